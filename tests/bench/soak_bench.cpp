// Soak (issue 19, item 4): one simulated hour at 30 Hz (108000 frames) through the StationRunner,
// headless (threaded = false, turned with Pump() flat out), on the default simulated source
// ("sim": the closed-loop world flying the default config's hover), recording on through the
// Recorder tap into a temporary session file that is removed at the end (its size is printed).
//
// Prints:
//  - resident memory (VmRSS of /proc/self/status) at each simulated minute, and its growth after
//    the first minute;
//  - per 10-minute window: the loop turn's latency (source + pipeline + tap: what a frame costs
//    the station) and the pipeline's own stages (without the source's rendering), p50/p95/p99/max in ms;
//  - per window, every warning, drop and error counter the runner, the pipeline and the
//    recorder expose (counts within the window; levels as the window's maximum).
// Exits 1 when RSS grows by more than --rss-bound-mb (default 32 MiB) after the first minute,
// when a level (writer queue, writer backlog, undrained history, distinct warning texts) in the
// last window exceeds twice the first window's plus a slack, when an event counter's rate in the
// last window exceeds twice the first window's plus 1 % of the window's frames (a counter that
// grows faster and faster), or on any error (the runner stopped, the writer failed, a non-finite
// number in a valid estimate, a frame out of order). Not a test: `make soak` runs it.
//
//   soak_bench [--minutes N (60)] [--window-minutes N (10)] [--no-record]
//              [--frames lossless|jpeg:Q|none (jpeg:90)]
//              [--dir DIR (temporary folder)] [--rss-bound-mb M (32)] [--csv FILE]
// --csv writes one row per simulated minute (rss, latency percentiles of that minute, counters).
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>
#include <unistd.h>

#include "core/pipeline/station_runner.h"
#include "core/record/recorder.h"
#include "core/sim/sim_sources.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_stop = 0;  // SIGINT/SIGTERM: finish the frame, print what was measured
extern "C" void OnSignal(int) { g_stop = 1; }

double RssMiB() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;  // kB
  }
  return -1.0;
}

struct Percentiles {
  double p50 = 0, p95 = 0, p99 = 0, max = 0;
};
Percentiles Of(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  p.p50 = at(0.50);
  p.p95 = at(0.95);
  p.p99 = at(0.99);
  p.max = v.back();
  return p;
}

// The counters, in print order. Events are counted within a window; levels are the window's max.
enum Counter {
  kFramesWithWarning,
  kWarnings,
  kFusionWarnings,
  kStereoInvalid,
  kMonocularInvalid,
  kFusedInvalid,
  kTrackLeftFullFrame,   // the left tracker searched the whole frame (reacquisition)
  kTrackRightFullFrame,
  kTrackLost,            // either tracker not found
  kNonFinite,            // a valid estimate with a non-finite h or sigma (an error)
  kBehindRealTime,       // frames the runner said it could not keep up (flat out: informative)
  kRunnerWaiting,        // turns a live source had no frame (never for sim)
  kOutOfOrder,           // recorder: frames left out, time not increasing (an error)
  kImagesDropped,        // writer: frames whose images were left out (could not keep up)
  kLevelQueuedFrames,    // writer: frames waiting (level)
  kLevelBacklog,         // writer: messages queued but not committed (level)
  kLevelHistory,         // runner: history samples one TakeHistory returned (level; 1 when drained each frame)
  kLevelDistinctWarnings,  // distinct warning texts so far (level)
  kCounterCount
};
const char* kCounterNames[kCounterCount] = {
    "frames_with_warning", "warnings", "fusion_warnings", "stereo_invalid", "monocular_invalid",
    "fused_invalid", "track_left_full_frame", "track_right_full_frame", "track_lost", "non_finite",
    "behind_real_time", "runner_waiting", "rec_out_of_order", "rec_images_dropped",
    "max_writer_queued_frames", "max_writer_backlog_msgs", "max_history_per_take",
    "distinct_warning_texts"};
