#include "core/geometry/rigid_transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

RigidTransform RandomTransform(std::mt19937& rng) {
  std::uniform_real_distribution<double> a(-3.0, 3.0), p(-5.0, 5.0);
  return RigidTransform(RotationFromEulerZyx({a(rng), 0.5 * a(rng), a(rng)}),
                        Eigen::Vector3d(p(rng), p(rng), p(rng)));
}

TEST(RigidTransform, ComposeAndInverseFollowTheFrames) {
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const RigidTransform X_AB = RandomTransform(rng), X_BC = RandomTransform(rng);
    const Eigen::Vector3d p_CQ(0.3 * i, -1.0, 2.0);
    // X_AC * p_CQ == X_AB * (X_BC * p_CQ)
    EXPECT_LT(((X_AB * X_BC) * p_CQ - X_AB * (X_BC * p_CQ)).norm(), 1e-12);
    EXPECT_TRUE((X_AB * X_AB.inverse()).IsNearlyEqualTo(RigidTransform(), 1e-12));
    EXPECT_TRUE((X_AB.inverse() * X_AB).IsNearlyEqualTo(RigidTransform(), 1e-12));
    // Agreement with Eigen's Isometry3d.
    EXPECT_LT((X_AB.isometry() * p_CQ - X_AB * p_CQ).norm(), 1e-12);
    EXPECT_LT((X_AB.matrix() * X_BC.matrix() - (X_AB * X_BC).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(RigidTransform, RejectsWhatIsNotARigidMotion) {
  EXPECT_THROW(RigidTransform(2.0 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()),
               std::invalid_argument);
  EXPECT_THROW(RigidTransform(-Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()),
               std::invalid_argument);
  EXPECT_THROW(RigidTransform(Eigen::Vector3d(0, std::nan(""), 0)), std::invalid_argument);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(3, 0) = 1.0;
  EXPECT_THROW(RigidTransform::FromMatrix4(T), std::invalid_argument);
  T(3, 0) = 0.0;
  T(0, 3) = 2.0;
  EXPECT_NEAR(RigidTransform::FromMatrix4(T).translation().x(), 2.0, 0.0);
}

}  // namespace
}  // namespace qs
