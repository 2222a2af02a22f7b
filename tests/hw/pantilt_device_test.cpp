#include "core/hw/pantilt_device.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "core/sim/servo.h"
#include "core/sim/simulated_pantilt.h"

namespace qs {
namespace {

using pantilt::DecodeError;

struct Rig {
  std::shared_ptr<SimulatedPanTilt> sim;
  std::unique_ptr<PanTiltDevice> device;
};

// A manual-clock controller and a non-threaded client whose host clock is the simulation's,
// shifted by host_offset_ns (the host's monotonic clock has another zero than the device's).
Rig MakeRig(const std::string& profile, const HeadAngles& initial = {},
            std::int64_t host_offset_ns = 5'000'000'000) {
  SimulatedPanTiltOptions so;
  so.profile = profile;
  so.initial = initial;
  Rig r;
  r.sim = SimulatedPanTilt::Create(so);
  PanTiltDeviceOptions o;
  o.threaded = false;
  auto sim = r.sim;
  o.clock_ns = [sim, host_offset_ns] { return sim->now_ns() + host_offset_ns; };
  r.device = std::make_unique<PanTiltDevice>(std::make_unique<SimulatedPanTiltConnector>(r.sim), o);
  return r;
}

void RunFor(Rig* r, double seconds, double pump_every_s = 0.002) {
  const int n = static_cast<int>(std::lround(seconds / pump_every_s));
  for (int k = 0; k < n; ++k) {
    r->sim->Advance(pump_every_s);
    r->device->Pump();
  }
}

std::int64_t HostNow(const Rig& r) {
  return r.device->host_now_ns();
}

double MaxDiff(const HeadAngles& a, const HeadAngles& b) {
  const auto x = JointArray(a), y = JointArray(b);
  double m = 0;
  for (std::size_t i = 0; i < 4; ++i) m = std::max(m, std::abs(x[i] - y[i]));
  return m;
}

TEST(PanTiltDevice, IdentifyGivesTheServoProfilesEncoder) {
  for (const std::string profile : {"14bit", "ax12"}) {
    Rig r = MakeRig(profile);
    EXPECT_FALSE(r.device->connected());
    r.device->Pump();  // connect, ask, read the answer
    ASSERT_TRUE(r.device->connected()) << r.device->status().last_error;
    const ServoParams p = ServoParams::Profile(profile);
    const auto spec = r.device->encoder_spec();
    ASSERT_TRUE(spec);
    EXPECT_NEAR(spec->step_rad, p.encoder_step_rad, 1e-7 * p.encoder_step_rad) << profile;
    EXPECT_NEAR(spec->backlash_rad, p.backlash_rad, 1e-6) << profile;
    const auto id = r.device->identify();
    ASSERT_TRUE(id);
    EXPECT_EQ(id->name_text(), "sim " + profile);
    EXPECT_NEAR(id->min_urad[0] * 1e-6, std::max(p.min_angle_rad, -3.141593), 1e-6);
    EXPECT_NEAR(id->max_urad[3] * 1e-6, std::min(p.max_angle_rad, 3.141593), 1e-6);
    // The client switched the torque on after the identify reply (the device boots with it off).
    RunFor(&r, 0.01);
    for (int j = 0; j < 4; ++j) EXPECT_TRUE(r.sim->torque_on(j)) << j;
    const DeviceStatus s = r.device->status();
    EXPECT_TRUE(s.connected);
    EXPECT_TRUE(s.simulated);
    EXPECT_EQ(s.name, "pan-tilt (simulated)");
    EXPECT_EQ(s.kind, "pantilt");
    EXPECT_TRUE(s.faults.empty()) << s.faults.front();
  }
}

// The encoder readings that come through the protocol are the servo model's, step for step:
// StepServo run directly from the moment the firmware took the targets.
TEST(PanTiltDevice, TargetsMoveTheEncodersAsTheServoModelSays) {
  for (const std::string profile : {"14bit", "ax12"}) {
    Rig r = MakeRig(profile);
    RunFor(&r, 0.01);
    ASSERT_TRUE(r.device->connected());
    const std::array<double, 4> target{0.30, -0.20, -0.45, 0.10};
    r.device->SetTargets(HeadAnglesFromArray(target));
    r.device->Pump();  // written now: the firmware steers from this instant
    const ServoParams p = ServoParams::Profile(profile);
    std::array<ServoState, 4> ref{};
    double worst = 0.0, mid_angle = 0.0;
    for (int k = 1; k <= 400; ++k) {  // 0.4 s in 1 ms steps, a status every 2 ms
      for (std::size_t i = 0; i < 4; ++i) ref[i] = StepServo(ref[i], target[i], 0.001, p);
      r.sim->Advance(0.001);
      if (k % 2 != 0) continue;
      r.device->Pump();
      const auto reading = r.device->EncoderAt(HostNow(r));
      ASSERT_TRUE(reading) << k;
      EXPECT_LT(reading->gap_ms, 1e-6);
      const auto got = JointArray(reading->angles);
      for (std::size_t i = 0; i < 4; ++i)
        worst = std::max(worst, std::abs(got[i] - MeasuredAngle(ref[i], p)));
      if (k == 100) mid_angle = got[2];
    }
    EXPECT_LT(worst, 1e-6) << profile;
    // It moved as a rate-limited servo does: not there after 0.1 s, there (within a step) at the
    // end.
    EXPECT_GT(std::abs(mid_angle - target[2]), 0.05) << profile;
    const auto end = JointArray(r.device->EncoderAt(HostNow(r))->angles);
    for (std::size_t i = 0; i < 4; ++i)
      EXPECT_NEAR(end[i], target[i], p.encoder_step_rad) << profile << i;
    EXPECT_EQ(r.sim->stats().commands_rejected, 0);
  }
}

// EncoderAt between two samples interpolates; it answers nothing far from every sample.
TEST(PanTiltDevice, EncoderAtInterpolatesAndRefusesFarTimes) {
  Rig r = MakeRig("ideal");
  RunFor(&r, 0.01);
  r.device->SetTargets(HeadAnglesFromArray({1.0, 0, 0, 0}));
  RunFor(&r, 0.02);
  // "ideal" reaches its target within a step, so a ramp comes from targets sent step by step.
  for (int k = 1; k <= 10; ++k) {
    r.device->SetTargets(HeadAnglesFromArray({1.0 + 0.01 * k, 0, 0, 0}));
    r.device->Pump();
    r.sim->Advance(0.002);
    r.device->Pump();
  }
  const std::int64_t now = HostNow(r);
  const auto at = r.device->EncoderAt(now);
  const auto before = r.device->EncoderAt(now - 2'000'000);
  const auto mid = r.device->EncoderAt(now - 1'000'000);
  ASSERT_TRUE(at && before && mid);
  EXPECT_NEAR(at->angles.head1.pan_rad - before->angles.head1.pan_rad, 0.01, 1e-6);
  EXPECT_NEAR(mid->angles.head1.pan_rad,
              0.5 * (at->angles.head1.pan_rad + before->angles.head1.pan_rad), 1e-6);
  EXPECT_NEAR(mid->gap_ms, 1.0, 1e-6);
  EXPECT_FALSE(r.device->EncoderAt(now + 21'000'000));  // beyond max_sample_gap_s of the newest
  EXPECT_TRUE(r.device->EncoderAt(now + 19'000'000));   // held, with its gap
  EXPECT_NEAR(r.device->EncoderAt(now + 19'000'000)->gap_ms, 19.0, 1e-6);
  EXPECT_FALSE(r.device->EncoderAt(now - 60'000'000'000));
}

// The host reads in bursts (every 10 ms, 1 ms after a status report at best): the mapping of the
// device clock takes the least delayed report, so a sample's host time is its device time plus
// the host clock's offset plus that least delay (1 ms), not the burst's mean delay.
TEST(PanTiltDevice, TheDeviceClockIsMappedByTheLeastDelayedReport) {
  const std::int64_t host_offset_ns = 5'000'000'000;
  Rig r = MakeRig("14bit", {}, host_offset_ns);
  r.sim->Advance(
      0.001);  // from here every read is 1 ms after a status report (at even ms) or later
  RunFor(&r, 0.01);
  r.device->SetTargets(HeadAnglesFromArray({1.0, -1.0, 0.5, -0.5}));
  r.device->Pump();
  std::vector<std::pair<std::int64_t, HeadAngles>> truth;  // (sim time, encoders) every ms
  for (int k = 0; k < 300; ++k) {
    r.sim->Advance(0.001);
    truth.emplace_back(r.sim->now_ns(), r.sim->MeasuredAngles());
    if (r.sim->now_ns() % 10'000'000 == 1'000'000) r.device->Pump();  // at 11, 21, 31 ... ms
  }
  int checked = 0;
  for (const auto& [t, q] : truth) {
    if (t % 2'000'000 != 0 || t > truth.back().first - 20'000'000 || t < 100'000'000)
      continue;  // status times
    const auto reading = r.device->EncoderAt(t + host_offset_ns + 1'000'000);
    ASSERT_TRUE(reading) << t;
    EXPECT_LT(reading->gap_ms, 1e-6) << t;
    EXPECT_LT(MaxDiff(reading->angles, q), 1e-12) << t;
    ++checked;
  }
  EXPECT_GT(checked, 80);
  // The joints were moving: a mapping 4 ms off (the mean delay of a burst) would read other angles.
  EXPECT_GT(MaxDiff(truth[150].second, truth[154].second), 0.01);
}

TEST(PanTiltDevice, ADisconnectIsReportedAndTheDeviceComesBack) {
  Rig r = MakeRig("14bit");
  RunFor(&r, 0.05);
  const HeadAngles target = HeadAnglesFromArray({0.2, 0.1, -0.2, 0.1});
  r.device->SetTargets(target);
  RunFor(&r, 0.5);
  ASSERT_LT(MaxDiff(r.device->EncoderAt(HostNow(r))->angles, target), 1e-3);

  r.sim->Unplug();
  r.sim->Advance(0.002);
  r.device->Pump();
  DeviceStatus s = r.device->status();
  EXPECT_FALSE(s.connected);
  EXPECT_EQ(s.last_error, "device disconnected");
  EXPECT_FALSE(r.device->EncoderAt(HostNow(r)));  // never the last angles while away
  EXPECT_FALSE(s.angles);
  r.device->SetTargets(HeadAnglesFromArray({-0.1, 0, 0.1, 0}));  // taken, sent after the reconnect
  RunFor(&r, 2.5);                                               // attempts once a second fail
  s = r.device->status();
  EXPECT_FALSE(s.connected);
  EXPECT_NE(s.last_error.find("unplugged"), std::string::npos) << s.last_error;
  EXPECT_EQ(s.reconnects, 0);

  r.sim->Replug();  // a power cycle: torque off until the client switches it on
  RunFor(&r, 1.2);
  s = r.device->status();
  EXPECT_TRUE(s.connected) << s.last_error;
  EXPECT_EQ(s.reconnects, 1);
  EXPECT_EQ(s.last_error, "");
  for (int j = 0; j < 4; ++j) EXPECT_TRUE(r.sim->torque_on(j));
  RunFor(&r, 0.5);
  EXPECT_LT(MaxDiff(r.sim->command(), HeadAnglesFromArray({-0.1, 0, 0.1, 0})), 1e-6);
  EXPECT_LT(MaxDiff(r.device->EncoderAt(HostNow(r))->angles, r.sim->MeasuredAngles()), 1e-6);
}

TEST(PanTiltDevice, GarbageInReportsAreCountedAndNeverActedOn) {
  Rig r = MakeRig("14bit", HeadAnglesFromArray({0.1, 0.2, 0.3, 0.4}));
  RunFor(&r, 0.02);
  r.device->SetTargets(HeadAnglesFromArray({0.1, 0.2, 0.3, 0.4}));
  RunFor(&r, 0.1);
  const pantilt::Counters before = r.device->counters();
  for (int k = 0; k < 10; ++k) {
    r.sim->InjectGarbage(3);  // random bytes, a status with a corrupted position, a short report
    RunFor(&r, 0.002);
    const auto reading = r.device->EncoderAt(HostNow(r));
    ASSERT_TRUE(reading);
    EXPECT_LT(MaxDiff(reading->angles, r.sim->MeasuredAngles()), 1e-9) << k;
  }
  const pantilt::Counters after = r.device->counters();
  EXPECT_EQ(after.dropped_total() - before.dropped_total(), 30);
  EXPECT_EQ(after.dropped[static_cast<std::size_t>(DecodeError::kWrongLength)] -
                before.dropped[static_cast<std::size_t>(DecodeError::kWrongLength)],
            10);
  EXPECT_GE(after.dropped[static_cast<std::size_t>(DecodeError::kBadCrc)],
            10);                       // and some random ones
  EXPECT_EQ(after.lost, before.lost);  // garbage is not a gap in the controller's sequence
  EXPECT_EQ(r.device->status().dropped, after.dropped_total());
  EXPECT_TRUE(r.device->connected());
}

// The firmware emulation checks too: a malformed OUT report moves nothing.
TEST(PanTiltDevice, GarbageOutReportsDoNotMoveTheJoints) {
  Rig r = MakeRig("14bit");
  RunFor(&r, 0.05);
  std::string error;
  const std::unique_ptr<HidTransport> raw = r.sim->Open(&error);  // a second writer on the device
  ASSERT_TRUE(raw) << error;
  const HeadAngles start = r.sim->TrueAngles();
  auto send = [&](pantilt::Report rep) { EXPECT_EQ(raw->Write(rep.data(), rep.size()), 64); };
  pantilt::Report flipped =
      pantilt::Encode(pantilt::SetTargets{{500000, 500000, 500000, 500000}}, 100);
  flipped[5] ^= 0x01;  // the CRC no longer matches
  send(flipped);
  send(pantilt::Encode(pantilt::SetTargets{{3141594, 0, 0, 0}}, 101));  // out of range
  send(pantilt::Encode(pantilt::Status{}, 102));                        // a device report
  pantilt::Report v2 = pantilt::Encode(pantilt::SetTargets{{500000, 0, 0, 0}}, 103);
  v2[0] = 2;
  send(v2);
  const std::uint8_t shorter[10] = {1, 1};
  EXPECT_EQ(raw->Write(shorter, sizeof shorter), 10);
  RunFor(&r, 0.3);
  EXPECT_EQ(r.sim->stats().commands_rejected, 5);
  EXPECT_LT(MaxDiff(r.sim->TrueAngles(), start), 1e-12);
  EXPECT_LT(MaxDiff(r.sim->command(), start), 1e-12);
}

// Torque, limits, speed and a stuck joint: the commands reach the firmware, the flags come back
// as the status's faults.
TEST(PanTiltDevice, CommandsAndFaultsGoThroughTheProtocol) {
  Rig r = MakeRig("14bit");
  RunFor(&r, 0.02);
  r.device->SetLimits({-0.1, -1, -1, -1}, {0.1, 1, 1, 1});
  r.device->SetSpeed({0.5, 6, 6, 6});
  r.sim->SetStuck(1, true);
  r.device->SetTargets(HeadAnglesFromArray({0.5, 0.3, 0.3, 0.0}));
  RunFor(&r, 0.1);
  // Head 1 pan at 0.5 rad/s: 0.05 rad after 0.1 s (less the acceleration from rest).
  const auto q = JointArray(r.device->EncoderAt(HostNow(r))->angles);
  EXPECT_GT(q[0], 0.035);
  EXPECT_LT(q[0], 0.0501);
  EXPECT_NEAR(q[1], 0.0, 1e-12);  // stuck
  EXPECT_GT(q[2], 0.2);
  RunFor(&r, 0.5);
  EXPECT_NEAR(JointArray(r.device->EncoderAt(HostNow(r))->angles)[0], 0.1, 4e-4);  // the limit
  DeviceStatus s = r.device->status();
  ASSERT_TRUE(s.targets);
  EXPECT_DOUBLE_EQ(s.targets->head1.pan_rad, 0.5);
  EXPECT_EQ(s.faults, (std::vector<std::string>{"head 1 pan at limit", "head 1 tilt fault"}));
  r.device->SetTorque(false);
  r.device->SetTargets(HeadAnglesFromArray({0.0, 0.0, -0.3, 0.0}));
  RunFor(&r, 0.2);
  s = r.device->status();
  EXPECT_NE(std::find(s.faults.begin(), s.faults.end(), "torque off"), s.faults.end());
  EXPECT_GT(JointArray(*s.angles)[2], 0.29);  // limp: stays
  for (int j = 0; j < 4; ++j) EXPECT_FALSE(r.sim->torque_on(j));
  // Bad values never leave the host.
  r.device->SetSpeed({0, 1, 1, 1});
  EXPECT_NE(r.device->status().last_error.find("speed of head 1 pan refused"), std::string::npos);
  r.device->SetLimits({0, 0, 0, 0}, {1, 1, 1, -1});
  EXPECT_NE(r.device->status().last_error.find("limits of head 2 tilt refused"), std::string::npos);
  RunFor(&r, 0.01);
  EXPECT_EQ(r.sim->stats().commands_rejected, 0);
}

// A host that stops reading: the device's buffer keeps the newest reports, the host counts the
// missing ones as a gap when it reads again.
TEST(PanTiltDevice, ReportsLostWhileTheHostDidNotReadAreCountedAsAGap) {
  Rig r = MakeRig("14bit");
  RunFor(&r, 0.02);
  const pantilt::Counters before = r.device->counters();
  r.sim->Advance(0.5);  // 250 reports, 64 kept
  r.device->Pump();
  const pantilt::Counters after = r.device->counters();
  EXPECT_EQ(after.accepted - before.accepted, 64);
  EXPECT_EQ(after.gaps - before.gaps, 1);
  EXPECT_EQ(after.lost - before.lost, 250 - 64);
  EXPECT_EQ(r.sim->stats().in_dropped, 250 - 64);
}

// A device that never answers identify (other firmware with the same VID:PID) is let go.
TEST(PanTiltDevice, NoIdentifyReplyDisconnectsWithAReason) {
  class Silent : public HidTransport {
   public:
    int Read(std::uint8_t*, std::size_t, int) override { return 0; }
    int Write(const std::uint8_t*, std::size_t size) override { return static_cast<int>(size); }
    std::string error() const override { return ""; }
    std::string path() const override { return "/dev/hidraw9"; }
  };
  class SilentConnector : public HidConnector {
   public:
    explicit SilentConnector(int* opens) : opens_(opens) {}
    std::unique_ptr<HidTransport> Connect(std::string*) override {
      ++*opens_;
      return std::make_unique<Silent>();
    }
    std::string describe() const override { return "/dev/hidraw9"; }

   private:
    int* opens_;
  };
  std::int64_t now = 0;
  int opens = 0;
  PanTiltDeviceOptions o;
  o.threaded = false;
  o.clock_ns = [&now] { return now; };
  PanTiltDevice device(std::make_unique<SilentConnector>(&opens), o);
  for (int k = 0; k < 210; ++k) {  // 2.1 s
    device.Pump();
    now += 10'000'000;
  }
  const DeviceStatus s = device.status();
  EXPECT_FALSE(s.connected);
  EXPECT_EQ(s.name, "pan-tilt /dev/hidraw9");
  EXPECT_NE(s.last_error.find("no identify reply from /dev/hidraw9"), std::string::npos)
      << s.last_error;
  EXPECT_EQ(opens, 2);  // at 0, and again at 2 s: a second after giving up at 1 s
}

bool WaitFor(const std::function<bool()>& condition, double timeout_s = 20.0) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));  // polling a condition, not timing
  }
  return true;
}

