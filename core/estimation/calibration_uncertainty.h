// How well a rig's calibration is known: the standard deviations (1 sigma) of the errors a
// calibration leaves, which are fixed over a flight (they do not average away with more frames).
// They come from the calibration itself (`calibrate` bootstraps its views and writes them with
// the calibration, core/io) or from a documented realistic default (core/sim/realism.h).
//
// Frames and units: the stereo rotation is the right camera's residual rotation relative to the
// left after rectification, about the rectified rig axes x_S (along the baseline), y_S (down in
// the images) and z_S (the optical axes), in rad; the principal point in px; focal length and
// baseline as fractions (0.0026 = 0.26 %). All zero: unknown or perfect (no systematic term).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace qs {

struct StereoCalibrationUncertainty {
  double focal_rel = 0.0;      // of fx (= fy) of the rectified pair
  double baseline_rel = 0.0;   // of the baseline
  double principal_px = 0.0;   // of cx and cy (each) of the rectified pair, which share them
  // Relative rotation about x_S, y_S, z_S after rectification. About y_S it is the disparity
  // offset at infinity over f (what the calibration's cx and rotation errors leave together).
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();

  bool known() const {
    return focal_rel > 0.0 || baseline_rel > 0.0 || principal_px > 0.0 || rotation_rad.cwiseAbs().maxCoeff() > 0.0;
  }
  // Throws std::invalid_argument("<prefix>focal_rel: expected ...") for a negative, non-finite or
  // absurd (focal or baseline over 50 %, rotation over 0.2 rad, principal point over 1000 px) field.
  void Validate(const std::string& prefix = "") const {
    auto check = [&](const char* name, double v, double max) {
      if (!std::isfinite(v) || v < 0.0 || v > max) {
        throw std::invalid_argument(prefix + name + ": expected a standard deviation in [0, " + std::to_string(max) +
                                    "], got " + std::to_string(v));
      }
    };
    check("focal_rel", focal_rel, 0.5);
    check("baseline_rel", baseline_rel, 0.5);
    check("principal_px", principal_px, 1000.0);
    check("rotation_rad.x", rotation_rad.x(), 0.2);
    check("rotation_rad.y", rotation_rad.y(), 0.2);
    check("rotation_rad.z", rotation_rad.z(), 0.2);
  }
};

// The heads: the encoder offsets left after the vergence calibration, per joint (rad), in the
// order head 1 pan, head 1 tilt, head 2 pan, head 2 tilt.
struct HeadsCalibrationUncertainty {
  std::array<double, 4> encoder_offset_rad{0.0, 0.0, 0.0, 0.0};

  bool known() const {
    for (double v : encoder_offset_rad) {
      if (v > 0.0) return true;
    }
    return false;
  }
  void Validate(const std::string& prefix = "") const {
    for (double v : encoder_offset_rad) {
      if (!std::isfinite(v) || v < 0.0 || v > 0.2) {
        throw std::invalid_argument(prefix + "encoder_offset_rad: expected standard deviations in [0, 0.2] rad, got " +
                                    std::to_string(v));
      }
    }
  }
};

