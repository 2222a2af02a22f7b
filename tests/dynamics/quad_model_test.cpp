#include "core/dynamics/quad_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "core/dynamics/paper_model.h"
#include "core/geometry/rotation.h"

namespace qs {
namespace {

constexpr double kDt = 1e-3;
const std::string kAssets = std::string(QS_SOURCE_DIR) + "/assets";

bool AllFinite(const QuadState& s) {
  return s.p_WB.allFinite() && s.v_WB_W.allFinite() && s.q_WB.coeffs().allFinite() &&
         s.w_WB_B.allFinite() && s.rotor_speed_radps.allFinite();
}

RotorCommands Off(int n) {
  return RotorCommands{RotorVector::Zero(n)};
}

TEST(DynamicsModel, HoverIsAnEquilibriumForEverySet) {
  for (const char* name : {"paper", "cf2x", "hummingbird", "asymmetric_quadrotor"}) {
    const QuadModel model(QuadParamsByName(name, kAssets));
    QuadState s = model.HoverState({0.3, -0.2, 1.5}, 0.7);
    const QuadState s0 = s;
    for (int i = 0; i < 10000; ++i) model.Step(model.HoverCommands(), kDt, &s);
    EXPECT_LT((s.p_WB - s0.p_WB).norm(), 1e-6) << name;
    EXPECT_LT(s.v_WB_W.norm(), 1e-6) << name;
    EXPECT_LT(s.w_WB_B.norm(), 1e-6) << name;
    EXPECT_LT(s.q_WB.angularDistance(s0.q_WB), 1e-6) << name;
  }
}

TEST(DynamicsModel, FreeFallIsAParabola) {
  const QuadModel model(QuadParamsByName("hummingbird", kAssets));
  QuadState s = model.HoverState({0, 0, 20}, 0.0);
  s.rotor_speed_radps.setZero();
  s.v_WB_W = {1.0, -0.5, 2.0};
  s.q_WB = Eigen::Quaterniond(RotationFromEulerZyx({0.3, -0.2, 1.0}));
  const Eigen::Vector3d p0 = s.p_WB, v0 = s.v_WB_W;
  const double g = model.params().gravity_mps2;
  for (int i = 0; i < 1500; ++i) model.Step(Off(4), kDt, &s);
  const double t = 1.5;
  // Rotor drag is proportional to rotor speed, so with the rotors stopped nothing but gravity acts.
  const Eigen::Vector3d p = p0 + v0 * t - 0.5 * g * t * t * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d v = v0 - g * t * Eigen::Vector3d::UnitZ();
  EXPECT_LT((s.p_WB - p).norm(), 1e-9);
  EXPECT_LT((s.v_WB_W - v).norm(), 1e-9);
}

// Torque-free tumbling: with gravity off and rotors stopped, the angular momentum in W and the
// kinetic energy are invariants. RK4 at 1 ms on |w| ~ 3.7 rad/s has a local error ~ (|w| dt)^5;
// over 20 s we assert a relative drift below 1e-9 for both (measured: a few 1e-12).
TEST(DynamicsModel, TorqueFreeTumblingConservesMomentumAndEnergy) {
  QuadParams p =
      QuadParamsByName("asymmetric_quadrotor", kAssets);  // full tensor with a product term
  p.gravity_mps2 = 0.0;
  p.inertia_B << 0.012, 0.001, -0.0005, 0.001, 0.02, 0.0008, -0.0005, 0.0008, 0.028;
  const QuadModel model(p);
  QuadState s = model.HoverState({0, 0, 5}, 0.0);
  s.rotor_speed_radps.setZero();
  s.w_WB_B = {3.0, 0.5, 2.0};  // near the unstable intermediate axis: a real tumble
  const Eigen::Vector3d L0 = AngularMomentumW(s, p);
  const double E0 = RotationalEnergy(s, p);
  double max_dL = 0.0, max_dE = 0.0;
  for (int i = 0; i < 20000; ++i) {
    model.Step(Off(4), kDt, &s);
    max_dL = std::max(max_dL, (AngularMomentumW(s, p) - L0).norm() / L0.norm());
    max_dE = std::max(max_dE, std::abs(RotationalEnergy(s, p) - E0) / E0);
  }
  std::printf("tumbling 20 s: max relative drift |dL|/|L| = %.2e, |dE|/E = %.2e\n", max_dL, max_dE);
  EXPECT_LT(max_dL, 1e-9);
  EXPECT_LT(max_dE, 1e-9);
  EXPECT_NEAR(s.q_WB.norm(), 1.0, 1e-12);
  EXPECT_NEAR(s.p_WB.z(), 5.0, 1e-12);
}

TEST(DynamicsModel, SpinningRotorsAddGyroscopicTorque) {
  // One rotor pair spinning, the other stopped: net rotor momentum h = Jp (w1 + w3) z_B. A roll
  // rate p then gives -w x h = (0, +p h, 0): a pitch acceleration p h / Iyy (and no roll one).
  QuadParams p =
      PlusLayoutParams(0.65, {7.5e-3, 7.5e-3, 1.3e-2}, 0.23, 3.13e-5, 7.5e-7, 6e-5, 400.0);
  p.gravity_mps2 = 0.0;
  const QuadModel model(p);
  QuadState s = model.HoverState({0, 0, 5}, 0.0);
  s.rotor_speed_radps << 200, 0, 200, 0;
  s.w_WB_B = {1.0, 0.0, 0.0};
  RotorCommands u{s.rotor_speed_radps};
  const QuadStateDerivative d = model.Derivative(s, u);
  const double h = 6e-5 * 400.0;
  EXPECT_NEAR(d.w_dot_B.y(), 1.0 * h / 7.5e-3, 1e-9);
  EXPECT_NEAR(d.w_dot_B.x(), 0.0, 1e-12);
  // Yaw: the ccw pair's drag reaction -2 d w^2.
  EXPECT_NEAR(d.w_dot_B.z(), -2 * 7.5e-7 * 200 * 200 / 1.3e-2, 1e-9);
}

PaperPlusParams PaperFrom(const QuadParams& q, double arm) {
  PaperPlusParams pp;
  pp.mass_kg = q.mass_kg;
  pp.Ixx = q.inertia_B(0, 0);
  pp.Iyy = q.inertia_B(1, 1);
  pp.Izz = q.inertia_B(2, 2);
  pp.arm_m = arm;
  pp.b = q.rotors[0].thrust_coeff;
  pp.d = q.rotors[0].drag_coeff;
  pp.jp = q.rotors[0].inertia_kgm2;
  pp.gravity_mps2 = q.gravity_mps2;
  return pp;
}

// The two implementations (quaternion Newton-Euler with per-rotor forces, and the paper's
// hybrid-frame eq. 25 with Euler angles and eq. 19's U1..U4) must agree for the "+" layout.
// Both are RK4 at 1 ms, so they differ only by O(dt^4) truncation: we assert 1e-7 over 1.5 s.
TEST(DynamicsModel, AgreesWithThePapersHybridEquationsForThePlusLayout) {
  const QuadParams q =
      PlusLayoutParams(0.65, {7.5e-3, 8.1e-3, 1.3e-2}, 0.23, 3.13e-5, 7.5e-7, 6e-5, 600.0);
  const QuadModel model(q);
  const PaperPlusParams pp = PaperFrom(q, 0.23);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.03, 0.03), rate(-1.5, 1.5);
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const double hover = model.hover_speed_radps()(0);
    RotorVector w(4);
    for (int i = 0; i < 4; ++i) w(i) = hover * (1.0 + jitter(rng));
    const EulerZyx e0{0.2 * jitter(rng) / 0.03, -0.15, 0.8};
    QuadState s = model.HoverState({1, 2, 50}, 0.0);
    s.q_WB = Eigen::Quaterniond(RotationFromEulerZyx(e0));
    s.v_WB_W = {0.5, -0.3, 0.2};
    s.w_WB_B = {rate(rng), rate(rng), rate(rng)};
    s.rotor_speed_radps = w;
    PaperHybridState h;
    h.p_W = s.p_WB;
    h.v_W = s.v_WB_W;
    h.rpy = {e0.roll, e0.pitch, e0.yaw};
    h.w_B = s.w_WB_B;
    const RotorCommands u{w};
    const Eigen::Vector4d omega = w.head<4>();
    for (int k = 0; k < 1500; ++k) {
      model.Step(u, kDt, &s);
      PaperHybridStep(omega, pp, kDt, &h);
      ASSERT_LT(std::abs(h.rpy(1)), 1.4) << "trial leaves the Euler-angle chart";
    }
    const Eigen::Matrix3d R_paper = RotationFromEulerZyx({h.rpy(0), h.rpy(1), h.rpy(2)});
    const double err =
        std::max({(s.p_WB - h.p_W).norm(), (s.v_WB_W - h.v_W).norm(), (s.w_WB_B - h.w_B).norm(),
                  (s.q_WB.toRotationMatrix() - R_paper).norm()});
    worst = std::max(worst, err);
    // The trials must actually move: a tumbling, drifting craft, not a hover.
    EXPECT_GT((s.p_WB - Eigen::Vector3d(1, 2, 50)).norm(), 0.3);
  }
  std::printf("plus layout cross-check: worst difference after 1.5 s = %.2e\n", worst);
  EXPECT_LT(worst, 1e-7);
}

