#include "core/sim/servo_heads.h"

#include <cmath>

namespace qs {
namespace {

std::array<double, 4> Flatten(const HeadAngles& q) {
  return {q.head1.pan_rad, q.head1.tilt_rad, q.head2.pan_rad, q.head2.tilt_rad};
}
HeadAngles Unflatten(const std::array<double, 4>& a) { return {{a[0], a[1]}, {a[2], a[3]}}; }

}  // namespace

HeadServos HeadServos::FromProfile(const std::string& profile, const std::array<double, 4>& offsets_rad) {
  HeadServos h;
  for (std::size_t i = 0; i < 4; ++i) {
    h.joint[i] = ServoParams::Profile(profile);
    h.joint[i].offset_error_rad = offsets_rad[i];
    h.joint[i].Validate("head servo " + std::to_string(i + 1) + ": ");
  }
  return h;
}

ServoHeadsState ServoHeadsAt(const HeadAngles& q) {
  ServoHeadsState s;
  const auto a = Flatten(q);
  for (std::size_t i = 0; i < 4; ++i) s.joint[i] = ServoAt(a[i]);
  return s;
}

ServoHeadsState StepServoHeads(const ServoHeadsState& s, const HeadAngles& command, double dt_s, const HeadServos& servos,
                               double max_substep_s) {
  ServoHeadsState out = s;
  if (!(dt_s > 0) || !std::isfinite(dt_s) || !(max_substep_s > 0)) return out;
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / max_substep_s - 1e-9)));
  const double h = dt_s / n;
  const auto c = Flatten(command);
  for (std::size_t i = 0; i < 4; ++i)
    for (int k = 0; k < n; ++k) out.joint[i] = StepServo(out.joint[i], c[i], h, servos.joint[i]);
  return out;
}

HeadAngles TrueHeadAngles(const ServoHeadsState& s) {
  return Unflatten({s.joint[0].camera_rad, s.joint[1].camera_rad, s.joint[2].camera_rad, s.joint[3].camera_rad});
}

HeadAngles MeasuredHeadAngles(const ServoHeadsState& s, const HeadServos& servos) {
  std::array<double, 4> a{};
  for (std::size_t i = 0; i < 4; ++i) a[i] = MeasuredAngle(s.joint[i], servos.joint[i]);
  return Unflatten(a);
}

}  // namespace qs
