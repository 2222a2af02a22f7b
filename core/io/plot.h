// A small headless plot writer over OpenCV drawing (lines, markers, shaded bands, linear or
// logarithmic axes with labelled ticks, a legend), for the figures the CLI writes: the height
// sweep and the flight test. No window, no GL: core/ stays headless.
//
// Units are the caller's (the axis labels say them). Non-finite points, and points <= 0 on a
// log axis, are skipped (a line breaks there). RenderPlot never throws for data; WritePlotPng
// throws std::runtime_error naming the path when the file cannot be written.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace qs {

enum class PlotMarker { kNone, kCircle, kSquare, kTriangle, kDiamond };

struct PlotSeries {
  std::string label;                       // "" keeps it out of the legend
  std::vector<double> x, y;
  std::vector<double> band_lo, band_hi;    // optional shaded band (same length as x)
  cv::Scalar color{0, 0, 0};               // BGR
  bool line = true;
  PlotMarker marker = PlotMarker::kNone;
  int thickness = 2;
  bool dashed = false;
};

struct PlotOptions {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  std::optional<std::pair<double, double>> x_range, y_range;  // default: the data's, padded
  bool equal_aspect = false;              // one unit is as long on both axes (e.g. x-y tracks)
  int width_px = 960, height_px = 600;
  // "upper left" | "upper right" | "lower left" | "lower right" (inside the axes) | "outside right"
  std::string legend_position = "upper left";
};

cv::Mat RenderPlot(const std::vector<PlotSeries>& series, const PlotOptions& options);  // CV_8UC3
void WritePlotPng(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& options);

// A stacked bar chart: one bar per category, made of one segment per layer (the first at the
// bottom). Values below 0 or not finite are drawn as 0; the y axis is linear from 0.
struct BarLayer {
  std::string label;
  cv::Scalar color{0, 0, 0};  // BGR
  std::vector<double> values;  // one per category
};
struct BarChart {
  std::string title, x_label, y_label;
  std::vector<std::string> categories;
  std::vector<BarLayer> layers;
  std::vector<std::string> notes;  // optional text above each bar (same length as categories)
  int width_px = 960, height_px = 420;
  bool legend = true;  // right of the axes
};
cv::Mat RenderStackedBars(const BarChart& chart);  // CV_8UC3
// Panels stacked top to bottom (widths padded to the widest) into one PNG, written atomically;
// throws std::runtime_error naming the path when it cannot be written.
void WritePanelsPng(const std::string& path, const std::vector<cv::Mat>& panels);

}  // namespace qs
