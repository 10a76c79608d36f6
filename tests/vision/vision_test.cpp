// `synet run` building blocks: preprocessing (stretch, letterbox, channel
// order, normalisation), the metadata form of the preprocessing block, the
// score map (direct or cosine to a prototype), robot.yaml parsing and the
// newest-frame capture mailbox.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "capture_thread.h"
#include "preprocess.h"
#include "preprocess_spec.h"
#include "run_config.h"
#include "score_map.h"

namespace synet::app {
namespace {

PreprocessSpec spec(int w, int h) {
  PreprocessSpec s;
  s.width = w;
  s.height = h;
  return s;
}

TEST(Preprocess, StretchNormalisesAndOrdersChannels) {
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(10, 128, 250));  // B, G, R
  PreprocessSpec s = spec(32, 24);
  std::vector<float> out(3 * 32 * 24);
  Preprocessor p(s);
  FrameMapping m;
  ASSERT_TRUE(p.run(img, out.data(), &m).ok());
  const size_t plane = 32 * 24;
  // RGB: channel 0 is red (250).
  EXPECT_NEAR(out[0], (250 / 255.f - 0.485f) / 0.229f, 1e-5);
  EXPECT_NEAR(out[plane + 100], (128 / 255.f - 0.456f) / 0.224f, 1e-5);
  EXPECT_NEAR(out[2 * plane + 700], (10 / 255.f - 0.406f) / 0.225f, 1e-5);
  EXPECT_DOUBLE_EQ(m.sx, 2.0);
  s.rgb = false;
  Preprocessor bgr(s);
  ASSERT_TRUE(bgr.run(img, out.data()).ok());
  EXPECT_NEAR(out[0], (10 / 255.f - 0.485f) / 0.229f, 1e-5);
}

TEST(Preprocess, LetterboxPadsTheShortSide) {
  cv::Mat img(20, 80, CV_8UC3, cv::Scalar(255, 255, 255));  // 4:1 into 40x40
  PreprocessSpec s = spec(40, 40);
  s.letterbox = true;
  s.pad_value = -7.f;
  std::vector<float> out(3 * 40 * 40);
  FrameMapping m;
  ASSERT_TRUE(Preprocessor(s).run(img, out.data(), &m).ok());
  // Scaled to 40x10, centred: rows 15..24 are image, the rest padding.
  EXPECT_FLOAT_EQ(out[0 * 40 + 5], -7.f);
  EXPECT_FLOAT_EQ(out[14 * 40 + 5], -7.f);
  EXPECT_NEAR(out[15 * 40 + 5], (1.f - 0.485f) / 0.229f, 1e-5);
  EXPECT_NEAR(out[24 * 40 + 5], (1.f - 0.485f) / 0.229f, 1e-5);
  EXPECT_FLOAT_EQ(out[25 * 40 + 5], -7.f);
  EXPECT_DOUBLE_EQ(m.sx, 2.0);
  EXPECT_DOUBLE_EQ(m.oy, -30.0);
}

TEST(Preprocess, RejectsEmptyAndOddFrames) {
  std::vector<float> out(3 * 8 * 8);
  Preprocessor p(spec(8, 8));
  EXPECT_FALSE(p.run(cv::Mat(), out.data()).ok());
  EXPECT_FALSE(p.run(cv::Mat(8, 8, CV_32FC3, cv::Scalar(0)), out.data()).ok());
  EXPECT_TRUE(p.run(cv::Mat(8, 8, CV_8UC1, cv::Scalar(3)), out.data()).ok());
  EXPECT_TRUE(p.run(cv::Mat(9, 5, CV_8UC4, cv::Scalar(3)), out.data()).ok());
}

TEST(PreprocessSpec, MetadataRoundTripAndErrors) {
  PreprocessSpec s = spec(320, 240);
  s.letterbox = true;
  s.rgb = false;
  s.mean = {0.5f, 0.25f, 0.125f};
  auto back = preprocess_from_metadata(preprocess_to_metadata(s), PreprocessSpec{});
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  EXPECT_EQ(back->width, 320);
  EXPECT_EQ(back->height, 240);
  EXPECT_TRUE(back->letterbox);
  EXPECT_FALSE(back->rgb);
  EXPECT_FLOAT_EQ(back->mean[2], 0.125f);
  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"preprocess.size", "320by240"}, {"preprocess.std", "1,0,1"}, {"preprocess.mean", "1,2"},
           {"preprocess.channels", "rgb"}, {"preprocess.gamma", "2"}, {"preprocess.scale", "nan"}}) {
    auto r = preprocess_from_metadata({{k, v}}, PreprocessSpec{});
    EXPECT_FALSE(r.ok()) << k << "=" << v;
    if (!r.ok()) {
      EXPECT_NE(r.status().message().find(k), std::string::npos) << r.status().message();
    }
  }
}