TEST(DynamicsModel, PrintedEq25WouldDisagree) {
  // Guard that the cross-check is sensitive: the paper's printed yaw line (U4 / Ixx) differs.
  const QuadParams q =
      PlusLayoutParams(0.65, {7.5e-3, 7.5e-3, 1.3e-2}, 0.23, 3.13e-5, 7.5e-7, 6e-5, 600.0);
  const QuadModel model(q);
  QuadState s = model.HoverState({0, 0, 50}, 0.0);
  s.rotor_speed_radps << 230, 220, 230, 220;
  const QuadStateDerivative d = model.Derivative(s, RotorCommands{s.rotor_speed_radps});
  const double U4 = 7.5e-7 * (2 * 220.0 * 220.0 - 2 * 230.0 * 230.0);
  EXPECT_NEAR(d.w_dot_B.z(), U4 / 1.3e-2, 1e-12);
  EXPECT_GT(std::abs(d.w_dot_B.z() - U4 / 7.5e-3), 0.1 * std::abs(U4 / 1.3e-2));
}

TEST(DynamicsModel, MotorLagHasSeparateUpDownConstantsAndLimits) {
  const QuadModel model(QuadParamsByName("hummingbird", kAssets));
  QuadState s = model.RestingState(0, 0, 0);
  RotorVector cmd = RotorVector::Constant(4, 400.0);
  for (int i = 0; i < 25; ++i) model.Step(RotorCommands{cmd}, 0.5e-3, &s);
  EXPECT_NEAR(s.rotor_speed_radps(0) / 400.0, 1.0 - std::exp(-1.0), 1e-6);  // one tau_up = 12.5 ms
  for (int i = 0; i < 2000; ++i) model.Step(RotorCommands{cmd}, kDt, &s);
  EXPECT_NEAR(s.rotor_speed_radps(0), 400.0, 1e-6);
  cmd.setConstant(200.0);
  for (int i = 0; i < 25; ++i) model.Step(RotorCommands{cmd}, kDt, &s);  // one tau_down
  EXPECT_NEAR((s.rotor_speed_radps(0) - 200.0) / 200.0, std::exp(-1.0), 1e-6);
  // Above the limit: settles at max_speed_radps. NaN: treated as "motor off".
  cmd.setConstant(5000.0);
  cmd(3) = std::nan("");
  for (int i = 0; i < 3000; ++i) model.Step(RotorCommands{cmd}, kDt, &s);
  EXPECT_NEAR(s.rotor_speed_radps(0), 838.0, 1e-6);
  EXPECT_LE(s.rotor_speed_radps.maxCoeff(), 838.0);
  EXPECT_NEAR(s.rotor_speed_radps(3), 0.0, 1e-6);
  EXPECT_TRUE(AllFinite(s));
}

