#include "core/hw/hw_sources.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "core/hw/camera_calibration.h"
#include "core/hw/camera_pair_source.h"
#include "core/hw/camera_v4l2.h"
#include "core/hw/image_folder_source.h"
#include "core/hw/spec_options.h"
#include "core/hw/video_camera.h"
#include "core/io/image_file.h"
#include "core/base/file_read.h"
#include "core/io/video_file.h"

namespace qs {
namespace {

bool IsCameraKind(const std::string& kind) {
  return kind == "cameras" || kind == "videos" || kind == "video" || kind == "images";
}

const std::vector<std::string>& KnownOptions(const std::string& kind) {
  static const std::vector<std::string> cameras{
      "calib", "size",          "fps",      "fourcc",     "max_skew_ms", "exposure",
      "gain",  "auto_exposure", "raw_mjpg", "timeout_ms", "attitude"};
  static const std::vector<std::string> videos{"times", "calib", "max_skew_ms", "attitude", "live"};
  static const std::vector<std::string> video{"calib", "attitude", "live"};
  static const std::vector<std::string> images{"calib", "rate_hz", "attitude"};
  if (kind == "cameras") return cameras;
  if (kind == "videos") return videos;
  if (kind == "video") return video;
  return images;
}

SpecOptions ParseFor(const SourceSpec& spec, std::size_t items, const char* what) {
  if (spec.rig != RigKind::kStereo)
    throw std::invalid_argument("source '" + spec.kind +
                                "': a camera pair is a stereo rig (the vergence rig is 'heads')");
  SpecOptions o = SpecOptions::Parse(spec.kind, spec.argument);
  o.RejectUnknown(KnownOptions(spec.kind));
  if (o.items().size() != items)
    throw std::invalid_argument("source '" + spec.kind + "': expected " + what + ", got '" +
                                spec.argument + "'");
  return o;
}

bool Flag(const SpecOptions& o, const std::string& key, bool fallback) {
  return o.Integer(key, fallback ? 1 : 0, 0, 1) == 1;
}

std::optional<Eigen::Vector3d> Attitude(const SpecOptions& o, const std::string& kind) {
  if (!o.has("attitude")) return std::nullopt;
  const std::string t = o.Text("attitude");
  SpecOptions parts = SpecOptions::Parse(kind, t);  // "r,p,y" parses as three items
  Eigen::Vector3d rpy;
  bool ok = parts.items().size() == 3;
  for (std::size_t i = 0; ok && i < 3; ++i) {
    char* end = nullptr;
    const std::string& s = parts.items()[i];
    rpy[static_cast<int>(i)] = std::strtod(s.c_str(), &end);
    ok = end == s.c_str() + s.size() && std::isfinite(rpy[static_cast<int>(i)]) &&
         std::abs(rpy[static_cast<int>(i)]) <= 180;
  }
  if (!ok)
    throw std::invalid_argument("source '" + kind + "': option attitude='" + t +
                                "': expected roll,pitch,yaw in degrees, each from -180 to 180");
  return rpy;
}

std::optional<StereoCalibration> Calibration(const SpecOptions& o, const std::string& kind) {
  if (!o.has("calib")) return std::nullopt;
  if (o.Text("calib").empty())
    throw std::invalid_argument("source '" + kind + "': option calib= names no file");
  return LoadPairCalibration(o.Text("calib"));
}

std::vector<std::int64_t> Times(const SpecOptions& o, std::size_t index, const std::string& kind) {
  if (!o.has("times")) return {};
  const SpecOptions parts = SpecOptions::Parse(kind, o.Text("times"));
  if (parts.items().size() != 2)
    throw std::invalid_argument("source '" + kind + "': option times='" + o.Text("times") +
                                "': expected two files TL,TR (one time per frame)");
  return LoadFrameTimes(parts.items()[index]);
}

std::unique_ptr<FrameSource> MakeCameras(const SourceSpec& spec, const Config& config) {
  const SpecOptions o = ParseFor(spec, 2, "two cameras A,B (an index or a /dev/video path each)");
  V4l2Settings s;
  o.Size("size", &s.width_px, &s.height_px);
  s.fps = o.Number("fps", 30.0, 1.0, 1000.0);
  s.fourcc = o.Text("fourcc", "MJPG");
  if (s.fourcc.size() != 4)
    throw std::invalid_argument("source 'cameras': option fourcc='" + s.fourcc +
                                "': expected four characters (MJPG, YUYV)");
  if (o.has("exposure")) s.exposure = o.Number("exposure", 0, -1e6, 1e6);
  if (o.has("gain")) s.gain = o.Number("gain", 0, -1e6, 1e6);
  if (o.has("auto_exposure")) s.auto_exposure = Flag(o, "auto_exposure", true);
  s.raw_mjpg = Flag(o, "raw_mjpg", true);
  CameraPairOptions p;
  p.name = "cameras:" + o.items()[0] + "," + o.items()[1];
  p.live = true;
  p.calibration = Calibration(o, spec.kind);
  p.calibration_label = o.Text("calib");
  p.max_skew_ms = o.Number("max_skew_ms", 0.0, 0.0, 10000.0);
  p.timeout_s = o.Integer("timeout_ms", 1000, 50, 60000) * 1e-3;
  p.attitude_rpy_deg = Attitude(o, spec.kind);
  p.default_fps = s.fps;
  p.expected_size = cv::Size(s.width_px, s.height_px);
  p.mount_rig = config.MakeStereoRig();
  if (o.items()[0] == o.items()[1])
    throw std::invalid_argument("source 'cameras': the two cameras are the same device");
  return std::make_unique<CameraPairSource>(std::make_unique<V4l2Camera>(o.items()[0], s),
                                            std::make_unique<V4l2Camera>(o.items()[1], s),
                                            std::move(p));
}

std::unique_ptr<FrameSource> MakeVideos(const SourceSpec& spec, const Config& config) {
  const bool sbs = spec.kind == "video";
  const SpecOptions o =
      ParseFor(spec, sbs ? 1 : 2, sbs ? "one side-by-side video file" : "two video files L,R");
  CameraPairOptions p;
  p.name = spec.kind + ":" + o.items()[0] + (sbs ? "" : "," + o.items()[1]);
  p.live = Flag(o, "live", false);
  p.calibration = Calibration(o, spec.kind);
  p.calibration_label = o.Text("calib");
  p.max_skew_ms = sbs ? 0.0 : o.Number("max_skew_ms", 0.0, 0.0, 10000.0);
  p.attitude_rpy_deg = Attitude(o, spec.kind);
  p.default_fps = config.simulation.camera_rate_hz;
  p.mount_rig = config.MakeStereoRig();
  std::vector<std::int64_t> tl, tr;
  if (!sbs) {
    tl = Times(o, 0, spec.kind);
    tr = Times(o, 1, spec.kind);
  }
  std::optional<PacedClock> paced;
  if (p.live) {
    PacedClock c;
    // Both files on one steady-clock epoch, a little ahead so that the readers are up.
    c.epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                     std::chrono::steady_clock::now().time_since_epoch())
                     .count() +
                 50'000'000;
    c.t_ref_ns = std::min(tl.empty() ? 0 : tl.front(), tr.empty() ? 0 : tr.front());
    paced = c;
  }
  std::unique_ptr<Camera> left, right;
  if (sbs) {
    left = std::make_unique<VideoCamera>(o.items()[0], std::vector<std::int64_t>{},
                                         VideoHalf::kLeft, paced);
    right = std::make_unique<VideoCamera>(o.items()[0], std::vector<std::int64_t>{},
                                          VideoHalf::kRight, paced);
  } else {
    left = std::make_unique<VideoCamera>(o.items()[0], std::move(tl), VideoHalf::kWhole, paced);
    right = std::make_unique<VideoCamera>(o.items()[1], std::move(tr), VideoHalf::kWhole, paced);
  }
  return std::make_unique<CameraPairSource>(std::move(left), std::move(right), std::move(p));
}

std::unique_ptr<FrameSource> MakeImages(const SourceSpec& spec, const Config& config) {
  const SpecOptions o = ParseFor(spec, 1, "a folder of image pairs (or a .csv list)");
  ImageFolderOptions f;
  f.rate_hz = o.Number("rate_hz", 2.0, 0.01, 100.0);
  f.calibration = Calibration(o, spec.kind);
  f.calibration_label = o.Text("calib");
  f.attitude_rpy_deg = Attitude(o, spec.kind);
  f.mount_rig = config.MakeStereoRig();
  return std::make_unique<ImageFolderSource>(o.items()[0], std::move(f));
}

// The images' size for a calibration without one (see the header).
cv::Size GuessSize(const SourceSpec& spec, const SpecOptions& o) {
  int w = 0, h = 0;
  if (spec.kind == "cameras" && o.Size("size", &w, &h)) return {w, h};
  if (spec.kind == "images") {
    const auto pairs = FindImagePairs(o.items()[0]);
    // From the header alone; a bad image is reported when the source reads it.
    try {
      const std::string bytes = ReadInputFile(pairs.front().first, kDefaultImageBudget.max_file_bytes, "image");
      const ImageHeader header = ParseImageHeader(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      if (header.ok() && CheckImageBudget(header, kDefaultImageBudget).empty())
        return {static_cast<int>(header.width), static_cast<int>(header.height)};
    } catch (const InputError&) {
    }
  }
  if (spec.kind == "videos" || spec.kind == "video") {
    cv::VideoCapture c;
    if (OpenVideoFile(o.items()[0], "video", &c).empty()) {
      w = static_cast<int>(c.get(cv::CAP_PROP_FRAME_WIDTH));
      h = static_cast<int>(c.get(cv::CAP_PROP_FRAME_HEIGHT));
      if (spec.kind == "video") w /= 2;
      if (w > 0 && h > 0) return {w, h};
    }
  }
  return {640, 480};
}

}  // namespace

void RegisterHardwareSources(SourceRegistry* registry) {
  registry->Register("cameras", MakeCameras);
  registry->Register("videos", MakeVideos);
  registry->Register("video", MakeVideos);
  registry->Register("images", MakeImages);
}

std::optional<StereoRig> StereoRigForSource(const SourceSpec& spec, const Config& config) {
  if (!IsCameraKind(spec.kind)) return std::nullopt;
  const std::size_t items = spec.kind == "cameras" || spec.kind == "videos" ? 2 : 1;
  const SpecOptions o = ParseFor(spec, items, "the source's items");
  const std::optional<StereoCalibration> calib = Calibration(o, spec.kind);
  if (!calib) return std::nullopt;
  const cv::Size size = calib->has_image_size()
                            ? cv::Size(calib->left.width_px, calib->left.height_px)
                            : GuessSize(spec, o);
  const PreparedRectification prep = PrepareRectification(*calib, size, spec.kind, o.Text("calib"));
  StereoRig rig = config.MakeStereoRig();
  rig.camera = prep.rig.camera;
  rig.baseline_m = prep.rig.baseline_m;
  return rig;
}

}  // namespace qs
