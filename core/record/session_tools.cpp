#include "core/record/session_tools.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "core/base/number_format.h"
#include "core/io/plot.h"
#include "core/pipeline/station_runner.h"
#include "core/record/recorder.h"
#include "core/record/replay_source.h"

namespace qs {
namespace {

using Clock = std::chrono::steady_clock;

std::string Num(double x) { return ShortestDecimal(x); }

// Writes a file through a temporary name, renamed when complete (no half file under the name).
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path) : path_(std::move(path)), tmp_(path_.string() + ".partial") {
    out_.open(tmp_);
    if (!out_) throw SessionError(path_.string() + ": cannot write");
  }
  std::ofstream& out() { return out_; }
  void Commit() {
    out_.close();
    if (!out_) throw SessionError(path_.string() + ": write failed");
    std::error_code ec;
    std::filesystem::rename(tmp_, path_, ec);
    if (ec) throw SessionError(path_.string() + ": " + ec.message());
  }
  ~AtomicFile() {
    if (out_.is_open()) {
      out_.close();
      std::error_code ec;
      std::filesystem::remove(tmp_, ec);
    }
  }

 private:
  std::filesystem::path path_, tmp_;
  std::ofstream out_;
};

// Every intact message of a channel, parsed; a message that does not parse is left out (the
// reader has counted a damaged one already).
template <class Parse>
auto ParseAll(const SessionReader& session, const char* channel_name, Parse parse) {
  using T = decltype(parse(std::string()));
  std::vector<std::pair<std::int64_t, T>> out;
  for (const auto& [t, text] : session.ReadRange(channel_name, INT64_MIN, INT64_MAX)) {
    try {
      out.emplace_back(t, parse(text));
    } catch (const std::exception&) {
    }
  }
  return out;
}

void MakeDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throw SessionError(dir + ": cannot create the folder");
}

}  // namespace

RecordResult RecordSession(const std::string& path, const SourceRegistry& registry, const Config& config,
                           const RecordOptions& o, const std::function<void(double)>& progress,
                           const volatile bool* stop) {
  if (!(o.duration_s > 0.0) || !std::isfinite(o.duration_s)) throw SessionError("--duration: expected a number of seconds > 0");
  // The source first (a paused turn builds it and processes nothing), so that a bad spec is
  // reported before a file is created, and the session rows name the source.
  StationRunner runner(registry, config, o.source, o.pipeline, /*threaded=*/false);
  runner.SetPaused(true);
  runner.Pump();
  const RunnerStatus first = runner.status();
  if (!first.running) throw SessionError(first.error);
  const std::string source_name = first.source_name;
  SessionInfo info;
  info.source = source_name;
  info.rig = first.rig;
  auto recorder = std::make_shared<Recorder>(path, info, config, o.writer);
  runner.SetTap(recorder);
  runner.SetPaused(false);
  RecordResult r;
  r.source_name = source_name;
  const auto t0 = Clock::now();
  auto due = t0;
  double t_start = -1.0;
  for (;;) {
    if (stop && *stop) break;
    const double wait = runner.Pump();
    const RunnerStatus st = runner.status();
    if (!st.running) {
      if (!st.error.empty() && st.error != "the source ended" && st.frames == 0) {
        recorder->Close("failed");
        throw SessionError(st.error);
      }
      break;
    }
    if (t_start < 0) t_start = st.source_time_s;
    r.frames = st.frames;
    if (progress) progress(st.source_time_s - t_start);
    if (st.source_time_s - t_start + 1e-9 >= o.duration_s) break;
    if (o.speed > 0 && wait > 0) {
      due += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait / o.speed));
      std::this_thread::sleep_until(due);
    }
  }
  recorder->Close(stop && *stop ? "interrupted" : "duration reached");
  runner.SetTap(nullptr);
  r.recorder = recorder->status();
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

