// The parameter files in assets/quadrotor against their sources in ../shared/data/quadrotor: the
// cf2x URDF (<properties> and <inertial> attributes), the RotorS xacro properties and the
// vehicle_params.yaml rotor configuration. A small attribute reader stands in for an XML parser.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/dynamics/quad_params.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kAssets = std::string(QS_SOURCE_DIR) + "/assets";
const std::string kData = std::string(QS_DATA_DIR) + "/quadrotor";

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// attr="value" inside the first element that starts with `element_start`, after `from`.
double Attr(const std::string& text, const std::string& element_start, const std::string& attr,
            std::size_t from = 0) {
  const std::size_t e = text.find(element_start, from);
  if (e == std::string::npos) throw std::runtime_error("no element " + element_start);
  const std::size_t end = text.find('>', e);
  const std::string el = text.substr(e, end - e);
  const std::size_t a = el.find(" " + attr + "=\"");
  if (a == std::string::npos)
    throw std::runtime_error("no attribute " + attr + " in " + element_start);
  return std::stod(el.substr(a + attr.size() + 3));
}

// <xacro:property name="NAME" value="..."/>
double XacroProperty(const std::string& text, const std::string& name) {
  return Attr(text, "<xacro:property name=\"" + name + "\"", "value");
}

// Numbers in the prop link origins: xyz="x y z" of the n-th <link name="propN_link">.
Eigen::Vector3d PropOrigin(const std::string& urdf, int n) {
  const std::size_t link = urdf.find("<link name=\"prop" + std::to_string(n) + "_link\"");
  const std::size_t origin = urdf.find("<origin", link);
  const std::size_t xyz = urdf.find("xyz=\"", origin);
  std::stringstream ss(urdf.substr(xyz + 5));
  Eigen::Vector3d p;
  ss >> p.x() >> p.y() >> p.z();
  return p;
}

TEST(DynamicsData, Cf2xYamlMatchesTheUrdf) {
  const std::string urdf = Slurp(kData + "/gym_pybullet_drones/cf2x.urdf");
  const QuadParams p = QuadParamsByName("cf2x", kAssets);
  const double rpm2 = std::pow(60.0 / (2.0 * kPi), 2);  // per rpm^2 -> per (rad/s)^2
  EXPECT_DOUBLE_EQ(p.mass_kg, Attr(urdf, "<mass", "value"));
  EXPECT_DOUBLE_EQ(p.inertia_B(0, 0), Attr(urdf, "<inertia ", "ixx"));
  EXPECT_DOUBLE_EQ(p.inertia_B(1, 1), Attr(urdf, "<inertia ", "iyy"));
  EXPECT_DOUBLE_EQ(p.inertia_B(2, 2), Attr(urdf, "<inertia ", "izz"));
  const double kf = Attr(urdf, "<properties", "kf"), km = Attr(urdf, "<properties", "km");
  const double arm = Attr(urdf, "<properties", "arm"),
               t2w = Attr(urdf, "<properties", "thrust2weight");
  for (int i = 0; i < 4; ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    EXPECT_NEAR(r.thrust_coeff, kf * rpm2, 1e-7 * kf * rpm2);
    EXPECT_NEAR(r.drag_coeff, km * rpm2, 1e-7 * km * rpm2);
    EXPECT_NEAR(r.rotor_drag_xy, Attr(urdf, "<properties", "drag_coeff_xy"), 1e-15);
    EXPECT_NEAR(r.rotor_drag_z, Attr(urdf, "<properties", "drag_coeff_z"), 1e-15);
    EXPECT_LT((r.p_BR - PropOrigin(urdf, i)).norm(), 1e-12) << "rotor " << i;
    EXPECT_NEAR(r.p_BR.head<2>().norm(), arm, 3e-4);  // 0.028 * sqrt(2) = 0.0396 vs arm 0.0397
    // MAX_RPM = sqrt(thrust2weight * m g / (4 kf)).
    const double max_rpm = std::sqrt(t2w * p.mass_kg * p.gravity_mps2 / (4 * kf));
    EXPECT_NEAR(r.max_speed_radps, max_rpm * 2 * kPi / 60, 1e-3);
  }
  // Spins: gym-pybullet-drones' z torque is -km (w0^2 - w1^2 + w2^2 - w3^2).
  EXPECT_EQ(p.rotors[0].spin, 1);
  EXPECT_EQ(p.rotors[1].spin, -1);
  EXPECT_EQ(p.rotors[2].spin, 1);
  EXPECT_EQ(p.rotors[3].spin, -1);
  EXPECT_NEAR(p.contact_height_m, 0.5 * Attr(urdf, "<cylinder", "length"), 1e-12);
}

