// `quadsight-cli shift A B [--window N] [--json]`: the phase-correlation translation that moves
// the content of A onto B (px, x right, y down) and the POC peak (the confidence).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "app/cli/command.h"
#include "app/number_options.h"
#include "core/vision/phase_correlation.h"
#include "core/io/image_file.h"

namespace qs::cli {
namespace {

struct ShiftOptions {
  std::string a, b;
  std::optional<int> window;
  bool json = false;
  bool whole_pixel = false;
  double band_limit = 1.0;
};

// The smallest window a phase correlation can be confident in (core/vision/phase_correlation.cpp).
constexpr int kMinWindowPx = 16;

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli shift: " << message << "\n";
  return 2;
}

int RunShift(const ShiftOptions& o) {
  cv::Mat a, b;
  try {
    a = ReadImage(o.a, ImageMode::kGrey, "image A");
    b = ReadImage(o.b, ImageMode::kGrey, "image B");
  } catch (const InputError& e) {
    return Fail(e.what());
  }
  if (a.size() != b.size()) {
    return Fail("A and B differ in size (" + std::to_string(a.cols) + "x" + std::to_string(a.rows) + " and " +
                std::to_string(b.cols) + "x" + std::to_string(b.rows) + ")");
  }
  cv::Rect roi(0, 0, a.cols, a.rows);
  if (o.window) {
    // The range --window allows ends at the image's smaller side; say which side narrowed it.
    const bool narrow = a.cols <= a.rows;
    const int side = std::min(a.cols, a.rows);
    const std::string side_text = "the image is " + std::to_string(side) + " px " + (narrow ? "wide" : "high");
    if (side < kMinWindowPx)
      return Fail(NarrowedRangeMessage("--window", std::to_string(*o.window),
                                       side_text + ", smaller than the " + std::to_string(kMinWindowPx) + " px minimum"));
    if (*o.window > side)
      return Fail(NarrowedRangeMessage("--window", std::to_string(*o.window),
                                       side_text + ": expected a window from " + std::to_string(kMinWindowPx) + " to " +
                                           std::to_string(side) + " px"));
    roi = cv::Rect((a.cols - *o.window) / 2, (a.rows - *o.window) / 2, *o.window, *o.window);  // the centre
  } else if (a.cols < 8 || a.rows < 8) {  // what PhaseCorrelator takes (under 16 px: never confident)
    return Fail("images smaller than 8 x 8 px");
  }
  PocOptions options;
  options.subpixel = !o.whole_pixel;
  options.band_limit = o.band_limit;
  PocResult r;
  try {
    r = PhaseCorrelator(roi.size(), options).Correlate(a(roi), b(roi));
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }
  if (o.json) {
    std::printf("{\"dx\": %.6f, \"dy\": %.6f, \"response\": %.6f, \"valid\": %s, \"sigma_px\": [%.6f, %.6f], \"reason\": %s}\n",
                r.shift_px.x(), r.shift_px.y(), r.peak, r.valid ? "true" : "false", r.sigma_px.x(), r.sigma_px.y(),
                r.valid ? "null" : ("\"" + std::string(r.reason) + "\"").c_str());
  } else {
    std::printf("dx %.4f px, dy %.4f px, response %.4f%s%s\n", r.shift_px.x(), r.shift_px.y(), r.peak,
                r.valid ? "" : " (not valid: ", r.valid ? "" : (std::string(r.reason) + ")").c_str());
  }
  return 0;
}

}  // namespace

void RegisterShiftCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<ShiftOptions>();
  CLI::App* cmd = app.add_subcommand("shift", "Phase-correlation translation of B relative to A: dx, dy (moves A's content onto B) and the peak");
  cmd->add_option("A", o->a, "first image")->required();
  cmd->add_option("B", o->b, "second image, the same size")->required();
  app::AddInteger(cmd, "--window", &o->window, NumberRange::Integer(kMinWindowPx, 1 << 16, "px"),
                  "correlate the central N x N window instead of the whole images");
  cmd->add_flag("--json", o->json, "print {\"dx\", \"dy\", \"response\", ...} as JSON");
  cmd->add_flag("--whole-pixel", o->whole_pixel, "no sub-pixel peak fit");
  NumberRange band = NumberRange::Between(0.0, 1.0, "");
  band.min_inclusive = false;
  app::AddNumber(cmd, "--band-limit", &o->band_limit, band, "fraction of the spectrum kept (default 1)");
  cmd->callback([&action, o] { action = [o] { return RunShift(*o); }; });
}

}  // namespace qs::cli
