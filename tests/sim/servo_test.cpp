#include "core/sim/servo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

double Deg(double deg) {
  return deg * kPi / 180.0;
}

bool IsFinite(const ServoState& s) {
  return std::isfinite(s.motor_rad) && std::isfinite(s.motor_rate_rad_s) &&
         std::isfinite(s.camera_rad);
}

// Shortest time to move distance_rad from rest under the rate and acceleration limits (no
// stop at the end): no servo within its limits gets there sooner. A discrete servo, whose rate
// changes at the start of each step, may be one step ahead.
double TimeOptimalFromRest(double distance_rad, double max_rate, double max_accel) {
  if (!std::isfinite(max_rate) || !std::isfinite(max_accel)) return 0.0;
  const double accel_distance = 0.5 * max_rate * max_rate / max_accel;
  if (distance_rad > accel_distance) {
    return (distance_rad - accel_distance) / max_rate + max_rate / max_accel;
  }
  return std::sqrt(2.0 * distance_rad / max_accel);
}

struct StepResponse {
  double halfway_s = kInf;   // first time the motor is half-way to the command
  double settle_s = kInf;    // from then on |motor - command| <= tolerance
  double overshoot_rad = 0;  // largest excursion of the motor past the command
  bool monotone = true;      // the motor never moved away from the command
};

StepResponse RunStep(const ServoParams& p, double from_rad, double to_rad, double dt_s,
                     double duration_s, double tolerance_rad) {
  StepResponse r;
  ServoState s = ServoAt(from_rad);
  const double direction = to_rad > from_rad ? 1.0 : -1.0;
  const int n = static_cast<int>(std::ceil(duration_s / dt_s));
  for (int k = 1; k <= n; ++k) {
    const ServoState next = StepServo(s, to_rad, dt_s, p);
    r.overshoot_rad = std::max(r.overshoot_rad, direction * (next.motor_rad - to_rad));
    if (direction * (next.motor_rad - s.motor_rad) < 0) r.monotone = false;
    if (!std::isfinite(r.halfway_s) &&
        std::abs(next.motor_rad - from_rad) >= 0.5 * std::abs(to_rad - from_rad)) {
      r.halfway_s = k * dt_s;
    }
    if (std::abs(next.motor_rad - to_rad) > tolerance_rad) {
      r.settle_s = kInf;
    } else if (!std::isfinite(r.settle_s)) {
      r.settle_s = k * dt_s;
    }
    s = next;
  }
  return r;
}

TEST(ServoProfile, DefaultsAreThe14bitProfileAndEveryProfileIsValid) {
  const ServoParams d;
  const ServoParams p = ServoParams::Profile("14bit");
  EXPECT_EQ(p.time_constant_s, d.time_constant_s);
  EXPECT_EQ(p.max_rate_rad_s, d.max_rate_rad_s);
  EXPECT_EQ(p.max_accel_rad_s2, d.max_accel_rad_s2);
  EXPECT_EQ(p.encoder_step_rad, d.encoder_step_rad);
  EXPECT_EQ(p.backlash_rad, d.backlash_rad);
  EXPECT_EQ(p.offset_error_rad, d.offset_error_rad);
  EXPECT_EQ(p.min_angle_rad, d.min_angle_rad);
  EXPECT_EQ(p.max_angle_rad, d.max_angle_rad);
  EXPECT_DOUBLE_EQ(p.encoder_step_rad * 16384, 2 * kPi);
  for (const char* name : {"14bit", "ax12", "ideal"}) {
    EXPECT_NO_THROW(ServoParams::Profile(name).Validate()) << name;
  }
}

TEST(ServoProfile, Ax12MatchesTheDynamixelAx12a) {
  const ServoParams p = ServoParams::Profile("ax12");
  EXPECT_NEAR(p.encoder_step_rad * 1024, Deg(300), 1e-15);      // 1024 steps over 300 deg
  EXPECT_NEAR(p.max_rate_rad_s * 60 / (2 * kPi), 59.0, 1e-12);  // no-load 59 rpm at 12 V
  EXPECT_NEAR(p.backlash_rad, Deg(0.3), 1e-15);
  EXPECT_NEAR(p.min_angle_rad, Deg(-150), 1e-15);
  EXPECT_NEAR(p.max_angle_rad, Deg(150), 1e-15);
  EXPECT_EQ(p.time_constant_s, 0.03);
  EXPECT_EQ(p.max_accel_rad_s2, 40.0);
  const ServoParams ideal = ServoParams::Profile("ideal");
  EXPECT_EQ(ideal.time_constant_s, 0.0);
  EXPECT_EQ(ideal.max_rate_rad_s, kInf);
  EXPECT_EQ(ideal.max_accel_rad_s2, kInf);
  EXPECT_EQ(ideal.encoder_step_rad, 0.0);
  EXPECT_EQ(ideal.backlash_rad, 0.0);
}

