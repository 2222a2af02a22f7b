#include "core/estimation/vergence.h"

#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "core/estimation/height_estimate.h"
#include "core/geometry/ray_triangulation.h"
#include "core/geometry/disk_image.h"

namespace qs {
namespace {

// The estimator's inputs as one vector: pan1, tilt1, pan2, tilt2 (rad), u1, v1, u2, v2 (px).
using Inputs = Eigen::Matrix<double, 8, 1>;

struct Point {
  bool valid = false;
  std::string reason;
  Eigen::Vector3d p_S = Eigen::Vector3d::Zero();
  double miss_m = 0.0;
};

double HeightOf(const Eigen::Vector3d& p_SL, const Eigen::Matrix3d& R_WS) { return -(R_WS * p_SL).z(); }

Point ClosedFormPoint(const Inputs& x, double D) {
  const ClosedFormVergence c = VergenceClosedForm(x[0], x[2], x[3], D);
  return {c.valid, c.reason, c.p_SL, 0.0};
}

Point RefinedPoint(const Inputs& x, const VergenceRig& rig, const PinholeCamera& cam) {
  std::vector<Ray> rays(2);
  for (int i = 0; i < 2; ++i) {
    const PanTiltHead& head = rig.head(i + 1);
    const RigidTransform X_SC = head.X_SC({x[2 * i], x[2 * i + 1]});
    const auto ray_C = cam.PixelRay(Eigen::Vector2d(x[4 + 2 * i], x[5 + 2 * i]));
    if (!ray_C) return {false, "head " + std::to_string(i + 1) + ": the landmark pixel cannot be undistorted", {}, 0};
    rays[static_cast<std::size_t>(i)] = {X_SC.translation(), X_SC.rotation() * *ray_C, 1.0};
  }
  // The closed form's degeneracy test, on the lines of sight this estimator intersects: their
  // angles towards each other in the plane of the baseline (head 1 at -D/2 looks towards +x,
  // head 2 towards -x). Nearly parallel or diverging lines of sight are degenerate here too,
  // not a valid far estimate.
  const Eigen::Vector3d& d1 = rays[0].direction;
  const Eigen::Vector3d& d2 = rays[1].direction;
  const ClosedFormVergence degeneracy =
      VergenceClosedForm(std::atan2(d1.x(), d1.z()), std::atan2(-d2.x(), d2.z()),
                         std::atan2(d2.y(), std::hypot(d2.x(), d2.z())), rig.separation_m());
  if (!degeneracy.valid) return {false, std::string("degenerate geometry: ") + degeneracy.reason, {}, 0};
  const RayIntersection r = TriangulateRays(rays);
  if (!r.valid) return {false, r.reason, {}, 0};
  return {true, "", r.point, r.max_miss_m};
}

}  // namespace

const char* VergenceMethodName(VergenceMethod m) {
  return m == VergenceMethod::kClosedForm ? "closed_form" : "refined";
}

ClosedFormVergence VergenceClosedForm(double a1_rad, double a2_rad, double a3_rad, double separation_m) {
  ClosedFormVergence c;
  const double D = separation_m;
  if (!(std::isfinite(a1_rad) && std::isfinite(a2_rad) && std::isfinite(a3_rad) && std::isfinite(D) && D > 0)) {
    c.reason = "non-finite joint angle or separation";
    return c;
  }
  if (std::abs(a1_rad) >= 0.5 * M_PI - 1e-9 || std::abs(a2_rad) >= 0.5 * M_PI - 1e-9 ||
      std::abs(a3_rad) >= 0.5 * M_PI - 1e-9) {
    c.reason = "a joint angle at or beyond 90 deg";
    return c;
  }
  const double sum = std::tan(a1_rad) + std::tan(a2_rad);
  // Nearly parallel lines of sight meet beyond any plausible height (height_estimate.h): that is
  // degenerate too, not a valid far estimate. Both estimators share this test.
  if (!(sum > D / kMaxPlausibleHeightM)) {
    c.reason = "the lines of sight are parallel or diverge (tan a1 + tan a2 <= D / 1000 m)";
    return c;
  }
  c.depth_m = D / sum;
  c.p_m = c.depth_m * std::tan(a1_rad);
  c.R_m = std::hypot(D - c.p_m, c.depth_m);
  c.Q_m = c.R_m * std::tan(a3_rad);
  c.p_SL = Eigen::Vector3d(-0.5 * D + c.p_m, c.Q_m, c.depth_m);
  if (!c.p_SL.allFinite()) {
    c.reason = "non-finite result";
    return c;
  }
  c.valid = true;
  return c;
}

Eigen::Matrix3d VergenceClosedFormJacobian(double a1, double a2, double a3, double D) {
  const double t1 = std::tan(a1), t2 = std::tan(a2), t3 = std::tan(a3);
  const double sec1 = 1 + t1 * t1, sec2 = 1 + t2 * t2, sec3 = 1 + t3 * t3;
  const double s = t1 + t2, Z = D / s, p = Z * t1, R = std::hypot(D - p, Z);
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  const Eigen::Vector2d dZ(-Z * sec1 / s, -Z * sec2 / s);   // by a1, a2
  const Eigen::Vector2d dp(t1 * dZ[0] + Z * sec1, t1 * dZ[1]);
  for (int i = 0; i < 2; ++i) {
    const double dR = (Z * dZ[i] - (D - p) * dp[i]) / R;
    J.col(i) = Eigen::Vector3d(dp[i], t3 * dR, dZ[i]);
  }
  J.col(2) = Eigen::Vector3d(0.0, R * sec3, 0.0);
  return J;
}

VergenceNoise VergenceNoise::FromEncoder(const EncoderSpec& encoder) {
  VergenceNoise n;
  n.encoder_sigma_rad = encoder.step_rad / std::sqrt(12.0);
  n.backlash_sigma_rad = encoder.backlash_rad / std::sqrt(12.0);
  n.offset_sigma_rad = encoder.offset_sigma_rad;
  return n;
}

double VergenceNoise::AngleSigma() const {
  return std::sqrt(encoder_sigma_rad * encoder_sigma_rad + backlash_sigma_rad * backlash_sigma_rad +
                   offset_sigma_rad * offset_sigma_rad);
}

HeightEstimate VergenceMeasurement::ToHeightEstimate(std::int64_t t_ns) const {
  HeightEstimate e = MakeHeightEstimate(t_ns, HeightSource::kVergence, valid, height_m, sigma_height_m, reason);
  if (e.valid) e.sigma_systematic_m = sigma_systematic_height_m;
  return e;
}

VergenceHeightEstimator::VergenceHeightEstimator(const VergenceRig& rig, const VergenceNoise& noise,
                                                 const VergenceHeightOptions& options)
    : rig_(rig), noise_(noise), options_(options) {
  rig_.Validate("vergence rig: ");
  auto require = [](bool ok, const char* field, const char* expected) {
    if (!ok) throw std::invalid_argument(std::string("vergence estimator: ") + field + ": expected " + expected);
  };
  require(std::isfinite(noise.encoder_sigma_rad) && noise.encoder_sigma_rad >= 0, "encoder_sigma_rad", "a finite value >= 0");
  require(std::isfinite(noise.backlash_sigma_rad) && noise.backlash_sigma_rad >= 0, "backlash_sigma_rad", "a finite value >= 0");
  require(std::isfinite(noise.offset_sigma_rad) && noise.offset_sigma_rad >= 0, "offset_sigma_rad", "a finite value >= 0");
  require(std::isfinite(noise.pixel_sigma_floor_px) && noise.pixel_sigma_floor_px >= 0, "pixel_sigma_floor_px",
          "a finite value >= 0");
  require(std::isfinite(options.landmark_radius_m) && options.landmark_radius_m >= 0, "landmark_radius_m",
          "a finite value >= 0");
  require(options.max_miss_m > 0, "max_miss_m", "a value > 0");
  options.calibration.Validate("vergence estimator: calibration.");
}

VergenceMeasurement VergenceHeightEstimator::Estimate(bool found1, const LandmarkMeasurement& l1, bool found2,
                                                      const LandmarkMeasurement& l2, const HeadAngles& measured,
                                                      const Eigen::Matrix3d& R_WB) const {
  VergenceMeasurement m;
  m.method = options_.method;
  if (!found1 || !found2) {
    m.reason = !found1 && !found2 ? "landmark in neither head's image"
                                  : (!found1 ? "landmark not in head 1's image" : "landmark not in head 2's image");
    return m;
  }
  Inputs x;
  x << measured.head1.pan_rad, measured.head1.tilt_rad, measured.head2.pan_rad, measured.head2.tilt_rad,
      l1.centroid_px.x(), l1.centroid_px.y(), l2.centroid_px.x(), l2.centroid_px.y();
  if (!x.allFinite()) {
    m.reason = "non-finite joint angle or centroid";
    return m;
  }
  const PinholeCamera cam(rig_.camera);
  const Eigen::Matrix3d R_WS = R_WB * rig_.X_BS.rotation();
  const double D = rig_.separation_m();
  const bool closed = options_.method == VergenceMethod::kClosedForm;

  // Perspective correction of the centroids: the offset of the disk's image centroid from the
  // image of its centre, in each camera (as in stereo_height.h). It depends on the landmark's
  // position, so it is computed from a refined estimate and iterated (the offset falls as 1/Z^3,
  // the first estimate can be 4 % off at 0.5 m; three rounds converge to well below 0.01 px).
  // The corrected pixels also give the closed form its pointing error (below).
  const Inputs measured_x = x;
  if (options_.landmark_radius_m > 0) {
    for (int round = 0; round < 3; ++round) {
      const Point est = RefinedPoint(x, rig_, cam);
      if (!est.valid) break;
      const RigidTransform X_WS(R_WS, -(R_WS * est.p_S));  // the disk centre at the world origin
      for (int i = 0; i < 2; ++i) {
        const RigidTransform X_WC = X_WS * rig_.head(i + 1).X_SC({x[2 * i], x[2 * i + 1]});
        const auto d = DiskCentroidOffset(cam, X_WC, options_.landmark_radius_m);
        if (d) x.segment<2>(4 + 2 * i) = measured_x.segment<2>(4 + 2 * i) - d->offset_px;
      }
    }
  }
  auto evaluate = [&](const Inputs& xi) { return closed ? ClosedFormPoint(xi, D) : RefinedPoint(xi, rig_, cam); };
  const Point p = evaluate(x);
  if (!p.valid) {
    m.reason = p.reason;
    return m;
  }
  if (!closed && p.miss_m > options_.max_miss_m) {
    m.reason = "the two lines of sight miss each other by " + std::to_string(p.miss_m) + " m";
    return m;
  }
  if (!(p.p_S.z() > 0)) {
    m.reason = "the landmark is behind the rig";
    return m;
  }
  const double h = HeightOf(p.p_S, R_WS);
  if (!(h > 0) || !std::isfinite(h)) {
    m.reason = "the landmark is not below the rig";
    return m;
  }

  // First-order uncertainty by central differences.
  std::array<double, 8> sigma{};
  const double sa = noise_.AngleSigma();
  for (int i = 0; i < 4; ++i) sigma[static_cast<std::size_t>(i)] = sa;
  const std::array<const LandmarkMeasurement*, 2> lm{&l1, &l2};
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector2d s = lm[static_cast<std::size_t>(i)]->sigma_px;
    sigma[static_cast<std::size_t>(4 + 2 * i)] = std::hypot(s.x(), noise_.pixel_sigma_floor_px);
    sigma[static_cast<std::size_t>(5 + 2 * i)] = std::hypot(s.y(), noise_.pixel_sigma_floor_px);
  }
  std::array<double, 8> J{};
  double var = 0.0;
  for (int k = 0; k < 8; ++k) {
    const double step = k < 4 ? 1e-6 : 1e-3;
    Inputs xp = x, xm = x;
    xp[k] += step;
    xm[k] -= step;
    const Point pp = evaluate(xp), pm = evaluate(xm);
    if (!pp.valid || !pm.valid) {
      m.reason = "degenerate geometry: the estimate is not differentiable here";
      return m;
    }
    J[static_cast<std::size_t>(k)] = (HeightOf(pp.p_S, R_WS) - HeightOf(pm.p_S, R_WS)) / (2 * step);
    var += J[static_cast<std::size_t>(k)] * J[static_cast<std::size_t>(k)] * sigma[static_cast<std::size_t>(k)] *
           sigma[static_cast<std::size_t>(k)];
  }
  // How far each landmark sits off its camera's optical axis, as angles.
  for (int i = 0; i < 2; ++i) {
    const auto ray = cam.PixelRay(lm[static_cast<std::size_t>(i)]->centroid_px);
    if (ray) m.pointing_error_rad[i] = std::atan2(ray->head<2>().norm(), ray->z());
  }
  if (closed) {
    // The error the closed form makes by ignoring where the landmark's centre is in each image
    // (the pointing residual of the tracking loop, and the perspective offset of the centroid):
    // the joint angles that would fixate it minus the measured ones, through the sensitivity of
    // h to a1, a2, a3. This frame's error, known to first order, so it adds linearly (signed):
    // a lateral lag of both heads cancels in tan a1 + tan a2, a vergence error does not.
    const Point at = RefinedPoint(x, rig_, cam);
    if (at.valid) {
      double bias = 0.0;
      for (int i = 0; i < 2; ++i) {
        const PanTiltHead& head = rig_.head(i + 1);
        const auto q = head.FixationAngles(at.p_S);
        if (!q) continue;
        if (i == 0) bias += J[0] * (q->pan_rad - x[0]);
        if (i == 1) bias += J[2] * (q->pan_rad - x[2]) + J[3] * (q->tilt_rad - x[3]);
      }
      var += bias * bias;
    }
  }
  m.sigma_height_m = std::sqrt(var);
  if (options_.calibration.known()) {
    // The encoder offsets: systematic, one per joint (vergence.h).
    const std::array<double, 4>& so = options_.calibration.encoder_offset_rad;
    double sys_var = 0.0;
    if (closed) {
      const Eigen::Matrix3d Jc = VergenceClosedFormJacobian(x[0], x[2], x[3], D);
      const Eigen::RowVector3d dh = -R_WS.row(2) * Jc;  // by a1 (head 1 pan), a2 (head 2 pan), a3 (head 2 tilt)
      sys_var = std::pow(dh[0] * so[0], 2) + std::pow(dh[1] * so[2], 2) + std::pow(dh[2] * so[3], 2);
    } else {
      for (int k = 0; k < 4; ++k) {
        const double sk = so[static_cast<std::size_t>(k)];
        if (!(sk > 0)) continue;
        Inputs xp = x, xm = x;
        xp[k] += sk;
        xm[k] -= sk;
        const Point pp = evaluate(xp), pm = evaluate(xm);
        // Off the estimator's domain at one sigma: the first-order term instead.
        const double dh = pp.valid && pm.valid ? 0.5 * (HeightOf(pp.p_S, R_WS) - HeightOf(pm.p_S, R_WS))
                                               : J[static_cast<std::size_t>(k)] * sk;
        sys_var += dh * dh;
      }
    }
    m.sigma_systematic_height_m = std::sqrt(sys_var);
    m.sigma_height_m = std::hypot(m.sigma_height_m, m.sigma_systematic_height_m);
  }
  {
    const std::string why = ImplausibleHeightReason(
        h, m.sigma_height_m, MaxVisibleHeightM(rig_.camera.fx_px, options_.landmark_radius_m > 0 ? options_.landmark_radius_m : 0.1));
    if (!why.empty()) {
      m.reason = why;
      return m;
    }
  }
  m.valid = true;
  m.height_m = h;
  m.depth_m = p.p_S.z();
  m.p_SL = p.p_S;
  m.miss_m = p.miss_m;
  const ClosedFormVergence cf = VergenceClosedForm(x[0], x[2], x[3], D);
  if (cf.valid) m.closed_form_height_m = HeightOf(cf.p_SL, R_WS);
  return m;
}

}  // namespace qs
