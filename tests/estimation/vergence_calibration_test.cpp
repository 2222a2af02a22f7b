#include "core/estimation/vergence_calibration.h"

#include <gtest/gtest.h>

#include <random>

#include "core/config/config.h"

namespace qs {
namespace {

// Fixations of targets at known positions by a rig whose true separation is D_true and whose
// encoders read true + offset; the cameras point near (not exactly at) each target.
std::vector<VergenceFixation> Fixations(const VergenceRig& true_rig, const std::array<double, 4>& offsets,
                                        const std::vector<double>& distances, double pixel_noise, std::mt19937* rng) {
  const PinholeCamera cam(true_rig.camera);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n(0, pixel_noise);
  std::vector<VergenceFixation> out;
  for (double Z : distances) {
    for (int k = 0; k < 3; ++k) {
      VergenceFixation f;
      f.p_SQ = Eigen::Vector3d(0.2 * u(*rng), 0.2 * u(*rng), Z);
      const auto q1 = true_rig.head1.FixationAngles(f.p_SQ), q2 = true_rig.head2.FixationAngles(f.p_SQ);
      const JointAngles t1{q1->pan_rad + 0.003 * u(*rng), q1->tilt_rad + 0.003 * u(*rng)};
      const JointAngles t2{q2->pan_rad + 0.003 * u(*rng), q2->tilt_rad + 0.003 * u(*rng)};
      f.measured = {{t1.pan_rad + offsets[0], t1.tilt_rad + offsets[1]}, {t2.pan_rad + offsets[2], t2.tilt_rad + offsets[3]}};
      f.pixel1 = *cam.Project(true_rig.head1.X_SC(t1).inverse() * f.p_SQ) + Eigen::Vector2d(n(*rng), n(*rng));
      f.pixel2 = *cam.Project(true_rig.head2.X_SC(t2).inverse() * f.p_SQ) + Eigen::Vector2d(n(*rng), n(*rng));
      out.push_back(f);
    }
  }
  return out;
}

TEST(VergenceCalibration, RecoversInjectedOffsetsAndSeparation) {
  const Config config;
  const VergenceRig nominal = config.MakeVergenceRig();  // D = 0.15
  const VergenceRig truth = VergenceRig::Symmetric(nominal.camera, 0.1523, nominal.X_BS);
  const std::array<double, 4> offsets{0.004, -0.0025, -0.0031, 0.0017};
  std::mt19937 rng(5);
  const auto exact = Fixations(truth, offsets, {0.5, 1.0, 2.0}, 0.0, &rng);
  const VergenceCalibration c = CalibrateVergence(nominal, exact);
  ASSERT_TRUE(c.valid) << c.reason;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(c.offsets_rad[static_cast<std::size_t>(i)], offsets[static_cast<std::size_t>(i)], 1e-8);
  EXPECT_NEAR(c.separation_m, 0.1523, 1e-8);
  EXPECT_LT(c.rms_residual_rad, 1e-9);
  EXPECT_EQ(c.residuals_rad.size(), 4 * exact.size());

  // With centroid noise, within 4 of the reported sigmas, and the corrected rig gives back the
  // true angles.
  const auto noisy = Fixations(truth, offsets, {0.5, 0.8, 1.2, 2.0, 3.0}, 0.1, &rng);
  const VergenceCalibration n = CalibrateVergence(nominal, noisy);
  ASSERT_TRUE(n.valid) << n.reason;
  for (int i = 0; i < 4; ++i) {
    const auto si = static_cast<std::size_t>(i);
    EXPECT_GT(n.sigma[si], 0.0);
    EXPECT_NEAR(n.offsets_rad[si], offsets[si], 4 * n.sigma[si] + 1e-6);
  }
  EXPECT_NEAR(n.separation_m, 0.1523, 4 * n.sigma[4] + 1e-6);
  EXPECT_NEAR(n.rms_residual_rad, 0.1 / nominal.camera.fx_px, 0.05 / nominal.camera.fx_px);
  EXPECT_NEAR(n.Apply(nominal).separation_m(), n.separation_m, 1e-12);
  const HeadAngles corrected = n.Correct(noisy[0].measured);
  EXPECT_NEAR(corrected.head1.pan_rad, noisy[0].measured.head1.pan_rad - n.offsets_rad[0], 1e-15);
}

TEST(VergenceCalibration, OneDistanceCannotSeparateOffsetsFromSeparation) {
  const Config config;
  const VergenceRig nominal = config.MakeVergenceRig();
  std::mt19937 rng(6);
  // Targets all on the centre line at one distance: pan offsets and D trade off exactly.
  std::vector<VergenceFixation> f;
  for (int k = 0; k < 4; ++k) {
    VergenceFixation x;
    x.p_SQ = Eigen::Vector3d(0, 0, 1.5);
    x.measured = {*nominal.head1.FixationAngles(x.p_SQ), *nominal.head2.FixationAngles(x.p_SQ)};
    x.pixel1 = x.pixel2 = Eigen::Vector2d(nominal.camera.cx_px, nominal.camera.cy_px);
    f.push_back(x);
  }
  const VergenceCalibration c = CalibrateVergence(nominal, f);
  EXPECT_FALSE(c.valid);
  EXPECT_NE(c.reason.find("two or more distances"), std::string::npos) << c.reason;
  EXPECT_FALSE(CalibrateVergence(nominal, {f[0]}).valid);
}

}  // namespace
}  // namespace qs
