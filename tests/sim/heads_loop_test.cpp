// The whole vergence loop through the HID protocol: codec -> transport -> simulated controller
// (servo model) -> status reports -> device client (clock mapping, interpolation) -> encoder
// readings in the pair -> Pipeline vergence height, with the head cameras rendered at the
// controller's true angles over the default scene (landmark on the floor, craft hovering at the
// config's height). The visual servo runs in HeadsSource::OnSnapshot and its targets go back
// through the device. Deterministic: a manual clock and a non-threaded client.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "core/hw/heads_source.h"
#include "core/pipeline/pipeline.h"
#include "core/pipeline/source_registry.h"
#include "core/sim/sim_sources.h"
#include "core/sim/simulated_heads.h"

namespace qs {
namespace {

struct Loop {
  Config config;
  std::shared_ptr<SimulatedPanTilt> sim;
  std::shared_ptr<PanTiltDevice> device;
  std::unique_ptr<HeadsSource> source;
  std::unique_ptr<Pipeline> pipeline;
  PipelineState state;
  SimulatedHeadCameras* cameras = nullptr;

  explicit Loop(const std::string& profile, const HeadsSourceOptions& heads_options = {}) {
    config.vergence.servo_profile = profile;
    SimulatedPanTiltOptions so;
    so.profile = profile;
    auto probe = SimulatedPanTilt::Create();
    // Powered up off the landmark: the servo has to find and fixate it.
    HeadAngles q = SimulatedHeadCameras(config, probe).FixationAt(0.0);
    q.head1.pan_rad += 0.04;
    q.head1.tilt_rad -= 0.03;
    q.head2.pan_rad -= 0.03;
    q.head2.tilt_rad += 0.02;
    so.initial = q;
    sim = SimulatedPanTilt::Create(so);
    PanTiltDeviceOptions o;
    o.threaded = false;
    auto s = sim;
    // The host clock is the cameras' clock (CLOCK_MONOTONIC for V4L2); the controller's own
    // clock starts elsewhere (boot_offset_us), so the mapping has work to do.
    o.clock_ns = [s] { return s->now_ns(); };
    device = std::make_shared<PanTiltDevice>(std::make_unique<SimulatedPanTiltConnector>(sim), o);
    device->Pump();
    auto cams = std::make_unique<SimulatedHeadCameras>(config, sim);
    cameras = cams.get();
    PipelineOptions po;
    po.dense_disparity = false;
    po.poc_surface = false;
    po.encoder = device->encoder_spec();  // the identify reply's noise model
    pipeline = std::make_unique<Pipeline>(config, po);
    source = std::make_unique<HeadsSource>(std::move(cams), device, pipeline->vergence_rig(), true, heads_options);
  }

