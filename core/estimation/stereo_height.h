// Height from the parallel stereo pair (the paper's section 3), to sub-pixel accuracy.
//
// Coarse to fine: the trackers' sub-pixel centroids give the coarse disparity d0 = u_left -
// u_right (any size, e.g. 166 px at 0.5 m); then phase-only correlation of a window around the
// landmark in the left image against the window d0 (rounded) to the left in the right image
// measures the remaining shift, so the correlated windows always overlap almost entirely. The
// window is square, about three landmark radii (a power of two from 32 to 256 px): the disk's
// edge and the floor around it, all on the floor plane. The POC disparity and the centroids'
// disparity are two measurements of the same quantity with nearly independent errors (POC sees
// all the texture, the centroids only the disk's rim), so they are combined by their inverse
// variances; when POC cannot be used (window off the image, weak peak) the centroids' alone.
//
//   d_poc = round(d0) - shift_x,  Z = f b / d  (depth along the optical axes, z_S)
//   p_S = Z (x_n, y_n, 1) + (-b / 2, 0, 0)   (the landmark centre in the rig frame, from the left pixel)
//   h = -(R_WS p_S).z                          (R_WS = R_WB R_BS: the rig's height above the floor)
//   sigma_Z = Z sigma_d / d,  sigma_h = |h| sigma_d / d
// sigma_d of each: the POC fit's standard deviation, and the two centroids' (from the unmixing
// residuals, see MeasureLandmark), each combined in quadrature with a floor for what they cannot
// see (see StereoHeightOptions).
// The calibration's own uncertainty (StereoHeightOptions::calibration; zero: unknown) adds a
// systematic part, fixed over a flight, derived term by term in calibration_uncertainty.h:
//   sigma_height_m = sqrt(sigma_random^2 + sigma_systematic^2), sigma_systematic_height_m the latter.
//
// Invalid (with a reason, never NaN) when a landmark is missing in either image, the two are
// not on one epipolar line or differ in size by more than max_radius_mismatch, d <= 0, the POC peak is weak, or the result is not finite.
// Inputs are rectified images (rectify live cameras first with their calibration).
#pragma once

#include <array>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/estimation/calibration_uncertainty.h"
#include "core/estimation/height_estimate.h"
#include "core/geometry/rigid_transform.h"
#include "core/geometry/rigs.h"
#include "core/vision/blobs.h"
#include "core/vision/phase_correlation.h"

namespace qs {

struct StereoHeightOptions {
  bool use_poc = true;            // false: the centroids' disparity only
  bool subpixel = true;           // false: whole-pixel matching (the paper's), POC and centroids rounded
  double window_radii = 3.0;      // window side in landmark radii (then a power of two in [32, 256])
  bool poc_1d = false;            // 1-D POC along the epipolar line (rows averaged) instead of 2-D
  double max_row_mismatch_px = 2.0;  // |v_left - v_right| allowed on the rectified pair (plus 5% of r)
  double max_radius_mismatch = 0.1;  // |r_left - r_right| allowed, as a fraction of the larger (or 1 px)
  double poc_sigma_floor_px = 0.006;       // added in quadrature to the POC fit's sigma_d
  double centroid_sigma_floor_px = 0.0015;  // ... and to the centroids' sigma_d
  bool combine = true;                    // false: POC alone when it is available
  // Radius of the landmark disk (m), for the perspective correction: a tilted view puts the
  // disk's image centroid off the image of its centre, differently in the two cameras; the
  // offsets are computed from the first estimate (the exact conic image of the disk) and
  // removed from the centroids. 0: no correction.
  double landmark_radius_m = 0.10;
  PocOptions poc = [] {
    PocOptions p;
    p.band_limit = 0.6;  // the rendered and real images carry little signal near Nyquist
    return p;
  }();
  // How well the rig's calibration is known (a calibration file's `uncertainty`, or a profile's):
  // its propagated height error is the systematic part of sigma. All zero: none (as before).
  StereoCalibrationUncertainty calibration;
};

struct StereoMeasurement {
  bool valid = false;
  std::string reason;
  double disparity_px = 0.0, sigma_disparity_px = 0.0;
  double coarse_disparity_px = 0.0;  // from the centroids
  double depth_m = 0.0, sigma_depth_m = 0.0;
  double height_m = 0.0, sigma_height_m = 0.0;  // sigma: random and systematic in quadrature
  double sigma_systematic_height_m = 0.0;        // the calibration's part of sigma_height_m
  Eigen::Vector3d p_SL = Eigen::Vector3d::Zero();  // landmark centre in the rig frame (m)
  double poc_peak = 0.0;
  bool used_poc = false;  // false: the centroid disparity alone (POC disabled, off the image or weak)
  double poc_disparity_px = 0.0, poc_sigma_px = 0.0;
  std::string poc_note;   // why POC was not used
  int window_px = 0;
  // The left and right windows POC correlated (empty when it read none): with the trackers'
  // ROIs, all of the images an estimate reads (a simulator that rendered only a region checks
  // them, core/sim/rig_loop.h), and the windows a display shows the POC surface of.
  std::array<cv::Rect, 2> poc_windows;

  HeightEstimate ToHeightEstimate(std::int64_t t_ns) const;
};

class StereoHeightEstimator {
 public:
  StereoHeightEstimator(const StereoRig& rig, const StereoHeightOptions& options = {});  // validates

  // left, right: the rectified pair (same size, 8-bit); the landmark as each camera's tracker
  // measured it (found_left / found_right false when a tracker has none); R_WB the body attitude.
  // right_sync_px: where the right camera would have seen the landmark at the left camera's
  // exposure, less where it saw it (cameras that do not expose together, the craft moving:
  // core/pipeline/exposure_sync.h); zero for a synchronised pair. It moves the right centroid
  // and the POC disparity alike (the POC windows still read the right image as it is);
  // right_sync_sigma_px, its uncertainty along the rows, is added to the disparity's sigma.
  StereoMeasurement Estimate(const cv::Mat& left, const cv::Mat& right, bool found_left, const LandmarkMeasurement& l,
                             bool found_right, const LandmarkMeasurement& r, const Eigen::Matrix3d& R_WB,
                             const Eigen::Vector2d& right_sync_px = Eigen::Vector2d::Zero(),
                             double right_sync_sigma_px = 0.0) const;

  const StereoRig& rig() const { return rig_; }
  const StereoHeightOptions& options() const { return options_; }

 private:
  // The centroids after perspective correction, the coarse disparity and the POC windows.
  struct PocPlan {
    Eigen::Vector2d cl = Eigen::Vector2d::Zero();
    double d0 = 0.0;
    int n = 32, shift0 = 0;
    cv::Rect wl, wr;  // empty when the centroids are not finite
  };
  PocPlan Plan(const LandmarkMeasurement& l, const LandmarkMeasurement& r, const Eigen::Matrix3d& R_WB) const;

  StereoRig rig_;
  StereoHeightOptions options_;
  std::vector<PhaseCorrelator> correlators_;  // windows 32, 64, 128, 256
};

}  // namespace qs
