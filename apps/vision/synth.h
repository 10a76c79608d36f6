// Synthetic negatives (SyNeT): obstacles pasted into the ground region of a
// robot's images, for training and for annotation-free evaluation. Each
// cutout is scaled with its foot row as perspective would (objects lower in
// the image are nearer, so larger), placed with its foot inside the ground
// region, and blended (alpha, or Poisson with cv::seamlessClone). The result
// is the composite, the negative-object mask and the synthetic ground truth
// (the original labels with the object pixels non-traversable). Everything
// is a function of the seed.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "synet/status.h"

namespace synet::app {

struct Cutout {
  cv::Mat bgr;    // CV_8UC3
  cv::Mat alpha;  // CV_8UC1, same size; > 0 = object
  std::string name;
};

// RGBA images (alpha channel), or IMAGE + IMAGE_mask.png pairs, from a folder.
Expected<std::vector<Cutout>> load_cutouts(const std::string& dir);

struct SynthOptions {
  int per_image = 2;               // objects per image: uniform in [1, per_image]
  // Object height as a fraction of the image height, at the horizon row and at the bottom row.
  float height_at_horizon = 0.05f;
  float height_at_bottom = 0.45f;
  float band = 0.45f;              // no ground mask: the bottom `band` of the image is ground
  bool seamless = false;           // Poisson blending instead of alpha
  int max_tries = 20;              // placements tried per object before giving up
};

struct SynthResult {
  cv::Mat image;        // composite, CV_8UC3
  cv::Mat objects;      // CV_8UC1: 1 where an inserted obstacle is, else 0
  cv::Mat ground_truth; // CV_8UC1: labels (1 traversable, 0 not, 255 ignore) with objects set to 0
  int placed = 0;
};

// ground: CV_8UC1 (1 = ground where objects may stand) or empty (the bottom
// band). labels: the original ground truth or empty (then ground pixels are
// 1 and the rest 255). Errors for mismatched sizes or no cutouts.
Expected<SynthResult> synthesize(const cv::Mat& image, const cv::Mat& ground, const cv::Mat& labels,
                                 const std::vector<Cutout>& cutouts, const SynthOptions& opt, std::mt19937& rng);

}  // namespace synet::app
