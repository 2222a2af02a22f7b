// The session commands (DESIGN.md, Command-line contract; docs/session_format.md):
//   record [--source SRC] [--duration S] [--frames lossless|jpeg[:Q]|none] F.qsdb
//   replay F.qsdb [--config F] [--speed S] [--from T] [--to T] [--out DIR]   (the what-if)
//   info F.qsdb [--json]
//   export F.qsdb [--csv DIR] [--mcap F.mcap] [--vtp F.vtp]
// Bad input (a file that is not a session, a damaged one, a newer schema, a bad option): one line
// on stderr, exit 2. SIGINT during record or replay finishes the current frame and keeps what
// was done (the session is closed properly; replay writes its outputs for the frames it ran).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "app/cli/command.h"
#include "app/number_options.h"
#include "app/cli/source_loop.h"
#include "app/cli/session_export.h"
#include "core/base/number_format.h"
#include "core/record/session_tools.h"
#include "core/sim/sim_sources.h"

namespace qs::cli {
namespace {

volatile bool g_interrupted = false;
extern "C" void OnSigint(int) { g_interrupted = true; }

int Fail(const char* command, const std::string& message) {
  std::cerr << "quadsight-cli " << command << ": " << message << "\n";
  return 2;
}


std::string Mb(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
  return buf;
}

// "\rNAME [#####     ]  NN%" on stderr, redrawn at every 5 %.
class ProgressBar {
 public:
  explicit ProgressBar(const char* name, bool enabled = true) : name_(name), enabled_(enabled) {}
  void Show(double fraction) {
    const int pct = static_cast<int>(100 * std::clamp(fraction, 0.0, 1.0));
    if (!enabled_ || pct == last_ || pct % 5 != 0) return;
    std::fprintf(stderr, "\r%s [%-20s] %3d%%", name_, std::string(static_cast<std::size_t>(pct / 5), '#').c_str(), pct);
    std::fflush(stderr);
    last_ = pct;
  }
  void Done() {
    if (enabled_ && last_ >= 0) std::fprintf(stderr, "\n");
  }

