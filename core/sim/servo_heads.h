// The vergence rig's four servos (pan and tilt of heads 1 and 2) as one value: the state of the
// physical heads that the world steps between frames. Each joint has its own ServoParams (the
// same profile, with per-joint encoder offsets when simulating an uncalibrated rig).
//
// Units: rad, s. Joint order everywhere: head 1 pan, head 1 tilt, head 2 pan, head 2 tilt.
#pragma once

#include <array>
#include <string>

#include "core/frames/frame_pair.h"
#include "core/sim/servo.h"

namespace qs {

struct HeadServos {
  std::array<ServoParams, 4> joint;

  // Every joint with the named profile (ServoParams::Profile; throws for an unknown name) and
  // the given encoder offsets.
  static HeadServos FromProfile(const std::string& profile, const std::array<double, 4>& offsets_rad = {0, 0, 0, 0});
};

struct ServoHeadsState {
  std::array<ServoState, 4> joint;
};

// Heads at rest at the given angles.
ServoHeadsState ServoHeadsAt(const HeadAngles& q);
// Steps every joint towards its command for dt_s, in substeps of at most max_substep_s.
ServoHeadsState StepServoHeads(const ServoHeadsState& s, const HeadAngles& command, double dt_s, const HeadServos& servos,
                               double max_substep_s = 0.001);
HeadAngles TrueHeadAngles(const ServoHeadsState& s);  // where the cameras point
HeadAngles MeasuredHeadAngles(const ServoHeadsState& s, const HeadServos& servos);  // what the encoders say

}  // namespace qs