// The threaded client over the real-time controller: identify, move, unplug, come back; the
// destructor joins both threads (ASan/TSan builds check the rest).
TEST(PanTiltDevice, ThreadedClientFollowsARealTimeControllerThroughAnUnplug) {
  SimulatedPanTiltOptions so;
  so.real_time = true;
  auto sim = SimulatedPanTilt::Create(so);
  PanTiltDeviceOptions o;
  o.reconnect_period_s = 0.05;
  auto device =
      std::make_unique<PanTiltDevice>(std::make_unique<SimulatedPanTiltConnector>(sim), o);
  ASSERT_TRUE(WaitFor([&] { return device->connected(); })) << device->status().last_error;
  const HeadAngles target = HeadAnglesFromArray({0.05, -0.05, 0.05, -0.05});
  device->SetTargets(target);
  ASSERT_TRUE(WaitFor([&] {
    const auto t = device->newest_sample_ns();
    const auto r = t ? device->EncoderAt(*t) : std::nullopt;
    return r && MaxDiff(r->angles, target) < 1e-3;
  }));
  // The sample for a time just past is bracketed and close to what the encoders read then.
  const std::int64_t t = device->host_now_ns();
  ASSERT_TRUE(device->WaitForSample(t, 5.0));
  EXPECT_LT(MaxDiff(device->EncoderAt(t)->angles, target), 1e-3);

  sim->Unplug();
  ASSERT_TRUE(WaitFor([&] { return !device->connected(); }));
  EXPECT_FALSE(device->EncoderAt(device->host_now_ns()));
  sim->Replug();
  ASSERT_TRUE(
      WaitFor([&] { return device->connected() && device->newest_sample_ns().has_value(); }));
  EXPECT_EQ(device->status().reconnects, 1);
  EXPECT_GT(device->status().frames, 0);
  device.reset();  // joins
}

}  // namespace
}  // namespace qs
