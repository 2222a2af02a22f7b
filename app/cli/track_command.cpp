// `quadsight-cli track INPUT... [--hsv H0,H1,S0,S1,V0,V1] [--csv F]`: the landmark tracker over
// images, folders of images or video files; one CSV row per frame. `track --source SPEC` tracks
// both cameras of a frame source instead (a live pair, two videos, a recording, the simulator):
// one row per camera and frame, with the pair's time.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "app/cli/command.h"
#include "app/cli/interrupt.h"
#include "app/cli/source_loop.h"
#include "app/number_options.h"
#include "core/config/config.h"
#include "core/vision/tracker.h"
#include "core/io/image_file.h"
#include "core/io/video_file.h"

namespace qs::cli {
namespace {

struct TrackOptions {
  std::vector<std::string> inputs;
  std::string hsv;
  std::string config_path;
  std::string csv_path;
  double fps = 30.0;
  // --source: a frame source instead of INPUT files.
  std::string source, cameras, calib, hid, rig = "stereo";
  std::optional<std::int64_t> frames;
  std::optional<double> duration_s;
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli track: " << message << "\n";
  return 2;
}

bool IsImageName(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm", ".webp"}) {
    if (ext == e) return true;
  }
  return false;
}

int RunTrackSource(const TrackOptions& o, const Config& config, const HsvThresholds& thresholds) {
  RigKind rig;
  if (!ParseRigName(o.rig, &rig)) return Fail("--rig: expected stereo or vergence, got '" + o.rig + "'");
  SourceSpec spec;
  try {
    spec = SourceSpec::Parse(ComposeSourceSpec(o.source, o.cameras, o.calib, o.hid), rig);
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }
  TableOutput table("--csv", o.csv_path);
  std::ostream& out = table.stream();
  out << "frame,t_s,camera,found,cx_px,cy_px,radius_px,area_px,state,method,fraction_residual\n";
  const LandmarkTracker tracker(thresholds);
  TrackerState states[2];
  long long frame = 0, found[2] = {0, 0};
  SourceLoopLimits limits;
  limits.frames = o.frames.value_or(0);
  limits.duration_s = o.duration_s.value_or(0.0);
  bool interrupted = false;
  const int rc = ForEachPair("track", spec, config, limits, [&](const FramePair& pair) {
    const cv::Mat* images[2] = {&pair.left, &pair.right};
    const std::int64_t times[2] = {pair.t_left_ns, pair.t_right_ns};
    for (int c = 0; c < 2; ++c) {
      const char* camera = c == 0 ? "left" : "right";
      if (images[c]->empty() || images[c]->type() != CV_8UC3) {
        out << frame << "," << static_cast<double>(pair.t_ns) * 1e-9 << "," << camera << ",0,,,,,no image,,\n";
        continue;
      }
      const TrackResult r = tracker.Step(*images[c], times[c], &states[c]);
      char row[200];
      if (r.found) {
        std::snprintf(row, sizeof row, "%lld,%.6f,%s,1,%.4f,%.4f,%.4f,%.2f,%s,%s,%.4f\n", frame,
                      static_cast<double>(pair.t_ns) * 1e-9, camera, r.landmark.centroid_px.x(), r.landmark.centroid_px.y(),
                      r.landmark.radius_px, r.landmark.area_px2, TrackStateName(r.state),
                      LandmarkMethodName(r.landmark.method), r.landmark.fraction_residual);
        ++found[c];
      } else {
        std::snprintf(row, sizeof row, "%lld,%.6f,%s,0,,,,,%s,,\n", frame, static_cast<double>(pair.t_ns) * 1e-9, camera,
                      TrackStateName(r.state));
      }
      out << row;
    }
    ++frame;
    return static_cast<bool>(out);
  }, {}, &interrupted);
  out.flush();
  if (rc != 0) return rc;
  if (!out) return Fail("cannot write the CSV output");
  table.Commit();  // the rows of every frame that was finished, also after Ctrl-C
  if (interrupted) {
    std::cerr << "quadsight-cli track: interrupted after " << frame << " frames from " << spec.ToString()
              << (o.csv_path.empty() ? "" : "; wrote them to " + o.csv_path) << "\n";
    return kInterruptedExit;
  }
  std::cerr << "track: " << frame << " frames from " << spec.ToString() << ", landmark found in " << found[0]
            << " left and " << found[1] << " right\n";
  return 0;
}

int RunTrack(const TrackOptions& o) {
  const std::optional<Config> loaded = LoadConfigOrReport(o.config_path);
  if (!loaded) return 2;
  const Config& config = *loaded;
  HsvThresholds thresholds = config.hsv;
  std::string error;
  if (!o.hsv.empty() && !ParseHsv(o.hsv, &thresholds, &error)) return Fail(error);
  if (!o.source.empty()) {
    if (!o.inputs.empty()) return Fail("give INPUT files or --source, not both");
    return RunTrackSource(o, config, thresholds);
  }
  if (o.inputs.empty()) return Fail("expected INPUT images, folders or videos (or --source SPEC)");
  if (!o.cameras.empty() || !o.calib.empty() || !o.hid.empty() || o.frames || o.duration_s)
    return Fail("--cameras, --calib, --hid, --frames and --duration are for --source");

  // Expand folders into their images (sorted); anything else is an image or a video file.
  std::vector<std::string> sources;
  for (const std::string& in : o.inputs) {
    std::error_code ec;
    if (std::filesystem::is_directory(in, ec)) {
      std::vector<std::string> files;
      for (const auto& e : std::filesystem::directory_iterator(in, ec)) {
        if (e.is_regular_file() && IsImageName(e.path())) files.push_back(e.path().string());
      }
      std::sort(files.begin(), files.end());
      if (files.empty()) return Fail(in + ": folder holds no images");
      sources.insert(sources.end(), files.begin(), files.end());
    } else if (!std::filesystem::exists(in, ec)) {
      return Fail(in + ": no such file or folder");
    } else {
      sources.push_back(in);
    }
  }

  TableOutput table("--csv", o.csv_path);
  std::ostream& out = table.stream();
  out << "frame,found,cx_px,cy_px,radius_px,area_px,state,method,fraction_residual\n";

  const LandmarkTracker tracker(thresholds);
  TrackerState state;
  const bool progress = isatty(STDERR_FILENO) != 0;
  long long frame = 0, found = 0;
  auto step = [&](const cv::Mat& image) {
    const auto t_ns = static_cast<std::int64_t>(static_cast<double>(frame) * 1e9 / o.fps);
    const TrackResult r = tracker.Step(image, t_ns, &state);
    char row[200];
    if (r.found) {
      std::snprintf(row, sizeof row, "%lld,1,%.4f,%.4f,%.4f,%.2f,%s,%s,%.4f\n", frame, r.landmark.centroid_px.x(),
                    r.landmark.centroid_px.y(), r.landmark.radius_px, r.landmark.area_px2, TrackStateName(r.state),
                    LandmarkMethodName(r.landmark.method), r.landmark.fraction_residual);
      ++found;
    } else {
      std::snprintf(row, sizeof row, "%lld,0,,,,,%s,,\n", frame, TrackStateName(r.state));
    }
    out << row;
    ++frame;
    if (progress && frame % 50 == 0) std::fprintf(stderr, "\rtrack: frame %lld", frame);
  };
  for (const std::string& src : sources) {
    if (IsImageName(src)) {
      cv::Mat image;
      try {
        image = ReadImage(src, ImageMode::kColour, "image");
      } catch (const InputError& e) {
        return Fail(e.what());
      }
      step(image);
      continue;
    }
    cv::VideoCapture video;
    const std::string open_error = OpenVideoFile(src, "video", &video);
    if (!open_error.empty()) return Fail(open_error);
    cv::Mat image;
    long long read = 0;
    while (video.read(image)) {
      if (image.type() != CV_8UC3) return Fail(src + ": frame " + std::to_string(read) + " is not 8-bit colour");
      step(image);
      ++read;
    }
    if (read == 0) return Fail(src + ": the video has no readable frame");
  }
  out.flush();
  if (!out) return Fail("cannot write the CSV output");
  table.Commit();
  if (progress) std::fprintf(stderr, "\r");
  std::cerr << "track: " << frame << " frames, landmark found in " << found << "\n";
  return 0;
}

}  // namespace

void RegisterTrackCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<TrackOptions>();
  CLI::App* cmd = app.add_subcommand(
      "track", "Track the landmark in images, folders of images or videos; CSV: frame,found,cx_px,cy_px,radius_px,area_px,state,method,fraction_residual");
  cmd->add_option("INPUT", o->inputs, "image files, folders of images (sorted by name) or video files");
  cmd->add_option("--hsv", o->hsv, "thresholds H0,H1,S0,S1,V0,V1 on OpenCV's 8-bit scale (H0 > H1 wraps through 0); default: the config's");
  cmd->add_option("--config", o->config_path, "YAML configuration (default: the built-in defaults)");
  cmd->add_option("--csv", o->csv_path, "write the CSV here instead of standard output");
  NumberRange fps = NumberRange::Between(0.0, 10000.0, "Hz");
  fps.min_inclusive = false;
  app::AddNumber(cmd, "--fps", &o->fps, fps,
                 "frame rate of image sequences, for the tracker's motion prediction (default 30)");
  cmd->add_option("--source", o->source,
                  "track both cameras of a frame source instead of INPUT: cameras (with --cameras A,B), heads (with "
                  "--hid), videos:L,R, video:SIDE_BY_SIDE, images:DIR, replay:F.qsdb, sim; CSV: "
                  "frame,t_s,camera,found,...");
  AddLiveSourceFlags(cmd, &o->cameras, &o->calib, &o->hid);
  cmd->add_option("--rig", o->rig, "--source sim: stereo (default) or vergence");
  app::AddInteger(cmd, "--frames", &o->frames, NumberRange::Integer(0, std::nullopt),
                  "--source: stop after N frames (default: the source's end or Ctrl-C)");
  app::AddNumber(cmd, "--duration", &o->duration_s, NumberRange::Between(0.0, 86400.0, "s"),
                 "--source: stop after S seconds of source time");
  cmd->callback([&action, o] { action = [o] { return RunTrack(*o); }; });
}

}  // namespace qs::cli
