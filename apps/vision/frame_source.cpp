#include "frame_source.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace synet::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Sleeps so that successive reads come 1/fps apart (files play back at their
// nominal rate instead of as fast as the disk allows).
class Pacer {
 public:
  explicit Pacer(double fps) : period_(fps > 0 ? std::chrono::duration<double>(1.0 / fps) : std::chrono::duration<double>(0)) {}
  void wait() {
    if (period_.count() <= 0) return;
    const auto now = Clock::now();
    if (next_ > now) std::this_thread::sleep_until(next_);
    next_ = std::max(next_, now) + std::chrono::duration_cast<Clock::duration>(period_);
  }

 private:
  std::chrono::duration<double> period_;
  Clock::time_point next_{};
};

class FolderSource final : public FrameSource {
 public:
  FolderSource(std::string dir, std::vector<std::string> files, const SourceOptions& o)
      : dir_(std::move(dir)), files_(std::move(files)), opt_(o), pacer_(o.folder_fps) {}
  ReadResult read(cv::Mat* frame, std::string* error) override {
    if (next_ >= files_.size()) {
      if (!opt_.loop) return ReadResult::kEnd;
      next_ = 0;
    }
    pacer_.wait();
    const std::string& f = files_[next_++];
    *frame = cv::imread(f, cv::IMREAD_COLOR);
    if (frame->empty()) {
      *error = "cannot decode image '" + f + "' (skipped)";
      return ReadResult::kError;
    }
    return ReadResult::kFrame;
  }
  std::string describe() const override { return "folder " + dir_ + " (" + std::to_string(files_.size()) + " images)"; }
  double fps() const override { return opt_.folder_fps; }
  bool is_live() const override { return false; }

 private:
  std::string dir_;
  std::vector<std::string> files_;
  SourceOptions opt_;
  Pacer pacer_;
  size_t next_ = 0;
};

class CaptureSource final : public FrameSource {
 public:
  CaptureSource(std::string spec, bool live, const SourceOptions& o)
      : spec_(std::move(spec)), live_(live), opt_(o), pacer_(live ? 0 : o.folder_fps) {}
  bool open() {
    if (live_ && spec_.find('!') == std::string::npos) return cap_.open(std::stoi(spec_), cv::CAP_ANY);
    if (spec_.find('!') != std::string::npos) return cap_.open(spec_, cv::CAP_GSTREAMER);
    return cap_.open(spec_, cv::CAP_ANY);
  }
  ReadResult read(cv::Mat* frame, std::string* error) override {
    pacer_.wait();
    if (cap_.read(*frame) && !frame->empty()) return ReadResult::kFrame;
    if (!live_ && opt_.loop && cap_.set(cv::CAP_PROP_POS_FRAMES, 0) && cap_.read(*frame) && !frame->empty())
      return ReadResult::kFrame;
    if (!live_) return ReadResult::kEnd;
    *error = "camera '" + spec_ + "' returned no frame";
    return ReadResult::kError;
  }
  std::string describe() const override { return (live_ ? "camera " : "video ") + spec_; }
  double fps() const override {
    const double f = cap_.get(cv::CAP_PROP_FPS);
    return f > 0 && f < 1000 ? f : 0;
  }
  bool is_live() const override { return live_; }

 private:
  std::string spec_;
  bool live_;
  SourceOptions opt_;
  Pacer pacer_;
  mutable cv::VideoCapture cap_;
};

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

}  // namespace

std::vector<std::string> list_images(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".ppm" || ext == ".pgm" ||
        ext == ".tif" || ext == ".tiff")
      out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

Expected<std::unique_ptr<FrameSource>> open_frame_source(const std::string& spec, const SourceOptions& opt) {
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    auto files = list_images(spec);
    if (files.empty()) return InvalidArgument("source folder '" + spec + "' has no images (png, jpg, bmp, ppm, tif)");
    return std::unique_ptr<FrameSource>(std::make_unique<FolderSource>(spec, std::move(files), opt));
  }
  const bool pipeline = spec.find('!') != std::string::npos;
  const bool camera = all_digits(spec);
  if (!pipeline && !camera && !fs::exists(spec, ec))
    return InvalidArgument("source '" + spec +
                           "' is not a camera index, an existing video file or folder, or a GStreamer pipeline");
  auto src = std::make_unique<CaptureSource>(spec, camera || pipeline, opt);
  if (!src->open())
    return IoError("cannot open source '" + spec + "'" +
                   (camera ? " (is the camera connected, and is /dev/video" + spec + " readable?)" : ""));
  return std::unique_ptr<FrameSource>(std::move(src));
}

}  // namespace synet::app
