// EncoderSpec: what a height estimator must know of a pan-tilt head's joint sensing: the
// encoder's quantisation step, the gear backlash between the encoder and the camera, and the
// residual zero error left after calibration. It sets the joint-angle noise model of the
// vergence estimator (vergence.h). A simulated head takes it from its servo model
// (core/sim/servo.h, ServoParams::encoder()), a real one from its controller's identify reply
// or from the config's servo profile.
//
// Units: rad. Profile() throws std::invalid_argument naming the valid profiles.
#pragma once

#include <string>

namespace qs {

struct EncoderSpec {
  double step_rad = 0.0;          // quantisation step of a reading; 0: none
  double backlash_rad = 0.0;      // total width of the dead band between encoder and camera
  double offset_sigma_rad = 0.0;  // 1-sigma zero error after calibration

  // The encoders of the named servo profiles (the figures are explained in core/sim/servo.h):
  //   "14bit"  16384 steps per turn, no backlash;
  //   "ax12"   300 deg / 1024 steps, 0.3 deg backlash (Dynamixel AX-12A);
  //   "ideal"  exact readings.
  static EncoderSpec Profile(const std::string& name);

  void Validate() const;  // throws std::invalid_argument naming the field
};

}  // namespace qs
