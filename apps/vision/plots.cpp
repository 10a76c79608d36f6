#include "plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace synet::app {

namespace {

const cv::Scalar kColours[] = {{200, 80, 30}, {30, 30, 220}, {40, 160, 40}, {150, 40, 160}, {20, 150, 220}, {90, 90, 90}};

struct Frame {
  cv::Mat img;
  cv::Rect area;
  PlotSpec s;
  cv::Point at(double x, double y) const {
    const double fx = (x - s.x_min) / (s.x_max - s.x_min), fy = (y - s.y_min) / (s.y_max - s.y_min);
    return {area.x + static_cast<int>(std::lround(std::clamp(fx, 0.0, 1.0) * area.width)),
            area.y + area.height - static_cast<int>(std::lround(std::clamp(fy, 0.0, 1.0) * area.height))};
  }
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, std::fabs(v) >= 100 ? "%.0f" : "%.2g", v);
  return b;
}

Frame axes(const PlotSpec& s) {
  Frame f;
  f.s = s;
  f.img = cv::Mat(s.height, s.width, CV_8UC3, cv::Scalar(255, 255, 255));
  f.area = cv::Rect(60, 44, s.width - 80, s.height - 94);
  const cv::Scalar ink(40, 40, 40), grid(225, 225, 225);
  for (int k = 0; k <= 5; ++k) {
    const double x = s.x_min + (s.x_max - s.x_min) * k / 5, y = s.y_min + (s.y_max - s.y_min) * k / 5;
    const cv::Point px = f.at(x, s.y_min), py = f.at(s.x_min, y);
    cv::line(f.img, {px.x, f.area.y}, px, grid, 1);
    cv::line(f.img, py, {f.area.x + f.area.width, py.y}, grid, 1);
    cv::putText(f.img, num(x), {px.x - 12, px.y + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
    cv::putText(f.img, num(y), {py.x - 48, py.y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
  }
  cv::rectangle(f.img, f.area, ink, 1);
  // Title shrunk to fit the width.
  int base = 0;
  double scale = 0.55;
  while (scale > 0.3 && cv::getTextSize(s.title, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base).width > s.width - 70) scale -= 0.05;
  cv::putText(f.img, s.title, {60, 18}, cv::FONT_HERSHEY_SIMPLEX, scale, ink, 1, cv::LINE_AA);
  cv::putText(f.img, s.x_label, {f.area.x + f.area.width / 2 - 40, s.height - 14}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1,
              cv::LINE_AA);
  cv::putText(f.img, s.y_label, {4, 36}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
  return f;
}

Status save(const Frame& f, const std::string& path) {
  try {
    if (cv::imwrite(path, f.img)) return {};
  } catch (const cv::Exception&) {
  }
  return IoError("cannot write plot '" + path + "' (does the folder exist, and does the name end in .png?)");
}

}  // namespace

Status plot_lines(const PlotSpec& spec_in, const std::vector<Series>& series, const std::string& path) {
  PlotSpec spec = spec_in;
  if (spec.y_max <= spec.y_min) {
    double hi = -1e300, lo = 1e300;
    for (const Series& s : series)
      for (double v : s.y)
        if (std::isfinite(v)) {
          hi = std::max(hi, v);
          lo = std::min(lo, v);
        }
    spec.y_min = lo < hi ? std::min(0.0, lo) : 0;
    spec.y_max = lo < hi ? hi * 1.05 : 1;
  }
  Frame f = axes(spec);
  for (size_t i = 0; i < series.size(); ++i) {
    const cv::Scalar c = kColours[i % 6];
    const Series& s = series[i];
    for (size_t k = 1; k < std::min(s.x.size(), s.y.size()); ++k)
      if (std::isfinite(s.y[k - 1]) && std::isfinite(s.y[k]))
        cv::line(f.img, f.at(s.x[k - 1], s.y[k - 1]), f.at(s.x[k], s.y[k]), c, 2, cv::LINE_AA);
    const cv::Point legend(f.area.x + f.area.width - 200, f.area.y + 18 + 18 * static_cast<int>(i));
    cv::line(f.img, legend, legend + cv::Point(20, 0), c, 2, cv::LINE_AA);
    cv::putText(f.img, s.label.substr(0, 28), legend + cv::Point(26, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, c, 1, cv::LINE_AA);
  }
  return save(f, path);
}

Status plot_histogram(PlotSpec spec, const std::vector<double>& values, int bins, const std::string& path) {
  if (values.empty() || bins < 1) return InvalidArgument("histogram needs values and at least one bin");
  if (spec.x_max <= spec.x_min) {
    const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
    spec.x_min = *lo;
    spec.x_max = *hi > *lo ? *hi + (*hi - *lo) * 1e-6 : *lo + 1;
  }
  std::vector<double> count(static_cast<size_t>(bins), 0);
  for (double v : values) {
    const int b = static_cast<int>((v - spec.x_min) / (spec.x_max - spec.x_min) * bins);
    count[static_cast<size_t>(std::clamp(b, 0, bins - 1))] += 1;
  }
  spec.y_min = 0;
  spec.y_max = *std::max_element(count.begin(), count.end()) * 1.1;
  Frame f = axes(spec);
  for (int b = 0; b < bins; ++b) {
    const double x0 = spec.x_min + (spec.x_max - spec.x_min) * b / bins, x1 = spec.x_min + (spec.x_max - spec.x_min) * (b + 1) / bins;
    cv::rectangle(f.img, f.at(x0, count[static_cast<size_t>(b)]), f.at(x1, 0) - cv::Point(1, 0), kColours[0], cv::FILLED);
  }
  return save(f, path);
}

}  // namespace synet::app
