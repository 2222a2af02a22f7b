#include "core/geometry/ray_triangulation.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace qs {

RayIntersection TriangulateRays(const std::vector<Ray>& rays, double min_angle_rad) {
  RayIntersection out;
  if (rays.size() < 2) {
    out.reason = "need at least two rays";
    return out;
  }
  std::vector<Eigen::Vector3d> d(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const double n = rays[i].direction.norm();
    if (!rays[i].origin.allFinite() || !std::isfinite(n) || n < 1e-300 || !(rays[i].weight > 0) ||
        !std::isfinite(rays[i].weight)) {
      out.reason = "ray " + std::to_string(i + 1) + " is not finite";
      return out;
    }
    d[i] = rays[i].direction / n;
  }
  // The largest angle between any two rays decides whether the system is determined.
  double max_sin = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j) max_sin = std::max(max_sin, d[i].cross(d[j]).norm());
  if (!(max_sin > std::sin(min_angle_rad))) {
    out.reason = "parallel rays";
    return out;
  }
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d[i] * d[i].transpose();
    A += rays[i].weight * P;
    b += rays[i].weight * P * rays[i].origin;
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (lu.rank() < 3) {
    out.reason = "parallel rays";
    return out;
  }
  const Eigen::Vector3d p = lu.solve(b);
  if (!p.allFinite()) {
    out.reason = "parallel rays";
    return out;
  }
  out.range_m.resize(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d r = p - rays[i].origin;
    out.range_m[i] = d[i].dot(r);
    out.max_miss_m = std::max(out.max_miss_m, (r - out.range_m[i] * d[i]).norm());
    if (!(out.range_m[i] > 0)) {
      out.reason = "rays diverge (they meet behind ray " + std::to_string(i + 1) + ")";
      return out;
    }
  }
  out.point = p;
  out.valid = true;
  return out;
}

}  // namespace qs
