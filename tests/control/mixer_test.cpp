#include "core/control/mixer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

namespace qs {
namespace {

const std::string kAssets = std::string(QS_SOURCE_DIR) + "/assets";

TEST(ControlMixer, RoundTripReproducesFeasibleWrenches) {
  std::mt19937 rng(5);
  for (const char* name : {"paper", "cf2x", "hummingbird", "asymmetric_quadrotor"}) {
    const QuadParams p = QuadParamsByName(name, kAssets);
    const Mixer mixer(p);
    const double mg = p.mass_kg * p.gravity_mps2;
    // Torques a few percent of the hover thrust times the arm: feasible around hover.
    const double arm = p.rotors[0].p_BR.head<2>().norm();
    std::uniform_real_distribution<double> thrust(0.7 * mg, 1.3 * mg),
        tau(-0.03 * mg * arm, 0.03 * mg * arm), yaw(-0.02, 0.02);
    for (int i = 0; i < 200; ++i) {
      const double yaw_max = 0.2 * mg * p.rotors[0].drag_coeff / p.rotors[0].thrust_coeff;
      const Eigen::Vector4d w(thrust(rng), tau(rng), tau(rng), yaw(rng) / 0.02 * yaw_max);
      const MixerOutput out = mixer.Mix(w);
      EXPECT_FALSE(out.saturated) << name << " " << w.transpose();
      EXPECT_LT((out.wrench - w).cwiseAbs().maxCoeff(), 1e-9 * mg) << name;
      // And through the model's own allocation: the commanded speeds give the wrench.
      EXPECT_LT((AllocationMatrix(p) * out.commands.speed_radps.cwiseAbs2() - w).norm(), 1e-9 * mg);
    }
  }
}

TEST(ControlMixer, SaturationKeepsThrustThenRollPitchThenYaw) {
  const QuadParams p = QuadParamsByName("cf2x", kAssets);
  const Mixer mixer(p);
  const double mg = p.mass_kg * p.gravity_mps2;
  // A roll torque far beyond what the rotors can give at hover thrust.
  const MixerOutput roll = mixer.Mix(Eigen::Vector4d(mg, 1.0, 0.0, 0.0));
  EXPECT_TRUE(roll.saturated);
  EXPECT_NEAR(roll.wrench(0), mg, 1e-9);  // thrust kept
  EXPECT_GT(roll.wrench(1), 0.0);         // right sign, reduced
  EXPECT_LT(roll.roll_pitch_scale, 1.0);
  EXPECT_NEAR(roll.wrench(2), 0.0, 1e-12);
  for (int i = 0; i < 4; ++i)
    EXPECT_LE(roll.commands.speed_radps(i), p.rotors[0].max_speed_radps + 1e-9);
  // The delivered roll torque is the largest possible: one rotor pair at a bound.
  const bool at_bound =
      (roll.commands.speed_radps.array() >= p.rotors[0].max_speed_radps - 1e-6).any() ||
      (roll.commands.speed_radps.array() <= p.rotors[0].min_speed_radps + 1e-6).any();
  EXPECT_TRUE(at_bound);

  // Feasible roll plus an impossible yaw: roll delivered in full, yaw scaled down.
  const double small_roll = 1e-3;
  const MixerOutput yaw = mixer.Mix(Eigen::Vector4d(mg, small_roll, 0.0, 1.0));
  EXPECT_NEAR(yaw.wrench(0), mg, 1e-9);
  EXPECT_NEAR(yaw.wrench(1), small_roll, 1e-12);
  EXPECT_DOUBLE_EQ(yaw.roll_pitch_scale, 1.0);
  EXPECT_LT(yaw.yaw_scale, 1.0);
  EXPECT_GT(yaw.wrench(3), 0.0);

  // Thrust beyond the maximum: clamped to the maximum, torques given up rather than thrust.
  const MixerOutput high = mixer.Mix(Eigen::Vector4d(10 * mg, 1e-4, 0.0, 0.0));
  EXPECT_TRUE(high.thrust_clamped);
  EXPECT_NEAR(high.wrench(0), mixer.max_thrust_N(), 1e-9);
  EXPECT_NEAR(mixer.max_thrust_N(), 2.25 * mg, 1e-6 * mg);  // cf2x thrust-to-weight
  // Garbage in: treated as zero, speeds stay finite.
  const MixerOutput nan = mixer.Mix(Eigen::Vector4d(std::nan(""), 0, 0, 0));
  EXPECT_TRUE(nan.commands.speed_radps.allFinite());
  EXPECT_EQ(nan.wrench(0), 0.0);
}

}  // namespace
}  // namespace qs
