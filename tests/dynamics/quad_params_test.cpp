#include "core/dynamics/quad_params.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kAssets = std::string(QS_SOURCE_DIR) + "/assets";

QuadParams Plus() {
  return PlusLayoutParams(0.65, {7.5e-3, 7.5e-3, 1.3e-2}, 0.23, 3.13e-5, 7.5e-7, 6e-5, 400.0);
}

// The message of the std::invalid_argument that Validate throws ("" if none).
std::string ValidationError(const QuadParams& p) {
  try {
    p.Validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(DynamicsParams, PlusLayoutAllocationIsThePapersEq19) {
  const QuadParams p = Plus();
  const double b = 3.13e-5, d = 7.5e-7, l = 0.23;
  Eigen::Matrix4d expected;
  // Columns: rotors 1..4; rows: U1 = b sum, U2 = b l (w4^2 - w2^2), U3 = b l (w3^2 - w1^2),
  // U4 = d (w2^2 + w4^2 - w1^2 - w3^2).
  expected << b, b, b, b, 0, -b * l, 0, b * l, -b * l, 0, b * l, 0, -d, d, -d, d;
  EXPECT_LT((AllocationMatrix(p) - expected).cwiseAbs().maxCoeff(), 1e-18);
}

TEST(DynamicsParams, PseudoInverseInvertsTheAllocation) {
  for (const char* name : {"paper", "cf2x", "hummingbird", "asymmetric_quadrotor"}) {
    const Allocation a(QuadParamsByName(name, kAssets));
    const Eigen::Matrix4d I = a.matrix() * a.pseudo_inverse();
    EXPECT_LT((I - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-9) << name;
  }
  // Six rotors: the least-norm solution still reproduces the wrench.
  QuadParams hex = Plus();
  hex.rotors.clear();
  for (int i = 0; i < 6; ++i) {
    RotorParams r = Plus().rotors[0];
    r.p_BR = 0.3 * Eigen::Vector3d(std::cos(i * kPi / 3), std::sin(i * kPi / 3), 0.0);
    r.spin = i % 2 == 0 ? 1 : -1;
    hex.rotors.push_back(r);
  }
  const Allocation a(hex);
  const Eigen::Vector4d w(7.0, 0.1, -0.2, 0.01);
  EXPECT_LT((a.matrix() * a.SquaredSpeeds(w) - w).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(DynamicsParams, HoverSpeedIsSqrtMgOver4bForEachSet) {
  struct Case {
    const char* name;
    double expected_radps, tol;
  };
  // cf2x: 14,468 RPM at g = 9.8 (MANIFEST); hummingbird: about 442 rad/s; paper (OS4 guesses):
  // 225.7.
  const Case cases[] = {{"cf2x", 14468.0 * 2 * kPi / 60, 0.5 * 2 * kPi / 60},
                        {"hummingbird", 442.0, 0.5},
                        {"paper", 225.68, 0.01}};
  for (const Case& c : cases) {
    const QuadParams p = QuadParamsByName(c.name, kAssets);
    const RotorVector w = HoverRotorSpeeds(p);
    const double formula = std::sqrt(p.mass_kg * p.gravity_mps2 / (4.0 * p.rotors[0].thrust_coeff));
    ASSERT_EQ(w.size(), 4);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(w(i), formula, 1e-9 * formula) << c.name << " rotor " << i;
      EXPECT_NEAR(w(i), c.expected_radps, c.tol) << c.name;
    }
  }
  EXPECT_NEAR(HoverRotorSpeeds(QuadParamsByName("cf2x", kAssets))(0) * 60 / (2 * kPi), 14468.4,
              0.1);
}

TEST(DynamicsParams, AsymmetricHoverSpeedsBalanceTheTorques) {
  const QuadParams p = QuadParamsByName("asymmetric_quadrotor", kAssets);
  const RotorVector w = HoverRotorSpeeds(p);
  const Eigen::Vector4d wrench = AllocationMatrix(p) * w.cwiseAbs2();
  EXPECT_NEAR(wrench(0), p.mass_kg * p.gravity_mps2, 1e-9);
  EXPECT_LT(wrench.tail<3>().cwiseAbs().maxCoeff(), 1e-12);
  // Worked by hand from the geometry: w0^2 = 1.25 w1^2, w2^2 = 0.75 w1^2, w3 = w1. The RotorS log
  // hovers at 581, 520, 450, 519 rad/s, which is this ratio.
  EXPECT_NEAR(w(0) * w(0) / (w(1) * w(1)), 1.25, 1e-3);
  EXPECT_NEAR(w(2) * w(2) / (w(1) * w(1)), 0.75, 1e-3);
  EXPECT_NEAR(w(3), w(1), 1e-9);
  EXPECT_NEAR(w(0), 580.0, 5.0);
}

TEST(DynamicsParams, RejectsBadParametersNamingTheField) {
  EXPECT_EQ(ValidationError(Plus()), "");
  QuadParams p = Plus();
  p.mass_kg = -1.0;
  EXPECT_NE(ValidationError(p).find("mass_kg"), std::string::npos) << ValidationError(p);
  p = Plus();
  p.mass_kg = std::nan("");
  EXPECT_NE(ValidationError(p).find("mass_kg"), std::string::npos);
  p = Plus();
  p.inertia_B(2, 2) = -1e-3;
  EXPECT_NE(ValidationError(p).find("inertia_B"), std::string::npos) << ValidationError(p);
  p = Plus();
  p.inertia_B(0, 1) = 1e-3;  // not symmetric
  EXPECT_NE(ValidationError(p).find("inertia_B"), std::string::npos);
  p = Plus();
  p.rotors[1].spin = 0;
  EXPECT_NE(ValidationError(p).find("rotors[1].spin"), std::string::npos) << ValidationError(p);
  p = Plus();
  p.rotors[2].min_speed_radps = 500.0;
  EXPECT_NE(ValidationError(p).find("rotors[2].max_speed_radps"), std::string::npos)
      << ValidationError(p);
  p = Plus();
  p.rotors[3].time_constant_down_s = -0.1;
  EXPECT_NE(ValidationError(p).find("rotors[3].time_constant_down_s"), std::string::npos);
  p = Plus();
  p.rotors.pop_back();
  EXPECT_NE(ValidationError(p).find("rotors"), std::string::npos);
  // All rotors on the x axis: no roll torque, the allocation is singular.
  p = Plus();
  p.rotors[1].p_BR = {0.1, 0, 0};
  p.rotors[3].p_BR = {-0.1, 0, 0};
  const std::string singular = ValidationError(p);
  EXPECT_NE(singular.find("rotors"), std::string::npos) << singular;
  EXPECT_NE(singular.find("singular"), std::string::npos) << singular;
  // All rotors spinning the same way: no yaw torque.
  p = Plus();
  for (RotorParams& r : p.rotors) r.spin = 1;
  EXPECT_NE(ValidationError(p).find("singular"), std::string::npos);
  // Zero drag coefficient: no yaw torque either.
  p = Plus();
  for (RotorParams& r : p.rotors) r.drag_coeff = 0.0;
  EXPECT_NE(ValidationError(p).find("singular"), std::string::npos);
  EXPECT_THROW(Allocation{p}, std::invalid_argument);
}

TEST(DynamicsParams, HoverBeyondMaxSpeedIsRejected) {
  QuadParams p = Plus();
  for (RotorParams& r : p.rotors) r.max_speed_radps = 200.0;  // hover needs 225.7
  try {
    HoverRotorSpeeds(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_speed_radps"), std::string::npos) << e.what();
  }
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const char* kGoodYaml = R"(name: t
mass_kg: 1.0
inertia_kgm2: {xx: 0.01, yy: 0.01, zz: 0.02}
rotor_defaults: {thrust_coeff: 1e-5, drag_coeff: 1.6e-7, max_speed_radps: 1000}
rotors:
  - {p_BR_m: [0.2, 0, 0], spin: 1}
  - {p_BR_m: [0, 0.2, 0], spin: -1}
  - {p_BR_m: [-0.2, 0, 0], spin: 1}
  - {p_BR_m: [0, -0.2, 0], spin: -1, max_speed_radps: 900}
)";

TEST(DynamicsParams, LoaderReadsDefaultsAndOverrides) {
  const QuadParams p = LoadQuadParams(WriteTemp("good.yaml", kGoodYaml));
  EXPECT_EQ(p.name, "t");
  EXPECT_DOUBLE_EQ(p.mass_kg, 1.0);
  EXPECT_DOUBLE_EQ(p.inertia_B(2, 2), 0.02);
  EXPECT_DOUBLE_EQ(p.gravity_mps2, 9.81);
  ASSERT_EQ(p.rotors.size(), 4u);
  EXPECT_DOUBLE_EQ(p.rotors[0].max_speed_radps, 1000.0);
  EXPECT_DOUBLE_EQ(p.rotors[3].max_speed_radps, 900.0);
  EXPECT_EQ(p.rotors[1].spin, -1);
  EXPECT_DOUBLE_EQ(p.rotors[1].p_BR.y(), 0.2);
}

std::string LoadError(const std::string& name, const std::string& text) {
  const std::string path = WriteTemp(name, text);
  try {
    LoadQuadParams(path);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path, 0), 0u) << "message does not start with the file: " << what;
    return what;
  }
  return "";
}

TEST(DynamicsParams, LoaderErrorsNameFileAndField) {
  std::string y = kGoodYaml;
  std::string neg = y;
  neg.replace(neg.find("mass_kg: 1.0"), 12, "mass_kg: -2.0");
  const std::string neg_error = LoadError("neg.yaml", neg);
  EXPECT_NE(neg_error.find("QuadParams.mass_kg"), std::string::npos) << neg_error;
  EXPECT_NE(LoadError("unk.yaml", y + "colour: red\n").find("colour: unknown key"),
            std::string::npos);
  EXPECT_NE(LoadError("typ.yaml", "name: t\nmass_kg: heavy\n").find("mass_kg: expected a number"),
            std::string::npos);
  std::string spin = y;
  spin.replace(spin.find("spin: -1}"), 9, "spin: 2}");
  EXPECT_NE(LoadError("spin.yaml", spin).find("rotors[1].spin"), std::string::npos);
  EXPECT_NE(LoadError("missing.yaml", "name: t\nmass_kg: 1\n").find("inertia_kgm2: missing"),
            std::string::npos);
  EXPECT_THROW(LoadQuadParams(::testing::TempDir() + "/does_not_exist.yaml"), std::runtime_error);
  EXPECT_THROW(QuadParamsByName("../etc", kAssets), std::invalid_argument);
  EXPECT_THROW(QuadParamsByName("nosuchset", kAssets), std::runtime_error);
}

}  // namespace
}  // namespace qs
