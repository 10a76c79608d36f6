// Synthetic negatives: determinism, masks consistent with the composite,
// objects standing in the ground region, perspective scaling, bad input.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "synth.h"

namespace synet::app {
namespace {

std::vector<Cutout> red_disc() {
  Cutout c;
  c.bgr = cv::Mat(40, 20, CV_8UC3, cv::Scalar(0, 0, 255));
  c.alpha = cv::Mat::zeros(40, 20, CV_8UC1);
  cv::ellipse(c.alpha, cv::Point(10, 20), cv::Size(9, 19), 0, 0, 360, cv::Scalar(255), -1);
  c.name = "disc";
  return {c};
}

cv::Mat grey(int h, int w) { return cv::Mat(h, w, CV_8UC3, cv::Scalar(90, 140, 90)); }

TEST(Synth, DeterministicForASeed) {
  const auto cut = red_disc();
  SynthOptions o;
  o.per_image = 3;
  std::mt19937 a(42), b(42), c(43);
  auto r1 = synthesize(grey(120, 160), {}, {}, cut, o, a);
  auto r2 = synthesize(grey(120, 160), {}, {}, cut, o, b);
  auto r3 = synthesize(grey(120, 160), {}, {}, cut, o, c);
  ASSERT_TRUE(r1.ok() && r2.ok() && r3.ok());
  EXPECT_EQ(cv::norm(r1->image, r2->image, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(r1->objects, r2->objects, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(r1->objects, r3->objects, cv::NORM_L1) + cv::norm(r1->image, r3->image, cv::NORM_L1), 0);
}

TEST(Synth, MasksMatchTheCompositeAndStandOnTheGround) {
  const auto cut = red_disc();
  SynthOptions o;
  o.band = 0.5f;
  for (unsigned seed = 1; seed < 30; ++seed) {
    std::mt19937 rng(seed);
    auto r = synthesize(grey(120, 160), {}, {}, cut, o, rng);
    ASSERT_TRUE(r.ok());
    ASSERT_GE(r->placed, 1);
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 160; ++x) {
        const bool obj = r->objects.at<uint8_t>(y, x) == 1;
        const uint8_t gt = r->ground_truth.at<uint8_t>(y, x);
        if (obj) {
          EXPECT_EQ(gt, 0);
          EXPECT_GT(r->image.at<cv::Vec3b>(y, x)[2], 170) << "object pixel not mostly the cutout (alpha > 1/2)";
        } else {
          EXPECT_EQ(gt, y >= 60 ? 1 : 255) << y;
        }
      }
    // Each object's lowest pixel (its foot) lies in the ground band.
    for (int x = 0; x < 160; ++x)
      for (int y = 119; y >= 0; --y)
        if (r->objects.at<uint8_t>(y, x)) {
          EXPECT_GE(y, 55) << "foot above the ground region at column " << x;
          break;
        }
  }
}

TEST(Synth, NearerObjectsAreLarger) {
  // One object per image; its height should grow with its foot row.
  const auto cut = red_disc();
  SynthOptions o;
  o.per_image = 1;
  double sum_y = 0, sum_h = 0, sum_yh = 0, sum_yy = 0;
  int n = 0;
  for (unsigned seed = 1; seed < 60; ++seed) {
    std::mt19937 rng(seed);
    auto r = synthesize(grey(240, 320), {}, {}, cut, o, rng);
    ASSERT_TRUE(r.ok());
    if (r->placed != 1) continue;
    const cv::Rect box = cv::boundingRect(r->objects);
    const double foot = box.y + box.height, h = box.height;
    sum_y += foot;
    sum_h += h;
    sum_yh += foot * h;
    sum_yy += foot * foot;
    ++n;
  }
  ASSERT_GT(n, 20);
  const double cov = sum_yh / n - (sum_y / n) * (sum_h / n), var = sum_yy / n - (sum_y / n) * (sum_y / n);
  EXPECT_GT(cov / var, 0.2);  // slope of height over foot row: clearly positive
}

TEST(Synth, GroundMaskAndLabelsAreRespected) {
  const auto cut = red_disc();
  cv::Mat ground = cv::Mat::zeros(120, 160, CV_8UC1);
  ground(cv::Rect(100, 70, 50, 50)).setTo(1);  // only the right part is ground
  cv::Mat labels(120, 160, CV_8UC1, cv::Scalar(1));
  std::mt19937 rng(5);
  SynthOptions o;
  o.per_image = 2;
  auto r = synthesize(grey(120, 160), ground, labels, cut, o, rng);
  ASSERT_TRUE(r.ok());
  ASSERT_GE(r->placed, 1);
  const cv::Rect box = cv::boundingRect(r->objects);
  EXPECT_GE(box.x + box.width / 2, 95);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x)
      EXPECT_EQ(r->ground_truth.at<uint8_t>(y, x), r->objects.at<uint8_t>(y, x) ? 0 : 1);
}

TEST(Synth, BadInputIsAnError) {
  std::mt19937 rng(1);
  const auto cut = red_disc();
  SynthOptions o;
  EXPECT_FALSE(synthesize(cv::Mat(), {}, {}, cut, o, rng).ok());
  EXPECT_FALSE(synthesize(grey(10, 10), cv::Mat::ones(5, 5, CV_8UC1), {}, cut, o, rng).ok());
  EXPECT_FALSE(synthesize(grey(10, 10), cv::Mat::zeros(10, 10, CV_8UC1), {}, cut, o, rng).ok());
  EXPECT_FALSE(synthesize(grey(10, 10), {}, {}, {}, o, rng).ok());
  EXPECT_FALSE(load_cutouts("/nonexistent").ok());
}

}  // namespace
}  // namespace synet::app
