#include "core/estimation/stereo_height.h"

#include <cmath>
#include <stdexcept>

#include "core/estimation/height_estimate.h"
#include "core/geometry/disk_image.h"

namespace qs {

const char* HeightSourceName(HeightSource s) {
  switch (s) {
    case HeightSource::kStereo: return "stereo";
    case HeightSource::kVergence: return "vergence";
    case HeightSource::kMonocular: return "monocular";
    case HeightSource::kFused: return "fused";
  }
  return "unknown";
}

HeightEstimate StereoMeasurement::ToHeightEstimate(std::int64_t t_ns) const {
  HeightEstimate e = MakeHeightEstimate(t_ns, HeightSource::kStereo, valid, height_m, sigma_height_m, reason);
  if (e.valid) e.sigma_systematic_m = sigma_systematic_height_m;
  return e;
}

StereoHeightEstimator::StereoHeightEstimator(const StereoRig& rig, const StereoHeightOptions& options)
    : rig_(rig), options_(options) {
  rig_.Validate("stereo.");
  options_.poc.Validate();
  options_.calibration.Validate("stereo_height.calibration.");
  if (!(options_.window_radii >= 1.0)) throw std::invalid_argument("stereo_height.window_radii: expected >= 1");
  if (!(options_.poc_sigma_floor_px >= 0.0) || !(options_.centroid_sigma_floor_px >= 0.0)) {
    throw std::invalid_argument("stereo_height.*_sigma_floor_px: expected >= 0");
  }
  if (!(options_.max_row_mismatch_px > 0.0)) throw std::invalid_argument("stereo_height.max_row_mismatch_px: expected > 0");
  PocOptions poc = options_.poc;
  poc.subpixel = options_.subpixel;
  for (int n = 32; n <= 256; n *= 2) correlators_.emplace_back(cv::Size(n, n), poc);
}

StereoHeightEstimator::PocPlan StereoHeightEstimator::Plan(const LandmarkMeasurement& l, const LandmarkMeasurement& r,
                                                          const Eigen::Matrix3d& R_WB) const {
  PocPlan p;
  const double fx = rig_.camera.fx_px, b = rig_.baseline_m;
  const Eigen::Matrix3d R_WS = R_WB * rig_.X_BS.rotation();
  const PinholeCamera cam(rig_.camera);
  Eigen::Vector2d cl = l.centroid_px, cr = r.centroid_px;
  if (options_.subpixel && options_.landmark_radius_m > 0 && cl.x() - cr.x() > 0) {
    // Perspective correction of the centroids (see the options).
    const double Z0 = fx * b / (cl.x() - cr.x());
    const Eigen::Vector2d xn = cam.PixelToNormalized(cl);
    const Eigen::Vector3d p_S(Z0 * xn.x() - 0.5 * b, Z0 * xn.y(), Z0);
    const RigidTransform X_WS(R_WS, -(R_WS * p_S));  // the disk centre at the world origin
    for (int i = 0; i < 2; ++i) {
      const RigidTransform X_WC = X_WS * (i == 0 ? rig_.X_SCl() : rig_.X_SCr());
      const auto d = DiskCentroidOffset(cam, X_WC, options_.landmark_radius_m);
      if (d) (i == 0 ? cl : cr) -= d->offset_px;
    }
  }
  p.cl = cl;
  p.d0 = cl.x() - cr.x();
  if (!options_.subpixel) p.d0 = std::round(l.centroid_px.x()) - std::round(r.centroid_px.x());
  int n = 32;
  while (n < options_.window_radii * l.radius_px && n < 256) n *= 2;
  p.n = n;
  if (std::isfinite(cl.x()) && std::isfinite(cl.y()) && std::isfinite(p.d0) && std::abs(cl.x()) < 1e6 &&
      std::abs(cl.y()) < 1e6 && std::abs(p.d0) < 1e6) {
    const int cx = static_cast<int>(std::lround(cl.x())), cy = static_cast<int>(std::lround(cl.y()));
    p.shift0 = static_cast<int>(std::lround(p.d0));
    p.wl = cv::Rect(cx - n / 2, cy - n / 2, n, n);
    p.wr = cv::Rect(cx - p.shift0 - n / 2, cy - n / 2, n, n);
  }
  return p;
}

StereoMeasurement StereoHeightEstimator::Estimate(const cv::Mat& left, const cv::Mat& right, bool found_left,
                                                  const LandmarkMeasurement& l, bool found_right,
                                                  const LandmarkMeasurement& r_seen, const Eigen::Matrix3d& R_WB,
                                                  const Eigen::Vector2d& right_sync_px,
                                                  double right_sync_sigma_px) const {
  StereoMeasurement m;
  LandmarkMeasurement r = r_seen;  // the right landmark at the left camera's exposure
  const bool synced = right_sync_px.allFinite();
  if (synced) r.centroid_px += right_sync_px;
  if (left.empty() || right.empty() || left.size() != right.size() || left.type() != right.type()) {
    m.reason = "stereo pair: expected two non-empty images of the same size and type";
    return m;
  }
  if (!found_left || !found_right) {
    m.reason = !found_left && !found_right ? "landmark in neither image"
                                           : (!found_left ? "landmark not in the left image" : "landmark not in the right image");
    return m;
  }
  // A calibration known to leave a rotation about x_S moves the right rows by f theta_x: the
  // tolerance grows by three of its sigmas (a rig's fixed misalignment is not another landmark).
  const double row_tol = options_.max_row_mismatch_px + 0.05 * std::max(l.radius_px, r.radius_px) +
                         3.0 * rig_.camera.fy_px * options_.calibration.rotation_rad.x();
  if (!(std::abs(l.centroid_px.y() - r.centroid_px.y()) <= row_tol)) {
    m.reason = "landmarks not on one epipolar line (rows differ by more than " + std::to_string(row_tol) + " px)";
    return m;
  }
  // Both cameras of a rectified pair see the disk at nearly one size (the ranges differ by about
  // b/2 sin(tilt)); a clearly different size is another blob or not a rectified pair.
  const double r_max = std::max(l.radius_px, r.radius_px), r_min = std::min(l.radius_px, r.radius_px);
  if (r_max - r_min > std::max(1.0, options_.max_radius_mismatch * r_max)) {
    m.reason = "the landmarks differ in size (" + std::to_string(l.radius_px) + " and " + std::to_string(r.radius_px) +
               " px radius): not the same landmark, or not a rectified pair";
    return m;
  }
  const double fx = rig_.camera.fx_px, b = rig_.baseline_m;
  const Eigen::Matrix3d R_WS = R_WB * rig_.X_BS.rotation();
  const PinholeCamera cam(rig_.camera);
  const PocPlan plan = Plan(l, r, R_WB);
  const Eigen::Vector2d cl = plan.cl;
  const double d0 = plan.d0;
  m.coarse_disparity_px = d0;
  double d = d0;
  double sigma_d = options_.subpixel ? std::hypot(std::hypot(l.sigma_px.x(), r.sigma_px.x()), options_.centroid_sigma_floor_px)
                                     : 1.0 / std::sqrt(6.0);  // two roundings
  if (options_.use_poc) {
    const int n = plan.n, shift0 = plan.shift0;
    const cv::Rect wl = plan.wl, wr = plan.wr;
    const cv::Rect frame(0, 0, left.cols, left.rows);
    m.window_px = n;
    if (!wl.empty() && (wl & frame) == wl && (wr & frame) == wr) {
      const PhaseCorrelator& poc = correlators_[static_cast<std::size_t>(std::log2(n / 32))];
      const PocResult pr = options_.poc_1d ? poc.Correlate1D(left(wl), right(wr)) : poc.Correlate(left(wl), right(wr));
      m.poc_windows = {wl, wr};
      m.poc_peak = pr.peak;
      if (pr.valid) {
        // The right window starts shift0 px left of the left one; the landmark sits (shift0 - d)
        // px right of where it sits in the left window: B(x) = A(x - (shift0 - d)).
        m.poc_disparity_px = shift0 - pr.shift_px.x() - (synced ? right_sync_px.x() : 0.0);
        m.poc_sigma_px = options_.subpixel ? std::hypot(pr.sigma_px.x(), options_.poc_sigma_floor_px) : 1.0 / std::sqrt(12.0);
        m.used_poc = true;
        if (options_.combine && options_.subpixel) {
          const double wc = 1.0 / (sigma_d * sigma_d), wp = 1.0 / (m.poc_sigma_px * m.poc_sigma_px);
          d = (wc * d + wp * m.poc_disparity_px) / (wc + wp);
          sigma_d = 1.0 / std::sqrt(wc + wp);
        } else {
          d = m.poc_disparity_px;
          sigma_d = m.poc_sigma_px;
        }
      } else {
        m.poc_note = std::string("POC not used: ") + pr.reason;
      }
    } else {
      m.poc_note = "POC not used: its window leaves the image";
    }
  }
  if (right_sync_sigma_px > 0.0 && std::isfinite(right_sync_sigma_px)) sigma_d = std::hypot(sigma_d, right_sync_sigma_px);
  if (!(d > 0.0) || !std::isfinite(d)) {
    m.reason = "disparity " + std::to_string(d) + " px: expected > 0 (the landmark must be in front of both cameras)";
    return m;
  }
  const double Z = fx * b / d;
  const Eigen::Vector2d xn = cam.PixelToNormalized(cl);  // rectified: no distortion
  m.p_SL = Eigen::Vector3d(Z * xn.x(), Z * xn.y(), Z) + Eigen::Vector3d(-0.5 * b, 0.0, 0.0);
  const double h = -(R_WS * m.p_SL).z();
  if (!std::isfinite(h) || !(h > 0.0)) {
    m.reason = "height " + std::to_string(h) + " m: the landmark is not below the rig";
    return m;
  }
  {
    const double max_h = MaxVisibleHeightM(fx, options_.landmark_radius_m > 0 ? options_.landmark_radius_m : 0.1);
    const std::string why = ImplausibleHeightReason(h, h * sigma_d / d, max_h);
    if (!why.empty()) {
      m.reason = why;
      return m;
    }
  }
  m.disparity_px = d;
  m.sigma_disparity_px = sigma_d;
  m.depth_m = Z;
  m.sigma_depth_m = Z * sigma_d / d;
  m.height_m = h;
  m.sigma_height_m = h * sigma_d / d;
  if (options_.calibration.known()) {
    m.sigma_systematic_height_m = StereoSystematicHeightSigma(options_.calibration, fx, b, d, xn, m.p_SL, R_WS).total_m;
    m.sigma_height_m = std::hypot(m.sigma_height_m, m.sigma_systematic_height_m);
  }
  m.valid = true;
  return m;
}

}  // namespace qs