TEST(ServoProfile, UnknownNameThrowsNamingTheValidOnes) {
  try {
    ServoParams::Profile("nope");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const char* word : {"nope", "14bit", "ax12", "ideal"}) {
      EXPECT_NE(what.find(word), std::string::npos) << what;
    }
  }
  EXPECT_THROW(ServoParams::Profile("AX12"), std::invalid_argument);
  EXPECT_THROW(ServoParams::Profile(""), std::invalid_argument);
}

TEST(ServoParams, ValidateNamesTheFirstBadField) {
  struct Case {
    std::string field;
    std::function<void(ServoParams&)> spoil;
  };
  const std::vector<Case> cases = {
      {"time_constant_s", [](ServoParams& p) { p.time_constant_s = -0.01; }},
      {"time_constant_s", [](ServoParams& p) { p.time_constant_s = kNaN; }},
      {"time_constant_s", [](ServoParams& p) { p.time_constant_s = kInf; }},
      {"max_rate_rad_s", [](ServoParams& p) { p.max_rate_rad_s = 0; }},
      {"max_rate_rad_s", [](ServoParams& p) { p.max_rate_rad_s = kNaN; }},
      {"max_accel_rad_s2", [](ServoParams& p) { p.max_accel_rad_s2 = -40; }},
      {"max_accel_rad_s2", [](ServoParams& p) { p.max_accel_rad_s2 = kNaN; }},
      {"encoder_step_rad", [](ServoParams& p) { p.encoder_step_rad = -1e-3; }},
      {"encoder_step_rad", [](ServoParams& p) { p.encoder_step_rad = kInf; }},
      {"backlash_rad", [](ServoParams& p) { p.backlash_rad = -1e-3; }},
      {"backlash_rad", [](ServoParams& p) { p.backlash_rad = kNaN; }},
      {"offset_error_rad", [](ServoParams& p) { p.offset_error_rad = kNaN; }},
      {"min_angle_rad", [](ServoParams& p) { p.min_angle_rad = -kInf; }},
      {"max_angle_rad", [](ServoParams& p) { p.max_angle_rad = kNaN; }},
      {"min_angle_rad", [](ServoParams& p) { p.min_angle_rad = p.max_angle_rad = 1.0; }},
      {"min_angle_rad", [](ServoParams& p) { p.min_angle_rad = 3.0; }},
  };
  for (const Case& c : cases) {
    ServoParams p = ServoParams::Profile("ax12");
    c.spoil(p);
    try {
      p.Validate("vergence.head1.pan.");
      ADD_FAILURE() << "accepted a bad " << c.field;
    } catch (const std::invalid_argument& e) {
      const std::string expected = "vergence.head1.pan." + c.field + ": expected ";
      EXPECT_EQ(std::string(e.what()).rfind(expected, 0), 0u) << e.what();
    }
  }
  // Unlimited rate and acceleration, a negative offset and no backlash are all valid.
  ServoParams p = ServoParams::Profile("ideal");
  p.offset_error_rad = -0.02;
  EXPECT_NO_THROW(p.Validate());
}

