#include "core/geometry/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

TEST(EulerZyx, MatchesEigenAngleAxisComposition) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> any(-kPi, kPi), half(-kPi / 2, kPi / 2);
  for (int i = 0; i < 1000; ++i) {
    const EulerZyx e{any(rng), half(rng), any(rng)};
    const Eigen::Matrix3d expected =
        (Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
    EXPECT_LT((RotationFromEulerZyx(e) - expected).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(EulerZyx, RoundTripAwayFromGimbalLock) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> any(-kPi + 1e-9, kPi), half(-kPi / 2 + 1e-6, kPi / 2 - 1e-6);
  for (int i = 0; i < 5000; ++i) {
    const EulerZyx e{any(rng), half(rng), any(rng)};
    const EulerZyx back = EulerZyxFromRotation(RotationFromEulerZyx(e));
    EXPECT_NEAR(WrapAngle(back.roll - e.roll), 0.0, 1e-9);
    EXPECT_NEAR(back.pitch, e.pitch, 1e-9);
    EXPECT_NEAR(WrapAngle(back.yaw - e.yaw), 0.0, 1e-9);
  }
}

TEST(EulerZyx, GimbalLockKeepsTheRotation) {
  // At pitch = +-pi/2 the angles are not unique, but the rotation they give back must be.
  for (double pitch : {kPi / 2, -kPi / 2}) {
    for (double roll : {-2.0, 0.0, 0.3, 1.2}) {
      for (double yaw : {-3.0, 0.0, 0.7}) {
        const Eigen::Matrix3d R = RotationFromEulerZyx({roll, pitch, yaw});
        const EulerZyx e = EulerZyxFromRotation(R);
        EXPECT_DOUBLE_EQ(e.roll, 0.0);
        EXPECT_NEAR(e.pitch, pitch, 1e-7);
        EXPECT_LT((RotationFromEulerZyx(e) - R).cwiseAbs().maxCoeff(), 1e-12);
        // pitch +pi/2 observes yaw - roll, pitch -pi/2 observes yaw + roll.
        const double observable = pitch > 0 ? yaw - roll : yaw + roll;
        EXPECT_NEAR(WrapAngle(e.yaw - observable), 0.0, 1e-9);
      }
    }
  }
}

TEST(EulerZyx, NamesFollowTheBodyAxes) {
  // A pure roll turns about body x, so the body y axis tips towards world z.
  const Eigen::Matrix3d R = RotationFromEulerZyx({0.1, 0.0, 0.0});
  EXPECT_NEAR(R(2, 1), std::sin(0.1), 1e-15);
  // A pure yaw turns body x towards world y.
  const Eigen::Matrix3d Y = RotationFromEulerZyx({0.0, 0.0, 0.2});
  EXPECT_NEAR(Y(1, 0), std::sin(0.2), 1e-15);
  // A pure positive pitch turns the nose (body x) down, towards -z_W.
  const Eigen::Matrix3d P = RotationFromEulerZyx({0.0, 0.3, 0.0});
  EXPECT_NEAR(P(2, 0), -std::sin(0.3), 1e-15);
}

TEST(Rotation, IsRotationAndFitToRotation) {
  const Eigen::Matrix3d R = RotationFromEulerZyx({0.4, -0.2, 1.0});
  EXPECT_TRUE(IsRotation(R));
  EXPECT_FALSE(IsRotation(-R));       // det -1
  EXPECT_FALSE(IsRotation(1.01 * R));  // not orthonormal
  Eigen::Matrix3d noisy = R;
  noisy(0, 1) += 1e-4;
  EXPECT_FALSE(IsRotation(noisy));
  const Eigen::Matrix3d fitted = FitToRotation(noisy);
  EXPECT_TRUE(IsRotation(fitted, 1e-12));
  EXPECT_LT((fitted - R).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_THROW(FitToRotation(Eigen::Matrix3d::Zero()), std::invalid_argument);
  Eigen::Matrix3d nan = R;
  nan(1, 1) = std::nan("");
  EXPECT_FALSE(IsRotation(nan));
  EXPECT_THROW(FitToRotation(nan), std::invalid_argument);
}

TEST(Rotation, SkewIsTheCrossProduct) {
  const Eigen::Vector3d v(0.3, -1.2, 2.0), u(-0.7, 0.1, 0.9);
  EXPECT_LT((Skew(v) * u - v.cross(u)).norm(), 1e-15);
  EXPECT_LT((Skew(v) + Skew(v).transpose()).norm(), 1e-15);
}

}  // namespace
}  // namespace qs
