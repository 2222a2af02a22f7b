#include "core/estimation/image_height.h"

#include <cmath>

#include "core/vision/tracker.h"

namespace qs {
namespace {

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// Tracks the landmark in both images; fills the result's landmarks. False (with the reason set)
// when the sizes do not fit the camera.
bool TrackBoth(const cv::Mat& a, const cv::Mat& b, const CameraIntrinsics& camera, const HsvThresholds& hsv,
               ImageHeightResult* out, TrackResult* ta, TrackResult* tb) {
  if (a.size() != b.size()) {
    out->reason = "the two images differ in size (" + SizeText(a.cols, a.rows) + " and " + SizeText(b.cols, b.rows) + ")";
    return false;
  }
  if (a.cols != camera.width_px || a.rows != camera.height_px) {
    out->reason = "the camera model is for " + SizeText(camera.width_px, camera.height_px) + " images, these are " +
                  SizeText(a.cols, a.rows);
    return false;
  }
  const LandmarkTracker tracker(hsv);
  TrackerState sa, sb;
  *ta = tracker.Step(a, 0, &sa);
  *tb = tracker.Step(b, 0, &sb);
  if (ta->found) out->landmark_left = ImageLandmark{ta->landmark.centroid_px.x(), ta->landmark.centroid_px.y(), ta->landmark.radius_px};
  if (tb->found) out->landmark_right = ImageLandmark{tb->landmark.centroid_px.x(), tb->landmark.centroid_px.y(), tb->landmark.radius_px};
  return true;
}

void Finish(bool valid, double h, double sigma, const std::string& reason, ImageHeightResult* out) {
  if (valid && std::isfinite(h) && std::isfinite(sigma)) {
    out->valid = true;
    out->h_m = h;
    out->sigma_m = sigma;
  } else {
    out->valid = false;
    out->reason = valid ? "non-finite estimate" : reason;
    out->disparity_px.reset();
  }
}

}  // namespace

ImageHeightResult StereoHeightFromImages(const cv::Mat& left_bgr, const cv::Mat& right_bgr, const StereoRig& rig,
                                         const StereoRectifier* rectifier, const HsvThresholds& hsv,
                                         const Eigen::Matrix3d& R_WB, const StereoHeightOptions& options) {
  ImageHeightResult out;
  out.system = "stereo";
  cv::Mat left = left_bgr, right = right_bgr;
  if (rectifier) {
    if (left.size() != right.size()) {
      out.reason = "the two images differ in size (" + SizeText(left.cols, left.rows) + " and " +
                   SizeText(right.cols, right.rows) + ")";
      return out;
    }
    if (left.size() != rectifier->image_size()) {
      out.reason = "the calibration is for " + SizeText(rectifier->image_size().width, rectifier->image_size().height) +
                   " images, these are " + SizeText(left.cols, left.rows);
      return out;
    }
    const RectifiedPair r = rectifier->Rectify(left, right);
    left = r.left;
    right = r.right;
  }
  TrackResult tl, tr;
  if (!TrackBoth(left, right, rig.camera, hsv, &out, &tl, &tr)) return out;
  const StereoHeightEstimator estimator(rig, options);
  const StereoMeasurement m = estimator.Estimate(left, right, tl.found, tl.landmark, tr.found, tr.landmark, R_WB);
  if (m.valid) out.disparity_px = m.disparity_px;
  Finish(m.valid, m.height_m, m.sigma_height_m, m.reason, &out);
  return out;
}

ImageHeightResult VergenceHeightFromImages(const cv::Mat& head1_bgr, const cv::Mat& head2_bgr, const VergenceRig& rig,
                                           const HeadAngles& measured, const VergenceNoise& noise,
                                           const HsvThresholds& hsv, const Eigen::Matrix3d& R_WB,
                                           const VergenceHeightOptions& options) {
  ImageHeightResult out;
  out.system = "vergence";
  TrackResult t1, t2;
  if (!TrackBoth(head1_bgr, head2_bgr, rig.camera, hsv, &out, &t1, &t2)) return out;
  const VergenceHeightEstimator estimator(rig, noise, options);
  const VergenceMeasurement m = estimator.Estimate(t1.found, t1.landmark, t2.found, t2.landmark, measured, R_WB);
  Finish(m.valid, m.height_m, m.sigma_height_m, m.reason, &out);
  return out;
}

}  // namespace qs