ReplayComparison ReplaySession(const std::string& path, const Config& config, const PipelineOptions& options,
                               const ReplayOptions& replay, const std::function<void(double, double)>& progress,
                               double speed, const volatile bool* stop) {
  ReplayComparison c;
  ReplaySource source(path, replay);
  Pipeline pipeline(config, options);
  PipelineState state;
  if (std::optional<PipelineState> first = source.StateBeforeNext(config)) {
    state = *first;
    c.state_restored = true;
  }
  const PlaybackPosition pos0 = source.position();
  c.session_s = 1e-9 * static_cast<double>(pos0.end_ns - pos0.begin_ns);
  const auto t0 = Clock::now();
  std::map<std::string, EstimatorComparison> by;
  std::map<std::string, double> se_rt, se_rect, se_rr;
  std::vector<std::string> order;
  auto due = t0;
  while (!(stop && *stop)) {
    if (speed > 0) {
      due += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(source.pacing_period_s() / speed));
      std::this_thread::sleep_until(due);
    }
    std::optional<FramePair> pair = source.Next();
    if (!pair) break;
    const RecordedOutputs* rec = source.last_recorded();
    const PipelineSnapshot snap = pipeline.Step(*pair, &state);
    const double t_s = 1e-9 * static_cast<double>(pair->t_ns - pos0.begin_ns);
    std::map<std::string, ReplayRow> rows;
    auto row = [&](const std::string& name) -> ReplayRow& {
      auto it = rows.find(name);
      if (it != rows.end()) return it->second;
      ReplayRow& r = rows[name];
      r.frame = c.frames;
      r.t_s = t_s;
      r.source = name;
      if (pair->truth) {
        r.has_truth = true;
        r.h_true_m = pair->truth->height_m;
      }
      if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
      return r;
    };
    for (const HeightEstimate& e : snap.estimates) row(HeightSourceName(e.source)).rerun = e;
    if (rec)
      for (const HeightEstimate& e : rec->estimates) row(HeightSourceName(e.source)).recorded = e;
    for (const std::string& name : order) {
      auto it = rows.find(name);
      if (it == rows.end()) continue;
      const ReplayRow& r = it->second;
      EstimatorComparison& s = by[name];
      s.source = name;
      ++s.frames;
      const bool vr = r.recorded && r.recorded->valid, vn = r.rerun && r.rerun->valid;
      s.valid_recorded += vr;
      s.valid_rerun += vn;
      if (vr && vn) {
        ++s.valid_both;
        const double d = r.rerun->h_m - r.recorded->h_m;
        se_rr[name] += d * d;
        s.max_abs_rerun_vs_recorded_m = std::max(s.max_abs_rerun_vs_recorded_m.value_or(0.0), std::abs(d));
      }
      if (r.has_truth && vn) se_rt[name] += (r.rerun->h_m - r.h_true_m) * (r.rerun->h_m - r.h_true_m);
      if (r.has_truth && vr) se_rect[name] += (r.recorded->h_m - r.h_true_m) * (r.recorded->h_m - r.h_true_m);
      c.rows.push_back(r);
    }
    ++c.frames;
    if (progress) progress(t_s, c.session_s);
  }
  c.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  c.skipped_frames = source.skipped_frames();
  c.corrupt_messages = source.corrupt_messages();
  const bool truth = std::any_of(c.rows.begin(), c.rows.end(), [](const ReplayRow& r) { return r.has_truth; });
  for (const std::string& name : order) {
    EstimatorComparison s = by[name];
    if (truth && s.valid_rerun > 0) s.rmse_rerun_vs_truth_m = std::sqrt(se_rt[name] / static_cast<double>(s.valid_rerun));
    if (truth && s.valid_recorded > 0)
      s.rmse_recorded_vs_truth_m = std::sqrt(se_rect[name] / static_cast<double>(s.valid_recorded));
    if (s.valid_both > 0) s.rmse_rerun_vs_recorded_m = std::sqrt(se_rr[name] / static_cast<double>(s.valid_both));
    c.estimators.push_back(s);
  }
  return c;
}

