#include "core/geometry/ray_triangulation.h"

#include <gtest/gtest.h>

#include <random>

namespace qs {
namespace {

TEST(RayTriangulation, ExactRaysReturnThePointTo1e9) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    std::vector<Ray> rays;
    for (int i = 0; i < 2 + k % 3; ++i) {
      const Eigen::Vector3d o(u(rng), u(rng), u(rng) - 5.0);
      rays.push_back({o, (p - o) * (0.5 + std::abs(u(rng))), 1.0 + i});
    }
    const RayIntersection r = TriangulateRays(rays);
    ASSERT_TRUE(r.valid) << r.reason;
    EXPECT_LT((r.point - p).norm(), 1e-9);
    EXPECT_LT(r.max_miss_m, 1e-9);
    for (std::size_t i = 0; i < rays.size(); ++i)
      EXPECT_NEAR(r.range_m[i], (p - rays[i].origin).norm(), 1e-9);
  }
}

TEST(RayTriangulation, SkewRaysGiveTheMidpointOfTheCommonPerpendicular) {
  // x axis at z = 0 and the y axis shifted to z = 2: closest points (0,0,0) and (0,0,2).
  const RayIntersection r = TriangulateRays({{Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d::UnitX(), 1},
                                             {Eigen::Vector3d(0, -1, 2), Eigen::Vector3d::UnitY(), 1}});
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_LT((r.point - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
  EXPECT_NEAR(r.max_miss_m, 1.0, 1e-12);
  // Weights pull the point towards the more certain ray.
  const RayIntersection w = TriangulateRays({{Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d::UnitX(), 3},
                                             {Eigen::Vector3d(0, -1, 2), Eigen::Vector3d::UnitY(), 1}});
  EXPECT_NEAR(w.point.z(), 0.5, 1e-12);
}

TEST(RayTriangulation, ParallelAndDivergingRaysAreInvalidWithAReason) {
  const RayIntersection par = TriangulateRays({{Eigen::Vector3d(-0.075, 0, 0), Eigen::Vector3d::UnitZ(), 1},
                                               {Eigen::Vector3d(0.075, 0, 0), Eigen::Vector3d::UnitZ(), 1}});
  EXPECT_FALSE(par.valid);
  EXPECT_NE(par.reason.find("parallel"), std::string::npos) << par.reason;
  // Lines that meet behind the origins (the cameras look apart).
  const RayIntersection div = TriangulateRays({{Eigen::Vector3d(-0.075, 0, 0), Eigen::Vector3d(-0.1, 0, 1), 1},
                                               {Eigen::Vector3d(0.075, 0, 0), Eigen::Vector3d(0.1, 0, 1), 1}});
  EXPECT_FALSE(div.valid);
  EXPECT_NE(div.reason.find("diverge"), std::string::npos) << div.reason;
  EXPECT_TRUE(div.point.allFinite());
  EXPECT_FALSE(TriangulateRays({{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 1}}).valid);
  EXPECT_FALSE(TriangulateRays({{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1},
                                {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), 1}}).valid);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(TriangulateRays({{Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::UnitZ(), 1},
                                {Eigen::Vector3d::UnitX(), Eigen::Vector3d(-1, 0, 1), 1}}).valid);
}

}  // namespace
}  // namespace qs
