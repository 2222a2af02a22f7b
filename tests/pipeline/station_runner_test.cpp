#include "core/pipeline/station_runner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/sim/simulated_source.h"

namespace qs {
namespace {

// The runner turned by hand (threaded = false): every test below is deterministic, with no sleep
// and no timing assert, except the last one, which checks that the worker thread runs and joins.

constexpr double kPeriodS = 1.0 / 30.0;
constexpr std::int64_t kPeriodNs = 33333333;

// What the fakes a registry made did, shared by all the fakes of one test.
struct FakeLog {
  int made = 0;        // factory calls that returned a source
  int next_calls = 0;  // Next() calls, over all the sources made
  Config last_config;  // the config the factory was last given
};

// A source replaying the pairs rendered once for the suite, pair k at t_ns = k * period with a
// valid (level) attitude sample. end_after > 0: ends (nullopt) after that many pairs; throw_at > 0:
// throws on that Next() call (1-based).
class FakeSource : public FrameSource {
 public:
  FakeSource(const std::vector<FramePair>* pairs, FakeLog* log, std::string name, double pacing_s,
             int end_after, int throw_at)
      : pairs_(pairs),
        log_(log),
        name_(std::move(name)),
        pacing_s_(pacing_s),
        end_after_(end_after),
        throw_at_(throw_at) {}

  std::string name() const override { return name_; }
  RigKind rig() const override { return RigKind::kStereo; }
  double frame_period_s() const override { return kPeriodS; }
  double pacing_period_s() const override { return pacing_s_; }
  std::optional<FramePair> Next() override {
    ++log_->next_calls;
    ++calls_;
    if (throw_at_ > 0 && calls_ == throw_at_) throw std::runtime_error("camera unplugged");
    if (end_after_ > 0 && emitted_ >= end_after_) return std::nullopt;
    FramePair pair = (*pairs_)[static_cast<std::size_t>(emitted_) % pairs_->size()];
    pair.t_ns = pair.t_left_ns = pair.t_right_ns = emitted_ * kPeriodNs;
    pair.attitude = AttitudeSample{};
    pair.attitude.t_ns = pair.t_ns;
    pair.attitude.valid = true;  // identity R_WB
    ++emitted_;
    return pair;
  }

 private:
  const std::vector<FramePair>* pairs_;
  FakeLog* log_;
  std::string name_;
  double pacing_s_;
  int end_after_, throw_at_;
  int calls_ = 0;
  std::int64_t emitted_ = 0;
};

class StationRunnerTest : public ::testing::Test {
 protected:
  // Rendering builds a Scene (about a second): once for the suite. The fakes replay these.
  static void SetUpTestSuite() {
    pairs_ = new std::vector<FramePair>;
    SimulatedFrameSource source(Config{}, RigKind::kStereo);
    for (int k = 0; k < 4; ++k) pairs_->push_back(WithoutTruth(*source.Next()));
  }
  static void TearDownTestSuite() {
    delete pairs_;
    pairs_ = nullptr;
  }

  StationRunnerTest() {
    auto add = [&](const std::string& kind, double pacing_s, int end_after, int throw_at) {
      registry_.Register(kind, [this, pacing_s, end_after, throw_at](const SourceSpec& spec,
                                                                     const Config& config) {
        ++log_.made;
        log_.last_config = config;
        return std::make_unique<FakeSource>(pairs_, &log_, spec.ToString(), pacing_s, end_after,
                                            throw_at);
      });
    };
    add("fake", kPeriodS, 0, 0);
    add("ending", kPeriodS, 2, 0);
    add("throwing", kPeriodS, 0, 3);
    add("flat", 0.0, 0, 0);
    options_.dense_disparity = false;  // not what these tests are about, and the slowest stage
    options_.poc_surface = false;
  }

  std::unique_ptr<StationRunner> Make(const std::string& spec, const Config& config = {}) {
    return std::make_unique<StationRunner>(registry_, config, SourceSpec::Parse(spec), options_,
                                           /*threaded=*/false);
  }

