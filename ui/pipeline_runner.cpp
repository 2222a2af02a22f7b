#include "ui/pipeline_runner.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <exception>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "core/sim/frame_source.h"
#include "core/sim/world.h"
#include "ui/gl_util.h"

namespace qs::ui {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kWorkerNice = 3;  // a little below the UI thread (and llvmpipe's threads)

// Whether a config change means a new flight (the source renders from these sections).
bool NeedsNewSource(const Config& a, const Config& b) {
  Config a2 = a, b2 = b;
  a2.hsv = b2.hsv = HsvThresholds{};
  return ConfigToYaml(a2) != ConfigToYaml(b2);
}

}  // namespace

struct PipelineRunner::Shared {
  mutable std::mutex mutex;
  std::condition_variable wake;
  // Commands (under mutex).
  std::optional<Config> new_config;
  std::optional<SourceSettings> new_source;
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
};

PipelineRunner::PipelineRunner(const Config& config, const SourceSettings& source, const PipelineOptions& options)
    : shared_(std::make_unique<Shared>()) {
  shared_->new_config = config;
  shared_->new_source = source;
  shared_->new_options = options;
  shared_->restart = true;
  worker_ = std::thread([this] { Run(); });
}

PipelineRunner::~PipelineRunner() {
  {
    std::lock_guard<std::mutex> lock(shared_->mutex);
    shared_->stop = true;
  }
  shared_->wake.notify_all();
  if (worker_.joinable()) worker_.join();
}

std::shared_ptr<const PipelineSnapshot> PipelineRunner::Latest() const {
  std::lock_guard<std::mutex> lock(shared_->mutex);
  return shared_->latest;
}

std::vector<HistorySample> PipelineRunner::TakeHistory() {
  std::lock_guard<std::mutex> lock(shared_->mutex);
  std::vector<HistorySample> out;
  out.swap(shared_->history);
  return out;
}

RunnerStatus PipelineRunner::status() const {
  std::lock_guard<std::mutex> lock(shared_->mutex);
  RunnerStatus s = shared_->status;
  s.paused = shared_->paused;
  s.speed = shared_->speed;
  return s;
}

#define QS_RUNNER_COMMAND(body)                          \
  {                                                      \
    std::lock_guard<std::mutex> lock(shared_->mutex);    \
    body;                                                \
  }                                                      \
  shared_->wake.notify_all();

void PipelineRunner::ApplyConfig(const Config& config) { QS_RUNNER_COMMAND(shared_->new_config = config) }
void PipelineRunner::SetSource(const SourceSettings& source) { QS_RUNNER_COMMAND(shared_->new_source = source) }
void PipelineRunner::SetOptions(const PipelineOptions& options) { QS_RUNNER_COMMAND(shared_->new_options = options) }
void PipelineRunner::Restart() { QS_RUNNER_COMMAND(shared_->restart = true) }
void PipelineRunner::SetPaused(bool paused) { QS_RUNNER_COMMAND(shared_->paused = paused) }
void PipelineRunner::Step() { QS_RUNNER_COMMAND(++shared_->steps) }
void PipelineRunner::SetSpeed(double speed) { QS_RUNNER_COMMAND(shared_->speed = std::clamp(speed, 0.05, 8.0)) }

#undef QS_RUNNER_COMMAND

