// `quadsight-cli height --rig stereo|vergence LEFT RIGHT ...`: the height from the user's own
// images (core/io/image_height.h), as JSON (--json) or one line; many pairs with --list.
//
// Exit codes: 2 for bad usage, a missing or unreadable image, images of different sizes, or a
// calibration file that cannot be read; 0 otherwise, also when no landmark is found or the
// calibration does not fit the images (then valid = false and the reason). With --list every row
// is written; the exit code is 2 if any row had an unreadable pair (named on stderr).
// `height --source SPEC` runs the ground station's pipeline over a frame source (a live pair,
// the heads, two videos, a recording, the simulator) instead: one CSV row per estimate and frame
// (frame,t_s,estimator,valid,h_m,sigma_m,reason), or one JSON object per line with --json.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli/command.h"
#include "app/cli/interrupt.h"
#include "app/cli/source_loop.h"
#include "app/number_options.h"
#include "core/pipeline/pipeline.h"
#include "core/io/image_height.h"
#include "core/io/image_list.h"
#include "core/io/pair_files.h"
#include "core/geometry/rotation.h"
#include "core/io/calibration_opencv.h"
#include "core/io/calibration_ros.h"
#include "core/io/height_report.h"
#include "core/io/rectification.h"
#include "core/sim/servo.h"
#include "core/io/image_file.h"