TEST(ServoStep, StepResponseSettlesInTheStatedTimeWithoutOvershoot) {
  // Settling to 0.1 mrad (below one step of either encoder), at a 1 kHz dynamics rate and at a
  // 30 Hz camera rate (dt longer than either time constant). A 1 rad step is limited by the rate
  // and the acceleration (time-optimal: 0.264 s for "14bit", 0.316 s for "ax12"); a 0.01 rad step
  // by the lag (tau ln(100) = 0.092 s and 0.138 s). The ideal servo settles in its first step.
  struct Case {
    const char* profile;
    double large_step_bound_s, small_step_bound_s;
  };
  const double tolerance = 1e-4;
  for (const Case& c : {Case{"14bit", 0.3, 0.12}, Case{"ax12", 0.35, 0.2}, Case{"ideal", 0, 0}}) {
    const ServoParams p = ServoParams::Profile(c.profile);
    for (const double dt : {1e-3, 1.0 / 30.0}) {
      for (const auto& [from, to] : {std::pair{0.0, 1.0}, std::pair{0.3, -0.7},
                                     std::pair{0.0, 0.01}, std::pair{-0.2, -0.21}}) {
        SCOPED_TRACE(std::string(c.profile) + " dt " + std::to_string(dt) + " from " +
                     std::to_string(from) + " to " + std::to_string(to));
        const StepResponse r = RunStep(p, from, to, dt, 2.0, tolerance);
        EXPECT_EQ(r.overshoot_rad, 0.0);
        EXPECT_TRUE(r.monotone);
        const double bound =
            std::abs(to - from) > 0.5 ? c.large_step_bound_s : c.small_step_bound_s;
        // Within the stated time, rounded up to whole steps ...
        EXPECT_LE(r.settle_s, std::ceil(std::max(bound, dt) / dt - 1e-9) * dt + 1e-12);
        // ... and no sooner than the limits allow.
        EXPECT_GE(r.halfway_s + dt, TimeOptimalFromRest(0.5 * std::abs(to - from), p.max_rate_rad_s,
                                                        p.max_accel_rad_s2));
      }
    }
  }
}

TEST(ServoStep, LagMatchesTheContinuousFirstOrderSolution) {
  ServoParams p = ServoParams::Profile("ideal");
  p.time_constant_s = 0.05;
  for (const double dt : {1e-3, 0.1}) {  // 0.1 s: two time constants per step
    ServoState s = ServoAt(0.0);
    for (int k = 1; k <= 30; ++k) {
      s = StepServo(s, 1.0, dt, p);
      EXPECT_NEAR(s.motor_rad, 1.0 - std::exp(-k * dt / p.time_constant_s), 1e-12)
          << "dt " << dt << " step " << k;
    }
  }
}

TEST(ServoStep, RateAndAccelerationLimitsHoldOverRandomCommands) {
  for (const char* profile : {"14bit", "ax12"}) {
    const ServoParams p = ServoParams::Profile(profile);
    for (const double dt : {1e-3, 1.0 / 30.0}) {
      SCOPED_TRACE(std::string(profile) + " dt " + std::to_string(dt));
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> angle(-4.0, 4.0);  // beyond the travel, too
      std::uniform_int_distribution<int> hold_steps(1, static_cast<int>(0.4 / dt));
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      ServoState s = ServoAt(0.0);
      double command = 0.0, max_rate_seen = 0.0, max_accel_seen = 0.0;
      int left = 0;
      const int n = static_cast<int>(200.0 / dt);
      for (int k = 0; k < n; ++k) {
        if (left-- <= 0) {
          command = unit(rng) < 0.05 ? kNaN : angle(rng);
          left = hold_steps(rng);
        }
        const ServoState next = StepServo(s, command, dt, p);
        ASSERT_TRUE(IsFinite(next)) << "step " << k;
        const double accel = std::abs(next.motor_rate_rad_s - s.motor_rate_rad_s) / dt;
        EXPECT_LE(std::abs(next.motor_rate_rad_s), p.max_rate_rad_s * (1 + 1e-12)) << k;
        EXPECT_LE(std::abs(next.motor_rad - s.motor_rad), p.max_rate_rad_s * dt * (1 + 1e-9)) << k;
        EXPECT_LE(accel, p.max_accel_rad_s2 * (1 + 1e-9)) << k;
        EXPECT_GE(next.motor_rad, p.min_angle_rad);
        EXPECT_LE(next.motor_rad, p.max_angle_rad);
        EXPECT_LE(std::abs(next.motor_rad - next.camera_rad), 0.5 * p.backlash_rad + 1e-12);
        max_rate_seen = std::max(max_rate_seen, std::abs(next.motor_rate_rad_s));
        max_accel_seen = std::max(max_accel_seen, accel);
        s = next;
        if (HasFailure()) return;
      }
      // The sequence drove the servo to both limits, so the checks above were tested.
      EXPECT_GT(max_rate_seen, 0.999 * p.max_rate_rad_s);
      EXPECT_GT(max_accel_seen, 0.999 * p.max_accel_rad_s2);
    }
  }
}