void WriteReplayComparison(const ReplayComparison& c, const std::string& session_path, const std::string& config_source,
                           const std::string& dir) {
  MakeDir(dir);
  const std::filesystem::path d(dir);
  {
    AtomicFile f(d / "comparison.csv");
    f.out() << "frame,t_s,source,h_true_m,recorded_valid,recorded_h_m,recorded_sigma_m,rerun_valid,rerun_h_m,"
               "rerun_sigma_m,rerun_minus_recorded_m\n";
    for (const ReplayRow& r : c.rows) {
      const bool vr = r.recorded && r.recorded->valid, vn = r.rerun && r.rerun->valid;
      f.out() << r.frame << "," << Num(r.t_s) << "," << r.source << "," << (r.has_truth ? Num(r.h_true_m) : "") << ","
              << (vr ? 1 : 0) << "," << (vr ? Num(r.recorded->h_m) : "") << "," << (vr ? Num(r.recorded->sigma_m) : "")
              << "," << (vn ? 1 : 0) << "," << (vn ? Num(r.rerun->h_m) : "") << "," << (vn ? Num(r.rerun->sigma_m) : "")
              << "," << (vr && vn ? Num(r.rerun->h_m - r.recorded->h_m) : "") << "\n";
    }
    f.Commit();
  }
  {
    nlohmann::json j;
    j["session"] = session_path;
    j["config"] = config_source;
    j["frames"] = c.frames;
    j["skipped_frames"] = c.skipped_frames;
    j["corrupt_messages"] = c.corrupt_messages;
    j["session_s"] = c.session_s;
    j["wall_s"] = c.wall_s;
    j["state_restored"] = c.state_restored;
    auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
    for (const EstimatorComparison& s : c.estimators) {
      j["estimators"][s.source] = {{"frames", s.frames},
                                   {"valid_recorded", s.valid_recorded},
                                   {"valid_rerun", s.valid_rerun},
                                   {"rmse_rerun_vs_truth_m", opt(s.rmse_rerun_vs_truth_m)},
                                   {"rmse_recorded_vs_truth_m", opt(s.rmse_recorded_vs_truth_m)},
                                   {"rmse_rerun_vs_recorded_m", opt(s.rmse_rerun_vs_recorded_m)},
                                   {"max_abs_rerun_vs_recorded_m", opt(s.max_abs_rerun_vs_recorded_m)}};
    }
    AtomicFile f(d / "summary.json");
    f.out() << j.dump(2) << "\n";
    f.Commit();
  }
  // The plot: recorded (dashed) and re-run (solid) per estimator, truth in black.
  const cv::Scalar colors[] = {{200, 90, 30}, {40, 140, 40}, {30, 60, 200}, {150, 40, 150}};
  std::vector<PlotSeries> series;
  std::map<std::string, int> color_of;
  PlotSeries truth;
  truth.label = "truth";
  truth.color = {0, 0, 0};
  truth.thickness = 1;
  std::map<std::string, PlotSeries> rec, rerun;
  std::int64_t last_truth_frame = -1;
  for (const ReplayRow& r : c.rows) {
    if (!color_of.count(r.source)) color_of[r.source] = static_cast<int>(color_of.size()) % 4;
    const cv::Scalar col = colors[color_of[r.source]];
    PlotSeries& a = rec[r.source];
    PlotSeries& b = rerun[r.source];
    a.label = r.source + " (recorded)";
    a.dashed = true;
    a.color = col;
    a.thickness = 1;
    b.label = r.source + " (re-run)";
    b.color = col;
    a.x.push_back(r.t_s);
    a.y.push_back(r.recorded && r.recorded->valid ? r.recorded->h_m : NAN);
    b.x.push_back(r.t_s);
    b.y.push_back(r.rerun && r.rerun->valid ? r.rerun->h_m : NAN);
    if (r.has_truth && r.frame != last_truth_frame) {
      truth.x.push_back(r.t_s);
      truth.y.push_back(r.h_true_m);
      last_truth_frame = r.frame;
    }
  }
  if (!truth.x.empty()) series.push_back(truth);
  for (auto& [name, s] : rec) series.push_back(s);
  for (auto& [name, s] : rerun) series.push_back(s);
  PlotOptions po;
  po.title = "what-if: recorded and re-run heights";
  po.x_label = "t (s)";
  po.y_label = "height (m)";
  po.legend_position = "outside right";
  po.width_px = 1200;
  try {
    WritePlotPng((d / "comparison.png").string(), series, po);
  } catch (const std::exception& e) {
    throw SessionError(e.what());
  }
}

