// Calibration of the vergence rig from fixations on a target at known positions: a least-squares
// estimate of the four encoder zero errors and of the head separation D.
//
// Model: the true joint angle is measured - offset (ServoParams::offset_error_rad: measured =
// true + offset); the heads are VergenceRig::Symmetric at separation D (the nominal rig's pivots
// scaled about the rig origin). For each fixation, each camera sees the target at the normalised
// image coordinates of its (undistorted) centroid; the residual is the difference between those
// and the target's projection through the model, 4 per fixation (x1, y1, x2, y2), in normalised
// units (radians near the axis). Gauss-Newton with a Levenberg damping and numerical Jacobians
// over (offset pan1, tilt1, pan2, tilt2, D). The heads need not be centred on the target: the
// pixel offsets are part of the data.
//
// Observability: D and the pan offsets separate only with targets at two or more distances;
// the tilt offsets need no more than one. Invalid (with a reason) with fewer than two
// fixations, a rank-deficient problem, or no convergence.
// Units: rad, m, px.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "core/geometry/rigs.h"

namespace qs {

struct VergenceFixation {
  Eigen::Vector3d p_SQ = Eigen::Vector3d::Zero();  // target position in the rig frame (m), known
  HeadAngles measured;                              // encoder readings
  Eigen::Vector2d pixel1 = Eigen::Vector2d::Zero(); // the target's centroid in head 1's image
  Eigen::Vector2d pixel2 = Eigen::Vector2d::Zero(); // ... and in head 2's
};

struct VergenceCalibration {
  bool valid = false;
  std::string reason;
  std::array<double, 4> offsets_rad{0, 0, 0, 0};  // pan1, tilt1, pan2, tilt2: measured - true
  double separation_m = 0.0;
  std::array<double, 5> sigma{0, 0, 0, 0, 0};     // standard deviations of the five (rad, m)
  double rms_residual_rad = 0.0;
  std::vector<double> residuals_rad;              // 4 per fixation
  int iterations = 0;

  // The rig with the calibrated separation, and angles with the offsets removed.
  VergenceRig Apply(const VergenceRig& nominal) const;
  HeadAngles Correct(const HeadAngles& measured) const;
};

VergenceCalibration CalibrateVergence(const VergenceRig& nominal, const std::vector<VergenceFixation>& fixations);

}  // namespace qs