  struct Frame {
    PipelineSnapshot snapshot;
    std::optional<HeightEstimate> vergence;
    double h_true_m = 0.0;
  };
  Frame Step() {
    Frame f;
    std::optional<FramePair> pair = source->Next();
    EXPECT_TRUE(pair);
    f.h_true_m = pair->truth->height_m;
    f.snapshot = pipeline->Step(*pair, &state);
    source->OnSnapshot(f.snapshot);
    for (const HeightEstimate& e : f.snapshot.estimates) {
      if (e.source == HeightSource::kVergence) f.vergence = e;
    }
    return f;
  }
};

bool HasWarning(const PipelineSnapshot& s, const std::string& text) {
  for (const auto& w : s.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

// Fixates, estimates the true height within a few sigma, survives garbage, goes invalid (with a
// reason) while the controller is unplugged and comes back correct after the replug.
TEST(HeadsLoop, TheServoThroughTheDeviceFixatesAndTheVergenceHeightIsRight) {
  for (const std::string profile : {"14bit", "ax12"}) {
    SCOPED_TRACE(profile);
    Loop loop(profile);
    ASSERT_TRUE(loop.device->connected());
    int frame = 0;
    auto check_correct = [&](int frames, double max_sigmas, const char* phase) {
      double worst = 0.0;
      for (int k = 0; k < frames; ++k, ++frame) {
        const Loop::Frame f = loop.Step();
        ASSERT_TRUE(f.vergence) << phase << " frame " << frame;
        ASSERT_TRUE(f.vergence->valid) << phase << " frame " << frame << ": " << f.vergence->reason;
        ASSERT_GT(f.vergence->sigma_m, 0.0);
        worst = std::max(worst, std::abs(f.vergence->h_m - f.h_true_m) / f.vergence->sigma_m);
        // Fixated: each landmark within a couple of pixels of its principal point.
        const Eigen::Vector2d c(loop.config.camera.width_px / 2.0 - 0.5,
                                loop.config.camera.height_px / 2.0 - 0.5);
        EXPECT_LT((f.snapshot.track_left.result.landmark.centroid_px - c).norm(), 3.0)
            << phase << " frame " << frame;
        EXPECT_LT((f.snapshot.track_right.result.landmark.centroid_px - c).norm(), 3.0)
            << phase << " frame " << frame;
      }
      EXPECT_LT(worst, max_sigmas) << phase;
      if (frames > 1) {
        std::printf("[ %s ] %s: worst |h - h_true| = %.2f sigma over %d frames\n", profile.c_str(),
                    phase, worst, frames);
      }
    };

    // Acquire: 1.5 s for the servo to centre both landmarks from the offset power-up pose.
    for (; frame < 45; ++frame) loop.Step();
    EXPECT_NE(loop.source->tracking(1).status, HeadTrackingStatus::kSearching);
    check_correct(30, 4.0, "tracking");

    // Garbage on the IN pipe: dropped, counted, no effect on the estimates.
    const std::int64_t dropped_before = loop.device->counters().dropped_total();
    for (int k = 0; k < 10; ++k) {
      loop.sim->InjectGarbage(6);
      check_correct(1, 4.0, "garbage");
    }
    EXPECT_EQ(loop.device->counters().dropped_total() - dropped_before, 60);

    // Unplugged for a second: no head angles, no vergence estimate, the reason said; the device
    // status says disconnected with the error.
    loop.sim->Unplug();
    for (int k = 0; k < 30; ++k, ++frame) {
      const Loop::Frame f = loop.Step();
      EXPECT_FALSE(f.snapshot.measured) << frame;
      EXPECT_FALSE(f.vergence && f.vergence->valid) << frame;
      EXPECT_TRUE(HasWarning(f.snapshot, "carries no head angles")) << frame;
    }
    const std::vector<DeviceStatus> away = loop.source->device_status();
    ASSERT_EQ(away.size(), 1u);
    EXPECT_FALSE(away[0].connected);
    EXPECT_FALSE(away[0].last_error.empty());

    // Replugged: reconnected within the reconnect period, torque on again, the servo re-acquires.
    loop.sim->Replug();
    for (int k = 0; k < 45; ++k, ++frame) loop.Step();
    const DeviceStatus back = loop.source->device_status().back();
    EXPECT_TRUE(back.connected) << back.last_error;
    EXPECT_EQ(back.reconnects, 1);
    check_correct(30, 4.0, "after the replug");
  }
}

// The same loop made by the registry's "heads:hid=sim" kind, in real time with the threaded
// client (what the GUI runs): pairs come with encoder readings and a vergence estimate.
TEST(HeadsLoop, TheRegistryMakesTheSimulatedRigAndItDeliversMeasuredPairs) {
  SourceRegistry registry;
  RegisterSimulatedSources(&registry, "");
  Config config;
  const auto source = registry.Make(SourceSpec::Parse("heads:hid=sim"), config);
  ASSERT_TRUE(source);
  EXPECT_EQ(source->rig(), RigKind::kVergence);
  auto* heads = dynamic_cast<HeadsSource*>(source.get());
  ASSERT_NE(heads, nullptr);
  PipelineOptions po;
  po.dense_disparity = false;
  po.poc_surface = false;
  Pipeline pipeline(config, po);
  PipelineState state;
  int measured = 0, valid = 0;
  for (int k = 0; k < 20; ++k) {
    std::optional<FramePair> pair;
    try {
      pair = source->Next();
    } catch (const FrameTimeout&) {
      continue;
    }
    ASSERT_TRUE(pair);
    if (pair->measured) ++measured;
    const PipelineSnapshot s = pipeline.Step(*pair, &state);
    heads->OnSnapshot(s);
    for (const auto& e : s.estimates) {
      if (e.source == HeightSource::kVergence && e.valid &&
          std::abs(e.h_m - pair->truth->height_m) < 0.1)
        ++valid;
    }
  }
  // The first pairs may come before the client has identified the controller.
  EXPECT_GE(measured, 10);
  EXPECT_GE(valid, 10);
  const std::vector<DeviceStatus> st = heads->device_status();
  ASSERT_EQ(st.size(), 1u);
  EXPECT_TRUE(st[0].simulated);
  EXPECT_TRUE(st[0].connected);
  std::printf(
      "heads:hid=sim in real time: %.0f status reports/s, last encoder gap %.3f ms, %d of 20 pairs "
      "measured\n",
      st[0].frames_per_s, st[0].encoder_gap_ms, measured);
  EXPECT_EQ(heads->SetControl(st[0].name, "torque", 0), "");
  EXPECT_NE(heads->SetControl(st[0].name, "exposure", 1), "");
  EXPECT_NE(heads->SetControl("nothing", "torque", 1), "");
}

// What registry.Make says of `spec` ("" when it makes a source).
std::string MakeError(const SourceRegistry& registry, const std::string& spec, const Config& config) {
  try {
    registry.Make(SourceSpec::Parse(spec), config);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(HeadsLoop, BadHeadsSpecificationsSayWhatWasExpected) {
  SourceRegistry registry;
  RegisterSimulatedSources(&registry, "");
  const Config config;
  auto message = [&](const std::string& spec) { return MakeError(registry, spec, config); };
  EXPECT_NE(message("heads:").find("no controller"), std::string::npos);
  EXPECT_NE(message("heads:hid=sim;colour=red").find("colour"), std::string::npos);
  EXPECT_NE(message("heads:hid=/dev/hidraw3").find("needs cameras="), std::string::npos);
  EXPECT_NE(
      message("heads:hid=/dev/hidraw3;cameras=/dev/video0,/dev/video2").find("no HID support"),
      std::string::npos);
  EXPECT_NE(message("heads:hid=sim;serial=12").find("not both"), std::string::npos);
  EXPECT_NE(message("heads:hid=sim;profile=servo9").find("profile=servo9"), std::string::npos);
  // hid=sim with cameras from the registry: an unknown camera kind is the registry's error.
  EXPECT_NE(message("heads:hid=sim;cameras=nosuch:a,b").find("nosuch"), std::string::npos);
}


// The heads' own options stay with the heads; every other option goes on to the camera pair's
// specification, whatever its place in the order (attitude sorts before cameras); footage plays
// through the live path so that its frames and the encoder samples share the host's clock.
TEST(HeadsLoop, OtherOptionsGoToTheCameraPair) {
  SourceRegistry registry;
  RegisterSimulatedSources(&registry, "");
  std::vector<std::string> made;
  for (const char* kind : {"rec", "videos"})
    registry.Register(kind, [&made](const SourceSpec& spec, const Config&) -> std::unique_ptr<FrameSource> {
      made.push_back(spec.ToString());
      throw std::invalid_argument("recorded");
    });
  const Config config;
  auto message = [&](const std::string& spec) { return MakeError(registry, spec, config); };
  EXPECT_EQ(message("heads:hid=sim;cameras=rec:a,b;attitude=1,2,3;fps=30;profile=ax12"), "recorded");
  ASSERT_EQ(made.size(), 1u);
  EXPECT_EQ(made[0], "rec:a,b;attitude=1,2,3;fps=30");
  EXPECT_EQ(message("heads:hid=sim;cameras=videos:l.avi,r.avi;times=tl,tr"), "recorded");
  ASSERT_EQ(made.size(), 2u);
  EXPECT_EQ(made[1], "videos:l.avi,r.avi;times=tl,tr;live=1");
  EXPECT_NE(message("heads:hid=sim;cameras=rec:a,b;calib=s.yml").find("calib= is for a stereo pair"), std::string::npos);
  EXPECT_EQ(made.size(), 2u) << "a refused spec makes no camera pair";
}


// Footage that does not follow the heads (a frozen pair: the landmark never comes to the centre)
// drives the visual servo to the controller's travel limits and holds it there: no target, and
// no servo command, ever past the limits the controller identified.
class FrozenCameras : public FrameSource {
 public:
  FrozenCameras(std::unique_ptr<SimulatedHeadCameras> cameras, std::shared_ptr<SimulatedPanTilt> sim)
      : cameras_(std::move(cameras)), sim_(std::move(sim)) {}
  std::string name() const override { return "frozen"; }
  RigKind rig() const override { return RigKind::kVergence; }
  double frame_period_s() const override { return cameras_->frame_period_s(); }
  std::optional<FramePair> Next() override {
    if (!first_) first_ = cameras_->Next();  // advances the controller's clock by a frame
    else sim_->Advance(frame_period_s());
    FramePair pair = *first_;
    pair.t_ns = pair.t_left_ns = pair.t_right_ns = sim_->now_ns();
    return pair;
  }

 private:
  std::unique_ptr<SimulatedHeadCameras> cameras_;
  std::shared_ptr<SimulatedPanTilt> sim_;
  std::optional<FramePair> first_;
};

TEST(HeadsLoop, FootageThatDoesNotFollowTheHeadsHoldsTheServoAtTheLimits) {
  Config config;
  config.vergence.servo_profile = "ax12";
  SimulatedPanTiltOptions so;
  so.profile = "ax12";
  auto probe = SimulatedPanTilt::Create(so);
  HeadAngles q = SimulatedHeadCameras(config, probe).FixationAt(0.0);
  q.head1.pan_rad += 0.08;  // the landmark well off the centre of head 1's view, for good
  so.initial = q;
  auto sim = SimulatedPanTilt::Create(so);
  PanTiltDeviceOptions o;
  o.threaded = false;
  o.clock_ns = [sim] { return sim->now_ns(); };
  auto device = std::make_shared<PanTiltDevice>(std::make_unique<SimulatedPanTiltConnector>(sim), o);
  device->Pump();
  ASSERT_TRUE(device->identify());
  const pantilt::Identify id = *device->identify();
  PipelineOptions po;
  po.dense_disparity = false;
  po.poc_surface = false;
  Pipeline pipeline(config, po);
  HeadsSource source(std::make_unique<FrozenCameras>(std::make_unique<SimulatedHeadCameras>(config, sim), sim), device,
                     pipeline.vergence_rig(), true);
  PipelineState state;
  bool reached = false;
  for (int k = 0; k < 450; ++k) {
    std::optional<FramePair> pair = source.Next();
    ASSERT_TRUE(pair);
    const PipelineSnapshot snap = pipeline.Step(WithoutTruth(*pair), &state);
    source.OnSnapshot(snap);
    const std::array<double, 4> c =
        JointArray(HeadAngles{source.tracking(1).command, source.tracking(2).command});
    for (std::size_t i = 0; i < 4; ++i) {
      const double lo = id.min_urad[i] * 1e-6, hi = id.max_urad[i] * 1e-6;
      ASSERT_GE(c[i], lo - 1e-9) << "joint " << i << " frame " << k;
      ASSERT_LE(c[i], hi + 1e-9) << "joint " << i << " frame " << k;
      reached = reached || std::abs(c[i] - lo) < 1e-6 || std::abs(c[i] - hi) < 1e-6;
    }
    if (const std::optional<HeadAngles> t = device->status().targets) {
      const std::array<double, 4> a = JointArray(*t);
      for (std::size_t i = 0; i < 4; ++i) ASSERT_LE(std::abs(a[i]), std::max(std::abs(id.min_urad[i]), std::abs(id.max_urad[i])) * 1e-6 + 1e-6);
    }
  }
  EXPECT_TRUE(reached) << "the frozen landmark should have driven a joint to its limit in 15 s";
}

}  // namespace
}  // namespace qs

namespace qs {
namespace {

// The visual servo steps with the time between the snapshots it is given, not a fixed period:
// a landmark off-centre makes the step rate-limited (max_rate_rad_s x dt) and led by the
// target's rate, so a dt taken wrong (twice, or the frame period instead of the true gap) moves
// the command by a different amount. Checked against StepPanTiltTracking run by hand on the same
// inputs (issue 19's mutation check: the servo's dt doubled passed every test before this one).
TEST(HeadsLoop, TheServoStepsWithTheTimeBetweenSnapshots) {
  // A slow servo with a wide wind-up margin: the rate limit (0.1 rad/s x dt) is what bounds
  // each step. (With the defaults the margin binds, and dt cancels out of the feedforward.)
  HeadsSourceOptions slow;
  slow.tracking.max_rate_rad_s = 0.1;
  slow.tracking.windup_margin_rad = 0.5;
  Loop loop("14bit", slow);
  std::optional<FramePair> pair = loop.source->Next();
  ASSERT_TRUE(pair);
  PipelineSnapshot snap = loop.pipeline->Step(*pair, &loop.state);
  ASSERT_TRUE(snap.measured);
  const HeadAngles measured = *snap.measured;
  const VergenceRig& rig = loop.pipeline->vergence_rig();
  const PinholeCamera camera(rig.camera);
  // 10-17 px off the principal point and moving: a step of gain x error (about 0.01 rad) that
  // the slow servo's rate limit cuts to max_rate x dt.
  const Eigen::Vector2d pp(camera.intrinsics().cx_px, camera.intrinsics().cy_px);
  const Eigen::Vector2d c1 = pp + Eigen::Vector2d(10.0, 8.0), c2 = pp + Eigen::Vector2d(14.0, 11.0);
  snap.track_left.result.found = true;
  snap.track_left.result.landmark.centroid_px = c1;
  const PanTiltTrackingParams params = slow.tracking;

  PanTiltTrackingState ref;
  ref.command = measured.head1;
  loop.source->OnSnapshot(snap);
  StepPanTiltTracking(&ref, rig.head1, camera, true, c1, measured.head1,
                      loop.source->frame_period_s(), params);
  EXPECT_NEAR(loop.source->tracking(1).command.pan_rad, ref.command.pan_rad, 1e-12);
  EXPECT_NEAR(loop.source->tracking(1).command.tilt_rad, ref.command.tilt_rad, 1e-12);

  // The next snapshot 12 ms later (not a frame period): the step is max_rate x 12 ms. The
  // encoders followed the first command (a servo that keeps up).
  const JointAngles before = loop.source->tracking(1).command;
  snap.t_ns += 12'000'000;
  snap.measured->head1 = before;
  snap.track_left.result.landmark.centroid_px = c2;
  loop.source->OnSnapshot(snap);
  StepPanTiltTracking(&ref, rig.head1, camera, true, c2, before, 0.012, params);
  const JointAngles after = loop.source->tracking(1).command;
  EXPECT_NEAR(after.pan_rad, ref.command.pan_rad, 1e-12);
  EXPECT_NEAR(after.tilt_rad, ref.command.tilt_rad, 1e-12);
  const double step = std::hypot(after.pan_rad - before.pan_rad, after.tilt_rad - before.tilt_rad);
  EXPECT_GT(step, 0.5 * params.max_rate_rad_s * 0.012);  // rate-limited: it moved as far as allowed
  EXPECT_LE(step, params.max_rate_rad_s * 0.012 * std::sqrt(2.0) + 1e-12);
}

}  // namespace
}  // namespace qs
