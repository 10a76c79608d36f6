// Where frames come from: a V4L2 camera index ("0"), a video file, an image
// folder (sorted by name), or a GStreamer pipeline (anything containing '!').
// Cameras and pipelines go through cv::VideoCapture; folders are read with
// cv::imread so an unreadable file is reported and skipped, not fatal.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "synet/status.h"

namespace synet::app {

enum class ReadResult { kFrame, kEnd, kError };

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Blocks until the next frame (cameras) or reads the next file.
  virtual ReadResult read(cv::Mat* frame, std::string* error) = 0;
  virtual std::string describe() const = 0;
  // Frames per second the source claims (0 = unknown); folders use the
  // rate they were opened with.
  virtual double fps() const = 0;
  virtual bool is_live() const = 0;  // a camera: frames are produced whether we read them or not
};

struct SourceOptions {
  double folder_fps = 10;  // pace for image folders and video files (0 = as fast as read)
  bool loop = false;       // restart folders / files at the end
};

Expected<std::unique_ptr<FrameSource>> open_frame_source(const std::string& spec, const SourceOptions& opt);

// The image files of a folder, sorted (png, jpg, jpeg, bmp, ppm, pgm, tif, tiff).
std::vector<std::string> list_images(const std::string& dir);

}  // namespace synet::app
