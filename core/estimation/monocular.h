// Height from one camera and the landmark's known size (DESIGN.md: the 10 cm radius disk).
//
// A disk of radius r at range s along the ray through its image centroid covers, to first order,
// A = pi f^2 r^2 cos(theta) / s^2 px^2 (theta: the angle between the ray and the disk's normal).
// Starting from that, the range is refined so that the exact image of the disk (the conic of
// disk_image.h in core/geometry, for the camera's attitude) has the measured area: s <- s sqrt(A_pred / A_meas), a few
// iterations. The disk centre is then at s along the ray (the centroid corrected for perspective
// the same way), and the height of the rig origin is
//   h = -(R_WC s ray_C).z - (R_WS p_SC).z,   i.e. the camera's height minus its offset in the rig.
// Uncertainty: h scales as A^(-1/2), so sigma_h / h = sigma_A / (2 A), with sigma_A in quadrature
// of the tracker's area sigma (noise), an edge term (an edge position error of edge_sigma_px all
// round the rim: 2 pi r_px edge_sigma_px) and an area floor (area_floor_px2), plus the relative
// error of the radius itself. The floors are measured, not derived: on rendered sequences
// (tests/bench/height_eval) the area error is between 0.9 and 1.4 px^2 from 12 to 111 px
// radius (the rim's partial pixels and the colour unmixing), which dominates the noise.
// With two cameras (the stereo pair), the two estimates are averaged by their variances.
// The calibration's focal length error (focal_rel_sigma, from a calibration's uncertainty): the
// range s is proportional to f (s = f r sqrt(pi cos(theta) / A)), so the camera's height moves by
// camera_height * focal_rel_sigma: a systematic part, fixed over a flight, added in quadrature
// and reported on its own (the pair's cameras share the rectified f: common to both). A JPEG
// compressed image (Estimate's jpeg_quality) adds the rim error JpegEdgeSigmaPx, e / r_px of
// the height, to that systematic part.
//
// Units: m, px, rad. Invalid (with a reason, never NaN) when the landmark is missing, too small
// (radius below min_radius_px), clipped by the image border or the geometry degenerates.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "core/estimation/height_estimate.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"
#include "core/vision/blobs.h"

namespace qs {

// The rim position error (px) that JPEG compression at libjpeg quality `quality` (1..100; 0: not
// compressed) puts in a landmark's measured size. The quantisation step of every DCT coefficient
// scales as libjpeg's quality scaling, s(q) = 50 / q below 50 and (200 - 2 q) / 100 from 50 up,
// and so do the block artifacts along the rim; the chroma subsampling smears the red rim at any
// quality. So e(q) = sqrt((kJpegEdgePxPerScale s(q))^2 + kJpegEdgeFloorPx^2), fitted (0.10 px,
// 0.035 px) to tests/bench/mjpg_edge_eval on the realistic rig's images (`--with
// rolling_shutter,motion_blur,defocus,exposure_mismatch,flicker`: a webcam's rim is never
// sharp; OpenCV's libjpeg, 4:2:0 chroma, radii 12 to 55 px): measured 0.10-0.14 px at q 50,
// 0.041-0.052 at 80, 0.034-0.041 at 90, 0.031-0.039 at 95; the model gives 0.106, 0.053, 0.040,
// 0.036. On sharp renders (MJPG alone) the error is about 0.7x that (0.031-0.036 px at q 80):
// there the sigma is on the safe side; on strongly textured floors at small radii
// (mjpg_edge_eval --floors, tests/vision/test_floors.h) it is 2-5x this, which the model does not
// know. Most of it is a bias (the disk comes out smaller, the
// height larger), the same from flight to flight: it is not corrected (another encoder, 4:2:2
// chroma as UVC cameras send, moves it differently) but counted as a systematic part of the
// height's sigma, which frames do not average away.
double JpegEdgeSigmaPx(int quality);

struct MonocularHeightOptions {
  double landmark_radius_m = 0.10;
  double radius_rel_sigma = 0.0;    // relative uncertainty of the landmark's true radius
  double edge_sigma_px = 0.003;     // systematic edge position error (blur, colour model)
  double area_floor_px2 = 1.1;      // systematic area error independent of the size (px^2)
  double min_radius_px = 3.0;
  double border_margin_px = 2.0;    // the disk must be this far inside the frame
  double focal_rel_sigma = 0.0;     // calibration: relative sigma of f (systematic); 0: unknown
};

struct MonocularMeasurement {
  bool valid = false;
  std::string reason;
  double height_m = 0.0, sigma_height_m = 0.0;  // sigma: random and systematic in quadrature
  double sigma_systematic_height_m = 0.0;        // the focal length's and JPEG's part of sigma_height_m
  double range_m = 0.0;  // camera to disk centre
  HeightEstimate ToHeightEstimate(std::int64_t t_ns) const;
};

class MonocularHeightEstimator {
 public:
  // Throws std::invalid_argument naming the field for bad options or camera.
  MonocularHeightEstimator(const CameraIntrinsics& camera, const MonocularHeightOptions& options = {});

  // One camera: X_SC its pose in the rig, R_WS the rig's attitude.
  // jpeg_quality: what the image went through (FramePair::left_jpeg_quality), 0 for none.
  MonocularMeasurement Estimate(bool found, const LandmarkMeasurement& l, const RigidTransform& X_SC,
                                const Eigen::Matrix3d& R_WS, int jpeg_quality = 0) const;
  // Several cameras (e.g. the stereo pair): inverse-variance mean of the valid ones; invalid
  // when none is, with the first camera's reason.
  static MonocularMeasurement Combine(const MonocularMeasurement& a, const MonocularMeasurement& b);

  const MonocularHeightOptions& options() const { return options_; }

 private:
  CameraIntrinsics camera_;
  MonocularHeightOptions options_;
};

}  // namespace qs
