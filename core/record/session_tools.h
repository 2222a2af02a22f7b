// What the CLI's record, replay, info and export commands and the GUI's timeline do with a
// session file, headless:
//   RecordSession   a source from the registry through the station runner into a session file
//   ReplaySession   the what-if: a session's frames re-run through the pipeline under another
//                   config (and options), compared with what was recorded and with the truth
//   ExportCsv       trajectory.csv, estimates.csv, tracks.csv, events.csv
//   ReadOverview    the whole session's markers, trajectory and recorded estimates (the timeline)
// Units: s, m; CSV columns carry their units; estimator names as DESIGN.md.
// Throws SessionError (one line naming the file) for a bad session or an unwritable output.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/source_registry.h"
#include "core/record/replay_source.h"
#include "core/record/recorder.h"
#include "core/record/session_writer.h"

namespace qs {

struct RecordOptions {
  SourceSpec source;
  double duration_s = 10.0;   // of source time
  SessionWriterOptions writer;
  PipelineOptions pipeline;
  double speed = 0.0;         // 0: as fast as possible; else x real time (a live source paces itself)
};
struct RecordResult {
  RecorderStatus recorder;
  std::int64_t frames = 0;
  double wall_s = 0.0;
  std::string source_name;
};
// progress(source_time_s) after each frame; the stop flag ends it early (SIGINT), keeping what
// was recorded.
RecordResult RecordSession(const std::string& path, const SourceRegistry& registry, const Config& config,
                           const RecordOptions& options, const std::function<void(double)>& progress = {},
                           const volatile bool* stop = nullptr);

struct ReplayRow {
  std::int64_t frame = 0;
  double t_s = 0.0;            // from the session's first frame
  std::string source;          // estimator
  bool has_truth = false;
  double h_true_m = 0.0;
  std::optional<HeightEstimate> recorded, rerun;
};
struct EstimatorComparison {
  std::string source;
  std::int64_t frames = 0;
  std::int64_t valid_recorded = 0, valid_rerun = 0, valid_both = 0;
  // nullopt where nothing was valid (never a 0 for "no data").
  std::optional<double> rmse_rerun_vs_truth_m, rmse_recorded_vs_truth_m, rmse_rerun_vs_recorded_m,
      max_abs_rerun_vs_recorded_m;
};
struct ReplayComparison {
  std::vector<ReplayRow> rows;
  std::vector<EstimatorComparison> estimators;  // stereo/vergence, monocular, fused
  std::int64_t frames = 0, skipped_frames = 0, corrupt_messages = 0;
  double wall_s = 0.0, session_s = 0.0;
  bool state_restored = false;  // the play started from the recorded state (the config carries over)
};
// speed: 0 as fast as possible, else x real time; the stop flag ends it early (SIGINT), keeping
// the frames done.
ReplayComparison ReplaySession(const std::string& path, const Config& config, const PipelineOptions& options,
                               const ReplayOptions& replay, const std::function<void(double, double)>& progress = {},
                               double speed = 0.0, const volatile bool* stop = nullptr);
// comparison.csv, summary.json, comparison.png in dir.
void WriteReplayComparison(const ReplayComparison& c, const std::string& session_path, const std::string& config_source,
                           const std::string& dir);

// trajectory.csv, estimates.csv, tracks.csv, events.csv in dir.
void ExportCsv(const SessionReader& session, const std::string& dir);

// The recorded pairs as two videos, for other tools and for the `videos:` source (core/hw):
// DIR/left.avi and DIR/right.avi (Motion JPEG at `quality`, OpenCV's own writer, at the
// recording's frame rate), and DIR/left_times.txt and DIR/right_times.txt with each frame's
// exposure time (integer ns of the recording's clock, one line per frame: the times-file format
// of core/hw/video_camera.h). A frame recorded without images is left out of both. Each file is
// written under a temporary name and renamed when complete. Throws SessionError for the session,
// std::runtime_error naming the file for what cannot be written.
struct VideoExportStats {
  std::int64_t frames = 0, skipped = 0;
  int width = 0, height = 0;
  double rate_hz = 0.0;
};
VideoExportStats ExportVideos(const std::string& session_path, const std::string& dir, int quality = 90);

// A marker on the timeline.
struct PlaybackMarker {
  std::int64_t t_ns = 0;
  std::string kind;    // "config", "hsv", "lost" (the tracker lost the landmark), "dropped", "end", ...
  std::string detail;
};

struct SessionOverview {
  std::vector<std::int64_t> frame_t_ns;  // every frame's time
  std::vector<PlaybackMarker> markers;   // events, config changes and tracker losses
  struct Point {
    std::int64_t t_ns = 0;
    std::optional<Eigen::Vector3d> p_WS_true, p_WS_estimated;
    std::vector<HeightEstimate> estimates;
    double h_true_m = 0.0;
    bool has_truth = false;
  };
  std::vector<Point> points;             // one per frame with estimates
};
SessionOverview ReadOverview(const SessionReader& session);

}  // namespace qs
