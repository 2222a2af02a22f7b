#include "core/pipeline/station_runner.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

namespace qs {
namespace {

using Clock = std::chrono::steady_clock;

// Whether a config change means a new source (the sources render or open devices from these
// sections; the thresholds only concern the trackers).
bool NeedsNewSource(const Config& a, const Config& b) {
  Config a2 = a, b2 = b;
  a2.hsv = b2.hsv = HsvThresholds{};
  return a2 != b2;
}

}  // namespace

struct StationRunner::Shared {
  mutable std::mutex mutex;
  std::condition_variable wake;
  // Commands (under mutex).
  std::optional<Config> new_config;
  std::optional<SourceSpec> new_source;
  std::optional<PipelineOptions> new_options;
  bool restart = false;
  bool paused = false;
  int steps = 0;
  double speed = 1.0;
  bool stop = false;
  // Results (under mutex).
  std::shared_ptr<const PipelineSnapshot> latest;
  std::vector<HistorySample> history;
  RunnerStatus status;

  bool HasCommand() const { return new_config || new_source || new_options || restart; }
};

// The loop's own state: touched only by the thread that turns it.
struct StationRunner::Loop {
  const SourceRegistry& registry;
  Config config;
  SourceSpec spec;
  PipelineOptions options;
  std::unique_ptr<FrameSource> source;
  std::unique_ptr<Pipeline> pipeline;
  PipelineState state;
  std::deque<Clock::time_point> recent;  // wall times of recent frames, for frames_per_s
  explicit Loop(const SourceRegistry& r) : registry(r) {}
};

StationRunner::StationRunner(const SourceRegistry& registry, const Config& config, const SourceSpec& source,
                             const PipelineOptions& options, bool threaded)
    : shared_(std::make_unique<Shared>()), loop_(std::make_unique<Loop>(registry)) {
  shared_->new_config = config;
  shared_->new_source = source;
  shared_->new_options = options;
  shared_->restart = true;
  if (threaded) worker_ = std::thread([this] { Run(); });
}

StationRunner::~StationRunner() {
  {
    std::lock_guard<std::mutex> lock(shared_->mutex);
    shared_->stop = true;
  }
  shared_->wake.notify_all();
  if (worker_.joinable()) worker_.join();
}

std::shared_ptr<const PipelineSnapshot> StationRunner::Latest() const {
  std::lock_guard<std::mutex> lock(shared_->mutex);
  return shared_->latest;
}

std::vector<HistorySample> StationRunner::TakeHistory() {
  std::lock_guard<std::mutex> lock(shared_->mutex);
  std::vector<HistorySample> out;
  out.swap(shared_->history);
  return out;
}

RunnerStatus StationRunner::status() const {
  std::lock_guard<std::mutex> lock(shared_->mutex);
  RunnerStatus s = shared_->status;
  s.paused = shared_->paused;
  s.speed = shared_->speed;
  return s;
}

#define QS_RUNNER_COMMAND(body)                       \
  {                                                   \
    std::lock_guard<std::mutex> lock(shared_->mutex); \
    body;                                             \
  }                                                   \
  shared_->wake.notify_all();

void StationRunner::ApplyConfig(const Config& config) { QS_RUNNER_COMMAND(shared_->new_config = config) }
void StationRunner::SetSource(const SourceSpec& source) { QS_RUNNER_COMMAND(shared_->new_source = source) }
void StationRunner::SetOptions(const PipelineOptions& options) { QS_RUNNER_COMMAND(shared_->new_options = options) }
void StationRunner::Restart() { QS_RUNNER_COMMAND(shared_->restart = true) }
void StationRunner::SetPaused(bool paused) { QS_RUNNER_COMMAND(shared_->paused = paused) }
void StationRunner::Step() { QS_RUNNER_COMMAND(++shared_->steps) }
void StationRunner::SetSpeed(double speed) { QS_RUNNER_COMMAND(shared_->speed = std::clamp(speed, 0.05, 8.0)) }

#undef QS_RUNNER_COMMAND

double StationRunner::Pump() {
  Shared& sh = *shared_;
  Loop& l = *loop_;
  bool rebuild = false, reconfigure = false, do_frame = false;
  double speed = 1.0;
  {
    std::lock_guard<std::mutex> lock(sh.mutex);
    if (sh.stop) return 0.0;
    if (sh.new_config) {
      rebuild = rebuild || !l.source || NeedsNewSource(l.config, *sh.new_config);
      if (l.pipeline && !Pipeline::StateCarriesOver(l.config, *sh.new_config)) {
        // The trackers' and the filter's memory is stale; the flight goes on, and so does its
        // frame count (frame_index must not repeat within one flight's history).
        const std::int64_t frames = l.state.frames;
        l.state = PipelineState{};
        l.state.frames = frames;
      }
      l.config = *sh.new_config;
      sh.new_config.reset();
      reconfigure = true;
    }
    if (sh.new_source) {
      rebuild = rebuild || *sh.new_source != l.spec || !l.source;
      l.spec = *sh.new_source;
      sh.new_source.reset();
    }
    if (sh.new_options) {
      if (sh.new_options->dense_scale != l.options.dense_scale) l.state.dense = DenseDisparityCache{};
      l.options = *sh.new_options;
      sh.new_options.reset();
      rebuild = rebuild || !l.pipeline;  // the last options (or config) failed: start again
      reconfigure = true;
    }
    rebuild = rebuild || sh.restart;
    sh.restart = false;
    if (!sh.paused) {
      sh.steps = 0;  // a step is one frame while paused: one asked while running is void
      do_frame = true;
    } else if (sh.steps > 0) {
      --sh.steps;
      do_frame = true;
    }
    speed = sh.speed;
  }

  if (reconfigure || rebuild) {
    try {
      l.pipeline = std::make_unique<Pipeline>(l.config, l.options);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(sh.mutex);
      sh.status.error = e.what();
      sh.status.running = false;
      sh.status.source_name.clear();
      l.pipeline.reset();
      l.source.reset();
      return 0.0;
    }
  }
  if (rebuild) {
    l.state = PipelineState{};
    l.recent.clear();
    try {
      l.source = l.registry.Make(l.spec, l.config);
      std::lock_guard<std::mutex> lock(sh.mutex);
      sh.status.error.clear();
      sh.status.running = true;
      sh.status.source_name = l.source->name();
      sh.status.frames = 0;
      sh.status.source_time_s = 0.0;
      sh.history.clear();
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(sh.mutex);
      sh.status.error = e.what();
      sh.status.running = false;
      sh.status.source_name.clear();
      l.source.reset();
    }
  }
  if (!l.source || !l.pipeline || !do_frame) return 0.0;

  const auto start = Clock::now();
  std::optional<FramePair> pair;
  std::string error;
  try {
    pair = l.source->Next();
  } catch (const std::exception& e) {
    error = e.what();
  }
  const double source_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (!pair) {
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.status.error = error.empty() ? "the source ended" : "source: " + error;
    sh.status.running = false;
    sh.status.source_name.clear();
    l.source.reset();
    return 0.0;
  }
  PipelineSnapshot snap = l.pipeline->Step(*pair, &l.state);
  snap.source = l.source->name();
  snap.latencies.insert(snap.latencies.begin(), StageLatency{"source", source_ms});

  HistorySample h;
  h.frame_index = snap.frame_index;
  h.t_s = static_cast<double>(snap.t_ns) * 1e-9;
  h.estimates = snap.estimates;
  h.p_WS_estimated = snap.p_WS_estimated;
  if (snap.truth) {
    h.has_truth = true;
    h.h_true_m = snap.truth->height_m;
    h.p_WS_true = snap.truth->X_WS.translation();
  }
  const auto now = Clock::now();
  l.recent.push_back(now);
  while (l.recent.size() > 30) l.recent.pop_front();
  const double span_s = std::chrono::duration<double>(l.recent.back() - l.recent.front()).count();
  const double t_s = h.t_s;
  {
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.latest = std::make_shared<const PipelineSnapshot>(std::move(snap));
    sh.history.push_back(std::move(h));
    if (sh.history.size() > 100000) sh.history.erase(sh.history.begin(), sh.history.begin() + 50000);
    sh.status.source_time_s = t_s;
    sh.status.frames += 1;
    sh.status.frames_per_s = l.recent.size() > 1 && span_s > 0 ? static_cast<double>(l.recent.size() - 1) / span_s : 0.0;
  }
  return l.source->pacing_period_s() / speed;
}

void StationRunner::Run() {
  Shared& sh = *shared_;
  // Pacing anchor: the frames' wall times follow w0 + (sum of waits since the anchor).
  Clock::time_point due = Clock::now();
  double last_speed = -1.0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(sh.mutex);
      // Sleep while paused with nothing to do, or while no source runs and no command came.
      sh.wake.wait(lock, [&] { return sh.stop || sh.HasCommand() || !sh.paused || sh.steps > 0; });
      if (sh.stop) return;
    }
    const bool had_source = loop_->source != nullptr;
    const double wait_s = Pump();
    if (!loop_->source) {
      // Stopped (ended, failed): wait for a command.
      std::unique_lock<std::mutex> lock(sh.mutex);
      sh.wake.wait(lock, [&] { return sh.stop || sh.HasCommand(); });
      continue;
    }
    double speed;
    bool paused;
    {
      std::lock_guard<std::mutex> lock(sh.mutex);
      speed = sh.speed;
      paused = sh.paused;
    }
    if (paused || wait_s <= 0.0) {
      due = Clock::now();
      continue;
    }
    const auto now = Clock::now();
    if (!had_source || speed != last_speed) due = now;  // re-anchor on a new source or speed
    last_speed = speed;
    due += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait_s));
    bool behind = false;
    if (due > now) {
      std::unique_lock<std::mutex> lock(sh.mutex);
      sh.wake.wait_until(lock, due, [&] { return sh.stop || sh.HasCommand() || sh.paused || sh.speed != speed; });
    } else if (now - due > std::chrono::milliseconds(250)) {
      behind = true;
      due = now;  // do not try to catch up a backlog; run flat out from here
    }
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.status.behind_real_time = behind || (sh.status.behind_real_time && due <= Clock::now());
  }
}

}  // namespace qs
