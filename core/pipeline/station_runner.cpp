#include "core/pipeline/station_runner.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <string>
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
  std::optional<std::int64_t> seek_ns;   // a seek asked
  std::int64_t step_frames = 0;          // a relative move asked (playback)
  std::optional<bool> loop;
  bool tap_changed = false;
  std::shared_ptr<StationTap> new_tap;
  struct Control {
    std::string device, control;
    double value = 0.0;
  };
  std::vector<Control> controls;
  // Results (under mutex).
  std::shared_ptr<const PipelineSnapshot> latest;
  std::vector<HistorySample> history;
  RunnerStatus status;

  bool HasCommand() const {
    return new_config || new_source || new_options || restart || seek_ns || step_frames != 0 || loop || tap_changed || !controls.empty();
  }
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
  std::shared_ptr<StationTap> tap;
  std::int64_t last_t_ns = 0;             // of the last frame processed
  bool loop_playback = false;
  std::int64_t playback_next = -1;        // the playback's frame number after the last Next()
  std::optional<StereoRig> source_rig;     // the source's own stereo geometry (a calibrated pair)
  StereoCalibrationUncertainty source_uncertainty;  // how well it is known (its calibration's)
  // The options the pipeline is built with: the user's, with the source's geometry.
  PipelineOptions EffectiveOptions() const {
    PipelineOptions o = options;
    if (source_rig && !o.stereo_rig) {
      o.stereo_rig = source_rig;
      if (!o.stereo_uncertainty.known()) o.stereo_uncertainty = source_uncertainty;
    }
    return o;
  }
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
void StationRunner::SetSpeed(double speed) { QS_RUNNER_COMMAND(shared_->speed = std::clamp(speed, 0.05, 10.0)) }
void StationRunner::Seek(double t_s) {
  QS_RUNNER_COMMAND(shared_->seek_ns = static_cast<std::int64_t>(std::llround(std::clamp(t_s, -1e9, 1e9) * 1e9));
                    shared_->step_frames = 0)
}
void StationRunner::StepFrames(std::int64_t n) { QS_RUNNER_COMMAND(shared_->step_frames += n) }
void StationRunner::SetLoop(bool loop) { QS_RUNNER_COMMAND(shared_->loop = loop) }
void StationRunner::SetDeviceControl(const std::string& device, const std::string& control, double value) {
  QS_RUNNER_COMMAND(shared_->controls.push_back({device, control, value}))
}
void StationRunner::SetTap(std::shared_ptr<StationTap> tap) {
  QS_RUNNER_COMMAND(shared_->new_tap = std::move(tap); shared_->tap_changed = true)
}

#undef QS_RUNNER_COMMAND

