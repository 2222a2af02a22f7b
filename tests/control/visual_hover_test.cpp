#include "core/control/visual_hover.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "core/dynamics/quad_model.h"
#include "core/geometry/rotation.h"

namespace qs {
namespace {

constexpr double kDt = 1e-3;
const std::string kAssets = std::string(QS_SOURCE_DIR) + "/assets";

// A stand-in for the vision loop (the world tests the real one later): at 30 Hz, the true rig
// height (rig at the centre of mass) and the landmark offset, each with Gaussian noise.
class FakeVision {
 public:
  FakeVision(double sigma_h, double sigma_xy, std::uint32_t seed)
      : sigma_h_(sigma_h), sigma_xy_(sigma_xy), rng_(seed) {}

  // Call every control step; measurements change only at frame times.
  void Observe(const QuadState& s, std::int64_t t_ns, bool valid, VisualHoverInput* in) {
    if (t_ns >= next_frame_ns_) {
      next_frame_ns_ += 33333333;
      std::normal_distribution<double> nh(0.0, sigma_h_), nxy(0.0, sigma_xy_);
      in->height.t_ns = t_ns;
      in->height.source = HeightSource::kFused;
      in->height.valid = valid;
      in->height.h_m = valid ? s.p_WB.z() + nh(rng_) : 0.0;
      in->height.sigma_m = valid ? sigma_h_ : 0.0;
      in->height.reason = valid ? "" : "lost";
      in->offset.t_ns = t_ns;
      in->offset.valid = valid;
      in->offset.p_RL_W = valid ? Eigen::Vector2d(-s.p_WB.x() + nxy(rng_), -s.p_WB.y() + nxy(rng_))
                                : Eigen::Vector2d::Zero();
      in->offset.sigma_m = sigma_xy_;
    }
    in->q_WB = s.q_WB;
    in->w_WB_B = s.w_WB_B;
  }

 private:
  double sigma_h_, sigma_xy_;
  std::mt19937 rng_;
  std::int64_t next_frame_ns_ = 0;
};

struct Loop {
  QuadParams params = QuadParamsByName("paper", kAssets);
  QuadModel model{params};
  CascadeController cascade{params};
  VisualHoverController hover{cascade};
  VisualHoverState st;
  QuadState s;
  VisualHoverInput in;
  std::int64_t t_ns = 0;

