// Live-path latency (issue 17): the time from a frame leaving its camera reader to the station
// runner's published PipelineSnapshot, on the two-video source read live (videos:L,R;live=1:
// one reader thread per file playing it in real time, newest frame kept, pairing by timestamps)
// against the simulated source through the same StationRunner ("sim": from the rendered pair
// leaving the source to the snapshot). The videos are the simulated pairs themselves, written as
// MJPG .avi at 30 fps, so both runs step the same pipeline on the same scene.
//
// Prints median and p95 of each, the live path's split (reader to the pair leaving the source;
// source to snapshot) and the ratio of the medians. Not a test; no assertion. Run:
//   build-h/tests/bench/live_latency_bench [frames, default 90]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "core/hw/camera_pair_source.h"
#include "core/hw/hw_sources.h"
#include "core/pipeline/station_runner.h"
#include "core/sim/sim_sources.h"

namespace {

std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Forwards a source and notes when its Next() returned, and the camera readers' handoff.
class Timed : public qs::FrameSource {
 public:
  Timed(std::unique_ptr<qs::FrameSource> inner, std::int64_t* returned_ns, std::int64_t* handoff_ns)
      : inner_(std::move(inner)),
        pair_(dynamic_cast<qs::CameraPairSource*>(inner_.get())),
        returned_ns_(returned_ns),
        handoff_ns_(handoff_ns) {}
  std::string name() const override { return inner_->name(); }
  qs::RigKind rig() const override { return inner_->rig(); }
  double frame_period_s() const override { return inner_->frame_period_s(); }
  double pacing_period_s() const override { return inner_->pacing_period_s(); }
  std::optional<qs::FramePair> Next() override {
    std::optional<qs::FramePair> p = inner_->Next();
    *returned_ns_ = SteadyNs();
    *handoff_ns_ = pair_ ? pair_->last_handoff_ns() : *returned_ns_;
    return p;
  }

 private:
  std::unique_ptr<qs::FrameSource> inner_;
  qs::CameraPairSource* pair_;
  std::int64_t *returned_ns_, *handoff_ns_;
};

struct Stats {
  double median_ms = 0, p95_ms = 0;
  std::size_t n = 0;
};
Stats Of(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median_ms = v[v.size() / 2];
  s.p95_ms =
      v[std::min(v.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(v.size())))];
  return s;
}

struct Run {
  std::vector<double> total_ms, source_ms, pipeline_ms;
};

Run RunSource(const std::string& spec, int frames, const std::string& assets) {
  qs::SourceRegistry inner;
  qs::RegisterSimulatedSources(&inner, assets);
  qs::RegisterHardwareSources(&inner);
  std::int64_t returned = 0, handoff = 0;
  qs::SourceRegistry timed;
  const std::string kind = qs::SourceSpec::Parse(spec).kind;
  timed.Register(
      kind, [&](const qs::SourceSpec& s, const qs::Config& c) -> std::unique_ptr<qs::FrameSource> {
        return std::make_unique<Timed>(inner.Make(s, c), &returned, &handoff);
      });
  qs::StationRunner runner(timed, qs::Config{}, qs::SourceSpec::Parse(spec), qs::PipelineOptions{},
                           false);
  Run r;
  std::int64_t last_frames = 0;
  for (int turn = 0; turn < 20 * frames && static_cast<int>(r.total_ms.size()) < frames; ++turn) {
    runner.Pump();  // flat out: a live source blocks on its cameras, the simulation renders
    const std::int64_t now = SteadyNs();
    const qs::RunnerStatus st = runner.status();
    if (!st.running) break;
    if (st.frames == last_frames) continue;  // a FrameTimeout turn
    last_frames = st.frames;
    if (st.frames <= 3) continue;  // warm-up: the first frames build the source and caches
    r.total_ms.push_back(static_cast<double>(now - handoff) * 1e-6);
    r.source_ms.push_back(static_cast<double>(returned - handoff) * 1e-6);
    r.pipeline_ms.push_back(static_cast<double>(now - returned) * 1e-6);
  }
  if (!runner.status().error.empty() && runner.status().error != "the source ended")
    std::fprintf(stderr, "%s: %s\n", spec.c_str(), runner.status().error.c_str());
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(10, std::atoi(argv[1])) : 90;
  const std::string assets = std::string(QS_SOURCE_DIR) + "/assets";
  const std::string dir = "/tmp/qs_live_latency_bench";
  (void)std::system(("mkdir -p " + dir).c_str());
  const std::string l = dir + "/left.avi", r = dir + "/right.avi";
  {
    // The simulated pairs as two videos.
    qs::SourceRegistry reg;
    qs::RegisterSimulatedSources(&reg, assets);
    std::unique_ptr<qs::FrameSource> sim = reg.Make(qs::SourceSpec::Parse("sim"), qs::Config{});
    cv::VideoWriter wl, wr;
    for (int i = 0; i < frames + 10; ++i) {
      const std::optional<qs::FramePair> p = sim->Next();
      if (!p) break;
      if (!wl.isOpened()) {
        wl.open(l, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, p->left.size());
        wr.open(r, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, p->right.size());
      }
      wl.write(p->left);
      wr.write(p->right);
    }
  }
  const Run live = RunSource("videos:" + l + "," + r + ";live=1", frames, assets);
  const Run sim = RunSource("sim", frames, assets);
  const Stats lt = Of(live.total_ms), ls = Of(live.source_ms), lp = Of(live.pipeline_ms),
              st = Of(sim.total_ms);
  std::printf("%-52s %6s %10s %10s\n", "frame leaving the camera -> published snapshot", "n",
              "median ms", "p95 ms");
  std::printf("%-52s %6zu %10.2f %10.2f\n", "live: two videos, reader threads (total)", lt.n,
              lt.median_ms, lt.p95_ms);
  std::printf("%-52s %6zu %10.2f %10.2f\n", "  of which reader -> pair out of the source", ls.n,
              ls.median_ms, ls.p95_ms);
  std::printf("%-52s %6zu %10.2f %10.2f\n", "  of which source -> snapshot (pipeline)", lp.n,
              lp.median_ms, lp.p95_ms);
  std::printf("%-52s %6zu %10.2f %10.2f\n", "sim: rendered pair -> snapshot", st.n, st.median_ms,
              st.p95_ms);
  if (st.median_ms > 0)
    std::printf("ratio live / sim (medians): %.2f\n", lt.median_ms / st.median_ms);
  return 0;
}