TEST(ScoreMap, DirectAndPrototypeCosine) {
  auto direct = ScoreMapper::create(Shape{1, 1, 2, 3}, {});
  ASSERT_TRUE(direct.ok());
  const float scores[6] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f};
  EXPECT_TRUE(direct->compute(scores));
  EXPECT_FLOAT_EQ(direct->map()[4], 0.5f);
  const float bad[6] = {0, 0, NAN, 0, 0, 0};
  EXPECT_FALSE(direct->compute(bad));
  EXPECT_FALSE(ScoreMapper::create(Shape{1, 4, 2, 2}, {}).ok());           // features need a prototype
  EXPECT_FALSE(ScoreMapper::create(Shape{1, 4, 2, 2}, {1, 0, 0}).ok());    // wrong length
  EXPECT_FALSE(ScoreMapper::create(Shape{2, 1, 2, 2}, {}).ok());           // batch 2
  auto proto = ScoreMapper::create(Shape{1, 2, 1, 2}, {2.f, 0.f});
  ASSERT_TRUE(proto.ok());
  const float feats[4] = {1.f, -3.f, 0.f, 4.f};  // pixel 0 = (1, 0), pixel 1 = (-3, 4)
  EXPECT_TRUE(proto->compute(feats));
  EXPECT_NEAR(proto->map()[0], 1.f, 1e-6);
  EXPECT_NEAR(proto->map()[1], -0.6f, 1e-6);
}

std::string write_temp(const std::string& text) {
  const std::string path = testing::TempDir() + "/robot_" + std::to_string(std::rand()) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(RunConfig, ReadsValuesAndRejectsTyposAndBadRanges) {
  auto c = load_run_config(write_temp(
      "%YAML:1.0\nmodel_id: 7\nsafety: {frame_budget_ms: 80, healthy_frames: 4}\n"
      "camera: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480, z: 0.7, pitch_deg: 20}\n"
      "corridor: {half_width_m: 0.35, stop_distance_m: 2.0}\nprototype: [1, 2, 3]\n"));
  ASSERT_TRUE(c.ok()) << c.status().to_string();
  EXPECT_EQ(c->model_id, 7);
  EXPECT_DOUBLE_EQ(c->safety.frame_budget_ms, 80);
  EXPECT_EQ(c->safety.healthy_frames, 4);
  EXPECT_TRUE(c->has_camera);
  EXPECT_NEAR(c->camera.pitch, 20 * 3.14159265358979 / 180, 1e-9);
  EXPECT_DOUBLE_EQ(c->camera.position.z(), 0.7);
  EXPECT_DOUBLE_EQ(c->corridor.stop_distance_m, 2.0);
  EXPECT_EQ(c->prototype.size(), 3u);
  auto typo = load_run_config(write_temp("%YAML:1.0\nsafety: {frame_budget: 80}\n"));
  ASSERT_FALSE(typo.ok());
  EXPECT_NE(typo.status().message().find("frame_budget"), std::string::npos);
  EXPECT_FALSE(load_run_config(write_temp("%YAML:1.0\nsafety: {frame_budget_ms: -1}\n")).ok());
  EXPECT_FALSE(load_run_config(write_temp("%YAML:1.0\ncorridor: {blocked_below: 9, clear_at_least: 3}\n")).ok());
  EXPECT_FALSE(load_run_config("/nonexistent/robot.yaml").ok());
  EXPECT_TRUE(load_run_config("").ok());  // defaults
}

// A source that produces numbered frames as fast as asked, then ends.
class CountingSource final : public FrameSource {
 public:
  explicit CountingSource(int n) : n_(n) {}
  ReadResult read(cv::Mat* f, std::string*) override {
    if (i_ >= n_) return ReadResult::kEnd;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    *f = cv::Mat(2, 2, CV_8UC3, cv::Scalar(++i_));
    return ReadResult::kFrame;
  }
  std::string describe() const override { return "counting"; }
  double fps() const override { return 0; }
  bool is_live() const override { return true; }

 private:
  int n_, i_ = 0;
};

TEST(CaptureThread, SlowConsumerGetsNewestFramesAndDropsAreCounted) {
  CaptureThread cap(std::make_unique<CountingSource>(40));
  cap.start();
  Frame f;
  uint64_t last = 0, taken = 0;
  for (;;) {
    const WaitResult r = cap.wait_newest(last, std::chrono::milliseconds(2000), &f);
    if (r == WaitResult::kEnd) break;
    ASSERT_EQ(r, WaitResult::kFrame);
    ASSERT_GT(f.seq, last);  // never an old frame twice
    EXPECT_EQ(f.image.at<cv::Vec3b>(0, 0)[0], static_cast<uint8_t>(f.seq));
    last = f.seq;
    ++taken;
    std::this_thread::sleep_for(std::chrono::milliseconds(9));  // slower than capture
  }
  cap.stop();
  EXPECT_EQ(cap.captured(), 40u);
  EXPECT_EQ(taken + cap.dropped(), 40u);
  EXPECT_GT(cap.dropped(), 0u);
}

TEST(CaptureThread, TimeoutWhenNoFrames) {
  class Silent final : public FrameSource {
   public:
    ReadResult read(cv::Mat*, std::string* e) override {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      *e = "no signal";
      return ReadResult::kError;
    }
    std::string describe() const override { return "silent"; }
    double fps() const override { return 0; }
    bool is_live() const override { return true; }
  };
  CaptureThread cap(std::make_unique<Silent>());
  cap.start();
  Frame f;
  EXPECT_EQ(cap.wait_newest(0, std::chrono::milliseconds(50), &f), WaitResult::kTimeout);
  EXPECT_GT(cap.read_errors(), 0u);
  EXPECT_EQ(cap.last_error(), "no signal");
  cap.stop();
}

}  // namespace
}  // namespace synet::app
