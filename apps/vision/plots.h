// Small PNG charts drawn with OpenCV: line plots with several series (PR
// curves, object-centric FPR sweeps, score densities) and histograms
// (latency). Axes with ticks and a legend; nothing fancier.
#pragma once

#include <string>
#include <vector>

#include "synet/status.h"

namespace synet::app {

struct Series {
  std::string label;
  std::vector<double> x, y;
};

struct PlotSpec {
  std::string title, x_label, y_label;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // y_max <= y_min: fit the data
  int width = 640, height = 420;
};

Status plot_lines(const PlotSpec& spec, const std::vector<Series>& series, const std::string& path);
// Bars over [x_min, x_max) in `bins` bins (x range fitted to the data when x_max <= x_min).
Status plot_histogram(PlotSpec spec, const std::vector<double>& values, int bins, const std::string& path);

}  // namespace synet::app