TEST(DynamicsModel, RestsOnTheFloorWithoutSinking) {
  const QuadModel model(QuadParamsByName("cf2x", kAssets));
  const double zc = model.params().contact_height_m;
  QuadState s = model.RestingState(0.5, 0.5, 0.3);
  // Motors at 60 % of hover thrust: not enough to lift.
  const RotorCommands weak{model.hover_speed_radps() * std::sqrt(0.6)};
  for (int i = 0; i < 3000; ++i) {
    model.Step(weak, kDt, &s);
    ASSERT_GE(s.p_WB.z(), zc);
  }
  EXPECT_DOUBLE_EQ(s.p_WB.z(), zc);
  EXPECT_EQ(s.v_WB_W.norm(), 0.0);
  EXPECT_TRUE(model.OnFloor(s));
  // Dropped from 1 m, tilted and spinning: lands, seated level, yaw kept, never below the floor.
  s = model.HoverState({0, 0, 1.0}, 0.0);
  s.q_WB = Eigen::Quaterniond(RotationFromEulerZyx({0.2, 0.1, 1.2}));
  s.w_WB_B = {0.5, -0.5, 1.0};
  for (int i = 0; i < 3000; ++i) {
    model.Step(Off(4), kDt, &s);
    ASSERT_GE(s.p_WB.z(), zc);
    ASSERT_TRUE(AllFinite(s));
  }
  EXPECT_DOUBLE_EQ(s.p_WB.z(), zc);
  EXPECT_EQ(s.v_WB_W.norm(), 0.0);
  EXPECT_EQ(s.w_WB_B.norm(), 0.0);
  const EulerZyx e = EulerZyxFromRotation(s.q_WB.toRotationMatrix());
  EXPECT_NEAR(e.roll, 0.0, 1e-12);
  EXPECT_NEAR(e.pitch, 0.0, 1e-12);
}

TEST(DynamicsModel, TakesOffWhenThrustExceedsWeight) {
  const QuadModel model(QuadParamsByName("cf2x", kAssets));
  const double zc = model.params().contact_height_m, g = model.params().gravity_mps2;
  QuadState s = model.RestingState(0, 0, 0);
  // 1.44 x hover thrust: once the motors are up to speed the craft climbs at 0.44 g.
  const RotorCommands strong{model.hover_speed_radps() * 1.2};
  for (int i = 0; i < 1000; ++i) model.Step(strong, kDt, &s);
  EXPECT_FALSE(model.OnFloor(s));
  // Lower bound: the motors' 15 ms lag costs a little; upper bound: free 0.44 g for 1 s.
  EXPECT_GT(s.p_WB.z() - zc, 0.5 * 0.44 * g * 0.9 * 0.9);
  EXPECT_LT(s.p_WB.z() - zc, 0.5 * 0.44 * g * 1.0 * 1.0);
  EXPECT_LT(std::abs(s.p_WB.x()) + std::abs(s.p_WB.y()), 1e-9);
}

}  // namespace
}  // namespace qs
