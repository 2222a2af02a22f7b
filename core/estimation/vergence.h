// Height from the vergence ("humanoid") rig of two pan-tilt heads (the paper's section 4).
//
// Two estimators over the same inputs (each head's landmark centroid and the encoders' joint
// angles):
//   closed form (the paper's): the heads are assumed to fixate the landmark exactly, so only the
//     angles count: Z = D / (tan a1 + tan a2), p = Z tan a1, Q = R tan a3 with
//     R = sqrt((D - p)^2 + Z^2); the landmark is at p_S = (-D/2 + p, Q, Z). a1, a2 are the pan
//     angles of heads 1 and 2 (positive inwards), a3 head 2's tilt (rigs.h). The form is exact for
//     VergenceRig::Symmetric with the cameras on their pivots; the pixel residual of an imperfect
//     fixation is ignored (and counted in its sigma, below).
//   refined: each camera's ray through its landmark centroid (undistorted, with the perspective
//     correction of the disk's image centroid), posed by the measured joint angles, and the two
//     rays intersected by least squares (ray_triangulation.h). Any head geometry, any residual.
// Both give the landmark in S, then the rig's height through the attitude: h = -(R_WS p_S).z.
//
// Uncertainty, first order: sigma_h^2 = J Sigma J^T over the inputs (four joint angles, four
// pixel coordinates), J by central differences of the whole estimator. Joint angles: encoder
// quantisation step / sqrt(12), backlash width / sqrt(12) (the camera lies anywhere in the dead
// band), and a calibration offset sigma, in quadrature; pixels: the tracker's centroid sigma and
// a floor. The closed form also counts the residual it ignores: the pixel offset of each
// landmark from the principal point, as an angle, times the sensitivity of h to that angle.
//
// The encoder offsets left after the vergence calibration (VergenceHeightOptions::calibration,
// HeadsCalibrationUncertainty; zero: unknown) are fixed over a flight: their part is systematic,
// reported as sigma_systematic_height_m and added in quadrature to sigma_height_m. Closed form:
// analytically, Z = D / s with s = tan a1 + tan a2, so dZ/da_i = -Z sec^2(a_i) / s; p = Z tan a1,
// dp = tan a1 dZ + Z sec^2(a1) da1; R = sqrt((D - p)^2 + Z^2), dR = (Z dZ - (D - p) dp) / R;
// Q = R tan a3, dQ = tan a3 dR + R sec^2(a3) da3; p_S = (p - D/2, Q, Z) and dh = -(R_WS dp_S).z
// (head 1's tilt does not enter). Refined: numerically, each joint moved by +-sigma,
// dh = (h(+sigma) - h(-sigma)) / 2, which also holds the curvature of h at that step. The terms
// are independent (one offset per joint) and add in quadrature. Monte Carlo check in
// tests/estimation/calibration_uncertainty_test.cpp.
//
// Units: rad, px, m. Invalid (with a reason, never NaN) when a landmark is missing, the rays are
// parallel or diverge (tan a1 + tan a2 <= 0), or the point is behind the rig.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "core/estimation/calibration_uncertainty.h"
#include "core/estimation/height_estimate.h"
#include "core/geometry/rigs.h"
#include "core/estimation/encoder_spec.h"
#include "core/vision/blobs.h"

namespace qs {

enum class VergenceMethod { kClosedForm, kRefined };
const char* VergenceMethodName(VergenceMethod m);  // "closed_form" | "refined"

struct ClosedFormVergence {
  bool valid = false;
  std::string reason;
  double depth_m = 0.0;  // Z
  double p_m = 0.0;      // x distance from head 1 to the landmark
  double R_m = 0.0;      // distance from head 2 to the landmark in the x-z plane
  double Q_m = 0.0;      // y_S of the landmark
  Eigen::Vector3d p_SL = Eigen::Vector3d::Zero();
};

// a1_rad, a2_rad: pan of heads 1 and 2 (inwards positive); a3_rad: tilt of head 2; D > 0.
ClosedFormVergence VergenceClosedForm(double a1_rad, double a2_rad, double a3_rad, double separation_m);

// The closed form's derivatives dp_S/da1, dp_S/da2, dp_S/da3 (columns), analytic (above);
// precondition: VergenceClosedForm(a1, a2, a3, D) is valid.
Eigen::Matrix3d VergenceClosedFormJacobian(double a1_rad, double a2_rad, double a3_rad, double separation_m);

// Standard deviations of the joint angle errors.
struct VergenceNoise {
  double encoder_sigma_rad = 0.0;   // quantisation: step / sqrt(12)
  double backlash_sigma_rad = 0.0;  // dead band width / sqrt(12)
  double offset_sigma_rad = 0.0;    // residual encoder zero error after calibration
  double pixel_sigma_floor_px = 0.02;  // added in quadrature to the tracker's centroid sigma

  static VergenceNoise FromEncoder(const EncoderSpec& encoder);
  double AngleSigma() const;  // the three angle terms in quadrature
};

struct VergenceHeightOptions {
  VergenceMethod method = VergenceMethod::kRefined;
  // Radius of the landmark (m) for the perspective correction of the refined estimator; 0: none.
  double landmark_radius_m = 0.10;
  double max_miss_m = 0.05;  // refined: rays passing farther apart than this are inconsistent
  HeadsCalibrationUncertainty calibration;  // encoder offsets left by the calibration (systematic)
};

struct VergenceMeasurement {
  bool valid = false;
  std::string reason;
  VergenceMethod method = VergenceMethod::kRefined;
  double height_m = 0.0, sigma_height_m = 0.0;  // sigma: random and systematic in quadrature
  double sigma_systematic_height_m = 0.0;        // the encoder offsets' part of sigma_height_m
  double depth_m = 0.0;                              // z_S of the landmark
  Eigen::Vector3d p_SL = Eigen::Vector3d::Zero();    // landmark centre in the rig frame (m)
  double miss_m = 0.0;                               // refined: largest distance to a ray
  double closed_form_height_m = 0.0;                 // the paper's answer, for comparison (0 if invalid)
  Eigen::Vector2d pointing_error_rad = Eigen::Vector2d::Zero();  // |angle| of each landmark off its axis

  HeightEstimate ToHeightEstimate(std::int64_t t_ns) const;
};

class VergenceHeightEstimator {
 public:
  // Validates the rig and options; throws std::invalid_argument naming the field.
  VergenceHeightEstimator(const VergenceRig& rig, const VergenceNoise& noise, const VergenceHeightOptions& options = {});

  // l1, l2: the landmark as heads 1 and 2 saw it (found1/found2 false when a tracker has none);
  // measured: the encoder readings at the exposure; R_WB the body attitude.
  VergenceMeasurement Estimate(bool found1, const LandmarkMeasurement& l1, bool found2, const LandmarkMeasurement& l2,
                               const HeadAngles& measured, const Eigen::Matrix3d& R_WB) const;

  const VergenceRig& rig() const { return rig_; }
  const VergenceHeightOptions& options() const { return options_; }
  const VergenceNoise& noise() const { return noise_; }

 private:
  VergenceRig rig_;
  VergenceNoise noise_;
  VergenceHeightOptions options_;
};

}  // namespace qs