  static std::vector<FramePair>* pairs_;
  SourceRegistry registry_;
  FakeLog log_;
  PipelineOptions options_;
};

std::vector<FramePair>* StationRunnerTest::pairs_ = nullptr;

const HeightEstimate* Find(const std::vector<HeightEstimate>& estimates, HeightSource source) {
  for (const HeightEstimate& e : estimates) {
    if (e.source == source) return &e;
  }
  return nullptr;
}

// The status of a runner whose source `name` runs without error.
::testing::AssertionResult Runs(const StationRunner& runner, const std::string& name) {
  const RunnerStatus st = runner.status();
  if (st.running && st.error.empty() && st.source_name == name)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "running " << st.running << ", source '" << st.source_name
                                       << "', error '" << st.error << "'";
}

// The status of a runner stopped by an error that contains `text`: no source runs.
::testing::AssertionResult StoppedWith(const StationRunner& runner, const std::string& text) {
  const RunnerStatus st = runner.status();
  if (!st.running && st.error.find(text) != std::string::npos && st.source_name.empty()) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "running " << st.running << ", source '" << st.source_name
                                       << "', error '" << st.error << "'";
}

TEST_F(StationRunnerTest, FirstPumpMakesTheSourceAndProcessesTheFirstPair) {
  auto runner = Make("fake:one");
  EXPECT_EQ(log_.made, 0) << "nothing is built before the loop's first turn";
  EXPECT_EQ(runner->Latest(), nullptr);

  runner->Pump();
  EXPECT_EQ(log_.made, 1);
  EXPECT_EQ(log_.next_calls, 1);
  EXPECT_TRUE(Runs(*runner, "fake:one"));
  EXPECT_EQ(runner->status().frames, 1);
  EXPECT_EQ(runner->status().source_time_s, 0.0);

  const auto s = runner->Latest();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->frame_index, 0);
  EXPECT_EQ(s->t_ns, 0);
  EXPECT_EQ(s->source, "fake:one");
  EXPECT_TRUE(s->attitude.valid);
  EXPECT_TRUE(s->track_left.result.found);
  EXPECT_TRUE(s->track_right.result.found);
  ASSERT_FALSE(s->latencies.empty());
  EXPECT_EQ(s->latencies.front().stage, "source");
  for (HeightSource src : {HeightSource::kStereo, HeightSource::kMonocular, HeightSource::kFused}) {
    const HeightEstimate* e = Find(s->estimates, src);
    ASSERT_NE(e, nullptr) << HeightSourceName(src);
    EXPECT_TRUE(e->valid) << HeightSourceName(src) << ": " << e->reason;
    EXPECT_NEAR(e->h_m, Config{}.simulation.hover_height_m, 0.1) << HeightSourceName(src);
  }

  const std::vector<HistorySample> history = runner->TakeHistory();
  ASSERT_EQ(history.size(), 1u);
  EXPECT_EQ(history[0].frame_index, 0);
  EXPECT_EQ(history[0].t_s, 0.0);
  EXPECT_FALSE(history[0].has_truth);
  ASSERT_EQ(history[0].estimates.size(), s->estimates.size());
  for (std::size_t i = 0; i < s->estimates.size(); ++i) {
    EXPECT_EQ(history[0].estimates[i].source, s->estimates[i].source);
    EXPECT_EQ(history[0].estimates[i].h_m, s->estimates[i].h_m);
    EXPECT_EQ(history[0].estimates[i].sigma_m, s->estimates[i].sigma_m);
  }
  ASSERT_TRUE(history[0].p_WS_estimated && s->p_WS_estimated);
  EXPECT_EQ(*history[0].p_WS_estimated, *s->p_WS_estimated);
  EXPECT_TRUE(runner->TakeHistory().empty()) << "TakeHistory hands each sample over once";