  VisualHoverOutput Step(FakeVision* vision, bool valid, double h_cmd) {
    vision->Observe(s, t_ns, valid, &in);
    const VisualHoverOutput out = hover.Step(in, h_cmd, kDt, &st);
    const ControlOutput u =
        cascade.AttitudeControl(NavFromQuadState(s), out.setpoint, kDt, &st.cascade);
    model.Step(u.commands, kDt, &s);
    t_ns += 1000000;
    return out;
  }
};

TEST(ControlVisualHover, HoldsHeightOverTheLandmarkWithNoisyVision) {
  Loop loop;
  loop.s = loop.model.HoverState({0.25, -0.15, 1.0}, 0.0);  // off the landmark, 0.5 m low
  FakeVision vision(0.01, 0.01, 42);
  double se_h = 0.0, se_xy = 0.0;
  int n = 0;
  for (int i = 0; i < 30000; ++i) {
    const VisualHoverOutput out = loop.Step(&vision, true, 1.5);
    ASSERT_TRUE(out.setpoint.q_WB.coeffs().allFinite());
    if (i >= 10000) {  // after 10 s of settling
      EXPECT_EQ(out.status, VisualHoverStatus::kTracking);
      se_h += std::pow(loop.s.p_WB.z() - 1.5, 2);
      se_xy += loop.s.p_WB.head<2>().squaredNorm();
      ++n;
    }
  }
  const double rms_h = std::sqrt(se_h / n), rms_xy = std::sqrt(se_xy / n);
  std::printf("visual hover, sigma 1 cm at 30 Hz, 20 s: height RMS %.4f m, horizontal RMS %.4f m\n",
              rms_h, rms_xy);
  EXPECT_LT(rms_h, 0.05);
  EXPECT_LT(rms_xy, 0.05);
}

TEST(ControlVisualHover, LostVisionHoldsLevelAndDecaysToHoverThrust) {
  Loop loop;
  loop.s = loop.model.HoverState({0.0, 0.0, 1.5}, 0.0);
  FakeVision vision(0.01, 0.01, 7);
  for (int i = 0; i < 5000; ++i) loop.Step(&vision, true, 1.5);
  const double hover = loop.params.mass_kg * loop.params.gravity_mps2;
  // Command a climb, then lose vision while the thrust is above hover.
  for (int i = 0; i < 300; ++i) loop.Step(&vision, true, 2.5);
  VisualHoverOutput out;
  const double z_loss = loop.s.p_WB.z(), vz_loss = loop.s.v_WB_W.z();
  for (int i = 0; i < 2000; ++i) {
    out = loop.Step(&vision, false, 2.5);
    ASSERT_TRUE(out.setpoint.q_WB.coeffs().allFinite());
    ASSERT_TRUE(std::isfinite(out.setpoint.thrust_N));
  }
  std::printf(
      "vision lost for 2 s while climbing at %.2f m/s: height moved %.3f m, final vz %.3f m/s\n",
      vz_loss, loop.s.p_WB.z() - z_loss, loop.s.v_WB_W.z());
  EXPECT_GT(vz_loss, 0.5);  // the case is a real one: the craft was climbing fast
  EXPECT_EQ(out.status, VisualHoverStatus::kVisionLost);
  EXPECT_NEAR(out.setpoint.thrust_N, hover, 0.01 * hover);
  EXPECT_LT(out.setpoint.q_WB.angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
  const EulerZyx e = EulerZyxFromRotation(loop.s.q_WB.toRotationMatrix());
  EXPECT_LT(std::abs(e.roll) + std::abs(e.pitch), 0.01);
  // No runaway while blind: the craft coasts but neither shoots up nor falls.
  // Stopping from ~1.2 m/s with the damping capped at 0.3 g takes about 0.8 m (measured).
  EXPECT_LT(std::abs(loop.s.p_WB.z() - z_loss), 1.0);
  EXPECT_LT(std::abs(loop.s.v_WB_W.z()), 0.1);
  // Vision back: tracking at once, and the height is recovered.
  out = loop.Step(&vision, true, 1.5);
  EXPECT_EQ(out.status, VisualHoverStatus::kTracking);
  for (int i = 0; i < 8000; ++i) loop.Step(&vision, true, 1.5);
  EXPECT_NEAR(loop.s.p_WB.z(), 1.5, 0.05);
}

TEST(ControlVisualHover, OffsetLostKeepsHeightLoop) {
  Loop loop;
  loop.s = loop.model.HoverState({0.0, 0.0, 1.2}, 0.0);
  FakeVision vision(0.01, 0.01, 9);
  VisualHoverOutput out;
  for (int i = 0; i < 8000; ++i) {
    vision.Observe(loop.s, loop.t_ns, true, &loop.in);
    loop.in.offset.valid = false;  // the height source works, the offset does not
    out = loop.hover.Step(loop.in, 1.5, kDt, &loop.st);
    const ControlOutput u =
        loop.cascade.AttitudeControl(NavFromQuadState(loop.s), out.setpoint, kDt, &loop.st.cascade);
    loop.model.Step(u.commands, kDt, &loop.s);
    loop.t_ns += 1000000;
  }
  EXPECT_EQ(out.status, VisualHoverStatus::kOffsetLost);
  EXPECT_NEAR(loop.s.p_WB.z(), 1.5, 0.03);
  EXPECT_LT(out.setpoint.q_WB.angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
}

TEST(ControlVisualHover, BodyFrameOffsetIsRotatedIntoWorldAxes) {
  const Eigen::Quaterniond q(
      RotationFromEulerZyx({0.0, 0.0, 3.14159265358979 / 2}));  // yawed 90 deg
  const LandmarkOffset o = OffsetFromBodyFrame({1.0, 0.0, -1.5}, q, 5, true, 0.01);
  EXPECT_TRUE(o.valid);
  EXPECT_NEAR(o.p_RL_W.x(), 0.0, 1e-12);
  EXPECT_NEAR(o.p_RL_W.y(), 1.0, 1e-12);
  EXPECT_FALSE(OffsetFromBodyFrame({std::nan(""), 0, 0}, q, 5, true, 0.01).valid);
}

}  // namespace
}  // namespace qs