namespace qs::cli {
namespace {

struct HeightOptions {
  std::string rig = "stereo";
  std::string left, right;
  std::string calib;
  std::optional<double> fx_px, baseline_m;  // not given: the config's (or the calibration's)
  std::string hsv, attitude, angles, method = "refined";
  std::string config_path, list_path, out_path;
  bool json = false;
  // --source: the pipeline over a frame source.
  std::string source, cameras, hid;
  std::optional<std::int64_t> frames;
  std::optional<double> duration_s;
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli height: " << message << "\n";
  return 2;
}

// What stays the same for every pair of a run.
struct Setup {
  Config config;
  HsvThresholds hsv;
  Eigen::Matrix3d R_WB = Eigen::Matrix3d::Identity();
  std::optional<StereoCalibration> calib;
  std::unique_ptr<StereoRectifier> rectifier;
  EncoderSpec encoder;
  VergenceHeightOptions vergence_options;
};

// Reads one image; "" on success, else the one-line error.
std::string ReadImage(const std::string& path, cv::Mat* image) {
  try {
    *image = qs::ReadImage(path, ImageMode::kColour, "image");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string SizeText(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

// The camera for images of this size: the calibration's, --fx's, or the config's field of view
// at this size with the principal point at the centre.
CameraIntrinsics CameraFor(const HeightOptions& o, const Setup& s, const cv::Mat& image) {
  if (s.calib) {
    CameraIntrinsics k = s.calib->left;
    k.distortion = Distortion{};  // the images are rectified
    if (!s.calib->has_image_size()) {
      k.width_px = image.cols;
      k.height_px = image.rows;
    }
    return k;
  }
  const CameraConfig& c = s.config.camera;
  CameraIntrinsics k = (image.cols == c.width_px && image.rows == c.height_px)
                           ? c.ToIntrinsics()
                           : CameraIntrinsics::FromFov(image.cols, image.rows, c.fov_x_deg);
  if (o.fx_px) k.fx_px = k.fy_px = *o.fx_px;
  return k;
}

// One pair. `error` gets the exit-2 cases (unreadable, different sizes); otherwise the result.
ImageHeightResult RunPairOrThrow(const HeightOptions& o, const Setup& s, const std::string& left_path,
                                 const std::string& right_path, const std::optional<HeadAngles>& angles,
                                 std::string* error) {
  cv::Mat left, right;
  *error = ReadImage(left_path, &left);
  if (error->empty()) *error = ReadImage(right_path, &right);
  if (!error->empty()) return {};
  if (left.size() != right.size()) {
    *error = left_path + " and " + right_path + " differ in size (" + SizeText(left) + " and " + SizeText(right) + ")";
    return {};
  }
  if (o.rig == "stereo") {
    StereoRig rig = s.config.MakeStereoRig();
    if (s.rectifier) {
      const StereoRig rectified = RectifiedStereoRig(*s.calib);
      rig.camera = rectified.camera;
      rig.baseline_m = rectified.baseline_m;
    } else {
      rig.camera = CameraFor(o, s, left);
      if (s.calib) rig.baseline_m = s.calib->baseline_m();
      if (o.baseline_m) rig.baseline_m = *o.baseline_m;
    }
    StereoHeightOptions so;
    so.landmark_radius_m = s.config.landmark.radius_m;
    if (s.calib) so.calibration = s.calib->uncertainty;  // its propagated part of sigma (systematic)
    return StereoHeightFromImages(left, right, rig, s.rectifier.get(), s.hsv, s.R_WB, so);
  }
  VergenceRig rig = s.config.MakeVergenceRig();
  rig.camera = CameraFor(o, s, left);
  return VergenceHeightFromImages(left, right, rig, *angles, s.encoder, s.hsv, s.R_WB, s.vergence_options);
}

// The same; a rig that the options make invalid (the rig's own Validate) is the input's error.
ImageHeightResult RunPair(const HeightOptions& o, const Setup& s, const std::string& left_path,
                          const std::string& right_path, const std::optional<HeadAngles>& angles, std::string* error) {
  try {
    return RunPairOrThrow(o, s, left_path, right_path, angles, error);
  } catch (const std::invalid_argument& e) {
    *error = e.what();
    return {};
  }
}

// A1,A2,A3[,A4]: pans of heads 1 and 2, tilt of head 2 (the paper's a3), and optionally head 1's
// tilt (taken equal to a3 when absent, as for heads that tilt together).
std::optional<HeadAngles> ParseAngles(const std::string& text) {
  std::vector<double> a;
  if (!ParseNumberList(text, &a) || (a.size() != 3 && a.size() != 4)) return std::nullopt;
  return HeadAngles{{a[0], a.size() == 4 ? a[3] : a[2]}, {a[1], a[2]}};
}

void PrintOne(const HeightOptions& o, const ImageHeightResult& r) {
  if (o.json) {
    std::cout << ImageHeightToJson(r) << "\n";
    return;
  }
  if (!r.valid) {
    std::printf("%s: no height: %s\n", r.system.c_str(), r.reason.c_str());
    return;
  }
  std::printf("%s: h = %.4f m +- %.2f mm", r.system.c_str(), r.h_m, 1000 * r.sigma_m);
  if (r.disparity_px) std::printf(" (disparity %.3f px)", *r.disparity_px);
  std::printf("\n");
}


int RunList(const HeightOptions& o, const Setup& s) {
  ImageList list;
  try {
    list = ReadImageList(o.list_path);  // the whole list is checked before any pair is measured
  } catch (const InputError& e) {
    return Fail(e.what());
  }
  if (o.rig == "vergence" && !list.has_angles)
    return Fail(o.list_path + ":1: --rig vergence needs columns a1,a2,a3 (joint angles, rad)");
  TableOutput table("--out", o.out_path);
  std::ostream& out = table.stream();
  out << ImageHeightCsvHeader() << "\n";
  const std::filesystem::path base = std::filesystem::path(o.list_path).parent_path();
  auto resolve = [&](const std::string& p) {
    const std::filesystem::path path(p);
    return (path.is_absolute() || base.empty() ? path : base / path).string();
  };
  int pairs = 0, valid = 0;
  std::string first_error;
  for (const ImageListRow& row : list.rows) {
    const std::string where = o.list_path + ":" + std::to_string(row.line) + ": ";
    std::optional<HeadAngles> angles;
    std::string error;
    ImageHeightResult r;
    r.system = o.rig;
    if (o.rig == "vergence") {
      const std::vector<double>& a = row.angles_rad;
      angles = HeadAngles{{a[0], a.size() == 4 ? a[3] : a[2]}, {a[1], a[2]}};
    }
    if (error.empty()) {
      r = RunPair(o, s, resolve(row.left), resolve(row.right), angles, &error);
      if (!error.empty()) error = where + error;
    }
    if (!error.empty()) {
      r = ImageHeightResult{};
      r.system = o.rig;
      r.reason = error;
      if (first_error.empty()) first_error = error;
      std::cerr << "quadsight-cli height: " << error << "\n";
    }
    out << ImageHeightToCsvRow(row.left, row.right, r) << "\n";
    ++pairs;
    valid += r.valid ? 1 : 0;
  }
  table.Commit();
  std::cerr << "height: " << pairs << " pairs, " << valid << " with a height"
            << (o.out_path.empty() ? "" : " -> " + o.out_path) << "\n";
  return first_error.empty() ? 0 : 2;
}

// A JSON string literal of s.
std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

int RunSource(const HeightOptions& o) {
  RigKind rig;
  if (!ParseRigName(o.rig, &rig)) return Fail("--rig: expected stereo or vergence, got '" + o.rig + "'");
  if (!o.left.empty() || !o.right.empty() || !o.list_path.empty()) return Fail("give LEFT RIGHT, --list or --source, not two");
  if (o.fx_px || o.baseline_m || !o.angles.empty() || !o.attitude.empty())
    return Fail("--fx, --baseline, --angles and --attitude are for LEFT RIGHT images; a source brings its own "
                "(--calib, the encoders, attitude=R,P,Y in the source's options)");
  std::optional<Config> config = LoadConfigOrReport(o.config_path);
  if (!config) return 2;
  std::string error;
  if (!o.hsv.empty() && !ParseHsv(o.hsv, &config->hsv, &error)) return Fail(error);
  SourceSpec spec;
  try {
    spec = SourceSpec::Parse(ComposeSourceSpec(o.source, o.cameras, o.calib, o.hid), rig);
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }
  std::unique_ptr<Pipeline> pipeline;
  // Built once the source is open: a calibrated pair brings its own rectified geometry.
  auto open = [&](const FrameSource& source) {
    PipelineOptions options;
    options.dense_disparity = false;
    options.stereo_rig = source.stereo_rig();
    if (const StereoCalibrationUncertainty* u = source.stereo_uncertainty()) options.stereo_uncertainty = *u;  // into sigma
    pipeline = std::make_unique<Pipeline>(*config, options);
  };
  TableOutput table("--out", o.out_path);
  std::ostream& out = table.stream();
  if (!o.json) out << "frame,t_s,estimator,valid,h_m,sigma_m,reason\n";
  PipelineState state;
  long long frames = 0, valid = 0;
  SourceLoopLimits limits;
  limits.frames = o.frames.value_or(0);
  limits.duration_s = o.duration_s.value_or(0.0);
  bool interrupted = false;
  const int rc = ForEachPair("height", spec, *config, limits, [&](const FramePair& pair) {
    const PipelineSnapshot snap = pipeline->Step(WithoutTruth(pair), &state);
    const double t_s = static_cast<double>(pair.t_ns) * 1e-9;
    for (const HeightEstimate& e : snap.estimates) {
      char row[160];
      if (o.json) {
        std::snprintf(row, sizeof row, "{\"frame\": %lld, \"t_s\": %.6f, \"estimator\": \"%s\", \"valid\": %s, ", frames,
                      t_s, HeightSourceName(e.source), e.valid ? "true" : "false");
        out << row;
        if (e.valid) {
          std::snprintf(row, sizeof row, "\"h_m\": %.6f, \"sigma_m\": %.6f, ", e.h_m, e.sigma_m);
          out << row;
        } else {
          out << "\"h_m\": null, \"sigma_m\": null, ";
        }
        out << "\"reason\": " << JsonString(e.reason) << "}\n";
      } else {
        std::snprintf(row, sizeof row, "%lld,%.6f,%s,%d,", frames, t_s, HeightSourceName(e.source), e.valid ? 1 : 0);
        out << row;
        if (e.valid) {
          std::snprintf(row, sizeof row, "%.6f,%.6f,", e.h_m, e.sigma_m);
          out << row;
        } else {
          out << ",,";
        }
        std::string reason = e.reason;
        for (char& c : reason)
          if (c == ',' || c == '\n') c = ';';
        out << reason << "\n";
      }
      if (e.valid && e.source == HeightSource::kFused) ++valid;
    }
    ++frames;
    return static_cast<bool>(out);
  }, open, &interrupted);
  if (rc != 0) return rc;
  if (!out) return Fail("cannot write the output");
  table.Commit();  // the rows of every frame that was finished, also after Ctrl-C
  if (interrupted) {
    std::cerr << "quadsight-cli height: interrupted after " << frames << " frames from " << spec.ToString()
              << (o.out_path.empty() ? "" : "; wrote them to " + o.out_path) << "\n";
    return kInterruptedExit;
  }
  std::cerr << "height: " << frames << " frames from " << spec.ToString() << ", " << valid << " with a fused height"
            << (o.out_path.empty() ? "" : " -> " + o.out_path) << "\n";
  return 0;
}

int RunHeight(const HeightOptions& o) {
  if (!o.source.empty()) return RunSource(o);
  if (!o.cameras.empty() || !o.hid.empty() || o.frames || o.duration_s)
    return Fail("--cameras, --hid, --frames and --duration are for --source");
  if (o.rig != "stereo" && o.rig != "vergence") return Fail("--rig: expected stereo or vergence, got '" + o.rig + "'");
  const bool list = !o.list_path.empty();
  if (list && (!o.left.empty() || !o.right.empty())) return Fail("give LEFT RIGHT or --list, not both");
  if (!list && (o.left.empty() || o.right.empty())) return Fail("expected LEFT and RIGHT images (or --list FILE.csv)");
  if (!o.calib.empty() && (o.fx_px || o.baseline_m)) return Fail("--calib and --fx/--baseline exclude each other");
  if (o.rig == "vergence" && (!o.calib.empty() || o.baseline_m))
    return Fail("--calib and --baseline are for --rig stereo (the vergence rig comes from --config)");
  const std::optional<Config> config = LoadConfigOrReport(o.config_path);
  if (!config) return 2;
  Setup s;
  s.config = *config;
  s.hsv = config->hsv;
  std::string error;
  if (!o.hsv.empty() && !ParseHsv(o.hsv, &s.hsv, &error)) return Fail(error);
  if (!o.attitude.empty()) {
    std::vector<double> a;
    if (!ParseNumberList(o.attitude, &a) || a.size() != 3)
      return Fail("--attitude: expected ROLL,PITCH,YAW in rad, got '" + o.attitude + "'");
    s.R_WB = RotationFromEulerZyx({a[0], a[1], a[2]});
  }
  if (!o.calib.empty()) {
    try {
      const std::size_t comma = o.calib.find(',');
      s.calib = comma == std::string::npos
                    ? LoadOpenCvStereoCalibration(o.calib)
                    : LoadRosStereoCalibration(o.calib.substr(0, comma), o.calib.substr(comma + 1));
      if (s.calib->rectification) {
        s.rectifier = std::make_unique<StereoRectifier>(*s.calib);
        RectifiedStereoRig(*s.calib);  // checked here, where its error names the file
      }
    } catch (const CalibrationError& e) {
      return Fail(e.what());
    } catch (const std::invalid_argument& e) {
      return Fail(o.calib + ": " + e.what());
    }
  }
  if (o.method != "refined" && o.method != "closed")
    return Fail("--method: expected refined or closed, got '" + o.method + "'");
  s.vergence_options.method = o.method == "closed" ? VergenceMethod::kClosedForm : VergenceMethod::kRefined;
  s.vergence_options.landmark_radius_m = config->landmark.radius_m;
  s.encoder = EncoderSpec::Profile(config->vergence.servo_profile);
  if (list) return RunList(o, s);

  std::optional<HeadAngles> angles;
  if (o.rig == "vergence") {
    if (o.angles.empty()) return Fail("--rig vergence needs --angles A1,A2,A3 (the encoders' joint angles, rad)");
    angles = ParseAngles(o.angles);
    if (!angles) return Fail("--angles: expected A1,A2,A3 or A1,A2,A3,A4 in rad, got '" + o.angles + "'");
  }
  const ImageHeightResult r = RunPair(o, s, o.left, o.right, angles, &error);
  if (!error.empty()) return Fail(error);
  PrintOne(o, r);
  return 0;
}

}  // namespace

void RegisterHeightCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<HeightOptions>();
  CLI::App* cmd = app.add_subcommand(
      "height",
      "Height from your own images: a rectified stereo pair, or two head images with their joint angles");
  cmd->add_option("LEFT", o->left, "left image (vergence: head 1, at -D/2)");
  cmd->add_option("RIGHT", o->right, "right image (vergence: head 2), the same size");
  cmd->add_option("--rig", o->rig, "stereo (default) or vergence");
  cmd->add_option("--calib", o->calib,
                  "stereo calibration: an OpenCV file (K1 D1 K2 D2 R T [R1 R2 P1 P2 Q]) or two ROS camera_info "
                  "files LEFT.yaml,RIGHT.yaml; with a rectification (R1..P2) the pair is rectified first, "
                  "otherwise it is taken as rectified");
  app::AddNumber(cmd, "--fx", &o->fx_px, NumberRange::Between(1.0, 1e6, "px"),
                 "focal length instead of the config's 60 deg field of view");
  NumberRange baseline = NumberRange::Between(0.0, 10.0, "m");  // the rig's own bound (core/geometry/rigs)
  baseline.min_inclusive = false;
  app::AddNumber(cmd, "--baseline", &o->baseline_m, baseline,
                 "stereo baseline, default the config's 0.15");
  cmd->add_option("--hsv", o->hsv, "thresholds H0,H1,S0,S1,V0,V1 (OpenCV 8-bit scale); default the config's");
  cmd->add_option("--attitude", o->attitude, "craft attitude ROLL,PITCH,YAW (rad, Z-Y-X); default level");
  cmd->add_option("--angles", o->angles,
                  "vergence: encoder angles A1,A2,A3[,A4] (rad): pan of head 1, pan of head 2 (inwards "
                  "positive), tilt of head 2, and head 1's tilt (default: A3)");
  cmd->add_option("--method", o->method, "vergence estimator: refined (default, two-ray triangulation) or closed "
                                         "(the paper's closed form)");
  cmd->add_option("--config", o->config_path, "configuration (camera, rigs, landmark, servo profile); default built-in");
  cmd->add_option("--list", o->list_path,
                  "CSV with a header: left,right (and a1,a2,a3[,a4] for vergence); relative paths are relative to "
                  "the list's folder. Writes one CSV row per pair");
  cmd->add_option("--out", o->out_path, "with --list: the CSV to write (default stdout)");
  cmd->add_flag("--json", o->json, "print the result as JSON (--source: one object per line)");
  cmd->add_option("--source", o->source,
                  "run the ground station's pipeline over a frame source instead of LEFT RIGHT: cameras (with "
                  "--cameras A,B --calib F), heads (with --hid and --cameras), videos:L,R, video:SIDE_BY_SIDE, "
                  "images:DIR, replay:F.qsdb, sim; one row per estimate and frame");
  AddLiveSourceFlags(cmd, &o->cameras, nullptr, &o->hid);  // --calib above serves both
  app::AddInteger(cmd, "--frames", &o->frames, NumberRange::Integer(0, std::nullopt),
                  "--source: stop after N frames (default: the source's end or Ctrl-C)");
  app::AddNumber(cmd, "--duration", &o->duration_s, NumberRange::Between(0.0, 86400.0, "s"),
                 "--source: stop after S seconds of source time");
  cmd->callback([&action, o] { action = [o] { return RunHeight(*o); }; });
}

}  // namespace qs::cli
