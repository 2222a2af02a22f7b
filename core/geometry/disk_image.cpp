#include "core/geometry/disk_image.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <vector>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Gauss-Legendre nodes and weights on [0, 1].
void GaussLegendre01(int n, std::vector<double>* x, std::vector<double>* wt) {
  x->resize(static_cast<std::size_t>(n));
  wt->resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double step = p1 / dp;
      z -= step;
      if (std::abs(step) < 1e-15) break;
    }
    (*x)[static_cast<std::size_t>(i)] = 0.5 * (1.0 - z);
    (*wt)[static_cast<std::size_t>(i)] = 1.0 / ((1.0 - z * z) * dp * dp);  // 2/((1-z^2)p'^2) / 2
  }
}

}  // namespace

DiskImage ImageOfDisk(const PinholeCamera& camera, const RigidTransform& X_WC, const Eigen::Vector3d& center_W,
                      double radius_m) {
  DiskImage out;
  const RigidTransform X_CW = X_WC.inverse();
  const auto c = camera.Project(X_CW * center_W);
  if (!c || !(radius_m > 0)) return out;
  out.center_px = *c;
  out.depth_m = (X_CW * center_W).z();

  constexpr int kRadial = 24, kAngular = 192;
  std::vector<double> rx, rw;
  GaussLegendre01(kRadial, &rx, &rw);
  const double h = 1e-6 * radius_m;  // finite-difference step for the Jacobian (m)
  double area = 0.0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  auto project = [&](double x, double y, Eigen::Vector2d* px) {
    const auto q = camera.Project(X_CW * (center_W + Eigen::Vector3d(x, y, 0.0)));
    if (!q) return false;
    *px = *q;
    return true;
  };
  for (int j = 0; j < kAngular; ++j) {
    const double a = 2.0 * kPi * j / kAngular;
    const double ca = std::cos(a), sa = std::sin(a);
    Eigen::Vector2d edge;
    if (!project(radius_m * ca, radius_m * sa, &edge)) return out;
    u0 = std::min(u0, edge.x());
    u1 = std::max(u1, edge.x());
    v0 = std::min(v0, edge.y());
    v1 = std::max(v1, edge.y());
    for (int i = 0; i < kRadial; ++i) {
      const double r = radius_m * rx[static_cast<std::size_t>(i)];
      const double x = r * ca, y = r * sa;
      Eigen::Vector2d q, qx0, qx1, qy0, qy1;
      if (!project(x, y, &q) || !project(x - h, y, &qx0) || !project(x + h, y, &qx1) ||
          !project(x, y - h, &qy0) || !project(x, y + h, &qy1)) {
        return out;
      }
      Eigen::Matrix2d J;
      J.col(0) = (qx1 - qx0) / (2 * h);
      J.col(1) = (qy1 - qy0) / (2 * h);
      // dA_image = |det J| dA_floor, dA_floor = r dr da.
      const double wgt = std::abs(J.determinant()) * r * radius_m * rw[static_cast<std::size_t>(i)] * (2.0 * kPi / kAngular);
      area += wgt;
      moment += wgt * q;
    }
  }
  out.valid = area > 0;
  if (!out.valid) return out;
  out.area_px2 = area;
  out.centroid_px = moment / area;
  out.radius_px = std::sqrt(area / kPi);
  const CameraIntrinsics& k = camera.intrinsics();
  out.in_image = u0 >= -0.5 && v0 >= -0.5 && u1 <= k.width_px - 0.5 && v1 <= k.height_px - 0.5;
  return out;
}

std::optional<Ellipse> ConicImageOfCircle(const CameraIntrinsics& intrinsics, const RigidTransform& X_WC,
                                          const Eigen::Vector3d& center_W, double radius_m) {
  // Floor point (x, y, 1) -> pixel: H = K [r1 r2 t] with X_CW = (R, t), for the plane z = z0.
  const RigidTransform X_CW = X_WC.inverse();
  Eigen::Matrix3d H;
  H.col(0) = X_CW.rotation().col(0);
  H.col(1) = X_CW.rotation().col(1);
  H.col(2) = X_CW.rotation().col(2) * center_W.z() + X_CW.translation();
  H = intrinsics.K() * H;
  if (std::abs(H.determinant()) < 1e-15) return std::nullopt;
  Eigen::Matrix3d Cf;
  const double cx = center_W.x(), cy = center_W.y();
  Cf << 1, 0, -cx, 0, 1, -cy, -cx, -cy, cx * cx + cy * cy - radius_m * radius_m;
  const Eigen::Matrix3d Hi = H.inverse();
  Eigen::Matrix3d C = Hi.transpose() * Cf * Hi;
  C = 0.5 * (C + C.transpose());
  const Eigen::Matrix2d M = C.topLeftCorner<2, 2>();
  const double detM = M.determinant();
  if (!(detM > 0)) return std::nullopt;  // not an ellipse (the circle crosses the camera plane)
  const Eigen::Vector2d d = C.topRightCorner<2, 1>();
  Ellipse e;
  e.center_px = -M.inverse() * d;
  const double kval = C(2, 2) + d.dot(e.center_px);  // conic value at the centre
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(M);
  const Eigen::Vector2d lam = eig.eigenvalues();
  if (!(-kval / lam(0) > 0) || !(-kval / lam(1) > 0)) return std::nullopt;
  e.semi_major_px = std::sqrt(-kval / lam(0));
  e.semi_minor_px = std::sqrt(-kval / lam(1));
  if (e.semi_minor_px > e.semi_major_px) std::swap(e.semi_major_px, e.semi_minor_px);
  e.area_px2 = kPi * e.semi_major_px * e.semi_minor_px;
  return e;
}

std::optional<DiskPerspective> DiskCentroidOffset(const PinholeCamera& camera, const RigidTransform& X_WC,
                                                  double radius_m) {
  const auto e = ConicImageOfCircle(camera.intrinsics(), X_WC, Eigen::Vector3d::Zero(), radius_m);
  const auto c = camera.Project(X_WC.inverse() * Eigen::Vector3d::Zero());
  if (!e || !c) return std::nullopt;
  return DiskPerspective{e->center_px - *c, e->area_px2};
}

}  // namespace qs
