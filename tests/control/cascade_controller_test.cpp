#include "core/control/cascade_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "core/dynamics/quad_model.h"
#include "core/geometry/rotation.h"
#include "tests/control/control_test_util.h"

namespace qs {
namespace {

constexpr double kDt = 1e-3;
const std::string kAssets = std::string(QS_SOURCE_DIR) + "/assets";

struct Trace {
  std::vector<double> x, y, z;
  QuadState final;
};

Trace Fly(const QuadModel& model, const CascadeController& ctl, QuadState s,
          const FlightCommand& cmd, double seconds, CascadeState* cs) {
  Trace t;
  const int n = static_cast<int>(std::lround(seconds / kDt));
  for (int i = 0; i < n; ++i) {
    const ControlOutput out = ctl.Step(NavFromQuadState(s), cmd, kDt, cs);
    model.Step(out.commands, kDt, &s);
    t.x.push_back(s.p_WB.x());
    t.y.push_back(s.p_WB.y());
    t.z.push_back(s.p_WB.z());
  }
  t.final = s;
  return t;
}

// Step responses of the cascade on each vehicle (same closed-loop gains). The position and
// velocity loops alone are s^2 + k_vel s + k_vel k_pos: for x (k_pos 1.5, k_vel 3) wn = 2.1 rad/s,
// zeta = 0.71, i.e. about 4 % overshoot and a 10-90 % rise near 1 s; the inner loops and motor lag
// add a little. Bounds: rise 0.6-1.6 s, overshoot < 12 %, 2 % settling < 4 s.
TEST(ControlCascade, StepResponseWithinBounds) {
  for (const char* name : {"paper", "cf2x", "hummingbird", "asymmetric_quadrotor"}) {
    const QuadParams p = QuadParamsByName(name, kAssets);
    const QuadModel model(p);
    const CascadeController ctl(p);
    CascadeState cs;
    cs.phase = FlightPhase::kFlying;
    FlightCommand cmd;
    cmd.setpoint.p_W = {1.0, 0.0, 1.0};
    const Trace tx = Fly(model, ctl, model.HoverState({0, 0, 1}, 0.0), cmd, 8.0, &cs);
    const testing_util::StepMetrics mx = testing_util::Measure(tx.x, 0.0, 1.0, kDt);
    double max_z_dev = 0.0;
    for (double z : tx.z) max_z_dev = std::max(max_z_dev, std::abs(z - 1.0));

    CascadeState cz;
    cz.phase = FlightPhase::kFlying;
    cmd.setpoint.p_W = {0.0, 0.0, 1.5};
    const Trace tz = Fly(model, ctl, model.HoverState({0, 0, 1}, 0.0), cmd, 8.0, &cz);
    const testing_util::StepMetrics mz = testing_util::Measure(tz.z, 1.0, 1.5, kDt);
    std::printf(
        "%-22s x step 1 m: rise %.2f s, overshoot %.1f %%, settling %.2f s, |z dev| %.3f m; "
        "z step 0.5 m: rise %.2f s, overshoot %.1f %%, settling %.2f s\n",
        name, mx.rise_s, 100 * mx.overshoot, mx.settling_s, max_z_dev, mz.rise_s,
        100 * mz.overshoot, mz.settling_s);
    EXPECT_GT(mx.rise_s, 0.6) << name;
    EXPECT_LT(mx.rise_s, 1.6) << name;
    EXPECT_LT(mx.overshoot, 0.12) << name;
    EXPECT_LT(mx.settling_s, 4.0) << name;
    EXPECT_LT(max_z_dev, 0.05) << name;
    EXPECT_GT(mz.rise_s, 0.4) << name;
    EXPECT_LT(mz.rise_s, 1.6) << name;
    EXPECT_LT(mz.overshoot, 0.12) << name;
    EXPECT_LT(mz.settling_s, 4.0) << name;
    EXPECT_NEAR(tx.final.p_WB.x(), 1.0, 0.005) << name;
    EXPECT_NEAR(tz.final.p_WB.z(), 1.5, 0.005) << name;
  }
}

TEST(ControlCascade, TakesOffFliesAndLands) {
  const QuadParams p = QuadParamsByName("cf2x", kAssets);
  const QuadModel model(p);
  const CascadeController ctl(p);
  CascadeState cs;
  FlightCommand cmd;
  cmd.mode = FlightMode::kFly;
  cmd.setpoint.p_W = {0.0, 0.0, 1.0};
  cmd.setpoint.yaw_rad = 0.5;
  Trace t = Fly(model, ctl, model.RestingState(0, 0, 0), cmd, 6.0, &cs);
  EXPECT_EQ(cs.phase, FlightPhase::kFlying);
  EXPECT_NEAR(t.final.p_WB.z(), 1.0, 0.01);
  EXPECT_NEAR(EulerZyxFromRotation(t.final.q_WB.toRotationMatrix()).yaw, 0.5, 0.01);
  // The climb follows the take-off ramp: it is not a jump.
  double max_z = 0.0;
  for (double z : t.z) max_z = std::max(max_z, z);
  EXPECT_LT(max_z, 1.1);
  EXPECT_GT(t.z[1000], 0.3);  // climbing at 0.6 m/s after 1 s
  EXPECT_LT(t.z[1000], 0.8);

  cmd.mode = FlightMode::kLand;
  t = Fly(model, ctl, t.final, cmd, 6.0, &cs);
  EXPECT_EQ(cs.phase, FlightPhase::kLanded);
  EXPECT_DOUBLE_EQ(t.final.p_WB.z(), p.contact_height_m);
  EXPECT_TRUE(model.OnFloor(t.final));
  const ControlOutput idle = ctl.Step(NavFromQuadState(t.final), cmd, kDt, &cs);
  EXPECT_EQ(idle.commands.speed_radps.norm(), 0.0);
}

TEST(ControlCascade, IntegratorsRemoveAModelMismatch) {
  // Plant 15 % heavier than the controller believes, with its centre of mass 5 mm off in x.
  QuadParams truth = QuadParamsByName("hummingbird", kAssets);
  const CascadeController ctl(truth);
  truth.mass_kg *= 1.15;
  for (RotorParams& r : truth.rotors) r.p_BR.x() -= 0.005;
  const QuadModel model(truth);
  CascadeState cs;
  cs.phase = FlightPhase::kFlying;
  FlightCommand cmd;
  cmd.setpoint.p_W = {0.0, 0.0, 1.0};
  const Trace t = Fly(model, ctl, model.HoverState({0, 0, 1}, 0.0), cmd, 15.0, &cs);
  EXPECT_NEAR(t.final.p_WB.z(), 1.0, 0.005);
  EXPECT_NEAR(t.final.p_WB.x(), 0.0, 0.005);
  EXPECT_TRUE(cs.vel_integral_mps2.allFinite());
  EXPECT_GT(cs.vel_integral_mps2.z(), 1.0);  // it is the integrator that carries the extra weight
}

TEST(ControlCascade, GarbageInputNeverReachesTheState) {
  const QuadParams p = QuadParamsByName("paper", kAssets);
  const CascadeController ctl(p);
  CascadeState cs;
  cs.phase = FlightPhase::kFlying;
  NavState nav;
  nav.p_WB = {0, 0, 1};
  nav.v_WB_W.x() = std::nan("");
  FlightCommand cmd;
  cmd.setpoint.p_W = {0, 0, 1};
  const ControlOutput out = ctl.Step(nav, cmd, kDt, &cs);
  EXPECT_FALSE(out.input_ok);
  EXPECT_TRUE(out.commands.speed_radps.allFinite());
  EXPECT_NEAR(out.wrench(0), p.mass_kg * p.gravity_mps2, 1e-9);
  nav.v_WB_W.setZero();
  cmd.setpoint.p_W.x() = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 10; ++i) ctl.Step(nav, cmd, std::nan(""), &cs);
  ctl.Step(nav, cmd, kDt, &cs);
  EXPECT_TRUE(cs.vel_integral_mps2.allFinite());
  EXPECT_TRUE(cs.rate_integral_radps2.allFinite());
}

TEST(ControlCascade, RejectsBadGainsNamingTheField) {
  CascadeGains g;
  g.k_vel.y() = -1.0;
  try {
    CascadeController ctl(QuadParamsByName("paper", kAssets), g);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CascadeGains.k_vel[1]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace qs