bool IsLevel(int c) { return c >= kLevelQueuedFrames; }
bool IsError(int c) { return c == kNonFinite || c == kOutOfOrder; }

struct Window {
  std::vector<double> turn_ms, pipeline_ms;
  long long counters[kCounterCount] = {};
  std::int64_t frames = 0;
  double abs_err_sum_m = 0.0;  // fused estimate against the truth, where valid
  std::int64_t err_n = 0;
  void Add(int c, long long v) {
    if (IsLevel(c)) counters[c] = std::max(counters[c], v);
    else counters[c] += v;
  }
};

[[noreturn]] void Usage(const char* why) {
  std::fprintf(stderr,
               "soak_bench: %s\nusage: soak_bench [--minutes N] [--window-minutes N] [--no-record] "
               "[--frames lossless|jpeg:Q|none] [--dir DIR] [--rss-bound-mb M] [--csv FILE]\n",
               why);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  double minutes = 60, window_minutes = 10, rss_bound_mb = 32;
  bool record = true;
  // JPEG 90 (record --frames jpeg), not the recorder's lossless default: lossless is ~1 MB a pair
  // (108 GB an hour), JPEG 90 ~180 kB (~20 GB).
  std::string frames_encoding = "jpeg:90", csv_path, dir_arg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage((a + ": expected a value").c_str());
      return argv[++i];
    };
    auto number = [&](double lo) {
      const std::string v = value();
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !std::isfinite(x) || x < lo) Usage((a + ": expected a number").c_str());
      return x;
    };
    if (a == "--help" || a == "-h") {
      std::printf(
          "soak_bench: the station runner headless on the default simulated source for N simulated minutes\n"
          "at 30 Hz (default 60), recording; prints RSS each minute, latency percentiles and counters per\n"
          "window; exits 1 when memory grows past --rss-bound-mb (default 32) or a counter keeps growing.\n"
          "usage: soak_bench [--minutes N] [--window-minutes N] [--no-record] [--frames lossless|jpeg:Q|none]\n"
          "                  [--dir DIR] [--rss-bound-mb M] [--csv FILE]\n");
      return 0;
    }
    if (a == "--minutes") minutes = number(0.05);
    else if (a == "--window-minutes") window_minutes = number(0.05);
    else if (a == "--rss-bound-mb") rss_bound_mb = number(0);
    else if (a == "--no-record") record = false;
    else if (a == "--frames") frames_encoding = value();
    else if (a == "--csv") csv_path = value();
    else if (a == "--dir") dir_arg = value();
    else Usage(("unknown option " + a).c_str());
  }
  qs::SessionWriterOptions writer_options;
  try {
    writer_options.frames = qs::FrameEncoding::Parse(frames_encoding);
  } catch (const std::exception& e) {
    Usage(e.what());
  }

  const qs::Config config;  // the defaults: the hover scenario at 30 Hz
  const double rate_hz = config.simulation.camera_rate_hz;
  const auto total_frames = static_cast<std::int64_t>(std::llround(minutes * 60.0 * rate_hz));
  const auto frames_per_minute = static_cast<std::int64_t>(std::llround(60.0 * rate_hz));
  const auto frames_per_window = std::max<std::int64_t>(1, std::llround(window_minutes * 60.0 * rate_hz));

  qs::SourceRegistry registry;
  qs::RegisterSimulatedSources(&registry, std::string(QS_SOURCE_DIR) + "/assets");
  qs::StationRunner runner(registry, config, qs::SourceSpec::Parse("sim"), qs::PipelineOptions{}, /*threaded=*/false);
  runner.SetPaused(true);
  runner.Pump();  // builds the source
  const qs::RunnerStatus first = runner.status();
  if (!first.running) {
    std::fprintf(stderr, "soak_bench: the source did not start: %s\n", first.error.c_str());
    return 1;
  }
  const fs::path dir = dir_arg.empty() ? fs::temp_directory_path() / ("qs_soak_" + std::to_string(::getpid()))
                                       : fs::path(dir_arg);
  fs::create_directories(dir);
  const fs::path session = dir / "soak.qsdb";
  std::shared_ptr<qs::Recorder> recorder;
  if (record) {
    qs::SessionInfo info;
    info.source = first.source_name;
    info.rig = first.rig;
    writer_options.overwrite = true;
    recorder = std::make_shared<qs::Recorder>(session.string(), info, config, writer_options);
    runner.SetTap(recorder);
  }
  runner.SetPaused(false);
  std::printf("soak: %lld frames (%.1f simulated min at %.0f Hz) of '%s' through the station runner, %s\n",
              static_cast<long long>(total_frames), minutes, rate_hz, first.source_name.c_str(),
              record ? ("recording (" + writer_options.frames.ToString() + ") to " + session.string()).c_str()
                     : "not recording");
  std::fflush(stdout);

  std::FILE* csv = nullptr;
  if (!csv_path.empty()) {
    csv = std::fopen(csv_path.c_str(), "w");
    if (!csv) Usage(("--csv " + csv_path + ": cannot be written").c_str());
    std::fprintf(csv, "minute,frames,wall_s,rss_mib,turn_p50_ms,turn_p95_ms,turn_p99_ms,turn_max_ms,"
                      "pipeline_p50_ms,pipeline_p99_ms,fused_mean_abs_err_m,session_bytes");
    for (int c = 0; c < kCounterCount; ++c) std::fprintf(csv, ",%s", kCounterNames[c]);
    std::fprintf(csv, "\n");
  }

  std::vector<Window> windows(1);
  Window minute;
  std::vector<double> rss_per_minute;
  std::map<std::string, long long> warning_texts;
  std::map<std::string, std::pair<double, long long>> stage_ms;  // stage: sum of ms where it ran, runs
  qs::RecorderStatus last_rec;
  std::int64_t last_frames = 0, frames_done = 0;
  bool failed_run = false;
  std::string stop_reason;
  const double rss_start = RssMiB();
  const auto wall0 = Clock::now();

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  auto print_window = [&](std::size_t index, const Window& w) {
    const Percentiles t = Of(w.turn_ms), p = Of(w.pipeline_ms);
    std::printf("window %zu (%lld frames): turn p50/p95/p99/max %.2f/%.2f/%.2f/%.2f ms, pipeline %.2f/%.2f/%.2f/%.2f ms;",
                index + 1, static_cast<long long>(w.frames), t.p50, t.p95, t.p99, t.max, p.p50, p.p95, p.p99, p.max);
    for (int k = 0; k < kCounterCount; ++k) std::printf(" %s %lld", kCounterNames[k], w.counters[k]);
    std::printf("\n");
    std::fflush(stdout);
  };
  while (frames_done < total_frames && !g_stop) {
    const auto t0 = Clock::now();
    runner.Pump();  // flat out: the simulation paces itself by its own clock
    const double turn_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    const qs::RunnerStatus st = runner.status();
    if (!st.running) {
      stop_reason = "the runner stopped: " + st.error;
      failed_run = true;
      break;
    }
    const std::vector<qs::HistorySample> history = runner.TakeHistory();  // as the GUI drains it
    Window& w = windows.back();
    if (!st.waiting.empty()) {
      w.Add(kRunnerWaiting, 1);
      minute.Add(kRunnerWaiting, 1);
    }
    if (st.frames == last_frames) continue;  // no frame this turn
    last_frames = st.frames;
    ++frames_done;
    const std::shared_ptr<const qs::PipelineSnapshot> snap = runner.Latest();

    long long c[kCounterCount] = {};
    c[kFramesWithWarning] = snap->warnings.empty() ? 0 : 1;
    c[kWarnings] = static_cast<long long>(snap->warnings.size());
    for (const std::string& text : snap->warnings) ++warning_texts[text];
    c[kFusionWarnings] = snap->fusion_warning.empty() ? 0 : 1;
    if (!snap->fusion_warning.empty()) ++warning_texts["fusion: " + snap->fusion_warning];
    for (const qs::HeightEstimate& e : snap->estimates) {
      if (e.valid && !(std::isfinite(e.h_m) && std::isfinite(e.sigma_m))) ++c[kNonFinite];
      if (!e.valid) {
        if (e.source == qs::HeightSource::kStereo) ++c[kStereoInvalid];
        if (e.source == qs::HeightSource::kMonocular) ++c[kMonocularInvalid];
        if (e.source == qs::HeightSource::kFused) ++c[kFusedInvalid];
        ++warning_texts[std::string(qs::HeightSourceName(e.source)) + " invalid: " + e.reason];
      }
      if (e.source == qs::HeightSource::kFused && e.valid && snap->truth) {
        w.abs_err_sum_m += std::abs(e.h_m - snap->truth->height_m);
        ++w.err_n;
        minute.abs_err_sum_m += std::abs(e.h_m - snap->truth->height_m);
        ++minute.err_n;
      }
    }
    if (snap->frame_index > 0) {
      c[kTrackLeftFullFrame] = snap->track_left.result.used_full_frame ? 1 : 0;
      c[kTrackRightFullFrame] = snap->track_right.result.used_full_frame ? 1 : 0;
    }
    c[kTrackLost] = (snap->track_left.result.found && snap->track_right.result.found) ? 0 : 1;
    c[kBehindRealTime] = st.behind_real_time ? 1 : 0;
    if (recorder) {
      const qs::RecorderStatus rs = recorder->status();
      c[kOutOfOrder] = rs.out_of_order - last_rec.out_of_order;
      c[kImagesDropped] = rs.writer.frames_dropped - last_rec.writer.frames_dropped;
      c[kLevelQueuedFrames] = rs.writer.queued_frames;
      c[kLevelBacklog] = rs.writer.messages_queued - rs.writer.messages_committed;
      if (!rs.open || !rs.writer.error.empty()) {
        stop_reason = "the recorder stopped: " + rs.ended + " " + rs.writer.error;
        failed_run = true;
      }
      last_rec = rs;
    }
    c[kLevelHistory] = static_cast<long long>(history.size());
    c[kLevelDistinctWarnings] = static_cast<long long>(warning_texts.size());
    for (int k = 0; k < kCounterCount; ++k) {
      if (k == kRunnerWaiting) continue;
      w.Add(k, c[k]);
      minute.Add(k, c[k]);
    }
    double pipeline_ms = 0.0;  // the pipeline's stages that ran, without the source's
    for (const qs::StageLatency& l : snap->latencies) {
      if (l.carried) continue;
      if (l.stage != "source") pipeline_ms += l.ms;
      stage_ms[l.stage].first += l.ms;
      ++stage_ms[l.stage].second;
    }
    w.turn_ms.push_back(turn_ms);
    w.pipeline_ms.push_back(pipeline_ms);
    minute.turn_ms.push_back(turn_ms);
    minute.pipeline_ms.push_back(pipeline_ms);
    ++w.frames;
    ++minute.frames;

    if (frames_done % frames_per_minute == 0 || frames_done == total_frames) {
      const double rss = RssMiB();
      rss_per_minute.push_back(rss);
      const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
      const Percentiles t = Of(minute.turn_ms), p = Of(minute.pipeline_ms);
      std::printf("minute %3zu: RSS %7.1f MiB (%+6.1f since minute 1)  turn p50 %5.1f p99 %6.1f ms  wall %6.0f s  "
                  "images dropped %lld  session %.0f MiB\n",
                  rss_per_minute.size(), rss, rss - rss_per_minute.front(), t.p50, t.p99, wall_s,
                  minute.counters[kImagesDropped], static_cast<double>(last_rec.writer.file_bytes) / (1 << 20));
      std::fflush(stdout);
      if (csv) {
        std::fprintf(csv, "%zu,%lld,%.1f,%.2f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.5f,%lld", rss_per_minute.size(),
                     static_cast<long long>(frames_done), wall_s, rss, t.p50, t.p95, t.p99, t.max, p.p50, p.p99,
                     minute.err_n ? minute.abs_err_sum_m / static_cast<double>(minute.err_n) : 0.0,
                     static_cast<long long>(last_rec.writer.file_bytes));
        for (int k = 0; k < kCounterCount; ++k) std::fprintf(csv, ",%lld", minute.counters[k]);
        std::fprintf(csv, "\n");
        std::fflush(csv);
      }
      minute = Window{};
    }
    if (w.frames == frames_per_window) {
      print_window(windows.size() - 1, w);
      if (frames_done < total_frames) windows.emplace_back();
    }
    if (failed_run) break;
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  if (windows.back().frames == 0) windows.pop_back();
  if (g_stop) {
    std::printf("interrupted after %lld frames (%.1f simulated min)\n", static_cast<long long>(frames_done),
                static_cast<double>(frames_done) / rate_hz / 60.0);
  }

  std::printf("\nper %.4g-minute window (latency in ms: the loop turn = source + pipeline + recorder tap; "
              "pipeline = its stages, without the source):\n", window_minutes);
  std::printf("%-26s", "window");
  for (std::size_t i = 0; i < windows.size(); ++i) std::printf(" %10zu", i + 1);
  std::printf("\n");
  auto row = [&](const char* name, auto get) {
    std::printf("%-26s", name);
    for (const Window& w : windows) std::printf(" %10s", get(w).c_str());
    std::printf("\n");
  };
  auto fmt = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", x);
    return std::string(b);
  };
  row("frames", [](const Window& w) { return std::to_string(w.frames); });
  row("turn p50", [&](const Window& w) { return fmt(Of(w.turn_ms).p50); });
  row("turn p95", [&](const Window& w) { return fmt(Of(w.turn_ms).p95); });
  row("turn p99", [&](const Window& w) { return fmt(Of(w.turn_ms).p99); });
  row("turn max", [&](const Window& w) { return fmt(Of(w.turn_ms).max); });
  row("pipeline p50", [&](const Window& w) { return fmt(Of(w.pipeline_ms).p50); });
  row("pipeline p95", [&](const Window& w) { return fmt(Of(w.pipeline_ms).p95); });
  row("pipeline p99", [&](const Window& w) { return fmt(Of(w.pipeline_ms).p99); });
  row("pipeline max", [&](const Window& w) { return fmt(Of(w.pipeline_ms).max); });
  row("fused mean |err| (mm)", [&](const Window& w) {
    return fmt(w.err_n ? 1e3 * w.abs_err_sum_m / static_cast<double>(w.err_n) : 0.0);
  });
  for (int k = 0; k < kCounterCount; ++k) {
    if (!record && k >= kOutOfOrder && k <= kLevelBacklog) continue;
    row(kCounterNames[k], [&](const Window& w) { return std::to_string(w.counters[k]); });
  }
  std::printf("stages, mean ms where they ran (runs):");
  for (const auto& [stage, v] : stage_ms)
    std::printf("  %s %.2f (%lld)", stage.c_str(), v.first / static_cast<double>(v.second), v.second);
  std::printf("\n");
  if (!warning_texts.empty()) {
    std::vector<std::pair<long long, std::string>> top;
    for (const auto& [text, n] : warning_texts) top.emplace_back(n, text);
    std::sort(top.rbegin(), top.rend());
    std::printf("warning and invalid-reason texts (all %zu, most frequent first):\n", top.size());
    for (std::size_t i = 0; i < top.size() && i < 12; ++i) std::printf("  %8lld  %s\n", top[i].first, top[i].second.c_str());
  }

  // Verdicts.
  bool ok = !failed_run;
  if (failed_run) std::printf("FAIL: %s\n", stop_reason.c_str());
  const double rss_first = rss_per_minute.empty() ? rss_start : rss_per_minute.front();
  const double rss_last = rss_per_minute.empty() ? rss_start : rss_per_minute.back();
  const double rss_max = rss_per_minute.empty() ? rss_start
                                                : *std::max_element(rss_per_minute.begin(), rss_per_minute.end());
  std::printf("RSS: %.1f MiB at the start, %.1f after minute 1, %.1f at the end, max %.1f: growth after minute 1 "
              "%+.1f MiB (bound %.0f MiB)\n",
              rss_start, rss_first, rss_last, rss_max, rss_max - rss_first, rss_bound_mb);
  if (rss_max - rss_first > rss_bound_mb) {
    std::printf("FAIL: resident memory grew by %.1f MiB after the first minute\n", rss_max - rss_first);
    ok = false;
  }
  if (windows.size() >= 2) {
    const Window& a = windows.front();
    const Window& b = windows.back();
    const double scale = static_cast<double>(b.frames) / static_cast<double>(std::max<std::int64_t>(1, a.frames));
    for (int k = 0; k < kCounterCount; ++k) {
      const double first_v = static_cast<double>(a.counters[k]) * (IsLevel(k) ? 1.0 : scale);
      const double last_v = static_cast<double>(b.counters[k]);
      const double slack = IsLevel(k) ? 8.0 : 0.01 * static_cast<double>(b.frames);
      if (last_v > 2.0 * first_v + slack) {
        std::printf("FAIL: %s grows: %.0f in the last window against %.0f in the first\n", kCounterNames[k], last_v,
                    first_v);
        ok = false;
      }
    }
  }
  for (const Window& w : windows) {
    for (int k = 0; k < kCounterCount; ++k) {
      if (IsError(k) && w.counters[k] > 0) ok = false;
    }
  }
  for (int k = 0; k < kCounterCount; ++k) {
    if (!IsError(k)) continue;
    long long n = 0;
    for (const Window& w : windows) n += w.counters[k];
    if (n > 0) std::printf("FAIL: %s: %lld\n", kCounterNames[k], n);
  }

  if (recorder) {
    recorder->Close("soak done");
    const qs::RecorderStatus rs = recorder->status();
    std::error_code ec;
    const auto bytes = fs::file_size(session, ec);
    std::printf("session: %lld frames recorded, %lld with images (%lld images dropped), %.1f MiB (%.1f kB/frame), "
                "mean encode %.2f ms/pair; removed\n",
                static_cast<long long>(rs.frames), static_cast<long long>(rs.writer.frames_written),
                static_cast<long long>(rs.writer.frames_dropped), ec ? -1.0 : static_cast<double>(bytes) / (1 << 20),
                ec || rs.frames == 0 ? -1.0 : static_cast<double>(bytes) / 1e3 / static_cast<double>(rs.frames),
                rs.writer.encode_ms);
    if (!rs.writer.error.empty()) {
      std::printf("FAIL: the writer: %s\n", rs.writer.error.c_str());
      ok = false;
    }
    runner.SetTap(nullptr);
  }
  if (dir_arg.empty()) fs::remove_all(dir);
  else fs::remove(session);
  if (csv) std::fclose(csv);
  std::printf("%lld frames in %.0f s wall (%.2f ms/frame, x%.2f real time): %s\n", static_cast<long long>(frames_done),
              wall_s, 1e3 * wall_s / static_cast<double>(std::max<std::int64_t>(1, frames_done)),
              static_cast<double>(frames_done) / rate_hz / wall_s, ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
