// Faults in flight (issue 19, item 3): each fault kind of core/sim/faults.h in a short closed-loop
// hover (1.5 m, the fused estimate flown), with its expected outcome. The numbers each test
// prints ("fault ...") are the source of docs/faults.md.
//
// Common to every scenario: no valid estimate (stereo, vergence, monocular, fused) is further
// from the truth than kSigmas of its own sigma plus kFloorM (a source that the fault makes
// confidently wrong is named where it is exempted: the slip); the craft stays within kBandM of
// the commanded height (or descends, where the test says so).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/sim/faults.h"
#include "core/sim/world.h"

namespace qs {
namespace {

constexpr double kSigmas = 5.0;
constexpr double kFloorM = 0.005;
constexpr double kBandM = 0.15;
constexpr double kHoverM = 1.5;
constexpr double kFaultStartS = 1.5;

QuadParams Cf2x() { return QuadParamsByName("cf2x", std::string(QS_SOURCE_DIR) + "/assets"); }

struct Frame {
  double t_s = 0;
  double h_true_m = 0;
  HeightEstimate stereo, vergence, monocular, fused;
  std::vector<SourceReport> sources;
  std::vector<std::string> warnings;
  std::string active;
  VisualHoverStatus status = VisualHoverStatus::kTracking;
};

std::vector<Frame> Fly(const std::string& faults, double duration_s = 4.0) {
  Config config;
  config.simulation.faults = faults;
  WorldOptions o;
  o.scenario = "hover";
  o.duration_s = duration_s;
  World world(config, Cf2x(), o);
  std::vector<Frame> out;
  while (!world.done()) {
    const WorldFrame& f = world.StepFrame();
    Frame r;
    r.t_s = 1e-9 * static_cast<double>(f.t_ns);
    r.h_true_m = f.h_true_m;
    r.stereo = f.stereo;
    r.vergence = f.vergence;
    r.monocular = f.monocular;
    r.fused = f.fused;
    r.sources = f.fusion_sources;
    r.warnings = f.warnings;
    r.active = f.active_faults;
    r.status = f.hover_status;
    out.push_back(r);
  }
  return out;
}

bool In(const Frame& f, double t0, double t1) { return f.t_s >= t0 && f.t_s < t1; }

// Whether a warning or an invalid estimate's reason holds text; *said gets the first that does.
bool Mentions(const Frame& f, const std::string& text, std::string* said = nullptr) {
  for (const std::string& w : f.warnings)
    if (w.find(text) != std::string::npos) {
      if (said && said->empty()) *said = w;
      return true;
    }
  for (const HeightEstimate* e : {&f.stereo, &f.vergence, &f.monocular, &f.fused})
    if (!e->valid && e->reason.find(text) != std::string::npos) {
      if (said && said->empty()) *said = e->reason;
      return true;
    }
  return false;
}

const SourceReport* Report(const Frame& f, HeightSource s) {
  for (const SourceReport& r : f.sources)
    if (r.source == s) return &r;
  return nullptr;
}

bool Used(const Frame& f, HeightSource s) {
  const SourceReport* r = Report(f, s);
  return r && r->used;
}

// What a scenario measured, printed for docs/faults.md.
struct Outcome {
  int flagged = 0, fault_frames = 0;
  double worst_sigmas = 0;           // largest |error| / sigma of a valid, non-exempt estimate
  double sigma_before = 0, sigma_during = 0;  // mean fused sigma before / during the fault (valid frames)
  int fused_valid_during = 0;
  double band = 0;                   // largest |h_true - command|
  bool recovered = false;            // fused valid and the faulted source used again at the end
  std::string said;                  // the first flag text seen
};

Outcome Check(const std::vector<Frame>& frames, double t0, double t1, const std::string& flag,
              HeightSource faulted, bool exempt_vergence = false) {
  Outcome o;
  int n_before = 0, n_during = 0;
  for (const Frame& f : frames) {
    for (const HeightEstimate* e : {&f.stereo, &f.vergence, &f.monocular, &f.fused}) {
      if (!e->valid) continue;
      EXPECT_TRUE(std::isfinite(e->h_m) && std::isfinite(e->sigma_m) && e->sigma_m > 0);
      if (exempt_vergence && e->source == HeightSource::kVergence) continue;
      const double err = std::abs(e->h_m - f.h_true_m);
      o.worst_sigmas = std::max(o.worst_sigmas, err / e->sigma_m);
      EXPECT_LE(err, kSigmas * e->sigma_m + kFloorM)
          << HeightSourceName(e->source) << " at t = " << f.t_s << " s: " << e->h_m << " m for " << f.h_true_m
          << " m, sigma " << e->sigma_m << " m (" << f.active << ")";
    }
    o.band = std::max(o.band, std::abs(f.h_true_m - kHoverM));
    if (f.t_s >= 0.5 && f.t_s < t0 && f.fused.valid) {
      o.sigma_before += f.fused.sigma_m;
      ++n_before;
    }
    if (In(f, t0, t1)) {
      ++o.fault_frames;
      o.flagged += flag.empty() ? 0 : Mentions(f, flag, &o.said);
      EXPECT_FALSE(f.active.empty()) << "t = " << f.t_s;
      if (f.fused.valid) {
        ++o.fused_valid_during;
        o.sigma_during += f.fused.sigma_m;
        ++n_during;
      }
    }
  }
  o.sigma_before /= std::max(1, n_before);
  o.sigma_during /= std::max(1, n_during);
  const Frame& last = frames.back();
  o.recovered = last.fused.valid && Used(last, faulted);
  return o;
}

void Print(const char* name, const Outcome& o) {
  std::printf(
      "fault %s: flagged %d/%d frames, worst error %.1f sigma, fused sigma %.2f -> %.2f mm, fused valid %d/%d, band "
      "%.3f m, recovered %d\n",
      name, o.flagged, o.fault_frames, o.worst_sigmas, 1e3 * o.sigma_before, 1e3 * o.sigma_during, o.fused_valid_during,
      o.fault_frames, o.band, o.recovered ? 1 : 0);
  if (!o.said.empty()) std::printf("fault %s says: %s\n", name, o.said.c_str());
}

// A stereo camera fault: the stereo estimate is invalid with the camera's reason, the fusion
// excludes it and says why, its sigma grows on vergence alone, and it all comes back.
void ExpectStereoCameraFault(const std::vector<Frame>& frames, const char* name, const std::string& flag) {
  const double t1 = kFaultStartS + 1.0;
  const Outcome o = Check(frames, kFaultStartS, t1, flag, HeightSource::kStereo);
  Print(name, o);
  EXPECT_GE(o.flagged, o.fault_frames - 1);  // every frame of the fault (the first may predate it)
  for (const Frame& f : frames) {
    if (!In(f, kFaultStartS + 0.05, t1)) continue;
    EXPECT_FALSE(f.stereo.valid) << "t = " << f.t_s;
    EXPECT_FALSE(Used(f, HeightSource::kStereo));
    const SourceReport* r = Report(f, HeightSource::kStereo);
    ASSERT_NE(r, nullptr);
    EXPECT_NE(r->reason.find(flag), std::string::npos) << r->reason;
    EXPECT_TRUE(f.fused.valid) << "t = " << f.t_s << ": " << f.fused.reason;
    EXPECT_TRUE(Used(f, HeightSource::kVergence)) << "t = " << f.t_s;
    EXPECT_EQ(f.status, VisualHoverStatus::kTracking);
  }
  EXPECT_GT(o.sigma_during, 1.2 * o.sigma_before);
  EXPECT_LT(o.band, kBandM);
  EXPECT_TRUE(o.recovered);
}

TEST(FaultScenarios, FramesDroppedOnOneCamera) {
  ExpectStereoCameraFault(Fly("frame_drop@1.5+1:left"), "frame_drop", "left camera: no frame");
}

TEST(FaultScenarios, FramesFrozenOnOneCamera) {
  ExpectStereoCameraFault(Fly("frame_freeze@1.5+1:left"), "frame_freeze", "left camera: frozen");
}

TEST(FaultScenarios, OneCameraDark) {
  ExpectStereoCameraFault(Fly("camera_dark@1.5+1:left"), "camera_dark", "left camera: too dark");
}

TEST(FaultScenarios, OneCameraSaturated) {
  ExpectStereoCameraFault(Fly("camera_saturated@1.5+1:right"), "camera_saturated", "right camera: saturated");
}

// The landmark hidden from every camera for a second: every source lost with its reason; the
// fused estimate coasts (sigma grows) for max_coast_s, then goes invalid saying why; the
// controller holds level at hover thrust; all comes back when the landmark does.
TEST(FaultScenarios, LandmarkOccludedForASecond) {
  const std::vector<Frame> frames = Fly("occlusion@1.5+1");
  const double t1 = kFaultStartS + 1.0;
  const Outcome o = Check(frames, kFaultStartS, t1, "landmark", HeightSource::kStereo);
  Print("occlusion", o);
  EXPECT_GE(o.flagged, o.fault_frames - 1);
  double coast_sigma_max = 0;
  bool went_invalid = false, held = false;
  for (const Frame& f : frames) {
    if (!In(f, kFaultStartS + 0.1, t1)) continue;
    EXPECT_FALSE(f.stereo.valid);
    EXPECT_FALSE(f.vergence.valid);
    if (f.fused.valid) coast_sigma_max = std::max(coast_sigma_max, f.fused.sigma_m);
    if (!f.fused.valid) {
      went_invalid = true;
      EXPECT_NE(f.fused.reason.find("no accepted height measurement"), std::string::npos) << f.fused.reason;
      EXPECT_NE(f.fused.reason.find("stereo"), std::string::npos) << f.fused.reason;
    }
    held = held || f.status == VisualHoverStatus::kVisionLost || f.status == VisualHoverStatus::kHeightLost;
  }
  EXPECT_TRUE(went_invalid);  // 1 s of occlusion is longer than max_coast_s
  EXPECT_TRUE(held);
  EXPECT_GT(coast_sigma_max, 1.5 * o.sigma_before);  // the prediction's noise while coasting
  EXPECT_LT(o.band, kBandM);
  EXPECT_TRUE(o.recovered);
  EXPECT_EQ(frames.back().status, VisualHoverStatus::kTracking);
}

// A landmark lost for good (occluded to the end): the controller holds, then after
// descend_after_s descends slowly, never climbing.
TEST(FaultScenarios, LongLossDescendsSlowly) {
  const std::vector<Frame> frames = Fly("occlusion@1+10", 6.0);
  double h_at_descent = -1, climb = 0;
  double prev = frames.front().h_true_m;
  bool descending = false;
  for (const Frame& f : frames) {
    if (f.t_s > 1.0) climb = std::max(climb, f.h_true_m - kHoverM);
    if (f.status == VisualHoverStatus::kDescending && h_at_descent < 0) h_at_descent = f.h_true_m;
    descending = descending || f.status == VisualHoverStatus::kDescending;
    prev = f.h_true_m;
  }
  const double rate = h_at_descent > 0 ? (h_at_descent - prev) / (frames.back().t_s - 4.2) : 0.0;
  std::printf("fault long occlusion: climb %.3f m, descent from %.3f m to %.3f m (%.2f m/s)\n", climb, h_at_descent,
              prev, rate);
  EXPECT_TRUE(descending);
  EXPECT_EQ(frames.back().status, VisualHoverStatus::kDescending);
  EXPECT_LT(climb, 0.1);
  EXPECT_LT(prev, h_at_descent - 0.1);  // it came down
  EXPECT_GT(prev, h_at_descent - 0.6);  // slowly: about 0.2 m/s
}

// A second red disk 0.25 m from the landmark for a second: the trackers follow their
// prediction; no estimate jumps to the wrong disk.
TEST(FaultScenarios, SecondRedObjectEntersTheView) {
  const std::vector<Frame> frames = Fly("second_landmark@1.5+1");
  const Outcome o = Check(frames, kFaultStartS, kFaultStartS + 1.0, "", HeightSource::kStereo);
  Print("second_landmark", o);
  for (const Frame& f : frames) {
    if (!In(f, kFaultStartS, kFaultStartS + 1.0)) continue;
    EXPECT_TRUE(f.fused.valid);
  }
  EXPECT_LT(o.band, kBandM);
  EXPECT_TRUE(o.recovered);
}

// Every image at half its brightness for a second: the jump is flagged at both edges; HSV
// tracking keeps the landmark, so the estimates stay valid and right.
TEST(FaultScenarios, SuddenLightingChange) {
  const std::vector<Frame> frames = Fly("lighting_jump@1.5+1=0.5");
  const Outcome o = Check(frames, kFaultStartS, kFaultStartS + 1.0, "lighting changed", HeightSource::kStereo);
  Print("lighting_jump", o);
  bool flagged_on = false, flagged_off = false;
  for (const Frame& f : frames) {
    if (In(f, kFaultStartS, kFaultStartS + 0.1)) flagged_on = flagged_on || Mentions(f, "lighting changed");
    if (In(f, kFaultStartS + 1.0, kFaultStartS + 1.1)) flagged_off = flagged_off || Mentions(f, "lighting changed");
  }
  EXPECT_TRUE(flagged_on);
  EXPECT_TRUE(flagged_off);
  EXPECT_LT(o.band, kBandM);
  EXPECT_TRUE(o.recovered);
}

// The AHRS link stops (its last sample repeats): the estimators say the attitude is stale and
// widen their sigmas for an unknown tilt; the fusion loses the IMU's acceleration input; the
// craft holds (its flight controller keeps its own attitude).
TEST(FaultScenarios, AttitudeSourceFails) {
  const std::vector<Frame> frames = Fly("attitude_loss@1.5+1");
  const Outcome o = Check(frames, kFaultStartS, kFaultStartS + 1.0, "attitude stale", HeightSource::kStereo);
  Print("attitude_loss", o);
  EXPECT_GE(o.flagged, o.fault_frames - 4);  // stale after kMaxAttitudeAgeS
  EXPECT_GT(o.sigma_during, 1.2 * o.sigma_before);
  EXPECT_LT(o.band, kBandM);
  EXPECT_TRUE(o.recovered);
}

// The pan encoder of head 1 reads 0.39 rad more for 0.3 s (the camera does not move): the
// landmark's bearing jumps where the image does not follow, so the head's estimates are invalid
// ("encoder reading not trusted") rather than a wrong height; the fusion flies on stereo.
TEST(FaultScenarios, EncoderGlitch) {
  const std::vector<Frame> frames = Fly("encoder_glitch@1.5+0.3:head1");
  const Outcome o = Check(frames, kFaultStartS, kFaultStartS + 0.3, "encoder reading not trusted", HeightSource::kVergence);
  Print("encoder_glitch", o);
  EXPECT_GE(o.flagged, o.fault_frames - 1);
  for (const Frame& f : frames) {
    if (!In(f, kFaultStartS + 0.05, kFaultStartS + 0.3)) continue;
    EXPECT_FALSE(Used(f, HeightSource::kVergence));
    EXPECT_TRUE(f.fused.valid);
  }
  EXPECT_LT(o.band, kBandM);
  EXPECT_TRUE(o.recovered);
}

// Head 1's pan servo stops for a second: its encoder still reads where the camera points, so the
// vergence estimate stays right (the visual servo's error grows, the geometry does not lie).
TEST(FaultScenarios, StuckServo) {
  const std::vector<Frame> frames = Fly("servo_stuck@1.5+1:head1");
  const Outcome o = Check(frames, kFaultStartS, kFaultStartS + 1.0, "", HeightSource::kVergence);
  Print("servo_stuck", o);
  EXPECT_LT(o.band, kBandM);
  EXPECT_TRUE(o.recovered);
}

// Head 1's camera slips on its shaft (kept afterwards); the encoder does not see it. A large slip
// (0.2 rad/s for 1 s) is confidently wrong for its first ~0.3 s, until the two rays diverge and
// the vergence estimator refuses ("the lines of sight are parallel or diverge"); the fusion's gate excludes it meanwhile. A small one (0.02 rad/s: 0.02 rad) passes every check of the vergence estimator and
// makes it confidently wrong; the fusion's gate excludes it against stereo ("rejected: N
// sigma") and the fused estimate stays right. The vergence estimate does not survive a small
// slip; the fused one does, while stereo is there.
TEST(FaultScenarios, SlippingServo) {
  {
    const std::vector<Frame> frames = Fly("servo_slip@1.5+1:head1=0.2");
    const Outcome o = Check(frames, kFaultStartS, kFaultStartS + 1.0, "diverge", HeightSource::kStereo, true);
    Print("servo_slip (0.2 rad)", o);
    EXPECT_GT(o.flagged, o.fault_frames / 3);
    EXPECT_LT(o.band, kBandM);
  }
  const std::vector<Frame> frames = Fly("servo_slip@1.5+1:head1=0.02");
  const Outcome o = Check(frames, kFaultStartS, kFaultStartS + 1.0, "", HeightSource::kStereo, true);
  Print("servo_slip (0.02 rad)", o);
  int rejected = 0, after = 0;
  double worst_vergence = 0;
  for (const Frame& f : frames) {
    if (f.t_s < kFaultStartS + 0.5) continue;
    ++after;
    const SourceReport* r = Report(f, HeightSource::kVergence);
    if (r && r->valid && !r->used && r->reason.find("rejected") != std::string::npos) ++rejected;
    if (std::getenv("QS_FAULT_DEBUG") && (after % 10) == 1)
      std::printf("  t %.2f vergence %d %.3f (%s) fused %.4f\n", f.t_s, f.vergence.valid, f.vergence.h_m,
                  f.vergence.reason.c_str(), f.fused.h_m);
    if (f.vergence.valid)
      worst_vergence = std::max(worst_vergence, std::abs(f.vergence.h_m - f.h_true_m) / f.vergence.sigma_m);
    EXPECT_TRUE(f.fused.valid);
  }
  std::printf("fault servo_slip (0.02 rad): vergence rejected by the fusion in %d/%d frames after +0.5 s, worst vergence %.0f sigma\n",
              rejected, after, worst_vergence);
  EXPECT_GT(worst_vergence, kSigmas);  // the estimator itself does not survive it (documented)
  EXPECT_GT(rejected, after / 2);
  EXPECT_LT(o.band, kBandM);
}

TEST(FaultSpecs, ParseAndReject) {
  const Fault f = ParseFault("encoder_glitch@3+0.3:head2=0.5");
  EXPECT_EQ(f.kind, FaultKind::kEncoderGlitch);
  EXPECT_DOUBLE_EQ(f.start_s, 3.0);
  EXPECT_DOUBLE_EQ(f.duration_s, 0.3);
  EXPECT_EQ(f.target, FaultTarget::kHead2);
  EXPECT_DOUBLE_EQ(f.magnitude, 0.5);
  const Fault d = ParseFault("frame_freeze@2");
  EXPECT_DOUBLE_EQ(d.duration_s, 1.0);
  EXPECT_EQ(d.target, FaultTarget::kLeft);
  EXPECT_EQ(ParseFaults(" frame_drop@1+1:right , occlusion@2 ").size(), 2u);
  EXPECT_TRUE(ParseFaults("").empty());
  for (const char* bad : {"nope@1", "frame_drop", "frame_drop@-1", "frame_drop@1+0", "frame_drop@nan", "frame_drop@1:head7",
                          "servo_stuck@1:left", "camera_dark@1=inf", "attitude_loss@1:left"}) {
    EXPECT_THROW(ParseFault(bad), std::invalid_argument) << bad;
  }
  for (FaultKind k : AllFaultKinds()) {
    const Fault g = ParseFault(std::string(FaultKindName(k)) + "@1");
    EXPECT_EQ(ParseFault(g.ToString()).kind, k);
  }
  Config config;
  config.simulation.faults = "frame_drop@x";
  WorldOptions o;
  o.duration_s = 0.1;
  try {
    World w(config, Cf2x(), o);
    ADD_FAILURE() << "a bad fault was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.faults"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace qs
