#include "synth.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "frame_source.h"

namespace synet::app {

namespace {
namespace fs = std::filesystem;
}

Expected<std::vector<Cutout>> load_cutouts(const std::string& dir) {
  std::vector<Cutout> out;
  for (const std::string& f : list_images(dir)) {
    const fs::path p(f);
    if (p.stem().string().size() > 5 && p.stem().string().substr(p.stem().string().size() - 5) == "_mask") continue;
    cv::Mat img = cv::imread(f, cv::IMREAD_UNCHANGED);
    if (img.empty() || img.depth() != CV_8U) continue;
    Cutout c;
    c.name = p.filename().string();
    if (img.channels() == 4) {
      cv::cvtColor(img, c.bgr, cv::COLOR_BGRA2BGR);
      cv::extractChannel(img, c.alpha, 3);
    } else {
      const fs::path mask = p.parent_path() / (p.stem().string() + "_mask.png");
      c.alpha = cv::imread(mask.string(), cv::IMREAD_GRAYSCALE);
      if (c.alpha.empty() || c.alpha.size() != img.size()) continue;  // an image without its mask is not a cutout
      if (img.channels() == 1)
        cv::cvtColor(img, c.bgr, cv::COLOR_GRAY2BGR);
      else
        c.bgr = img;
    }
    if (cv::countNonZero(c.alpha) == 0) continue;
    out.push_back(std::move(c));
  }
  if (out.empty())
    return InvalidArgument("no obstacle cutouts in '" + dir + "': need RGBA PNGs or IMAGE + IMAGE_mask.png pairs");
  return out;
}

Expected<SynthResult> synthesize(const cv::Mat& image, const cv::Mat& ground_in, const cv::Mat& labels,
                                 const std::vector<Cutout>& cutouts, const SynthOptions& opt, std::mt19937& rng) {
  if (image.empty() || image.type() != CV_8UC3) return InvalidArgument("synth: image must be 8-bit BGR");
  if (cutouts.empty()) return InvalidArgument("synth: no cutouts");
  if (!ground_in.empty() && (ground_in.size() != image.size() || ground_in.type() != CV_8UC1))
    return InvalidArgument("synth: ground mask must be 8-bit, the image's size");
  if (!labels.empty() && (labels.size() != image.size() || labels.type() != CV_8UC1))
    return InvalidArgument("synth: label mask must be 8-bit, the image's size");
  const int h = image.rows, w = image.cols;
  cv::Mat ground;
  if (ground_in.empty()) {
    ground = cv::Mat::zeros(h, w, CV_8UC1);
    const int top = std::clamp(static_cast<int>(std::lround(h * (1.f - opt.band))), 0, h - 1);
    ground.rowRange(top, h).setTo(1);
  } else {
    ground = ground_in != 0;
    ground.setTo(1, ground);
  }
  // The horizon: the top of the ground region (objects there are smallest).
  int horizon = h - 1;
  for (int y = 0; y < h; ++y)
    if (cv::countNonZero(ground.row(y)) > 0) {
      horizon = y;
      break;
    }
  std::vector<cv::Point> feet;
  cv::findNonZero(ground, feet);
  if (feet.empty()) return InvalidArgument("synth: the ground mask is empty");

  SynthResult r;
  r.image = image.clone();
  r.objects = cv::Mat::zeros(h, w, CV_8UC1);
  if (labels.empty()) {
    r.ground_truth = cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
    r.ground_truth.setTo(1, ground);
  } else {
    r.ground_truth = labels.clone();
  }
  std::uniform_int_distribution<int> count(1, std::max(1, opt.per_image));
  std::uniform_int_distribution<size_t> pick(0, cutouts.size() - 1), foot(0, feet.size() - 1);
  std::uniform_real_distribution<float> jitter(0.8f, 1.2f);
  const int n = count(rng);
  for (int i = 0; i < n; ++i) {
    const Cutout& c = cutouts[pick(rng)];
    for (int attempt = 0; attempt < opt.max_tries; ++attempt) {
      const cv::Point f = feet[foot(rng)];
      const float t = h - 1 > horizon ? static_cast<float>(f.y - horizon) / static_cast<float>(h - 1 - horizon) : 1.f;
      const float frac = (opt.height_at_horizon + t * (opt.height_at_bottom - opt.height_at_horizon)) * jitter(rng);
      const int oh = std::max(4, static_cast<int>(std::lround(frac * h)));
      const int ow = std::max(4, static_cast<int>(std::lround(static_cast<double>(oh) * c.bgr.cols / c.bgr.rows)));
      // Foot point = bottom centre of the object; it must fit in the image.
      const cv::Rect box(f.x - ow / 2, f.y - oh + 1, ow, oh);
      if (box.x < 0 || box.y < 0 || box.x + box.width > w || box.y + box.height > h) continue;
      cv::Mat obj, alpha;
      cv::resize(c.bgr, obj, box.size(), 0, 0, cv::INTER_AREA);
      cv::resize(c.alpha, alpha, box.size(), 0, 0, cv::INTER_LINEAR);
      if (cv::countNonZero(alpha > 127) == 0) continue;
      cv::Mat roi = r.image(box);
      if (opt.seamless && box.width > 4 && box.height > 4 && box.x > 0 && box.y > 0 && box.x + box.width < w &&
          box.y + box.height < h) {
        cv::Mat m = alpha > 127;
        cv::Mat out;
        cv::seamlessClone(obj, r.image, m, cv::Point(box.x + box.width / 2, box.y + box.height / 2), out,
                          cv::NORMAL_CLONE);
        r.image = out;
      } else {
        for (int y = 0; y < box.height; ++y) {
          const uint8_t* a = alpha.ptr<uint8_t>(y);
          const cv::Vec3b* o = obj.ptr<cv::Vec3b>(y);
          cv::Vec3b* d = roi.ptr<cv::Vec3b>(y);
          for (int x = 0; x < box.width; ++x) {
            const float k = a[x] / 255.f;
            for (int ch = 0; ch < 3; ++ch)
              d[x][ch] = static_cast<uint8_t>(std::lround(k * o[x][ch] + (1.f - k) * d[x][ch]));
          }
        }
      }
      // The object's pixels (alpha above half) are the negative.
      cv::Mat objmask = alpha > 127;
      r.objects(box).setTo(1, objmask);
      r.ground_truth(box).setTo(0, objmask);
      ++r.placed;
      break;
    }
  }
  return r;
}

}  // namespace synet::app
