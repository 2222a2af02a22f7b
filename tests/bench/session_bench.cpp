// Session file benchmarks (issue 16), each printed with its ratio:
//   1. Recording a 30 Hz stereo stream (lossless, and jpeg:90) on ONE core (the process pinned
//      to one CPU, so the writer thread shares it with the caller), against writing the same
//      frames as PNG files with OpenCV (cv::imwrite, the OpenCV way to keep lossless frames).
//   2. A 10-minute recording (18,000 pairs of JPEG frames): open, seek to a random time (the
//      frame there read and decoded), step one frame; median and max over 200 tries.
//   3. Replay as fast as possible with the pipeline re-running, against the live pipeline on the
//      same frames held in memory.
// Usage: session_bench [--minutes M] [--dir D]   (default 10 minutes in $TMPDIR; the files are
// removed at the end).
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "app/frame_allocator.h"
#include "core/pipeline/station_runner.h"
#include "core/record/recorder.h"
#include "core/record/replay_source.h"
#include "core/record/session_tools.h"
#include "core/sim/sim_sources.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Frames {
  std::vector<qs::FramePair> pairs;
  std::vector<qs::PipelineSnapshot> snaps;
  std::vector<qs::PipelineState> states;
};

// n pairs of the kinematic flight with their snapshots (computed once, outside the timing).
Frames MakeFrames(int n) {
  qs::SourceRegistry registry;
  qs::RegisterSimulatedSources(&registry, std::string(QS_SOURCE_DIR) + "/assets");
  auto src = registry.Make(qs::SourceSpec::Parse("sim:kinematic"), qs::Config{});
  qs::PipelineOptions po;
  po.dense_disparity = false;
  po.poc_surface = false;
  qs::Pipeline pipeline(qs::Config{}, po);
  qs::PipelineState state;
  Frames f;
  for (int i = 0; i < n; ++i) {
    f.pairs.push_back(*src->Next());
    f.snaps.push_back(pipeline.Step(f.pairs.back(), &state));
    f.states.push_back(state);
  }
  return f;
}

