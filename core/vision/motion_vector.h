// The image motion vector of the landmark, by the seed paper's eqs. 1-3 (eq. 1's "tan2^-1" is
// the two-argument arctangent):
//   V = c(t) - c(t-1) (centroids, px; x right, y down)
//   theta = atan2(Vy, Vx),  |V| = sqrt(Vx^2 + Vy^2)
//   pan = |V| cos(theta),  tilt = |V| sin(theta)
// pan and tilt equal Vx and Vy; the polar form is what the paper's servo law consumes.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace qs {

struct MotionVector {
  double vx_px = 0.0, vy_px = 0.0;
  double theta_rad = 0.0;     // direction of motion in the image, atan2(vy, vx); 0 when still
  double magnitude_px = 0.0;  // |V|
  double pan_px = 0.0;        // |V| cos(theta): along image x
  double tilt_px = 0.0;       // |V| sin(theta): along image y
};

inline MotionVector ComputeMotionVector(const Eigen::Vector2d& previous_px, const Eigen::Vector2d& current_px) {
  MotionVector m;
  m.vx_px = current_px.x() - previous_px.x();
  m.vy_px = current_px.y() - previous_px.y();
  m.theta_rad = std::atan2(m.vy_px, m.vx_px);
  m.magnitude_px = std::hypot(m.vx_px, m.vy_px);
  m.pan_px = m.magnitude_px * std::cos(m.theta_rad);
  m.tilt_px = m.magnitude_px * std::sin(m.theta_rad);
  return m;
}

}  // namespace qs
