// Least-squares intersection of rays: the point p minimising sum_i w_i |(I - d_i d_i^T)(p - o_i)|^2,
// the weighted squared distances from p to each ray's line. For two rays with equal weights it
// is the midpoint of their common perpendicular.
//
// Inputs: rays in one frame (any; the result is in the same frame), unit directions, origins in
// m. Invalid (with a reason, never NaN) when fewer than two rays, a direction is not a finite
// non-zero vector, the rays are parallel (no unique point), or the point lies behind a ray's
// origin (diverging rays: the lines meet behind the cameras).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace qs {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // normalised by TriangulateRays
  double weight = 1.0;                                   // 1 / sigma^2 of the distance to the line
};

struct RayIntersection {
  bool valid = false;
  std::string reason;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  std::vector<double> range_m;   // distance along each ray to the foot of the perpendicular from point
  double max_miss_m = 0.0;       // largest distance from point to a ray's line
};

// min_angle_rad: rays closer to parallel than this are rejected.
RayIntersection TriangulateRays(const std::vector<Ray>& rays, double min_angle_rad = 1e-7);

}  // namespace qs