void ExportCsv(const SessionReader& session, const std::string& dir) {
  MakeDir(dir);
  const std::filesystem::path d(dir);
  const std::optional<std::int64_t> first = session.first_frame_t_ns();
  const std::int64_t t0 = first.value_or(0);
  auto ts = [&](std::int64_t t) { return Num(1e-9 * static_cast<double>(t - t0)); };
  const auto estimates = ParseAll(session, channel::kEstimates, EstimatesFromJson);
  {
    AtomicFile f(d / "estimates.csv");
    f.out() << "frame,t_s,source,valid,h_m,sigma_m,reason\n";
    for (const auto& [t, e] : estimates) {
      for (const HeightEstimate& h : e.estimates) {
        std::string reason = h.reason;
        for (char& ch : reason)
          if (ch == ',' || ch == '\n' || ch == '"') ch = ';';
        f.out() << e.index << "," << ts(t) << "," << HeightSourceName(h.source) << "," << (h.valid ? 1 : 0) << ","
                << (h.valid ? Num(h.h_m) : "") << "," << (h.valid ? Num(h.sigma_m) : "") << "," << reason << "\n";
      }
    }
    f.Commit();
  }
  {
    AtomicFile f(d / "trajectory.csv");
    f.out() << "t_s,true_x_m,true_y_m,true_z_m,est_x_m,est_y_m,est_z_m,h_true_m\n";
    std::map<std::int64_t, FramePairTruth> truth_at;
    for (auto& [t, truth] : ParseAll(session, channel::kTruth, TruthFromJson)) truth_at[t] = truth;
    for (const auto& [t, e] : estimates) {
      const auto it = truth_at.find(t);
      f.out() << ts(t);
      if (it != truth_at.end()) {
        const Eigen::Vector3d p = it->second.X_WS.translation();
        f.out() << "," << Num(p.x()) << "," << Num(p.y()) << "," << Num(p.z());
      } else {
        f.out() << ",,,";
      }
      if (e.p_WS_estimated)
        f.out() << "," << Num(e.p_WS_estimated->x()) << "," << Num(e.p_WS_estimated->y()) << ","
                << Num(e.p_WS_estimated->z());
      else
        f.out() << ",,,";
      f.out() << "," << (it != truth_at.end() ? Num(it->second.height_m) : "") << "\n";
    }
    f.Commit();
  }
  {
    AtomicFile f(d / "tracks.csv");
    f.out() << "frame,t_s,camera,found,state,cx_px,cy_px,radius_px,area_px2,roi_x,roi_y,roi_w,roi_h,full_frame\n";
    for (const auto& [t, tr] : ParseAll(session, channel::kTracks, TracksFromJson)) {
      for (const auto& [name, c] : {std::pair<const char*, const RecordedTrack*>{"left", &tr.left}, {"right", &tr.right}}) {
        f.out() << tr.index << "," << ts(t) << "," << name << "," << (c->found ? 1 : 0) << "," << TrackStateName(c->state)
                << "," << (c->found ? Num(c->centroid_px.x()) : "") << "," << (c->found ? Num(c->centroid_px.y()) : "")
                << "," << (c->found ? Num(c->radius_px) : "") << "," << (c->found ? Num(c->area_px2) : "") << ","
                << c->roi.x << "," << c->roi.y << "," << c->roi.width << "," << c->roi.height << ","
                << (c->used_full_frame ? 1 : 0) << "\n";
      }
    }
    f.Commit();
  }
  {
    AtomicFile f(d / "events.csv");
    f.out() << "t_s,kind,detail\n";
    for (const RecordedEvent& e : session.Events()) {
      std::string detail = e.detail;
      for (char& ch : detail)
        if (ch == '\n' || ch == '"') ch = ' ';
      f.out() << ts(e.t_ns) << "," << e.kind << ",\"" << detail << "\"\n";
    }
    f.Commit();
  }
}