TEST(DynamicsData, HummingbirdYamlMatchesTheRotorsXacro) {
  const std::string x = Slurp(kData + "/rotors/hummingbird.xacro");
  const QuadParams p = QuadParamsByName("hummingbird", kAssets);
  EXPECT_DOUBLE_EQ(p.mass_kg, XacroProperty(x, "mass"));
  const std::size_t body = x.find("name=\"body_inertia\"");
  EXPECT_DOUBLE_EQ(p.inertia_B(0, 0), Attr(x, "<inertia ", "ixx", body));
  EXPECT_DOUBLE_EQ(p.inertia_B(2, 2), Attr(x, "<inertia ", "izz", body));
  const double kf = XacroProperty(x, "motor_constant"), arm = XacroProperty(x, "arm_length");
  const double mass_rotor = XacroProperty(x, "mass_rotor"),
               radius = XacroProperty(x, "radius_rotor");
  const double angles[4] = {0, kPi / 2, kPi, -kPi / 2};
  const int spins[4] = {-1, 1, -1, 1};  // front cw, left ccw, back cw, right ccw
  for (int i = 0; i < 4; ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(r.thrust_coeff, kf);
    EXPECT_NEAR(r.drag_coeff, XacroProperty(x, "moment_constant") * kf, 1e-15);
    EXPECT_DOUBLE_EQ(r.max_speed_radps, XacroProperty(x, "max_rot_velocity"));
    EXPECT_DOUBLE_EQ(r.time_constant_up_s, XacroProperty(x, "time_constant_up"));
    EXPECT_DOUBLE_EQ(r.time_constant_down_s, XacroProperty(x, "time_constant_down"));
    EXPECT_DOUBLE_EQ(r.rotor_drag_xy, XacroProperty(x, "rotor_drag_coefficient"));
    EXPECT_NEAR(r.inertia_kgm2, mass_rotor * (radius * radius + 0.015 * 0.015) / 12, 1e-12);
    EXPECT_LT((r.p_BR - Eigen::Vector3d(arm * std::cos(angles[i]), arm * std::sin(angles[i]),
                                        XacroProperty(x, "rotor_offset_top")))
                  .norm(),
              1e-12);
    EXPECT_EQ(r.spin, spins[i]);
  }
}

TEST(DynamicsData, AsymmetricYamlMatchesTheVehicleParams) {
  const std::string dir = kData + "/rotors/waypoint_example/";
  const std::string x = Slurp(dir + "asymmetric_quadrotor.xacro");
  const std::string y = Slurp(dir + "asymmetric_quadrotor_vehicle_params.yaml");
  const QuadParams p = QuadParamsByName("asymmetric_quadrotor", kAssets);
  const double kf = XacroProperty(x, "motor_constant");
  for (int i = 0; i < 4; ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    // '<i>': {angle: A, arm_length: L, ..., direction: D}
    const std::size_t at = y.find("'" + std::to_string(i) + "': {");
    const auto number_after = [&](const std::string& key) {
      return std::stod(y.substr(y.find(key + ": ", at) + key.size() + 2));
    };
    const double angle = number_after("angle"), arm = number_after("arm_length");
    EXPECT_NEAR(r.p_BR.x(), arm * std::cos(angle), 1e-6) << i;
    EXPECT_NEAR(r.p_BR.y(), arm * std::sin(angle), 1e-6) << i;
    EXPECT_EQ(r.spin, static_cast<int>(number_after("direction"))) << i;
    EXPECT_DOUBLE_EQ(r.thrust_coeff, number_after("rotor_force_constant"));
    EXPECT_DOUBLE_EQ(r.thrust_coeff, kf);
    EXPECT_NEAR(r.drag_coeff, number_after("rotor_moment_constant") * kf, 1e-15);
    EXPECT_DOUBLE_EQ(r.max_speed_radps, XacroProperty(x, "max_rot_velocity"));
  }
  // The composite mass: base + arms + rotors + the 0.015 kg IMU; its weight is the log's hover
  // thrust.
  const double m_rotor = XacroProperty(x, "mass_rotor"), m_arm = XacroProperty(x, "mass_arm");
  const double m = XacroProperty(x, "mass") + (m_rotor / 3 + m_arm * 5 / 9) * 2 + m_arm +
                   m_arm / 3 + m_arm + 4 * m_rotor + 0.015;
  EXPECT_NEAR(p.mass_kg, m, 1e-6);
  EXPECT_NEAR(p.mass_kg * p.gravity_mps2, 10.74, 0.01);
}

}  // namespace
}  // namespace qs
