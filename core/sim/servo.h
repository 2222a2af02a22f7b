// Servo model of one joint of the vergence rig's pan-tilt heads (DESIGN.md): a position command
// in, the true angle of the camera and the encoder reading out. Rate and acceleration limits, a
// first-order lag, travel limits, backlash between the motor and the camera mount, encoder
// quantisation and an encoder zero (offset) error.
//
// Units: rad, rad/s, rad/s^2, s. One joint, one angle: the frame is the joint's own axis
// (PanTiltHead in core/geometry/rigs.h); the angle is the pan or tilt angle of that head.
//
// Drake/PX4 style: ServoParams is const configuration, ServoState is the whole state, and
// StepServo is a pure function of (state, command, dt, params). One step, motor before the
// camera:
//   1. command: a non-finite command holds (it is replaced by the current motor angle, so the
//      motor brakes to rest as fast as the acceleration limit allows and stays); a finite one is
//      clamped to [min_angle_rad, max_angle_rad], as a servo clamps its goal to its angle limits.
//   2. lag: e = command - motor; the desired rate is the one that moves the motor, in this step,
//      where the continuous lag de/dt = -e/tau would: e (1 - exp(-dt/tau)) / dt. This is e/tau
//      for dt << tau and e/dt (reach the command in this step) for tau = 0; unlike the Euler rate
//      e/tau it never overshoots, even when dt > tau (a 30 Hz camera loop with tau = 20 ms).
//   3. |rate| <= max_rate_rad_s.
//   4. braking: |rate| <= the largest rate from which the motor, slowing by max_accel * dt per
//      step, still stops at the command (the discrete form of sqrt(2 max_accel |e|), exact for a
//      constant dt), so a step from rest settles without overshoot.
//   5. |rate - previous rate| <= max_accel_rad_s2 * dt. This limit wins over 3 and 4: when the
//      command jumps behind a fast-moving motor, the motor overshoots, as a real one would.
//   6. integrate motor += rate * dt (landing exactly on the command when the rate reaches it),
//      clamp to the travel limits and zero the rate of a motor forced past one. The command is
//      clamped and braked for, so only a state that was already too fast gets there.
//   7. backlash: the camera follows the motor with a dead band of total width b: it is pushed to
//      motor - b/2 or motor + b/2 when the motor leaves [camera - b/2, camera + b/2], and stays
//      otherwise.
// A large step is therefore rate- and acceleration-limited up to the end (time-optimal, and
// ending on the command exactly); the lag shapes the last part of small steps, where e/tau is
// below the braking rate (|e| < about 2 max_accel tau^2: 48 mrad for "14bit").
// MeasuredAngle = round((motor + offset_error) / step) * step: the encoder sits on the motor, so
// it sees neither the backlash nor the camera.
//
// ServoParams::Validate() and Profile() throw std::invalid_argument. StepServo never throws and
// only stores finite values when its state was finite.
#pragma once

#include <string>

#include "core/estimation/encoder_spec.h"

namespace qs {

// The in-class defaults are the "14bit" profile, the default rig (DESIGN.md).
struct ServoParams {
  // First-order lag of the position loop (s). 0: reaches the command within a step, subject to
  // the limits.
  double time_constant_s = 0.02;
  // |motor velocity| limit (rad/s), > 0; +inf: no limit.
  double max_rate_rad_s = 2.0 * 3.14159265358979323846;
  // |motor acceleration| limit (rad/s^2), > 0; +inf: no limit.
  double max_accel_rad_s2 = 60.0;
  // Quantisation step of the measured angle (rad); 0: no quantisation.
  double encoder_step_rad = 2.0 * 3.14159265358979323846 / 16384.0;
  // Total width of the dead band between the motor (where the encoder is) and the camera
  // mount (rad), >= 0.
  double backlash_rad = 0.0;
  // Encoder zero error (rad): measured = quantise(motor + offset_error).
  double offset_error_rad = 0.0;
  // Travel limits of the motor (rad), finite, min < max.
  double min_angle_rad = -3.14159265358979323846;
  double max_angle_rad = 3.14159265358979323846;

  // The named servo models of the heads:
  //   "14bit" (the default rig): a hobby-size digital servo with a 14-bit magnetic encoder
  //     (AS5048-class) on its output shaft: 16384 steps per turn, 0.38 mrad. tau 20 ms,
  //     2 pi rad/s (60 rpm) and 60 rad/s^2 (full speed in 0.1 s) are round numbers for that
  //     class of servo turning a webcam, not measurements. No backlash: the default rig is the
  //     idealised one, "ax12" the one with gear play. Travel +-pi: one turn, no wrap.
  //   "ax12": Dynamixel AX-12A, like the paper's heads. Its position is 10 bits over 300 deg
  //     (ROBOTIS e-manual: resolution 0.29 deg, positions 0..1023): step 300 deg / 1024,
  //     5.11 mrad, as DESIGN.md states it (300 deg / 1023 would be 0.2933 deg, not 0.2930).
  //     Rate: the no-load speed at 12 V is 59 rpm = 59 * 2 pi / 60 = 6.18 rad/s (5.9 rad/s
  //     would be 56 rpm); a webcam is close to no load. The AX-12A has no acceleration
  //     setting: 40 rad/s^2 (full speed in 0.15 s) and tau 30 ms stand for its soft
  //     proportional ("compliance") position loop; they are assumptions, not datasheet values.
  //     Backlash 0.3 deg: ROBOTIS states none for the AX series; this is about one encoder
  //     step, typical of a small plastic spur gear train. Travel +-150 deg: the 300 deg
  //     working range, centred on the middle position.
  //   "ideal": no lag, no rate or acceleration limit, no quantisation, no backlash: the motor
  //     and the camera are at the (travel-clamped) command after every step. Travel +-pi.
  // Offset error is 0 in every profile: it is a per-unit calibration error, set by the caller.
  // Throws std::invalid_argument naming the valid profiles for any other name.
  static ServoParams Profile(const std::string& name);

  // Throws std::invalid_argument("<prefix>field: expected ...") for the first bad field (NaN,
  // out of range, min_angle_rad >= max_angle_rad).
  void Validate(const std::string& prefix = "") const;

  // What the estimators know of this joint's sensing (the offset error itself is unknown to
  // them: offset_sigma_rad is 0 here, set it from the calibration's residual).
  EncoderSpec encoder() const { return EncoderSpec{encoder_step_rad, backlash_rad, 0.0}; }
};

struct ServoState {
  double motor_rad = 0.0;         // angle of the motor / output horn (what the encoder sees)
  double motor_rate_rad_s = 0.0;  // rate used over the last step
  double camera_rad = 0.0;        // true angle of the camera after the backlash
};

// One step of dt_s. Precondition (a bug otherwise): dt_s > 0 and finite; it asserts in debug
// builds and returns s unchanged in release builds. params are assumed valid (Validate()).
ServoState StepServo(const ServoState& s, double command_rad, double dt_s, const ServoParams& p);

// The encoder reading: round((motor + offset_error) / step) * step, or motor + offset_error
// when the step is 0. Halves round away from zero.
double MeasuredAngle(const ServoState& s, const ServoParams& p);

// A servo at rest at angle_rad, with the camera centred in the dead band (motor = camera).
ServoState ServoAt(double angle_rad);

}  // namespace qs
