// `quadsight-cli disparity LEFT RIGHT --out D.pfm [--method poc|bm|sgbm] [--max-disp N]`: the dense
// disparity of a rectified pair (core/vision/disparity.h), written as a Middlebury PFM of the left
// image, in px, +inf where there is no estimate. Prints one summary line.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "app/cli/command.h"
#include "app/number_options.h"
#include "core/io/pfm.h"
#include "core/vision/disparity.h"
#include "core/io/image_file.h"

namespace qs::cli {
namespace {

struct DisparityCommandOptions {
  std::string left, right, out;
  std::string method = "poc";
  int max_disp = 64;
  bool no_lr_check = false;
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli disparity: " << message << "\n";
  return 2;
}

int RunDisparity(const DisparityCommandOptions& c) {
  DisparityOptions options;
  const std::optional<DisparityMethod> method = ParseDisparityMethod(c.method);
  if (!method) return Fail("--method: expected poc, bm or sgbm, got '" + c.method + "'");
  options.method = *method;
  options.max_disparity_px = c.max_disp;
  options.left_right_check = !c.no_lr_check;
  try {
    options.Validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    return Fail(what.rfind("max_disparity_px", 0) == 0
                    ? "--max-disp: " + what.substr(what.find(':') + 2)
                    : what);
  }
  cv::Mat images[2];
  const std::string* paths[2] = {&c.left, &c.right};
  for (int i = 0; i < 2; ++i) {
    try {
      images[i] = ReadImage(*paths[i], ImageMode::kColour, i == 0 ? "LEFT image" : "RIGHT image");
    } catch (const InputError& e) {
      return Fail(e.what());
    }
  }
  if (images[0].size() != images[1].size()) {
    return Fail("LEFT and RIGHT differ in size (" + std::to_string(images[0].cols) + "x" +
                std::to_string(images[0].rows) + " and " + std::to_string(images[1].cols) + "x" +
                std::to_string(images[1].rows) + ")");
  }

  const auto t0 = std::chrono::steady_clock::now();
  const DisparityMap map = ComputeDisparity(images[0], images[1], options);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!map.valid) return Fail(c.left + ", " + c.right + ": " + map.reason);
  try {
    WritePfm(c.out, map.disparity_px);
  } catch (const PfmError& e) {
    return Fail(std::string("--out: ") + e.what());
  }

  long long valid = 0;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (int y = 0; y < map.disparity_px.rows; ++y) {
    const float* d = map.disparity_px.ptr<float>(y);
    for (int x = 0; x < map.disparity_px.cols; ++x) {
      if (!std::isfinite(d[x])) continue;
      ++valid;
      lo = std::min(lo, d[x]);
      hi = std::max(hi, d[x]);
    }
  }
  std::printf("disparity %s %dx%d: valid %.1f%%, range %.2f..%.2f px, %.1f ms -> %s\n",
              DisparityMethodName(options.method), map.disparity_px.cols, map.disparity_px.rows,
              100.0 * static_cast<double>(valid) / static_cast<double>(map.disparity_px.total()),
              lo, hi, ms, c.out.c_str());
  return 0;
}

}  // namespace

void RegisterDisparityCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<DisparityCommandOptions>();
  CLI::App* cmd = app.add_subcommand("disparity",
                                     "Dense disparity of a rectified pair: Middlebury PFM of the "
                                     "left image, px, +inf where invalid");
  cmd->add_option("LEFT", o->left, "left image of the rectified pair")->required();
  cmd->add_option("RIGHT", o->right, "right image, the same size")->required();
  cmd->add_option("--out", o->out, "the PFM to write (x_right = x_left - d)")->required();
  cmd->add_option("--method", o->method,
                  "poc (hierarchical phase-only correlation), bm (OpenCV StereoBM) or sgbm (OpenCV "
                  "StereoSGBM); default poc");
  app::AddInteger(cmd, "--max-disp", &o->max_disp, NumberRange::Integer(1, 1024, "px"),
                  "largest disparity searched (default 64)");
  cmd->add_flag("--no-lr-check", o->no_lr_check,
                "keep estimates that fail the left-right consistency check");
  cmd->callback([&action, o] { action = [o] { return RunDisparity(*o); }; });
}

}  // namespace qs::cli
