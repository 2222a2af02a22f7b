#include "core/estimation/monocular.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/geometry/disk_image.h"

namespace qs {

namespace {
constexpr double kJpegEdgePxPerScale = 0.10;  // tests/bench/mjpg_edge_eval (monocular.h)
constexpr double kJpegEdgeFloorPx = 0.035;
}  // namespace

double JpegEdgeSigmaPx(int quality) {
  if (quality <= 0) return 0.0;
  const int q = std::min(quality, 100);
  const double scale = q < 50 ? 50.0 / q : (200.0 - 2.0 * q) / 100.0;
  return std::hypot(kJpegEdgePxPerScale * scale, kJpegEdgeFloorPx);
}

HeightEstimate MonocularMeasurement::ToHeightEstimate(std::int64_t t_ns) const {
  HeightEstimate e = MakeHeightEstimate(t_ns, HeightSource::kMonocular, valid, height_m, sigma_height_m, reason);
  if (e.valid) e.sigma_systematic_m = sigma_systematic_height_m;
  return e;
}

MonocularHeightEstimator::MonocularHeightEstimator(const CameraIntrinsics& camera, const MonocularHeightOptions& options)
    : camera_(camera), options_(options) {
  camera_.Validate("monocular estimator: camera.");
  auto require = [](bool ok, const char* field, const char* expected) {
    if (!ok) throw std::invalid_argument(std::string("monocular estimator: ") + field + ": expected " + expected);
  };
  require(std::isfinite(options.landmark_radius_m) && options.landmark_radius_m > 0, "landmark_radius_m", "a radius > 0 (m)");
  require(std::isfinite(options.radius_rel_sigma) && options.radius_rel_sigma >= 0, "radius_rel_sigma", "a value >= 0");
  require(std::isfinite(options.edge_sigma_px) && options.edge_sigma_px >= 0, "edge_sigma_px", "a value >= 0 (px)");
  require(std::isfinite(options.area_floor_px2) && options.area_floor_px2 >= 0, "area_floor_px2", "a value >= 0 (px^2)");
  require(std::isfinite(options.min_radius_px) && options.min_radius_px > 0, "min_radius_px", "a value > 0 (px)");
  require(std::isfinite(options.border_margin_px) && options.border_margin_px >= 0, "border_margin_px", "a value >= 0 (px)");
  require(std::isfinite(options.focal_rel_sigma) && options.focal_rel_sigma >= 0 && options.focal_rel_sigma <= 0.5,
          "focal_rel_sigma", "a value in [0, 0.5]");
}

MonocularMeasurement MonocularHeightEstimator::Estimate(bool found, const LandmarkMeasurement& l,
                                                        const RigidTransform& X_SC, const Eigen::Matrix3d& R_WS,
                                                        int jpeg_quality) const {
  MonocularMeasurement m;
  if (!found) {
    m.reason = "landmark not found";
    return m;
  }
  if (!(l.area_px2 > 0) || !(l.radius_px >= options_.min_radius_px)) {
    m.reason = "landmark too small for its size to tell the range (radius " + std::to_string(l.radius_px) + " px)";
    return m;
  }
  const PinholeCamera cam(camera_);
  const double margin = l.radius_px * 1.5 + options_.border_margin_px;
  if (!cam.InImage(l.centroid_px, margin)) {
    m.reason = "landmark too close to the image border to measure its size";
    return m;
  }
  const Eigen::Matrix3d R_WC = R_WS * X_SC.rotation();
  const double r = options_.landmark_radius_m;
  const double f = std::sqrt(camera_.fx_px * camera_.fy_px);
  Eigen::Vector2d centroid = l.centroid_px;
  double s = 0.0;
  Eigen::Vector3d ray_C;
  for (int it = 0; it < 8; ++it) {
    const auto ray = cam.PixelRay(centroid);
    if (!ray) {
      m.reason = "the landmark pixel cannot be undistorted";
      return m;
    }
    ray_C = ray->normalized();
    const double cos_theta = std::abs((R_WC * ray_C).z());
    if (!(cos_theta > 0.05)) {
      m.reason = "the landmark is seen almost edge-on";
      return m;
    }
    if (it == 0) s = f * r * std::sqrt(M_PI * cos_theta / l.area_px2);
    // The disk centre at s along the ray; the camera posed so that the centre is the origin.
    const RigidTransform X_WC(R_WC, -(R_WC * (s * ray_C)));
    const auto d = DiskCentroidOffset(cam, X_WC, r);
    if (!d || !(d->area_px2 > 0)) {
      m.reason = "degenerate view of the landmark";
      return m;
    }
    const double s_new = s * std::sqrt(d->area_px2 / l.area_px2);
    centroid = l.centroid_px - d->offset_px;  // the image of the disk's centre
    const bool done = std::abs(s_new - s) < 1e-9 * s;
    s = s_new;
    if (done) break;
  }
  const double camera_height = -(R_WC * (s * ray_C)).z();
  const double h = camera_height - (R_WS * X_SC.translation()).z();
  if (!std::isfinite(h) || !(h > 0)) {
    m.reason = "the landmark is not below the camera";
    return m;
  }
  const double sigma_A =
      std::hypot(std::hypot(l.sigma_area_px2, 2 * M_PI * l.radius_px * options_.edge_sigma_px), options_.area_floor_px2);
  const double rel = std::hypot(0.5 * sigma_A / l.area_px2, options_.radius_rel_sigma);
  // What this camera can see of this landmark bounds the height it can report (height_estimate.h).
  const std::string why = ImplausibleHeightReason(h, camera_height * rel, MaxVisibleHeightM(f, r));
  if (!why.empty()) {
    m.reason = why;
    return m;
  }
  m.valid = true;
  m.height_m = h;
  m.range_m = s;
  m.sigma_height_m = camera_height * rel;
  // The systematic parts: the focal length's and the compression's (a rim moved by e px all
  // round moves the area by 2 pi r e, the height by e / r of itself).
  const double rel_jpeg = 0.5 * 2 * M_PI * l.radius_px * JpegEdgeSigmaPx(jpeg_quality) / l.area_px2;
  const double rel_sys = std::hypot(options_.focal_rel_sigma, rel_jpeg);
  if (rel_sys > 0) {
    m.sigma_systematic_height_m = std::abs(camera_height) * rel_sys;
    m.sigma_height_m = std::hypot(m.sigma_height_m, m.sigma_systematic_height_m);
  }
  return m;
}

MonocularMeasurement MonocularHeightEstimator::Combine(const MonocularMeasurement& a, const MonocularMeasurement& b) {
  if (!a.valid) return b.valid ? b : a;
  if (!b.valid) return a;
  const double wa = 1.0 / (a.sigma_height_m * a.sigma_height_m), wb = 1.0 / (b.sigma_height_m * b.sigma_height_m);
  MonocularMeasurement m = a;
  m.height_m = (wa * a.height_m + wb * b.height_m) / (wa + wb);
  m.range_m = 0.5 * (a.range_m + b.range_m);
  // The two cameras' size errors are mostly common (same blur, same colour model): do not
  // claim the sqrt(2) of independent errors; report the better camera's sigma.
  m.sigma_height_m = std::min(a.sigma_height_m, b.sigma_height_m);
  // The focal error is common to the two (one rectified f): it does not average down.
  m.sigma_systematic_height_m = (wa * a.sigma_systematic_height_m + wb * b.sigma_systematic_height_m) / (wa + wb);
  m.sigma_systematic_height_m = std::min(m.sigma_systematic_height_m, m.sigma_height_m);
  return m;
}

}  // namespace qs