TEST(ServoEncoder, MeasuredIsAMultipleOfTheStepWithinHalfAStepOfMotorPlusOffset) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (const char* profile : {"14bit", "ax12"}) {
    ServoParams p = ServoParams::Profile(profile);
    p.offset_error_rad = 0.0123;
    const double step = p.encoder_step_rad;
    for (int i = 0; i < 2000; ++i) {
      ServoState s = ServoAt(angle(rng));
      s.camera_rad = s.motor_rad + 0.01;  // the encoder reads the motor, not the camera
      const double m = MeasuredAngle(s, p);
      const double counts = m / step;
      EXPECT_NEAR(counts, std::round(counts), 1e-9) << profile;
      EXPECT_LE(std::abs(m - (s.motor_rad + p.offset_error_rad)), 0.5 * step * (1 + 1e-12))
          << profile;
    }
    // An angle just past the middle of a step rounds up, just short of it rounds down.
    EXPECT_EQ(MeasuredAngle(ServoAt(10.6 * step - p.offset_error_rad), p), 11.0 * step);
    EXPECT_EQ(MeasuredAngle(ServoAt(10.4 * step - p.offset_error_rad), p), 10.0 * step);
  }
  ServoParams none = ServoParams::Profile("ideal");
  none.offset_error_rad = -0.002;
  EXPECT_EQ(MeasuredAngle(ServoAt(0.4567), none), 0.4567 - 0.002);
}

TEST(ServoBacklash, CameraLagsByHalfTheBandAfterAReversal) {
  const ServoParams p = ServoParams::Profile("ax12");
  const double b = p.backlash_rad, dt = 1e-3;
  ServoState s = ServoAt(0.0);
  for (int k = 0; k < 1500; ++k) s = StepServo(s, 0.5, dt, p);
  EXPECT_NEAR(s.motor_rad, 0.5, 1e-6);
  EXPECT_NEAR(s.motor_rad - s.camera_rad, 0.5 * b, 1e-12);  // dragged from behind

  const double motor_at_reversal = s.motor_rad, camera_at_reversal = s.camera_rad;
  bool crossed = false;
  for (int k = 0; k < 1500; ++k) {
    s = StepServo(s, -0.5, dt, p);
    if (s.motor_rad > motor_at_reversal - b) {
      // Crossing the dead band: the camera does not move at all.
      ASSERT_FALSE(crossed);
      EXPECT_EQ(s.camera_rad, camera_at_reversal) << "step " << k;
    } else {
      crossed = true;
      EXPECT_NEAR(s.camera_rad - s.motor_rad, 0.5 * b, 1e-12) << "step " << k;
    }
  }
  EXPECT_TRUE(crossed);
  EXPECT_NEAR(s.motor_rad, -0.5, 1e-6);
  EXPECT_NEAR(s.camera_rad, -0.5 + 0.5 * b, 1e-6);
  // The encoder sees the motor: the reading is b/2 away from the camera's true angle.
  EXPECT_NEAR(MeasuredAngle(s, p), s.motor_rad, 0.5 * p.encoder_step_rad);
}

TEST(ServoBacklash, ReversalSmallerThanTheBandDoesNotMoveTheCamera) {
  const ServoParams p = ServoParams::Profile("ax12");
  const double b = p.backlash_rad, dt = 1e-3;
  ServoState s = ServoAt(0.0);
  for (int k = 0; k < 1500; ++k) s = StepServo(s, 0.5, dt, p);
  const double camera0 = s.camera_rad;

  for (int k = 0; k < 1000; ++k) {
    s = StepServo(s, 0.5 - 0.8 * b, dt, p);
    EXPECT_EQ(s.camera_rad, camera0) << "step " << k;
  }
  EXPECT_NEAR(s.motor_rad, 0.5 - 0.8 * b, 1e-6);  // the motor did move back

  // Reversing by more than the band does move it, to motor + b/2.
  for (int k = 0; k < 1000; ++k) s = StepServo(s, 0.5 - 1.2 * b, dt, p);
  EXPECT_LT(s.camera_rad, camera0);
  EXPECT_NEAR(s.camera_rad, 0.5 - 1.2 * b + 0.5 * b, 1e-6);
}