void PipelineRunner::Run() {
  // The worker yields to the UI thread: a frame the operator sees late is worse than a pipeline
  // frame processed late (the status panel says when the pipeline falls behind real time).
  // Linux applies a nice value per thread (the thread id as the process id).
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kWorkerNice);
  Shared& sh = *shared_;
  Config config;
  SourceSettings source_settings;
  PipelineOptions options;
  std::unique_ptr<SimulatedFrameSource> source;
  std::unique_ptr<Pipeline> pipeline;
  // Pacing anchor: source time t0 was at wall time w0.
  Clock::time_point w0 = Clock::now();
  double t0 = 0.0, last_speed = 1.0;
  std::deque<Clock::time_point> recent;  // wall times of recent frames, for frames_per_s

  for (;;) {
    bool rebuild = false, reanchor = false, do_step = false;
    double speed = 1.0;
    {
      std::unique_lock<std::mutex> lock(sh.mutex);
      // Sleep while paused with nothing to do.
      sh.wake.wait(lock, [&] {
        return sh.stop || !sh.paused || sh.steps > 0 || sh.new_config || sh.new_source || sh.new_options || sh.restart;
      });
      if (sh.stop) return;
      if (sh.new_config) {
        rebuild = rebuild || !source || NeedsNewSource(config, *sh.new_config);
        config = *sh.new_config;
        sh.new_config.reset();
        if (pipeline) {
          try {
            pipeline->Configure(config, options);
          } catch (const std::exception& e) {
            sh.status.error = e.what();
          }
        }
      }
      if (sh.new_source) {
        rebuild = rebuild || sh.new_source->rig != source_settings.rig || !source;
        source_settings = *sh.new_source;
        sh.new_source.reset();
      }
      if (sh.new_options) {
        options = *sh.new_options;
        sh.new_options.reset();
        if (pipeline) {
          try {
            pipeline->Configure(config, options);
          } catch (const std::exception& e) {
            sh.status.error = e.what();
          }
        }
      }
      rebuild = rebuild || sh.restart;
      sh.restart = false;
      if (sh.paused && sh.steps > 0) {
        --sh.steps;
        do_step = true;
      }
      if (sh.paused && !do_step && !rebuild) continue;
      speed = sh.speed;
      if (speed != last_speed || sh.paused) reanchor = true;
      last_speed = speed;
    }

    if (rebuild) {
      try {
        // The closed-loop dynamics world flies the scenario (sharing the source's scene); the
        // kinematic script stands in when the parameter set cannot be loaded (the status says so).
        source = std::make_unique<SimulatedFrameSource>(config, source_settings.rig);
        std::string flight_error;
        try {
          const std::string assets = ResourceDir("assets", "quadrotor/" + config.quadrotor.params + ".yaml");
          if (assets.empty()) throw std::invalid_argument("assets/quadrotor/" + config.quadrotor.params + ".yaml not found");
          source->SetFlight(std::make_unique<WorldFlight>(config, QuadParamsByName(config.quadrotor.params, assets),
                                                          VisionMode::kFused, &source->scene()));
        } catch (const std::exception& e) {
          flight_error = std::string("kinematic flight: ") + e.what();
        }
        if (!pipeline) {
          pipeline = std::make_unique<Pipeline>(config, options);
        } else {
          pipeline->Configure(config, options);
          pipeline->Reset();
        }
        std::lock_guard<std::mutex> lock(sh.mutex);
        sh.status.error = flight_error;
        sh.status.running = true;
        sh.status.frames = 0;
        sh.history.clear();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(sh.mutex);
        sh.status.error = e.what();
        sh.status.running = false;
        source.reset();
      }
      reanchor = true;
    }
    if (!source || !pipeline) {
      // Nothing to run until a new config or source arrives.
      std::unique_lock<std::mutex> lock(sh.mutex);
      sh.wake.wait(lock, [&] { return sh.stop || sh.new_config || sh.new_source || sh.restart; });
      continue;
    }

    const auto start = Clock::now();
    std::optional<FramePair> pair;
    std::string error;
    try {
      pair = source->Next();
    } catch (const std::exception& e) {
      error = e.what();
    }
    const double render_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    if (!pair) {
      std::lock_guard<std::mutex> lock(sh.mutex);
      sh.status.error = error.empty() ? "the source ended" : error;
      sh.status.running = false;
      source.reset();
      continue;
    }
    PipelineSnapshot snap = pipeline->Process(*pair);
    snap.source = source->name();
    snap.latencies.insert(snap.latencies.begin(), StageLatency{"source (render)", render_ms});

    HistorySample h;
    h.frame_index = snap.frame_index;
    h.t_s = static_cast<double>(snap.t_ns) * 1e-9;
    h.estimates = snap.estimates;
    if (snap.truth) {
      h.has_truth = true;
      h.h_true_m = snap.truth->height_m;
      h.p_WS_true = snap.truth->X_WS.translation();
      if (snap.p_SL) {
        const Eigen::Vector3d c_W(config.landmark.position_m[0], config.landmark.position_m[1], 0.0);
        h.p_WS_estimated = c_W - snap.truth->X_WS.rotation() * *snap.p_SL;
      }
    }

    const double t_s = h.t_s;
    if (reanchor) {
      w0 = Clock::now();
      t0 = t_s;
    }
    const auto now = Clock::now();
    recent.push_back(now);
    while (recent.size() > 30) recent.pop_front();
    const double span_s = std::chrono::duration<double>(recent.back() - recent.front()).count();
    {
      std::lock_guard<std::mutex> lock(sh.mutex);
      sh.latest = std::make_shared<const PipelineSnapshot>(std::move(snap));
      sh.history.push_back(std::move(h));
      if (sh.history.size() > 100000) sh.history.erase(sh.history.begin(), sh.history.begin() + 50000);
      sh.status.source_time_s = t_s;
      sh.status.frames += 1;
      sh.status.frames_per_s = recent.size() > 1 && span_s > 0 ? (recent.size() - 1) / span_s : 0.0;
    }

    // Pace the next frame: source time t_next at w0 + (t_next - t0) / speed.
    const double t_next = t_s + source->frame_period_s();
    const auto due = w0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>((t_next - t0) / speed));
    bool behind = false;
    if (due > Clock::now()) {
      std::unique_lock<std::mutex> lock(sh.mutex);
      sh.wake.wait_until(lock, due, [&] {
        return sh.stop || sh.new_config || sh.new_source || sh.new_options || sh.restart || sh.paused || sh.speed != speed;
      });
    } else if (Clock::now() - due > std::chrono::milliseconds(250)) {
      behind = true;
      w0 = Clock::now();  // do not try to catch up a backlog; run flat out from here
      t0 = t_next;
    }
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.status.behind_real_time = behind || (sh.status.behind_real_time && due <= Clock::now());
  }
}

}  // namespace qs::ui