SessionOverview ReadOverview(const SessionReader& session) {
  SessionOverview o;
  std::map<std::int64_t, FramePairTruth> truth_at;
  for (auto& [t, truth] : ParseAll(session, channel::kTruth, TruthFromJson)) truth_at[t] = truth;
  for (const auto& [t, e] : ParseAll(session, channel::kEstimates, EstimatesFromJson)) {
    SessionOverview::Point p;
    p.t_ns = t;
    p.estimates = e.estimates;
    p.p_WS_estimated = e.p_WS_estimated;
    const auto it = truth_at.find(t);
    if (it != truth_at.end()) {
      p.has_truth = true;
      p.h_true_m = it->second.height_m;
      p.p_WS_true = it->second.X_WS.translation();
    }
    o.frame_t_ns.push_back(t);
    o.points.push_back(std::move(p));
  }
  for (const RecordedEvent& e : session.Events())
    if (e.kind != "end") o.markers.push_back({e.t_ns, e.kind, e.detail});
  const auto configs = session.Configs();
  for (std::size_t i = 1; i < configs.size(); ++i) o.markers.push_back({configs[i].first, "config", "config changed"});
  bool was_found = true;
  for (const auto& [t, tr] : ParseAll(session, channel::kTracks, TracksFromJson)) {
    const bool found = tr.left.found && tr.right.found;
    if (was_found && !found) o.markers.push_back({t, "lost", "the tracker lost the landmark"});
    was_found = found;
  }
  std::sort(o.markers.begin(), o.markers.end(), [](const PlaybackMarker& a, const PlaybackMarker& b) { return a.t_ns < b.t_ns; });
  return o;
}

VideoExportStats ExportVideos(const std::string& session_path, const std::string& dir, int quality) {
  namespace fs = std::filesystem;
  if (quality < 1 || quality > 100) throw std::invalid_argument("video quality: expected 1 to 100");
  ReplaySource source(session_path);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the folder (" + ec.message() + ")");
  const std::string names[2] = {"left", "right"};
  auto tmp = [&](const std::string& file) { return (fs::path(dir) / ("." + file + ".part")).string(); };
  cv::VideoWriter video[2];
  std::ofstream times[2];
  VideoExportStats stats;
  stats.rate_hz = source.frame_period_s() > 0 ? 1.0 / source.frame_period_s() : 30.0;
  for (int c = 0; c < 2; ++c) {
    times[c].open(tmp(names[c] + "_times.txt"));
    if (!times[c]) throw std::runtime_error((fs::path(dir) / (names[c] + "_times.txt")).string() + ": cannot write");
    times[c] << "# exposure times of " << names[c] << ".avi, ns of the recording's clock (" << session_path << ")\n";
  }
  while (std::optional<FramePair> pair = source.Next()) {
    const cv::Mat* images[2] = {&pair->left, &pair->right};
    if (images[0]->empty() || images[1]->empty() || images[0]->size() != images[1]->size()) {
      ++stats.skipped;
      continue;
    }
    if (!video[0].isOpened()) {
      stats.width = images[0]->cols;
      stats.height = images[0]->rows;
      for (int c = 0; c < 2; ++c) {
        // The temporary name keeps its .avi extension: the writer picks the container by it.
        const std::string part = (fs::path(dir) / ("." + names[c] + ".part.avi")).string();
        video[c].open(part, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), stats.rate_hz,
                      images[0]->size());
        if (!video[c].isOpened()) throw std::runtime_error(part + ": cannot write a Motion JPEG video");
        video[c].set(cv::VIDEOWRITER_PROP_QUALITY, quality);
      }
    }
    if (images[0]->cols != stats.width || images[0]->rows != stats.height) {
      ++stats.skipped;  // a video has one size
      continue;
    }
    video[0].write(*images[0]);
    video[1].write(*images[1]);
    times[0] << pair->t_left_ns << "\n";
    times[1] << pair->t_right_ns << "\n";
    ++stats.frames;
  }
  if (stats.frames == 0) throw std::runtime_error(session_path + ": no frame with images to export");
  for (int c = 0; c < 2; ++c) {
    video[c].release();
    times[c].flush();
    if (!times[c]) throw std::runtime_error(tmp(names[c] + "_times.txt") + ": write failed");
    times[c].close();
    fs::rename(fs::path(dir) / ("." + names[c] + ".part.avi"), fs::path(dir) / (names[c] + ".avi"), ec);
    if (!ec) fs::rename(tmp(names[c] + "_times.txt"), fs::path(dir) / (names[c] + "_times.txt"), ec);
    if (ec) throw std::runtime_error(dir + ": cannot rename the finished files (" + ec.message() + ")");
  }
  return stats;
}

}  // namespace qs