// The systematic height error (1 sigma) that a stereo calibration's uncertainty leaves in one
// estimate, first order, term by term (each term independent; total in quadrature).
//
// Derivation. The estimator (stereo_height.h) computes, from the left pixel (u, v), the
// disparity d = u - u_r, the rectified focal length f and principal point (cx, cy), the baseline b:
//   p_S = (b / d) (u - cx, v - cy, f) + (-b/2, 0, 0),   h = n . p_S,  n = -(row z of R_WS)
// (h = -(R_WS p_S).z). With x = (u - cx) / f, y = (v - cy) / f and x_r = x - d / f:
//  - focal, f -> f (1 + e): (u - cx) b / d and (v - cy) b / d do not contain f, only the depth
//    Z = f b / d does: dp_S = (0, 0, Z e), so dh = n_z Z e.
//  - baseline, b -> b (1 + e): p_S scales as a whole, dh = h e.
//  - a disparity offset dd (what the rotation and the principal point below produce):
//    dp_S/dd = -(p_S + (b/2, 0, 0)) / d, so dh = a dd with a = -(h + n_x b / 2) / d.
//  - the right camera rotated by a small theta about the rectified axes: a point q = Z (x_r, y, 1)
//    of the right camera moves to q - theta x q, its image by
//      dx_r = -theta_y (1 + x_r^2) + theta_z y + theta_x x_r y,
//    so the disparity by dd = f [theta_y (1 + x_r^2) - theta_z y - theta_x x_r y]: about y_S an
//    offset of f theta_y px (1 px for 0.1 deg at f = 554 px, 24 cm at 4.5 m), about z_S the row
//    offset from the principal point times theta_z, about x_S a product term (x_S's main effect,
//    f theta_x px of row misalignment, moves no height: it only fails the epipolar check).
//    The rows (dy = -theta_x (1 + y^2) + ...) do not enter the height.
//  - the principal point: a rectified pair has ONE (cx, cy) for both cameras (stereoRectify
//    with CALIB_ZERO_DISPARITY writes the same in P1 and P2), so its error e moves both pixels
//    alike: the disparity does not change, only the left back-projection, by (b / d) (e_x, e_y, 0):
//      dh = (b / d) (n_x e_x + n_y e_y),   variance sigma^2 (b / d)^2 (n_x^2 + n_y^2).
//    (What a calibration leaves between the two cameras' principal points is a disparity offset,
//    and that is the rotation about y_S after rectification: `calibrate` measures it as such.)
// Checked against a Monte Carlo with the exact geometry (project through perturbed cameras, run
// the estimator) in tests/estimation/calibration_uncertainty_test.cpp.
struct StereoSystematicSigma {
  double focal_m = 0.0, baseline_m = 0.0, principal_m = 0.0;
  Eigen::Vector3d rotation_m = Eigen::Vector3d::Zero();  // about x_S, y_S, z_S
  double total_m = 0.0;                                  // all in quadrature
};

// f_px, baseline_m, disparity_px > 0: the rectified rig and this estimate; xy_left: the left
// landmark pixel's normalised coordinates ((u - cx) / f, (v - cy) / f); p_SL: the landmark in S;
// R_WS: the rig's attitude.
inline StereoSystematicSigma StereoSystematicHeightSigma(const StereoCalibrationUncertainty& u, double f_px,
                                                         double baseline_m, double disparity_px,
                                                         const Eigen::Vector2d& xy_left, const Eigen::Vector3d& p_SL,
                                                         const Eigen::Matrix3d& R_WS) {
  StereoSystematicSigma s;
  const double b = baseline_m, d = disparity_px, f = f_px;
  const Eigen::Vector3d n = -R_WS.row(2).transpose();
  const double h = n.dot(p_SL);
  const double a = -(h + n.x() * b / 2) / d;  // dh / dd
  const double x = xy_left.x(), y = xy_left.y(), x_r = x - d / f;
  s.focal_m = std::abs(n.z() * p_SL.z()) * u.focal_rel;
  s.baseline_m = std::abs(h) * u.baseline_rel;
  s.rotation_m = Eigen::Vector3d(std::abs(a * f * x_r * y) * u.rotation_rad.x(),
                                 std::abs(a * f * (1 + x_r * x_r)) * u.rotation_rad.y(),
                                 std::abs(a * f * y) * u.rotation_rad.z());
  const double g = b / d;
  s.principal_m = u.principal_px * g * std::sqrt(n.x() * n.x() + n.y() * n.y());
  s.total_m = std::sqrt(s.focal_m * s.focal_m + s.baseline_m * s.baseline_m + s.principal_m * s.principal_m +
                        s.rotation_m.squaredNorm());
  return s;
}

}  // namespace qs