double StationRunner::Pump() {
  Shared& sh = *shared_;
  Loop& l = *loop_;
  bool rebuild = false, reconfigure = false, do_frame = false;
  double speed = 1.0;
  std::optional<std::int64_t> seek_ns;
  std::int64_t step_frames = 0;
  std::optional<Config> old_config;
  bool attach = false;
  std::vector<Shared::Control> controls;
  {
    std::lock_guard<std::mutex> lock(sh.mutex);
    if (sh.stop) return 0.0;
    if (sh.tap_changed) {
      if (l.tap && l.tap != sh.new_tap) l.tap->OnSourceEnd("recording stopped");
      l.tap = std::move(sh.new_tap);
      sh.new_tap.reset();
      sh.tap_changed = false;
      attach = l.tap != nullptr;
    }
    if (sh.loop) {
      l.loop_playback = *sh.loop;
      sh.loop.reset();
      sh.status.loop = l.loop_playback;
    }
    seek_ns = sh.seek_ns;
    sh.seek_ns.reset();
    controls.swap(sh.controls);
    step_frames = sh.step_frames;
    sh.step_frames = 0;
    if (sh.new_config) {
      old_config = l.config;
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
  if (l.tap && old_config && !rebuild) {
    const HsvThresholds &a = old_config->hsv, &b = l.config.hsv;
    if (a.h_lo != b.h_lo || a.h_hi != b.h_hi || a.s_lo != b.s_lo || a.s_hi != b.s_hi || a.v_lo != b.v_lo || a.v_hi != b.v_hi)
      l.tap->OnEvent(l.last_t_ns, "hsv",
                     std::to_string(b.h_lo) + "," + std::to_string(b.h_hi) + "," + std::to_string(b.s_lo) + "," +
                         std::to_string(b.s_hi) + "," + std::to_string(b.v_lo) + "," + std::to_string(b.v_hi));
    if (*old_config != l.config) l.tap->OnConfig(l.last_t_ns, l.config);
  }
  if (l.tap && rebuild && l.source) {
    l.tap->OnSourceEnd("the source restarted");
    l.tap.reset();
  }

  if (reconfigure || rebuild) {
    try {
      l.pipeline = std::make_unique<Pipeline>(l.config, l.EffectiveOptions());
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
    l.last_t_ns = 0;
    l.playback_next = -1;
    try {
      l.source = l.registry.Make(l.spec, l.config);
      const std::optional<StereoRig> rig = l.source->stereo_rig();
      const bool had_rig = l.source_rig.has_value();
      l.source_rig = rig;
      const StereoCalibrationUncertainty* unc = l.source->stereo_uncertainty();
      l.source_uncertainty = unc ? *unc : StereoCalibrationUncertainty{};
      if (rig || had_rig) l.pipeline = std::make_unique<Pipeline>(l.config, l.EffectiveOptions());
      std::lock_guard<std::mutex> lock(sh.mutex);
      sh.status.error.clear();
      sh.status.running = true;
      sh.status.source_name = l.source->name();
      sh.status.rig = l.source->rig();
      sh.status.frames = 0;
      sh.status.source_time_s = 0.0;
      sh.history.clear();
      ++sh.status.history_epoch;
      if (auto* pb = dynamic_cast<Playback*>(l.source.get())) {
        pb->SetLoop(l.loop_playback);
        // A straight play starts from the state the recorder started with.
        if (std::optional<PipelineState> first = pb->StateBeforeNext(l.config)) l.state = *first;
        sh.status.playback = pb->position();
      } else {
        sh.status.playback.reset();
      }
      sh.status.devices.clear();
      sh.status.waiting.clear();
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(sh.mutex);
      sh.status.error = e.what();
      sh.status.running = false;
      sh.status.source_name.clear();
      l.source.reset();
    }
  }
  if (!l.source || !l.pipeline) return 0.0;
  auto* reporter = dynamic_cast<DeviceReporter*>(l.source.get());
  for (const Shared::Control& c : controls) {
    const std::string answer = reporter ? reporter->SetControl(c.device, c.control, c.value) : "this source has no controls";
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.status.control_result = answer;
  }
  if (attach && l.tap) l.tap->OnAttach(l.last_t_ns, l.config, l.state);
  Playback* playback = dynamic_cast<Playback*>(l.source.get());
  if (playback && (seek_ns || step_frames != 0)) {
    if (seek_ns) {
      playback->Seek(*seek_ns);
    } else {
      playback->StepFrames(step_frames);
    }
    SeekPipelineState(playback);
    do_frame = true;  // show the frame landed on, paused or not
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.history.clear();
    ++sh.status.history_epoch;
  } else if (playback && l.playback_next >= 0 && playback->position().frame < l.playback_next) {
    SeekPipelineState(playback);  // the play looped: start again as a straight play does
  } else if (!playback && step_frames > 0) {
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.steps += static_cast<int>(std::min<std::int64_t>(step_frames, 1000)) - 1;
    do_frame = true;
  }
  if (!do_frame) return 0.0;

  const auto start = Clock::now();
  std::optional<FramePair> pair;
  std::string error;
  try {
    pair = l.source->Next();
  } catch (const FrameTimeout& e) {
    // A live device is away or late: no frame this turn, the source goes on.
    std::lock_guard<std::mutex> lock(sh.mutex);
    sh.status.waiting = e.what();
    if (reporter) sh.status.devices = reporter->device_status();
    return 0.0;
  } catch (const std::exception& e) {
    error = e.what();
  }
  const double source_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (!pair) {
    if (l.tap) {
      l.tap->OnSourceEnd(error.empty() ? "the source ended" : "source: " + error);
      l.tap.reset();
    }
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
  const RecordedOutputs* recorded = playback ? playback->last_recorded() : nullptr;
  if (playback) l.playback_next = playback->position().frame;
  if (recorded) snap.recorded_estimates = recorded->estimates;
  l.last_t_ns = snap.t_ns;
  if (l.tap) l.tap->OnFrame(*pair, snap, l.state);
  if (auto* feedback = dynamic_cast<RigFeedback*>(l.source.get())) feedback->OnSnapshot(snap);
  std::vector<DeviceStatus> devices;
  if (reporter) devices = reporter->device_status();

  HistorySample h;
  h.frame_index = snap.frame_index;
  h.t_s = static_cast<double>(snap.t_ns) * 1e-9;
  h.estimates = snap.estimates;
  h.p_WS_estimated = snap.p_WS_estimated;
  h.recorded = snap.recorded_estimates;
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
    if (playback) sh.status.playback = playback->position();
    sh.status.tapped = l.tap != nullptr;
    sh.status.waiting.clear();
    if (reporter) sh.status.devices = std::move(devices);
  }
  return l.source->pacing_period_s() / speed;
}

void StationRunner::SeekPipelineState(Playback* playback) {
  Loop& l = *loop_;
  const std::int64_t frames = l.state.frames;
  if (std::optional<PipelineState> recorded = playback->StateBeforeNext(l.config)) {
    l.state = *recorded;  // exactly what a straight play had here
    return;
  }
  // No state to restore (not recorded, or under a config this one cannot carry on from): warm
  // the trackers and the filter up over the frames before the target.
  const PlaybackPosition target = playback->position();
  l.state = PipelineState{};
  l.state.frames = frames;
  playback->Seek(target.t_ns - static_cast<std::int64_t>(kSeekWarmupS * 1e9));
  while (playback->position().t_ns < target.t_ns && playback->position().frame < target.frame) {
    std::optional<FramePair> pair;
    try {
      pair = l.source->Next();
    } catch (const std::exception&) {
      break;
    }
    if (!pair) break;
    l.pipeline->Step(*pair, &l.state);
  }
  playback->Seek(target.t_ns);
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