  runner->Pump();
  EXPECT_EQ(runner->Latest()->frame_index, 1);
  EXPECT_EQ(runner->Latest()->t_ns, kPeriodNs);
  EXPECT_EQ(log_.made, 1);
}

TEST_F(StationRunnerTest, PausedPumpProcessesNothingAndEachStepOneFrame) {
  auto runner = Make("fake");
  runner->Pump();
  const auto first = runner->Latest();
  runner->SetPaused(true);
  EXPECT_TRUE(runner->status().paused);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_EQ(log_.next_calls, 1);
  EXPECT_EQ(runner->Latest(), first);
  EXPECT_EQ(runner->status().frames, 1);

  runner->Step();
  runner->Pump();
  EXPECT_EQ(log_.next_calls, 2);
  EXPECT_EQ(runner->Latest()->frame_index, 1);
  runner->Pump();
  EXPECT_EQ(log_.next_calls, 2) << "one step, one frame";

  runner->Step();
  runner->Step();
  runner->Pump();
  runner->Pump();
  runner->Pump();
  EXPECT_EQ(log_.next_calls, 4);
  EXPECT_EQ(runner->Latest()->frame_index, 3);
  EXPECT_EQ(runner->TakeHistory().size(), 4u);

  runner->SetPaused(false);
  runner->Pump();
  EXPECT_EQ(log_.next_calls, 5);
}

TEST_F(StationRunnerTest, AStepWhileRunningIsNotKeptForALaterPause) {
  auto runner = Make("fake");
  runner->Pump();
  runner->Step();  // "one frame while paused": running, there is nothing to step
  runner->Pump();
  EXPECT_EQ(log_.next_calls, 2);
  runner->SetPaused(true);
  runner->Pump();
  EXPECT_EQ(log_.next_calls, 2);
}

TEST_F(StationRunnerTest, PumpReturnsThePacingPeriodOverTheClampedSpeed) {
  auto runner = Make("fake");
  EXPECT_DOUBLE_EQ(runner->Pump(), kPeriodS);
  runner->SetSpeed(2.0);
  EXPECT_DOUBLE_EQ(runner->status().speed, 2.0);
  EXPECT_DOUBLE_EQ(runner->Pump(), kPeriodS / 2.0);
  runner->SetSpeed(100.0);
  EXPECT_DOUBLE_EQ(runner->status().speed, 10.0);
  EXPECT_DOUBLE_EQ(runner->Pump(), kPeriodS / 10.0);
  runner->SetSpeed(0.001);
  EXPECT_DOUBLE_EQ(runner->status().speed, 0.05);
  EXPECT_DOUBLE_EQ(runner->Pump(), kPeriodS / 0.05);
  EXPECT_EQ(log_.next_calls, 4);

  auto flat = Make("flat");
  flat->SetSpeed(2.0);
  EXPECT_EQ(flat->Pump(), 0.0);
  EXPECT_NE(flat->Latest(), nullptr) << "a source that paces itself still runs";
}

TEST_F(StationRunnerTest, NewThresholdsApplyOnTheNextFrameWithoutASourceRestart) {
  const Config red;
  auto runner = Make("fake", red);
  runner->Pump();
  ASSERT_TRUE(runner->Latest()->track_left.result.found);

  Config green = red;
  green.hsv = HsvThresholds{50, 70, 120, 255, 70, 255};  // nothing green in the scene
  runner->ApplyConfig(green);
  runner->Pump();
  EXPECT_EQ(log_.made, 1) << "the thresholds concern only the trackers";
  EXPECT_EQ(log_.next_calls, 2);
  const auto s = runner->Latest();
  EXPECT_EQ(s->thresholds.h_lo, 50);
  EXPECT_FALSE(s->track_left.result.found);
  EXPECT_FALSE(s->track_right.result.found);
  const HeightEstimate* stereo = Find(s->estimates, HeightSource::kStereo);
  ASSERT_NE(stereo, nullptr);
  EXPECT_FALSE(stereo->valid);
  // The source goes on: its clock, the frame count and the history continue; only the trackers'
  // and the filter's memory is reset (Pipeline::StateCarriesOver).
  EXPECT_EQ(s->t_ns, kPeriodNs);
  EXPECT_EQ(s->frame_index, 1);
  EXPECT_EQ(runner->status().frames, 2);
  EXPECT_EQ(runner->TakeHistory().size(), 2u);

  runner->ApplyConfig(red);
  runner->Pump();
  EXPECT_TRUE(runner->Latest()->track_left.result.found);
  EXPECT_EQ(runner->Latest()->frame_index, 2);
  EXPECT_EQ(log_.made, 1);
}

TEST_F(StationRunnerTest, ASourceSideConfigChangeRestartsTheSource) {
  auto runner = Make("fake");
  runner->Pump();
  runner->Pump();
  EXPECT_EQ(log_.made, 1);

  Config noisy;
  noisy.sensor.read_noise_dn = 3.0;
  runner->ApplyConfig(noisy);
  runner->Pump();
  EXPECT_EQ(log_.made, 2);
  EXPECT_EQ(log_.last_config.sensor.read_noise_dn, 3.0)
      << "the new source is made from the new config";
  EXPECT_EQ(runner->Latest()->frame_index, 0);
  EXPECT_EQ(runner->Latest()->t_ns, 0);
  EXPECT_EQ(runner->status().frames, 1);
  EXPECT_EQ(runner->TakeHistory().size(), 1u) << "a new flight: the old history is dropped";

  runner->ApplyConfig(noisy);  // the same config again: nothing to restart
  runner->Pump();
  EXPECT_EQ(log_.made, 2);
  EXPECT_EQ(runner->Latest()->frame_index, 1);
}

TEST_F(StationRunnerTest, SetSourceSwitchesAndAnUnknownKindIsReportedNotFatal) {
  auto runner = Make("fake:a");
  runner->Pump();
  runner->SetSource(SourceSpec::Parse("flat:b"));
  EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_EQ(log_.made, 2);
  EXPECT_TRUE(Runs(*runner, "flat:b"));
  EXPECT_EQ(runner->Latest()->source, "flat:b");
  EXPECT_EQ(runner->Latest()->frame_index, 0);

  runner->SetSource(SourceSpec::Parse("nonesuch"));
  EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_TRUE(StoppedWith(*runner, "unknown kind 'nonesuch'"));
  const std::string error = runner->status().error;
  for (const char* kind : {"fake", "ending", "throwing", "flat"}) {
    EXPECT_NE(error.find(kind), std::string::npos) << error;
  }
  const int calls = log_.next_calls;
  EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_EQ(log_.next_calls, calls);

  runner->SetSource(SourceSpec::Parse("fake:c"));
  EXPECT_DOUBLE_EQ(runner->Pump(), kPeriodS);
  EXPECT_TRUE(Runs(*runner, "fake:c"));
  EXPECT_EQ(runner->Latest()->source, "fake:c");
  EXPECT_EQ(runner->Latest()->frame_index, 0);
}

TEST_F(StationRunnerTest, ASourceThatEndsStopsTheLoopUntilARestart) {
  auto runner = Make("ending");
  runner->Pump();
  runner->Pump();
  EXPECT_TRUE(Runs(*runner, "ending"));
  EXPECT_EQ(runner->Pump(), 0.0);  // the third Next() ends the stream
  EXPECT_TRUE(StoppedWith(*runner, "the source ended"));
  EXPECT_EQ(runner->status().error, "the source ended");
  EXPECT_EQ(runner->status().frames, 2);
  EXPECT_EQ(log_.next_calls, 3);
  const auto last = runner->Latest();
  EXPECT_EQ(last->frame_index, 1);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_EQ(log_.next_calls, 3);
  EXPECT_EQ(runner->Latest(), last);
  EXPECT_EQ(runner->TakeHistory().size(), 2u);

  runner->Restart();
  runner->Pump();
  EXPECT_EQ(log_.made, 2);
  EXPECT_TRUE(Runs(*runner, "ending"));
  EXPECT_EQ(runner->status().frames, 1);
  EXPECT_EQ(runner->Latest()->frame_index, 0);
  EXPECT_EQ(runner->Latest()->t_ns, 0);
  const std::vector<HistorySample> history = runner->TakeHistory();
  ASSERT_EQ(history.size(), 1u);
  EXPECT_EQ(history[0].frame_index, 0);
}

TEST_F(StationRunnerTest, ASourceThatThrowsStopsTheLoopWithItsMessage) {
  auto runner = Make("throwing");
  runner->Pump();
  runner->Pump();
  EXPECT_EQ(runner->Pump(), 0.0);  // the third Next() throws
  EXPECT_TRUE(StoppedWith(*runner, "camera unplugged"));
  EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_EQ(log_.next_calls, 3);
  EXPECT_EQ(runner->Latest()->frame_index, 1);

  runner->Restart();
  runner->Pump();
  EXPECT_TRUE(Runs(*runner, "throwing"));
  EXPECT_EQ(log_.made, 2);
  EXPECT_EQ(runner->Latest()->frame_index, 0);
}

TEST_F(StationRunnerTest, AnInvalidConfigIsReportedNotFatal) {
  Config bad;
  bad.camera.fov_x_deg = 500.0;  // past the loader's range check, set in the struct
  auto runner = Make("fake", bad);
  EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_TRUE(StoppedWith(*runner, "fov_x_deg"));
  EXPECT_EQ(runner->Latest(), nullptr);
  EXPECT_EQ(log_.made, 0) << "no source from a config the pipeline refuses";

  runner->ApplyConfig(Config{});
  runner->Pump();
  EXPECT_TRUE(Runs(*runner, "fake"));
  ASSERT_NE(runner->Latest(), nullptr);
  EXPECT_EQ(runner->Latest()->frame_index, 0);

  // The same while a source runs.
  runner->ApplyConfig(bad);
  EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_TRUE(StoppedWith(*runner, "fov_x_deg"));
  const int calls = log_.next_calls;
  runner->Pump();
  EXPECT_EQ(log_.next_calls, calls);
  runner->ApplyConfig(Config{});
  runner->Pump();
  EXPECT_TRUE(Runs(*runner, "fake"));
  EXPECT_EQ(log_.next_calls, calls + 1);
}

TEST_F(StationRunnerTest, InvalidOptionsAreReportedAndValidOnesRecover) {
  auto runner = Make("fake");
  runner->Pump();
  PipelineOptions bad = options_;
  bad.dense_every_n_frames = 0;
  runner->SetOptions(bad);
  EXPECT_EQ(runner->Pump(), 0.0);
  EXPECT_TRUE(StoppedWith(*runner, "dense_every_n_frames"));

  runner->SetOptions(options_);
  runner->Pump();
  EXPECT_TRUE(Runs(*runner, "fake"));
  EXPECT_EQ(runner->status().frames, 1);
  EXPECT_EQ(runner->Latest()->frame_index, 0);
}

TEST_F(StationRunnerTest, TheWorkerThreadRunsAndJoins) {
  StationRunner runner(registry_, Config{}, SourceSpec::Parse("flat"), options_, /*threaded=*/true);
  // Bounded polling, generous for a loaded machine: this fails only if the loop never runs.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (runner.status().frames < 3 && runner.status().error.empty() &&
         std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(Runs(runner, "flat"));
  EXPECT_GE(runner.status().frames, 3);
  ASSERT_NE(runner.Latest(), nullptr);
  EXPECT_EQ(runner.Latest()->source, "flat");
  runner.SetPaused(true);
  // The destructor stops and joins the worker, paused or not.
}


// A live source (DeviceReporter, RigFeedback) over the suite's pairs: a script says, per Next()
// call, whether a pair comes ('p') or the device is away ('t': FrameTimeout). It may bring its own
// stereo geometry (a calibrated pair).
class FakeLiveSource : public FrameSource, public DeviceReporter, public RigFeedback {
 public:
  FakeLiveSource(const std::vector<FramePair>* pairs, std::string script, std::optional<StereoRig> rig,
                 std::vector<std::string>* log)
      : pairs_(pairs), script_(std::move(script)), rig_(std::move(rig)), log_(log) {}
  std::string name() const override { return "live"; }
  RigKind rig() const override { return RigKind::kStereo; }
  double frame_period_s() const override { return kPeriodS; }
  double pacing_period_s() const override { return 0.0; }
  std::optional<StereoRig> stereo_rig() const override { return rig_; }
  std::optional<FramePair> Next() override {
    const char c = calls_ < script_.size() ? script_[calls_] : 'p';
    ++calls_;
    if (c == 't') {
      connected_ = false;
      throw FrameTimeout("left camera lost, retrying");
    }
    connected_ = true;
    FramePair pair = (*pairs_)[emitted_ % pairs_->size()];
    pair.t_ns = pair.t_left_ns = pair.t_right_ns = static_cast<std::int64_t>(emitted_) * kPeriodNs;
    ++emitted_;
    return pair;
  }
  std::vector<DeviceStatus> device_status() const override {
    DeviceStatus d;
    d.name = "left";
    d.kind = "camera";
    d.connected = connected_;
    d.frames = static_cast<std::int64_t>(emitted_);
    d.details = {{"exposure", std::to_string(exposure_)}};
    return {d};
  }
  std::string SetControl(const std::string& device, const std::string& control, double value) override {
    if (device != "left" || control != "exposure") return "no control " + control + " on " + device;
    exposure_ = value;
    return "";
  }
  void OnSnapshot(const PipelineSnapshot& snapshot) override {
    log_->push_back("feedback " + std::to_string(snapshot.frame_index) + " " +
                    std::to_string(snapshot.track_left.result.found));
  }

