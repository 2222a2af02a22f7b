#include "core/sim/servo.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Rounding accumulated in the motor angle over many steps; a step that passes the command by
// less than this is not an overshoot. Far below any encoder step.
constexpr double kRoundoffRad = 1e-12;

double Deg(double deg) {
  return deg * kPi / 180.0;
}

void Require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument(field + ": expected " + expected);
}

// The largest rate (>= 0) at which the motor may move over this step, error_rad >= 0 away from
// the command, and still stop there slowing by accel * dt per step. After a step at rate w the
// motor can still cover, braking, dt * sum_j max(w - j a dt, 0); with w in [m a dt, (m+1) a dt)
// the whole distance, this step included, is dt ((m+1) w - a dt m (m+1) / 2). Setting it equal
// to the error gives w; m is the largest integer with a dt^2 m (m+1) / 2 <= error. w is
// continuous in the error, so an m off by one from rounding changes nothing. m = 0 is "reach the
// command in this step": w = error / dt. The continuous sqrt(2 a e) would overshoot by up to
// a dt^2 / 8.
double BrakingRate(double error_rad, double accel, double dt) {
  const double q = error_rad / (accel * dt * dt);
  if (!std::isfinite(q)) return error_rad > 0 ? kInf : 0.0;  // a dt^2 underflows: no bound
  const double m = std::floor(0.5 * (std::sqrt(1.0 + 8.0 * q) - 1.0));
  if (m <= 0.0) return error_rad / dt;
  return error_rad / ((m + 1.0) * dt) + 0.5 * accel * dt * m;
}

}  // namespace

ServoParams ServoParams::Profile(const std::string& name) {
  ServoParams p;  // the in-class defaults are "14bit"
  if (name == "14bit") {
    p.time_constant_s = 0.02;
    p.max_rate_rad_s = 2.0 * kPi;
    p.max_accel_rad_s2 = 60.0;
    p.min_angle_rad = -kPi;
    p.max_angle_rad = kPi;
  } else if (name == "ax12") {
    p.time_constant_s = 0.03;
    p.max_rate_rad_s = 59.0 * 2.0 * kPi / 60.0;
    p.max_accel_rad_s2 = 40.0;
    p.min_angle_rad = Deg(-150.0);
    p.max_angle_rad = Deg(150.0);
  } else if (name == "ideal") {
    p.time_constant_s = 0.0;
    p.max_rate_rad_s = kInf;
    p.max_accel_rad_s2 = kInf;
    p.min_angle_rad = -kPi;
    p.max_angle_rad = kPi;
  } else {
    throw std::invalid_argument("unknown servo profile \"" + name +
                                "\": expected one of 14bit, ax12, ideal");
  }
  // The encoder: one definition for the simulator and the estimators.
  const EncoderSpec encoder = EncoderSpec::Profile(name);
  p.encoder_step_rad = encoder.step_rad;
  p.backlash_rad = encoder.backlash_rad;
  p.offset_error_rad = 0.0;
  return p;
}

void ServoParams::Validate(const std::string& prefix) const {
  Require(std::isfinite(time_constant_s) && time_constant_s >= 0, prefix + "time_constant_s",
          "a finite time constant >= 0 s");
  Require(max_rate_rad_s > 0, prefix + "max_rate_rad_s", "a rate limit > 0 rad/s (inf: none)");
  Require(max_accel_rad_s2 > 0, prefix + "max_accel_rad_s2",
          "an acceleration limit > 0 rad/s^2 (inf: none)");
  Require(std::isfinite(encoder_step_rad) && encoder_step_rad >= 0, prefix + "encoder_step_rad",
          "a finite encoder step >= 0 rad (0: none)");
  Require(std::isfinite(backlash_rad) && backlash_rad >= 0, prefix + "backlash_rad",
          "a finite backlash >= 0 rad");
  Require(std::isfinite(offset_error_rad), prefix + "offset_error_rad", "a finite offset (rad)");
  Require(std::isfinite(min_angle_rad), prefix + "min_angle_rad", "a finite travel limit (rad)");
  Require(std::isfinite(max_angle_rad), prefix + "max_angle_rad", "a finite travel limit (rad)");
  Require(min_angle_rad < max_angle_rad, prefix + "min_angle_rad", "min_angle_rad < max_angle_rad");
}