TEST(ServoTravel, LimitsHoldAndStopTheMotor) {
  const double dt = 1e-3;
  for (const char* profile : {"14bit", "ax12", "ideal"}) {
    SCOPED_TRACE(profile);
    const ServoParams p = ServoParams::Profile(profile);
    for (const double side : {1.0, -1.0}) {
      const double limit = side > 0 ? p.max_angle_rad : p.min_angle_rad;
      // Commanded far past the limit: approaches it, never passes it.
      ServoState s = ServoAt(0.0);
      for (int k = 0; k < 4000; ++k) {
        s = StepServo(s, 10.0 * side, dt, p);
        ASSERT_LE(s.motor_rad, p.max_angle_rad);
        ASSERT_GE(s.motor_rad, p.min_angle_rad);
      }
      EXPECT_NEAR(s.motor_rad, limit, 1e-9);

      if (!std::isfinite(p.max_rate_rad_s)) continue;
      // Arriving at full speed too close to brake: stopped at the limit.
      s = ServoAt(limit - side * 0.01);
      s.motor_rate_rad_s = side * p.max_rate_rad_s;
      for (int k = 0; k < 100; ++k) {
        s = StepServo(s, 10.0 * side, dt, p);
        ASSERT_LE(s.motor_rad, p.max_angle_rad);
        ASSERT_GE(s.motor_rad, p.min_angle_rad);
      }
      EXPECT_EQ(s.motor_rad, limit);
      EXPECT_EQ(s.motor_rate_rad_s, 0.0);
    }
  }
}

TEST(ServoIdeal, TracksTheCommandExactly) {
  const ServoParams p = ServoParams::Profile("ideal");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  std::uniform_real_distribution<double> dt(1e-4, 0.1);
  ServoState s = ServoAt(0.0);
  for (int k = 0; k < 2000; ++k) {
    const double command = angle(rng);
    s = StepServo(s, command, dt(rng), p);
    ASSERT_EQ(s.motor_rad, command) << "step " << k;
    ASSERT_EQ(s.camera_rad, command);
    ASSERT_EQ(MeasuredAngle(s, p), command);
  }
  s = StepServo(s, 4.0, 1e-3, p);  // clamped to the travel
  EXPECT_EQ(s.motor_rad, p.max_angle_rad);
}

TEST(ServoStep, NonFiniteCommandHoldsWithAFiniteState) {
  const double dt = 1e-3;
  for (const double bad : {kNaN, kInf, -kInf}) {
    for (const char* profile : {"14bit", "ax12", "ideal"}) {
      SCOPED_TRACE(std::string(profile) + " command " + std::to_string(bad));
      const ServoParams p = ServoParams::Profile(profile);
      // At rest: nothing moves.
      const ServoState rest = ServoAt(0.2);
      const ServoState held = StepServo(rest, bad, dt, p);
      EXPECT_EQ(held.motor_rad, rest.motor_rad);
      EXPECT_EQ(held.motor_rate_rad_s, 0.0);
      EXPECT_EQ(held.camera_rad, rest.camera_rad);

      // Moving: brakes within the acceleration limit, comes to rest and stays there.
      ServoState s = ServoAt(0.0);
      for (int k = 0; k < 100; ++k) s = StepServo(s, 2.0, dt, p);
      const double rate0 = s.motor_rate_rad_s;
      if (std::isfinite(p.max_accel_rad_s2)) {
        ASSERT_GT(rate0, 1.0);
      }
      const int brake_steps =
          std::isfinite(p.max_accel_rad_s2)
              ? static_cast<int>(std::ceil(rate0 / (p.max_accel_rad_s2 * dt))) + 1
              : 1;
      for (int k = 0; k < brake_steps; ++k) {
        const ServoState next = StepServo(s, bad, dt, p);
        ASSERT_TRUE(IsFinite(next));
        EXPECT_LE(std::abs(next.motor_rate_rad_s - s.motor_rate_rad_s),
                  p.max_accel_rad_s2 * dt * (1 + 1e-9));
        s = next;
      }
      EXPECT_EQ(s.motor_rate_rad_s, 0.0);
      const ServoState stopped = s;
      for (int k = 0; k < 100; ++k) s = StepServo(s, bad, dt, p);
      EXPECT_TRUE(IsFinite(s));
      EXPECT_EQ(s.motor_rad, stopped.motor_rad);
      EXPECT_EQ(s.camera_rad, stopped.camera_rad);
    }
  }
}

}  // namespace
}  // namespace qs