 private:
  const std::vector<FramePair>* pairs_;
  std::string script_;
  std::optional<StereoRig> rig_;
  std::vector<std::string>* log_;
  std::size_t calls_ = 0, emitted_ = 0;
  bool connected_ = false;
  double exposure_ = 0.0;
};

TEST_F(StationRunnerTest, ALiveSourceThatTimesOutKeepsRunningAndReportsItsDevices) {
  std::vector<std::string> feedback;
  registry_.Register("live", [&](const SourceSpec& spec, const Config&) {
    return std::make_unique<FakeLiveSource>(pairs_, spec.argument, std::nullopt, &feedback);
  });
  auto runner = Make("live:pttp");
  runner->Pump();
  EXPECT_TRUE(Runs(*runner, "live"));
  EXPECT_EQ(runner->status().frames, 1);
  ASSERT_EQ(runner->status().devices.size(), 1u);
  EXPECT_TRUE(runner->status().devices[0].connected);
  EXPECT_TRUE(runner->status().waiting.empty());
  runner->Pump();
  runner->Pump();
  // Away: no frame, no error, the source still runs and says why it waits.
  EXPECT_TRUE(Runs(*runner, "live")) << "a FrameTimeout is not the end of the source";
  RunnerStatus st = runner->status();
  EXPECT_EQ(st.frames, 1);
  EXPECT_NE(st.waiting.find("left camera lost"), std::string::npos) << st.waiting;
  ASSERT_EQ(st.devices.size(), 1u);
  EXPECT_FALSE(st.devices[0].connected);
  runner->Pump();
  st = runner->status();
  EXPECT_EQ(st.frames, 2);
  EXPECT_TRUE(st.waiting.empty());
  EXPECT_TRUE(st.devices[0].connected);
  // The feedback saw each processed frame once, in order, with the tracker's result.
  ASSERT_EQ(feedback.size(), 2u);
  EXPECT_EQ(feedback[0], "feedback 0 1");
  EXPECT_EQ(feedback[1], "feedback 1 1");

  // Controls reach the source between frames; the answer is published.
  runner->SetDeviceControl("left", "exposure", 12.5);
  runner->Pump();
  st = runner->status();
  EXPECT_EQ(st.control_result, "");
  EXPECT_EQ(st.devices[0].details[0].second, std::to_string(12.5));
  runner->SetDeviceControl("left", "zoom", 2.0);
  runner->Pump();
  EXPECT_EQ(runner->status().control_result, "no control zoom on left");
  // A source without controls says so.
  auto plain = Make("fake");
  plain->SetDeviceControl("left", "exposure", 1.0);
  plain->Pump();
  EXPECT_EQ(plain->status().control_result, "this source has no controls");
  EXPECT_TRUE(plain->status().devices.empty());
}

TEST_F(StationRunnerTest, ASourceWithItsOwnStereoGeometryIsEstimatedWithIt) {
  // The same pairs, once with the config's geometry and once with a source that says its
  // baseline is twice the config's: the stereo height follows Z = f b / d, so the depth doubles.
  std::vector<std::string> feedback;
  StereoRig doubled = Config{}.MakeStereoRig();
  doubled.baseline_m *= 2.0;
  registry_.Register("calibrated", [&](const SourceSpec&, const Config&) {
    return std::make_unique<FakeLiveSource>(pairs_, "", doubled, &feedback);
  });
  registry_.Register("uncalibrated", [&](const SourceSpec&, const Config&) {
    return std::make_unique<FakeLiveSource>(pairs_, "", std::nullopt, &feedback);
  });
  auto plain = Make("uncalibrated");
  auto calibrated = Make("calibrated");
  plain->Pump();
  calibrated->Pump();
  const HeightEstimate* a = Find(plain->Latest()->estimates, HeightSource::kStereo);
  const HeightEstimate* b = Find(calibrated->Latest()->estimates, HeightSource::kStereo);
  ASSERT_TRUE(a && b && a->valid && b->valid);
  ASSERT_TRUE(plain->Latest()->stereo && calibrated->Latest()->stereo);
  EXPECT_NEAR(calibrated->Latest()->stereo->depth_m, 2.0 * plain->Latest()->stereo->depth_m,
              1e-4 * plain->Latest()->stereo->depth_m);  // the POC window follows the predicted disparity
  // A new config keeps the source's geometry (the pipeline is rebuilt with it).
  Config other;
  other.hsv.s_lo += 1;
  calibrated->ApplyConfig(other);
  calibrated->Pump();
  ASSERT_TRUE(calibrated->Latest()->stereo);
  EXPECT_NEAR(calibrated->Latest()->stereo->depth_m, 2.0 * plain->Latest()->stereo->depth_m,
              0.01 * plain->Latest()->stereo->depth_m);
}

}  // namespace
}  // namespace qs