ServoState StepServo(const ServoState& s, double command_rad, double dt_s, const ServoParams& p) {
  assert(dt_s > 0 && std::isfinite(dt_s));
  if (!(dt_s > 0) || !std::isfinite(dt_s)) return s;

  const double x = s.motor_rad;
  const double v0 = s.motor_rate_rad_s;
  const double command = std::isfinite(command_rad)
                             ? std::clamp(command_rad, p.min_angle_rad, p.max_angle_rad)
                             : x;  // hold: brake to rest where the motor is
  const double e = command - x;
  const double v_reach = e / dt_s;  // lands on the command in this step

  // Lag, rate limit, braking (see the header), then the acceleration limit.
  double v = p.time_constant_s > 0 ? -std::expm1(-dt_s / p.time_constant_s) * v_reach : v_reach;
  v = std::clamp(v, -p.max_rate_rad_s, p.max_rate_rad_s);
  if (std::isfinite(p.max_accel_rad_s2)) {
    const double w = BrakingRate(std::abs(e), p.max_accel_rad_s2, dt_s);
    v = std::clamp(v, -w, w);
    const double dv = p.max_accel_rad_s2 * dt_s;
    v = std::clamp(v, v0 - dv, v0 + dv);
  }

  ServoState out;
  out.motor_rate_rad_s = v;
  out.motor_rad = x + v * dt_s;
  const bool towards = (v > 0 && e > 0) || (v < 0 && e < 0);
  if (towards && std::abs(v) * dt_s <= std::abs(e) + kRoundoffRad) {
    // Not forced past the command by the acceleration limit (braking at the limit ends on the
    // command exactly, up to the rounding of e): the rate that reaches the command lands on it,
    // and rounding never carries the motor across it.
    if (std::abs(v) >= std::abs(v_reach) || (command - out.motor_rad) * e < 0) {
      out.motor_rad = command;
    }
  }
  // Only a motor forced past a travel limit hits it and stops; one that lands on it (up to
  // rounding) keeps its rate, which is then small enough to stop in the next step.
  if (out.motor_rad > p.max_angle_rad) {
    if (out.motor_rad > p.max_angle_rad + kRoundoffRad) {
      out.motor_rate_rad_s = std::min(out.motor_rate_rad_s, 0.0);
    }
    out.motor_rad = p.max_angle_rad;
  } else if (out.motor_rad < p.min_angle_rad) {
    if (out.motor_rad < p.min_angle_rad - kRoundoffRad) {
      out.motor_rate_rad_s = std::max(out.motor_rate_rad_s, 0.0);
    }
    out.motor_rad = p.min_angle_rad;
  }

  const double half_band = 0.5 * p.backlash_rad;
  out.camera_rad = s.camera_rad;
  if (out.motor_rad - out.camera_rad > half_band) {
    out.camera_rad = out.motor_rad - half_band;
  } else if (out.motor_rad - out.camera_rad < -half_band) {
    out.camera_rad = out.motor_rad + half_band;
  }
  return out;
}

double MeasuredAngle(const ServoState& s, const ServoParams& p) {
  const double angle = s.motor_rad + p.offset_error_rad;
  if (!(p.encoder_step_rad > 0)) return angle;
  return std::round(angle / p.encoder_step_rad) * p.encoder_step_rad;
}

ServoState ServoAt(double angle_rad) {
  ServoState s;
  s.motor_rad = angle_rad;
  s.camera_rad = angle_rad;
  return s;
}

}  // namespace qs
