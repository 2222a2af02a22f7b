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
    SpecOptions o = SpecOptions::Parse("heads", "");
    o.set("hid", Checked("controller", c.hid, true));
    // The simulated heads render their own cameras unless some are named.
    const bool own_cameras = c.input == PairInput::kCameras && c.left.empty() && c.right.empty();
    if (!own_cameras) {
      const PairPart p = PairOf(c);
      std::string cameras = p.kind == "cameras" ? "" : p.kind + ":";
      for (std::size_t i = 0; i < p.items.size(); ++i) cameras += (i ? "," : "") + p.items[i];
      o.set("cameras", cameras);
    }
    spec.argument = o.ToString();
    return spec;
  }

  const PairPart p = PairOf(c);
  spec.kind = p.kind;
  spec.rig = RigKind::kStereo;
  SpecOptions o = SpecOptions::Parse(p.kind, "");
  o.set_items(p.items);
  if (!c.calib_path.empty()) o.set("calib", Checked("calibration", c.calib_path, false));
  if (c.input == PairInput::kCameras) {
    // 0 (or "") leaves a setting to the source's default.
    if ((c.width_px != 0 || c.height_px != 0) &&
        (c.width_px < 1 || c.width_px > 16384 || c.height_px < 1 || c.height_px > 16384))
      throw std::invalid_argument("size: expected width and height from 1 to 16384 px, got " + std::to_string(c.width_px) +
                                  "x" + std::to_string(c.height_px));
    if (!(std::isfinite(c.fps) && c.fps >= 0.0 && c.fps <= 1000.0))
      throw std::invalid_argument("fps: expected a frame rate up to 1000 Hz (0: the camera's default), got " + Number(c.fps));
    if (!c.fourcc.empty() && c.fourcc.size() != 4)
      throw std::invalid_argument("fourcc: expected four characters such as MJPG, got '" + c.fourcc + "'");
    if (c.width_px != 0) o.set("size", std::to_string(c.width_px) + "x" + std::to_string(c.height_px));
    if (c.fps > 0.0) o.set("fps", Number(c.fps));
    if (!c.fourcc.empty()) o.set("fourcc", Checked("fourcc", c.fourcc, true));
  }
  if (c.max_skew_ms > 0.0 && (c.input == PairInput::kCameras || c.input == PairInput::kVideos))
    o.set("max_skew_ms", Number(c.max_skew_ms));
  spec.argument = o.ToString();
  return spec;
}

std::optional<DeviceChoices> ChoicesFromSpec(const SourceSpec& spec) {
  DeviceChoices c;
  try {
    SpecOptions o = SpecOptions::Parse(spec.kind, spec.argument);
    std::vector<std::string> items = o.items();
    if (spec.kind == "heads") {
      c.rig = LiveRig::kHeads;
      c.hid = o.Text("hid", "sim");
      if (!o.has("cameras")) {
        c.left.clear();
        c.right.clear();
        return c;
      }
      // cameras=A,B or cameras=KIND:ITEMS
      const std::string cameras = o.Text("cameras");
      const auto colon = cameras.find(':');
      SourceSpec inner;
      inner.kind = colon == std::string::npos ? "cameras" : cameras.substr(0, colon);
      inner.argument = colon == std::string::npos ? cameras : cameras.substr(colon + 1);
      std::optional<DeviceChoices> pair = ChoicesFromSpec(inner);
      if (!pair) return std::nullopt;
      pair->rig = LiveRig::kHeads;
      pair->hid = c.hid;
      return pair;
    }
    if (spec.kind == "cameras" || spec.kind == "videos") {
      if (items.size() != 2) return std::nullopt;
      c.input = spec.kind == "cameras" ? PairInput::kCameras : PairInput::kVideos;
      c.left = items[0];
      c.right = items[1];
    } else if (spec.kind == "video" || spec.kind == "images") {
      if (items.size() != 1) return std::nullopt;
      c.input = spec.kind == "video" ? PairInput::kSideBySide : PairInput::kImages;
      c.path = items[0];
    } else {
      return std::nullopt;
    }
    c.calib_path = o.Text("calib");
    c.max_skew_ms = o.Number("max_skew_ms", 0.0, 0.0, 10000.0);
    if (c.input == PairInput::kCameras) {
      if (!o.Size("size", &c.width_px, &c.height_px)) c.width_px = c.height_px = 0;
      c.fps = o.Number("fps", 0.0, 0.0, 1000.0);
      c.fourcc = o.Text("fourcc");
    }
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
  return c;
}

}  // namespace qs::ui
