// Blobs of a binary mask (connected components, 8-connected, by cv::connectedComponentsWithStats)
// with the shape measures that pick out the landmark, and the sub-pixel landmark measurement.
//
// Units: pixels, in full-image coordinates (pixel centres at integers); `offset` places a mask
// that covers only a region of interest.
//
// Sub-pixel measurement (MeasureLandmark): a pixel on the disk's edge is a mix of the disk's
// colour and the floor's, so its colour's position along the line from the floor colour to the
// disk colour is the fraction of it the disk covers. The disk colour is a plane fitted to the
// blob's interior (the support eroded by 2 px), the floor colour a plane fitted to a ring 3-4 px
// outside it plus the ring's residuals averaged in angular sectors (a floor that is not a plane);
// the fraction is the projection on w = Sigma^-1 (disk - floor), Sigma the ring's and the
// interior's colour covariance, which makes it blind to a floor's brightness texture. Each pixel
// within 2 px of the support's edge gets its fraction (clamped to [-0.5, 1.5]), interior pixels
// 1; a second pass takes f > 0.5 as the support. Centroid and area are the fraction-weighted
// moments, radius = sqrt(area / pi). Where the colour model does not fit (the fraction noise on
// the ring above 0.2, or a centroid more than 0.08 radii from the binary one) it falls back to
// the binary moments and says so (method, fraction_residual). docs/tracker_floors.md has the
// evaluation against OpenCV's binary moments on floors of 14 kinds.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace qs {

struct Blob {
  int area_px = 0;
  cv::Rect bbox;                                          // image coordinates
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();  // of the binary mask
  double radius_px = 0.0;       // equivalent radius sqrt(area / pi)
  double circularity = 0.0;     // 4 pi area / perimeter^2 (1 for a disk, less for anything else)
  double axis_ratio = 0.0;      // minor / major axis of the moment ellipse (1 for a disk)
};

// Blobs of at least min_area_px pixels in `mask` (CV_8UC1, nonzero = inside), placed at `offset`
// in the image. Throws std::invalid_argument for an empty mask or another type.
std::vector<Blob> FindBlobs(const cv::Mat& mask, const cv::Point& offset = {}, int min_area_px = 4);

struct LandmarkCriteria {
  double expected_radius_px = 0.0;  // from the height prior; 0: unknown (prefer the largest round blob)
  double radius_tolerance = 0.5;    // accept radius within expected * (1 +- tolerance)
  double min_circularity = 0.55;
  double min_axis_ratio = 0.6;      // a disk seen obliquely (up to 53 deg) stays above this
  int min_area_px = 6;
};

// The blob most like the landmark, or nullopt when none passes the criteria. Score: roundness
// (circularity^6 axis_ratio^2, so that a square's pi/4 loses to a disk) times, with a prior,
// closeness to the expected radius, and without one log(1 + area).
std::optional<Blob> SelectLandmark(const std::vector<Blob>& blobs, const LandmarkCriteria& criteria);

// How MeasureLandmark measured: kUnmixing (the colour model fitted), kMoments (the binary
// moments of the mask: blob too small, too little contrast, or the colour model did not fit).
enum class LandmarkMethod { kMoments, kUnmixing };
const char* LandmarkMethodName(LandmarkMethod m);  // "moments" | "unmixing"

struct LandmarkMeasurement {
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  // Standard deviation of the centroid: the spread of the fractions measured on floor pixels
  // (true fraction 0) propagated through the edge band's moments; half a pixel over sqrt(area)
  // for a binary measurement.
  Eigen::Vector2d sigma_px = Eigen::Vector2d::Zero();
  double area_px2 = 0.0;
  // Standard deviation of the area from the same fraction noise, sigma_f sqrt(band pixels);
  // for a binary measurement sqrt(2 pi r / 12) (each edge pixel in or out). It leaves out
  // systematic edge errors (blur, the colour model); the monocular estimator adds a floor.
  double sigma_area_px2 = 0.0;
  double radius_px = 0.0;
  bool subpixel = false;  // false: the binary moments were used (method kMoments)
  LandmarkMethod method = LandmarkMethod::kMoments;
  // The residual test of the colour model: the standard deviation of the fraction measured on
  // floor pixels (true fraction 0) near the disk, in units of the disk-floor contrast; 0 when the
  // unmixing was not tried.
  double fraction_residual = 0.0;
};

// Sub-pixel centroid and size of `blob` (see the header comment) from the BGR image and the mask
// it was found in (mask placed at `offset`).
LandmarkMeasurement MeasureLandmark(const cv::Mat& bgr, const cv::Mat& mask, const cv::Point& offset, const Blob& blob);

}  // namespace qs