// Records `count` pairs (cycling through f, times advanced at 30 Hz) as fast as the caller can
// hand them over; returns the wall time until the file is closed.
double RecordAll(const fs::path& file, const Frames& f, int count, const std::string& frames, qs::RecorderStatus* status) {
  fs::remove(file);
  qs::SessionWriterOptions o;
  o.frames = qs::FrameEncoding::Parse(frames);
  o.max_queued_frames = 1 << 20;  // measure the writer's own speed: never drop
  qs::SessionInfo info;
  info.source = "bench";
  const auto t0 = Clock::now();
  {
    qs::Recorder rec(file.string(), info, qs::Config{}, o);
    rec.OnAttach(0, qs::Config{}, qs::PipelineState{});
    for (int i = 0; i < count; ++i) {
      const std::size_t k = static_cast<std::size_t>(i) % f.pairs.size();
      qs::FramePair p = f.pairs[k];
      const std::int64_t t = static_cast<std::int64_t>(i) * 33333333 + 1000;
      p.t_ns = p.t_left_ns = p.t_right_ns = t;
      qs::PipelineSnapshot s = f.snaps[k];
      s.t_ns = t;
      rec.OnFrame(p, s, f.states[k]);
    }
    rec.Close("bench");
    *status = rec.status();
  }
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  double minutes = 10.0;
  fs::path dir = fs::temp_directory_path() / "qs_session_bench";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--minutes") minutes = std::atof(argv[i + 1]);
    if (a == "--dir") dir = argv[i + 1];
  }
  fs::create_directories(dir);
  qs::app::KeepFrameBuffersInHeap();  // as the programs do (app/frame_allocator.h)
  cv::setNumThreads(1);
  std::printf("preparing frames...\n");
  const Frames f = MakeFrames(90);

  // 1. Recording on one core.
  cpu_set_t one, all;
  sched_getaffinity(0, sizeof all, &all);
  CPU_ZERO(&one);
  CPU_SET(sched_getcpu(), &one);
  sched_setaffinity(0, sizeof one, &one);
  const int n_rec = 300;  // 10 s at 30 Hz
  for (const char* enc : {"lossless", "jpeg:90"}) {
    qs::RecorderStatus st;
    const double wall = RecordAll(dir / "rec.qsdb", f, n_rec, enc, &st);
    const double rt = n_rec / 30.0 / wall;
    const double mb_min = static_cast<double>(st.writer.file_bytes) / 1e6 / (n_rec / 30.0 / 60.0);
    std::printf("record %-9s 30 Hz stereo 640x480, one core: %6.2f ms/pair, x%.2f real time, %.0f MB a minute, "
                "encode %.2f ms/pair, dropped %lld\n",
                enc, 1e3 * wall / n_rec, rt, mb_min, st.writer.encode_ms, static_cast<long long>(st.writer.frames_dropped));
  }
  {
    // OpenCV's way: PNG files (fastest compression level).
    const auto t0 = Clock::now();
    for (int i = 0; i < 60; ++i) {
      const qs::FramePair& p = f.pairs[static_cast<std::size_t>(i) % f.pairs.size()];
      cv::imwrite((dir / "l.png").string(), p.left, {cv::IMWRITE_PNG_COMPRESSION, 1});
      cv::imwrite((dir / "r.png").string(), p.right, {cv::IMWRITE_PNG_COMPRESSION, 1});
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    std::printf("record opencv PNG files, one core:                  %6.2f ms/pair, x%.2f real time\n", 1e3 * wall / 60,
                60 / 30.0 / wall);
  }
  sched_setaffinity(0, sizeof all, &all);

  // 2. A long recording: open, seek, step.
  const int n_long = static_cast<int>(minutes * 60 * 30);
  std::printf("writing a %.0f-minute session (%d pairs, jpeg:75)...\n", minutes, n_long);
  qs::RecorderStatus st;
  const fs::path long_file = dir / "long.qsdb";
  const double wall_long = RecordAll(long_file, f, n_long, "jpeg:75", &st);
  std::printf("  written in %.1f s (x%.1f real time), %.0f MB\n", wall_long, n_long / 30.0 / wall_long,
              static_cast<double>(st.writer.file_bytes) / 1e6);
  auto t0 = Clock::now();
  qs::ReplaySource replay(long_file.string());
  const double open_ms = Ms(Clock::now() - t0);
  const qs::PlaybackPosition pos = replay.position();
  std::mt19937 rng(1);
  std::vector<double> seek_ms, step_now_ms, step_paused_ms, back_ms;
  for (int i = 0; i < 200; ++i) {
    const std::int64_t t = std::uniform_int_distribution<std::int64_t>(pos.begin_ns, pos.end_ns - 1000000000)(rng);
    t0 = Clock::now();
    replay.Seek(t);
    auto pair = replay.Next();
    seek_ms.push_back(Ms(Clock::now() - t0));
    if (!pair) continue;
    // A step at once (the read-ahead may still be decoding the next frame)...
    t0 = Clock::now();
    replay.StepFrames(1);
    pair = replay.Next();
    step_now_ms.push_back(Ms(Clock::now() - t0));
    // ...and as an operator steps a paused play (the read-ahead had 50 ms), and back.
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    t0 = Clock::now();
    replay.StepFrames(1);
    pair = replay.Next();
    step_paused_ms.push_back(Ms(Clock::now() - t0));
    t0 = Clock::now();
    replay.StepFrames(-1);
    pair = replay.Next();
    back_ms.push_back(Ms(Clock::now() - t0));
  }
  auto mx = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
  std::printf("%.0f-minute session: open %.1f ms (target < 100); seek + read + decode median %.2f ms, max %.2f ms "
              "(targets < 10, < 50)\n  step one frame (target < 5 ms): right after a seek median %.2f max %.2f ms; "
              "paused median %.2f max %.2f ms; one back median %.2f max %.2f ms\n",
              minutes, open_ms, Median(seek_ms), mx(seek_ms), Median(step_now_ms), mx(step_now_ms),
              Median(step_paused_ms), mx(step_paused_ms), Median(back_ms), mx(back_ms));

  // 3. Replay with the pipeline, as fast as possible, against the live pipeline on the same frames.
  qs::RecorderStatus st3;
  const fs::path short_file = dir / "short.qsdb";
  RecordAll(short_file, f, 90, "lossless", &st3);
  qs::PipelineOptions po;
  po.dense_disparity = false;
  po.poc_surface = false;
  t0 = Clock::now();
  const qs::ReplayComparison c = qs::ReplaySession(short_file.string(), qs::Config{}, po, qs::ReplayOptions{});
  const double replay_s = std::chrono::duration<double>(Clock::now() - t0).count();
  qs::Pipeline live(qs::Config{}, po);
  qs::PipelineState state;
  t0 = Clock::now();
  for (const qs::FramePair& p : f.pairs) live.Step(p, &state);
  const double live_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("replay with the pipeline: %.2f ms/frame (x%.1f real time); live pipeline on the same frames in memory: "
              "%.2f ms/frame; replay/live speed %.2f (target >= 1 means the replay, decoding on its own thread, "
              "keeps the live pace)\n",
              1e3 * replay_s / static_cast<double>(c.frames), c.frames / 30.0 / replay_s,
              1e3 * live_s / static_cast<double>(f.pairs.size()),
              (live_s / static_cast<double>(f.pairs.size())) / (replay_s / static_cast<double>(c.frames)));
  // The same through the station runner: live (the kinematic source renders, then the pipeline)
  // against the replay of its recording, as the ground station runs either.
  {
    qs::SourceRegistry registry;
    qs::RegisterSimulatedSources(&registry, std::string(QS_SOURCE_DIR) + "/assets");
    qs::RegisterReplaySource(&registry);
    auto run = [&](const std::string& spec) {
      qs::StationRunner runner(registry, qs::Config{}, qs::SourceSpec::Parse(spec), po, /*threaded=*/false);
      runner.Pump();  // builds the source, first frame
      const auto start = Clock::now();
      int n = 0;
      for (; n < 89 && runner.status().running; ++n) runner.Pump();
      return std::chrono::duration<double>(Clock::now() - start).count() / n;
    };
    const double live_ms = run("sim:kinematic");
    const double rep = run("replay:" + short_file.string());
    std::printf("station runner: live sim:kinematic %.2f ms/frame, replay of its recording %.2f ms/frame: replay x%.2f "
                "the live speed (target >= 1)\n",
                1e3 * live_ms, 1e3 * rep, live_ms / rep);
  }
  fs::remove_all(dir);
  return 0;
}