 private:
  const char* name_;
  bool enabled_;
  int last_ = -1;
};

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

struct RecordArgs {
  std::string path, source = "sim", rig = "stereo", frames = "lossless", config_path;
  std::string cameras, calib, hid;  // the live-source flags (source_loop.h ComposeSourceSpec)
  double duration_s = 10.0, speed = 0.0;
  bool overwrite = false, commit_log = false;
};

int RunRecord(const RecordArgs& a) {
  std::optional<Config> config = LoadConfigOrReport(a.config_path);
  if (!config) return 2;
  RecordOptions o;
  RigKind rig;
  if (!ParseRigName(a.rig, &rig)) return Fail("record", "--rig: expected stereo or vergence, got '" + a.rig + "'");
  try {
    o.source = SourceSpec::Parse(ComposeSourceSpec(a.source, a.cameras, a.calib, a.hid), rig);
  } catch (const std::invalid_argument& e) {
    return Fail("record", std::string("--source: ") + e.what());
  }
  try {
    o.writer.frames = FrameEncoding::Parse(a.frames);
  } catch (const std::invalid_argument& e) {
    return Fail("record", std::string("--frames: ") + e.what());
  }
  o.duration_s = a.duration_s;
  o.speed = a.speed;
  o.writer.overwrite = a.overwrite;
  if (a.commit_log)
    o.writer.on_commit = [](std::int64_t n) {
      std::printf("committed %lld\n", static_cast<long long>(n));
      std::fflush(stdout);
    };
  SourceRegistry registry;
  RegisterCliSources(&registry);
  std::signal(SIGINT, OnSigint);
  ProgressBar bar("record", !a.commit_log);
  try {
    const RecordResult r = RecordSession(
        a.path, registry, *config, o, [&](double t) { bar.Show(t / a.duration_s); }, &g_interrupted);
    bar.Done();
    const auto& w = r.recorder.writer;
    if (!w.error.empty()) return Fail("record", w.error);
    const double minutes = r.frames > 1 ? r.frames / (config->simulation.camera_rate_hz * 60.0) : 0.0;
    std::cout << a.path << ": " << r.frames << " frames from " << r.source_name << " (" << w.frames_written
              << " with images, " << w.frames_dropped << " dropped), " << Mb(static_cast<double>(w.file_bytes))
              << (minutes > 0 ? " (" + Mb(static_cast<double>(w.file_bytes) / minutes) + " a minute)" : "") << ", "
              << Seconds(r.wall_s) << " wall" << (g_interrupted ? ", interrupted" : "") << "\n";
  } catch (const SessionError& e) {
    return Fail("record", e.what());
  } catch (const std::invalid_argument& e) {
    return Fail("record", e.what());
  }
  return 0;
}

struct ReplayArgs {
  std::string path, config_path, out_dir;
  double speed = 0.0;
  std::optional<double> from_s, to_s;
};

int RunReplay(const ReplayArgs& a) {
  cv::setNumThreads(1);
  std::optional<Config> config;
  try {
    if (a.config_path.empty()) {
      config = SessionReader(a.path).config();  // the recorded config: a straight re-run
    } else {
      config = LoadConfigOrReport(a.config_path);
      if (!config) return 2;
    }
  } catch (const SessionError& e) {
    return Fail("replay", e.what());
  }
  if (a.speed > 0.0 && a.speed < 0.1) return Fail("replay", "--speed: expected 0 (as fast as possible) or 0.1 to 10");
  ReplayOptions ro;
  ro.from_s = a.from_s;
  ro.to_s = a.to_s;
  std::signal(SIGINT, OnSigint);
  try {
    ProgressBar bar("replay");
    PipelineOptions po;
    po.dense_disparity = false;  // display only
    po.poc_surface = false;
    const ReplayComparison c = ReplaySession(
        a.path, *config, po, ro,
        [&](double t, double total) { bar.Show(total > 0 ? t / total : 1.0); }, a.speed, &g_interrupted);
    bar.Done();
    if (c.frames == 0) return Fail("replay", a.path + ": no frame with images in the range");
    if (!a.out_dir.empty()) WriteReplayComparison(c, a.path, a.config_path.empty() ? "recorded" : a.config_path, a.out_dir);
    char speed[64];
    std::snprintf(speed, sizeof speed, "%.2f s (x%.1f real time)", c.wall_s, c.session_s / std::max(c.wall_s, 1e-9));
    std::cout << a.path << ": " << c.frames << " frames re-run in " << speed
              << (c.state_restored ? ", from the recorded state" : ", from a fresh state (the config differs)") << "\n";
    for (const EstimatorComparison& s : c.estimators) {
      auto mm = [](const std::optional<double>& v) {
        if (!v) return std::string("n/a");
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.3g mm", *v * 1e3);
        return std::string(buf);
      };
      std::cout << "  " << s.source << ": valid " << s.valid_rerun << "/" << s.frames << " (recorded "
                << s.valid_recorded << "), RMSE vs truth " << mm(s.rmse_rerun_vs_truth_m) << " (recorded "
                << mm(s.rmse_recorded_vs_truth_m) << "), vs recorded " << mm(s.rmse_rerun_vs_recorded_m) << "\n";
    }
    if (c.skipped_frames > 0 || c.corrupt_messages > 0)
      std::cerr << "quadsight-cli replay: " << a.path << ": skipped " << c.skipped_frames
                << " frames without images or damaged, " << c.corrupt_messages << " damaged messages\n";
  } catch (const SessionError& e) {
    return Fail("replay", e.what());
  } catch (const std::invalid_argument& e) {
    return Fail("replay", e.what());
  }
  return 0;
}

int RunInfo(const std::string& path, bool json) {
  try {
    const SessionReader reader(path);
    const SessionSummary s = reader.Summarize();
    if (json) {
      nlohmann::json j;
      j["file"] = path;
      j["schema_version"] = s.info.schema_version;
      j["program_version"] = s.info.program_version;
      j["source"] = s.info.source;
      j["rig"] = RigName(s.info.rig);
      j["started_utc"] = s.info.started_utc;
      j["ended_utc"] = s.info.ended_utc.empty() ? nlohmann::json() : nlohmann::json(s.info.ended_utc);
      j["frames_encoding"] = s.info.frames;
      j["frames"] = s.frames;
      j["frames_with_images"] = s.frames_with_images;
      j["frames_dropped"] = s.frames_dropped;
      j["duration_s"] = s.duration_s;
      j["file_bytes"] = s.file_bytes;
      j["corrupt_messages"] = s.corrupt_messages;
      for (const ChannelSummary& c : s.channels)
        j["channels"].push_back({{"name", c.spec.name}, {"type", c.spec.type}, {"encoding", c.spec.encoding},
                                 {"count", c.count}, {"bytes", c.bytes}});
      for (const auto& [t, len] : s.gaps) j["gaps"].push_back({{"t_s", t}, {"length_s", len}});
      if (s.gaps.empty()) j["gaps"] = nlohmann::json::array();
      j["events"] = s.events.size();
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << path << ": session schema " << s.info.schema_version << ", quadsight " << s.info.program_version
                << ", " << s.info.source << " (" << RigName(s.info.rig) << "), started " << s.info.started_utc
                << (s.info.ended_utc.empty() ? ", not closed (cut off)" : "") << "\n";
      std::cout << "  " << s.frames << " frames over " << ShortestDecimal(s.duration_s) << " s, " << s.frames_with_images
                << " with images (" << s.info.frames << "), " << s.frames_dropped << " dropped; "
                << Mb(static_cast<double>(s.file_bytes)) << "\n";
      for (const ChannelSummary& c : s.channels)
        std::printf("  %-16s %-17s %-8s %8lld messages %12s\n", c.spec.name.c_str(), c.spec.type.c_str(),
                    c.spec.encoding.c_str(), static_cast<long long>(c.count), Mb(static_cast<double>(c.bytes)).c_str());
      std::cout << "  gaps: " << s.gaps.size();
      for (std::size_t i = 0; i < s.gaps.size() && i < 5; ++i)
        std::cout << (i ? ", " : " (") << ShortestDecimal(s.gaps[i].second) << " s at " << ShortestDecimal(s.gaps[i].first)
                  << " s" << (i + 1 == std::min<std::size_t>(s.gaps.size(), 5) ? ")" : "");
      std::cout << "; events: " << s.events.size() << "; damaged messages: " << s.corrupt_messages << "\n";
    }
  } catch (const SessionError& e) {
    return Fail("info", e.what());
  }
  return 0;
}

struct ExportArgs {
  std::string path, csv_dir, mcap_path, vtp_path, videos_dir;
};

int RunExport(const ExportArgs& a) {
  if (a.csv_dir.empty() && a.mcap_path.empty() && a.vtp_path.empty() && a.videos_dir.empty())
    return Fail("export", "expected --csv DIR, --mcap F.mcap, --vtp F.vtp or --videos DIR (one or more)");
  try {
    const SessionReader reader(a.path);
    if (!a.csv_dir.empty()) {
      ExportCsv(reader, a.csv_dir);
      std::cout << a.csv_dir << ": trajectory.csv, estimates.csv, tracks.csv, events.csv\n";
    }
    if (!a.mcap_path.empty()) {
      const McapExportStats s = ExportMcap(reader, a.mcap_path);
      std::cout << a.mcap_path << ": " << s.messages << " messages on " << s.channels << " channels\n";
    }
    if (!a.vtp_path.empty()) {
      const std::string error = ExportVtp(reader, a.vtp_path);
      if (!error.empty()) return Fail("export", error);
      std::cout << a.vtp_path << ": the true and estimated trajectories\n";
    }
    if (!a.videos_dir.empty()) {
      const VideoExportStats v = ExportVideos(a.path, a.videos_dir);
      std::cout << a.videos_dir << ": left.avi, right.avi and their times files, " << v.frames << " frames "
                << v.width << "x" << v.height << " at " << v.rate_hz << " Hz"
                << (v.skipped ? ", " + std::to_string(v.skipped) + " without images left out" : "")
                << " (play them: --source \"videos:" << a.videos_dir << "/left.avi," << a.videos_dir
                << "/right.avi;times=" << a.videos_dir << "/left_times.txt," << a.videos_dir << "/right_times.txt\")\n";
    }
    if (reader.corrupt_messages() > 0)
      std::cerr << "quadsight-cli export: " << a.path << ": " << reader.corrupt_messages()
                << " damaged messages were left out\n";
  } catch (const SessionError& e) {
    return Fail("export", e.what());
  } catch (const std::exception& e) {
    return Fail("export", e.what());
  }
  return 0;
}

}  // namespace

void RegisterSessionCommands(CLI::App& app, Action& action) {
  {
    auto a = std::make_shared<RecordArgs>();
    CLI::App* cmd = app.add_subcommand("record", "record a session from a source into a session file (.qsdb)");
    cmd->add_option("file", a->path, "the session file to create")->required();
    cmd->add_option("--source", a->source,
                    "sim (default), replay:F.qsdb, cameras (with --cameras A,B --calib F), heads (with --hid), "
                    "videos:L,R, video:SIDE_BY_SIDE, images:DIR");
    AddLiveSourceFlags(cmd, &a->cameras, &a->calib, &a->hid);
    cmd->add_option("--rig", a->rig, "stereo (default) or vergence");
    NumberRange duration = NumberRange::Between(0.0, 86400.0, "s");
    duration.min_inclusive = false;
    app::AddNumber(cmd, "--duration", &a->duration_s, duration, "seconds of source time (default 10)");
    cmd->add_option("--frames", a->frames, "lossless (default), jpeg[:Q] (Q 1-100, default 90) or none");
    cmd->add_option("--config", a->config_path, "configuration (default built-in)");
    app::AddNumber(cmd, "--speed", &a->speed, NumberRange::Between(0.0, 100.0, ""),
                   "x real time; 0 (default): as fast as possible");
    cmd->add_flag("--overwrite", a->overwrite, "replace an existing file");
    cmd->add_flag("--commit-log", a->commit_log, "print 'committed N' after each commit (for crash tests)");
    cmd->callback([&action, a] { action = [a] { return RunRecord(*a); }; });
  }
  {
    auto a = std::make_shared<ReplayArgs>();
    CLI::App* cmd = app.add_subcommand(
        "replay", "re-run a session's frames through the pipeline (the what-if) and compare with what was recorded");
    cmd->add_option("file", a->path, "the session file")->required();
    cmd->add_option("--config", a->config_path, "the config to re-run with (default: the recorded one)");
    app::AddNumber(cmd, "--speed", &a->speed, NumberRange::Between(0.0, 10.0, ""),
                   "x real time, 0.1 to 10; 0 (default): as fast as possible");
    app::AddNumber(cmd, "--from", &a->from_s, NumberRange::NonNegative("s"), "start, s from the first frame");
    app::AddNumber(cmd, "--to", &a->to_s, NumberRange::NonNegative("s"), "end, s from the first frame");
    cmd->add_option("--out", a->out_dir, "folder for comparison.csv, summary.json and comparison.png");
    cmd->callback([&action, a] { action = [a] { return RunReplay(*a); }; });
  }
  {
    auto path = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    CLI::App* cmd = app.add_subcommand("info", "what a session file holds: channels, counts, duration, size, gaps");
    cmd->add_option("file", *path, "the session file")->required();
    cmd->add_flag("--json", *json, "print JSON");
    cmd->callback([&action, path, json] { action = [path, json] { return RunInfo(*path, *json); }; });
  }
  {
    auto a = std::make_shared<ExportArgs>();
    CLI::App* cmd = app.add_subcommand("export", "export a session: CSV, MCAP (Foxglove), VTK PolyData (ParaView)");
    cmd->add_option("file", a->path, "the session file")->required();
    cmd->add_option("--csv", a->csv_dir, "folder for trajectory.csv, estimates.csv, tracks.csv, events.csv");
    cmd->add_option("--mcap", a->mcap_path, "an MCAP file for Foxglove");
    cmd->add_option("--vtp", a->vtp_path, "a VTK XML PolyData file of the trajectories for ParaView");
    cmd->add_option("--videos", a->videos_dir,
                    "left.avi, right.avi (Motion JPEG) and their exposure times, for other tools and the videos: source");
    cmd->callback([&action, a] { action = [a] { return RunExport(*a); }; });
  }
}

}  // namespace qs::cli
