#include "ui/device_choices.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "core/hw/spec_options.h"

namespace qs::ui {
namespace {

// A value the grammar carries as it is: no ';' (it ends an option) and, for an item, no ','.
std::string Checked(const std::string& field, const std::string& value, bool item) {
  if (value.empty()) throw std::invalid_argument(field + ": expected a value, got nothing");
  if (value.find(';') != std::string::npos || (item && value.find(',') != std::string::npos)) {
    throw std::invalid_argument(field + ": '" + value + "' holds '" + (item ? ", or ;" : ";") +
                                "', which a source specification cannot carry (rename or link the file)");
  }
  return value;
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The pair part: items and options of the kind that delivers the images.
struct PairPart {
  std::string kind;
  std::vector<std::string> items;
};

PairPart PairOf(const DeviceChoices& c) {
  switch (c.input) {
    case PairInput::kCameras:
      return {"cameras", {Checked("left camera", c.left, true), Checked("right camera", c.right, true)}};
    case PairInput::kVideos:
      return {"videos", {Checked("left video", c.left, true), Checked("right video", c.right, true)}};
    case PairInput::kSideBySide:
      return {"video", {Checked("side-by-side video", c.path, true)}};
    case PairInput::kImages:
      return {"images", {Checked("image folder", c.path, true)}};
  }
  throw std::invalid_argument("input: unknown kind");
}

}  // namespace

const char* PairInputName(PairInput input) {
  switch (input) {
    case PairInput::kCameras: return "cameras";
    case PairInput::kVideos: return "video files";
    case PairInput::kSideBySide: return "side-by-side video";
    case PairInput::kImages: return "image folder";
  }
  return "?";
}

SourceSpec ComposeSourceSpec(const DeviceChoices& c) {
  if (!(std::isfinite(c.max_skew_ms) && c.max_skew_ms >= 0.0 && c.max_skew_ms <= 10000.0))
    throw std::invalid_argument("max skew: expected 0 (the source's default) to 10000 ms, got " + Number(c.max_skew_ms));
  SourceSpec spec;
  if (c.rig == LiveRig::kHeads) {
    spec.kind = "heads";
    spec.rig = RigKind::kVergence;
    // The form core/hw/spec_options.h documents for the heads: "hid=..." first, then the cameras.
    spec.argument = "hid=" + Checked("controller", c.hid, true);
    // The simulated heads render their own cameras unless some are named.
    const bool own_cameras = c.input == PairInput::kCameras && c.left.empty() && c.right.empty();
    if (!own_cameras) {
      const PairPart p = PairOf(c);
      std::string cameras = p.kind == "cameras" ? "" : p.kind + ":";
      for (std::size_t i = 0; i < p.items.size(); ++i) cameras += (i ? "," : "") + p.items[i];
      spec.argument += ";cameras=" + cameras;
    }
    return spec;
  }

  const PairPart p = PairOf(c);
  spec.kind = p.kind;
  spec.rig = RigKind::kStereo;
  SpecOptions o = SpecOptions::Parse(p.kind, "");
  o.set_items(p.items);
  if (!c.calib_path.empty()) o.set("calib", Checked("calibration", c.calib_path, false));
  if (c.input == PairInput::kCameras) {
    if (c.width_px < 1 || c.width_px > 16384 || c.height_px < 1 || c.height_px > 16384)
      throw std::invalid_argument("size: expected width and height from 1 to 16384 px, got " + std::to_string(c.width_px) +
                                  "x" + std::to_string(c.height_px));
    if (!(std::isfinite(c.fps) && c.fps > 0.0 && c.fps <= 1000.0))
      throw std::invalid_argument("fps: expected a frame rate above 0 and up to 1000 Hz, got " + Number(c.fps));
    if (c.fourcc.size() != 4) throw std::invalid_argument("fourcc: expected four characters such as MJPG, got '" + c.fourcc + "'");
    o.set("size", std::to_string(c.width_px) + "x" + std::to_string(c.height_px));
    o.set("fps", Number(c.fps));
    o.set("fourcc", Checked("fourcc", c.fourcc, true));
  }
  if (c.max_skew_ms > 0.0 && (c.input == PairInput::kCameras || c.input == PairInput::kVideos))
    o.set("max_skew_ms", Number(c.max_skew_ms));
  spec.argument = o.ToString();
  return spec;
}

}  // namespace qs::ui
