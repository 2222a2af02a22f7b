#include "core/dynamics/quad_params.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace qs {
namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("QuadParams." + field + ": " + what);
}

bool Finite(double x) {
  return std::isfinite(x);
}

std::string Num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

void CheckNonNegative(const std::string& field, double x) {
  if (!Finite(x) || x < 0.0) Fail(field, "expected a finite value >= 0, got " + Num(x));
}

}  // namespace

void QuadParams::Validate() const {
  if (!Finite(mass_kg) || mass_kg <= 0.0)
    Fail("mass_kg", "expected a finite mass > 0, got " + Num(mass_kg));
  if (!inertia_B.allFinite()) Fail("inertia_B", "not finite");
  if ((inertia_B - inertia_B.transpose()).cwiseAbs().maxCoeff() >
      1e-12 * inertia_B.cwiseAbs().maxCoeff()) {
    Fail("inertia_B", "not symmetric");
  }
  const Eigen::Vector3d eig =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia_B).eigenvalues();
  if (!(eig.minCoeff() > 0.0)) {
    Fail("inertia_B",
         "not positive definite (smallest eigenvalue " + Num(eig.minCoeff()) + " kg m^2)");
  }
  // A rigid body's principal moments obey the triangle inequality; a violation is a typo.
  if (eig(0) + eig(1) < eig(2) * (1.0 - 1e-9))
    Fail("inertia_B", "principal moments violate I1 + I2 >= I3");
  if (!Finite(gravity_mps2) || gravity_mps2 < 0.0)
    Fail("gravity_mps2", "expected a finite value >= 0");
  CheckNonNegative("contact_height_m", contact_height_m);
  for (int k = 0; k < 3; ++k)
    CheckNonNegative("linear_drag_B[" + std::to_string(k) + "]", linear_drag_B(k));
  const int n = static_cast<int>(rotors.size());
  if (n < 4 || n > kMaxRotors) {
    Fail("rotors",
         "expected 4 to " + std::to_string(kMaxRotors) + " rotors, got " + std::to_string(n));
  }
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = rotors[static_cast<std::size_t>(i)];
    const std::string f = "rotors[" + std::to_string(i) + "].";
    if (!r.p_BR.allFinite()) Fail(f + "p_BR", "not finite");
    if (r.spin != 1 && r.spin != -1)
      Fail(f + "spin", "expected +1 or -1, got " + std::to_string(r.spin));
    if (!Finite(r.thrust_coeff) || r.thrust_coeff <= 0.0)
      Fail(f + "thrust_coeff", "expected > 0, got " + Num(r.thrust_coeff));
    CheckNonNegative(f + "drag_coeff", r.drag_coeff);
    CheckNonNegative(f + "min_speed_radps", r.min_speed_radps);
    if (!Finite(r.max_speed_radps) || r.max_speed_radps <= r.min_speed_radps) {
      Fail(f + "max_speed_radps", "expected > min_speed_radps (" + Num(r.min_speed_radps) +
                                      "), got " + Num(r.max_speed_radps));
    }
    CheckNonNegative(f + "time_constant_up_s", r.time_constant_up_s);
    CheckNonNegative(f + "time_constant_down_s", r.time_constant_down_s);
    CheckNonNegative(f + "inertia_kgm2", r.inertia_kgm2);
    CheckNonNegative(f + "rotor_drag_xy", r.rotor_drag_xy);
    CheckNonNegative(f + "rotor_drag_z", r.rotor_drag_z);
  }
  // Rows carry different units (N, N m), so judge the rank on the row-normalised matrix.
  Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors> A = AllocationMatrix(*this);
  for (int row = 0; row < 4; ++row) {
    const double s = A.row(row).cwiseAbs().maxCoeff();
    if (s > 0.0) A.row(row) /= s;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv(3) > 1e-6 * sv(0))) {
    Fail("rotors",
         "allocation matrix is singular (rank < 4: thrust, roll, pitch and yaw torques are not "
         "independent; "
         "check rotor positions, spins and drag_coeff)");
  }
}

Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors> AllocationMatrix(const QuadParams& p) {
  Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors> A(4,
                                                               static_cast<int>(p.rotors.size()));
  for (int i = 0; i < A.cols(); ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    // tau = p_BR x (b w^2 z_B) - spin d w^2 z_B
    A(0, i) = r.thrust_coeff;
    A(1, i) = r.p_BR.y() * r.thrust_coeff;
    A(2, i) = -r.p_BR.x() * r.thrust_coeff;
    A(3, i) = -r.spin * r.drag_coeff;
  }
  return A;
}

Allocation::Allocation(const QuadParams& p) {
  p.Validate();
  A_ = AllocationMatrix(p);
  const Eigen::Matrix4d AAt = A_ * A_.transpose();
  A_pinv_ = A_.transpose() * AAt.inverse();
}

Eigen::Vector4d Allocation::Wrench(const RotorVector& speed_radps) const {
  return A_ * speed_radps.cwiseAbs2();
}

RotorVector Allocation::SquaredSpeeds(const Eigen::Vector4d& wrench) const {
  return A_pinv_ * wrench;
}

RotorVector HoverRotorSpeeds(const QuadParams& p) {
  const Allocation alloc(p);
  const RotorVector w2 = alloc.SquaredSpeeds(Eigen::Vector4d(p.mass_kg * p.gravity_mps2, 0, 0, 0));
  for (int i = 0; i < w2.size(); ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    if (w2(i) < 0.0)
      Fail("rotors[" + std::to_string(i) + "]", "hover needs a negative squared speed");
    if (std::sqrt(w2(i)) > r.max_speed_radps) {
      Fail("rotors[" + std::to_string(i) + "].max_speed_radps",
           "below the hover speed " + Num(std::sqrt(w2(i))));
    }
  }
  return w2.cwiseSqrt();
}

QuadParams PlusLayoutParams(double mass_kg, const Eigen::Vector3d& inertia_diag, double arm_m,
                            double b, double d, double jp, double max_speed_radps) {
  QuadParams p;
  p.name = "plus";
  p.mass_kg = mass_kg;
  p.inertia_B = inertia_diag.asDiagonal();
  const Eigen::Vector3d pos[4] = {{arm_m, 0, 0}, {0, -arm_m, 0}, {-arm_m, 0, 0}, {0, arm_m, 0}};
  const int spin[4] = {1, -1, 1, -1};
  for (int i = 0; i < 4; ++i) {
    RotorParams r;
    r.p_BR = pos[i];
    r.spin = spin[i];
    r.thrust_coeff = b;
    r.drag_coeff = d;
    r.max_speed_radps = max_speed_radps;
    r.inertia_kgm2 = jp;
    p.rotors.push_back(r);
  }
  return p;
}

// ---- YAML loader ------------------------------------------------------------------------------
namespace {

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void Bad(const std::string& field, const std::string& what) const {
    throw std::runtime_error(path_ + ": " + field + ": " + what);
  }

  double Number(const YAML::Node& parent, const std::string& key, const std::string& field) const {
    const YAML::Node n = parent[key];
    if (!n) Bad(field, "missing");
    return AsNumber(n, field);
  }
  double NumberOr(const YAML::Node& parent, const std::string& key, const std::string& field,
                  double dflt) const {
    const YAML::Node n = parent[key];
    return n ? AsNumber(n, field) : dflt;
  }
  double AsNumber(const YAML::Node& n, const std::string& field) const {
    double x = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, x)) Bad(field, "expected a number");
    return x;
  }
  Eigen::Vector3d Vec3(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence() || n.size() != 3) Bad(field, "expected a list of 3 numbers");
    return {AsNumber(n[0], field + "[0]"), AsNumber(n[1], field + "[1]"),
            AsNumber(n[2], field + "[2]")};
  }
  void CheckKeys(const YAML::Node& n, const std::vector<std::string>& allowed,
                 const std::string& where) const {
    if (!n.IsMap()) Bad(where.empty() ? "(top level)" : where, "expected a mapping");
    for (const auto& kv : n) {
      const std::string k = kv.first.as<std::string>();
      bool ok = false;
      for (const std::string& a : allowed) ok = ok || a == k;
      if (!ok) Bad(where.empty() ? k : where + "." + k, "unknown key");
    }
  }

 private:
  std::string path_;
};

const std::vector<std::string> kRotorKeys = {"p_BR_m",
                                             "spin",
                                             "thrust_coeff",
                                             "drag_coeff",
                                             "min_speed_radps",
                                             "max_speed_radps",
                                             "time_constant_up_s",
                                             "time_constant_down_s",
                                             "inertia_kgm2",
                                             "rotor_drag_xy",
                                             "rotor_drag_z"};

void ReadRotorFields(const Reader& rd, const YAML::Node& n, const std::string& f, RotorParams* r) {
  r->thrust_coeff = rd.NumberOr(n, "thrust_coeff", f + "thrust_coeff", r->thrust_coeff);
  r->drag_coeff = rd.NumberOr(n, "drag_coeff", f + "drag_coeff", r->drag_coeff);
  r->min_speed_radps = rd.NumberOr(n, "min_speed_radps", f + "min_speed_radps", r->min_speed_radps);
  r->max_speed_radps = rd.NumberOr(n, "max_speed_radps", f + "max_speed_radps", r->max_speed_radps);
  r->time_constant_up_s =
      rd.NumberOr(n, "time_constant_up_s", f + "time_constant_up_s", r->time_constant_up_s);
  r->time_constant_down_s =
      rd.NumberOr(n, "time_constant_down_s", f + "time_constant_down_s", r->time_constant_down_s);
  r->inertia_kgm2 = rd.NumberOr(n, "inertia_kgm2", f + "inertia_kgm2", r->inertia_kgm2);
  r->rotor_drag_xy = rd.NumberOr(n, "rotor_drag_xy", f + "rotor_drag_xy", r->rotor_drag_xy);
  r->rotor_drag_z = rd.NumberOr(n, "rotor_drag_z", f + "rotor_drag_z", r->rotor_drag_z);
}

}  // namespace

QuadParams LoadQuadParams(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": cannot read quadrotor parameters: " + e.what());
  }
  const Reader rd(path);
  rd.CheckKeys(root,
               {"name", "mass_kg", "inertia_kgm2", "gravity_mps2", "contact_height_m",
                "linear_drag_B_Nspm", "rotor_defaults", "rotors"},
               "");
  QuadParams p;
  if (!root["name"] || !root["name"].IsScalar()) rd.Bad("name", "missing");
  p.name = root["name"].as<std::string>();
  p.mass_kg = rd.Number(root, "mass_kg", "mass_kg");
  const YAML::Node I = root["inertia_kgm2"];
  if (!I) rd.Bad("inertia_kgm2", "missing");
  rd.CheckKeys(I, {"xx", "yy", "zz", "xy", "xz", "yz"}, "inertia_kgm2");
  const double xx = rd.Number(I, "xx", "inertia_kgm2.xx"),
               yy = rd.Number(I, "yy", "inertia_kgm2.yy"),
               zz = rd.Number(I, "zz", "inertia_kgm2.zz");
  const double xy = rd.NumberOr(I, "xy", "inertia_kgm2.xy", 0.0),
               xz = rd.NumberOr(I, "xz", "inertia_kgm2.xz", 0.0),
               yz = rd.NumberOr(I, "yz", "inertia_kgm2.yz", 0.0);
  p.inertia_B << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  p.gravity_mps2 = rd.NumberOr(root, "gravity_mps2", "gravity_mps2", p.gravity_mps2);
  p.contact_height_m = rd.NumberOr(root, "contact_height_m", "contact_height_m", 0.0);
  if (root["linear_drag_B_Nspm"])
    p.linear_drag_B = rd.Vec3(root["linear_drag_B_Nspm"], "linear_drag_B_Nspm");

  RotorParams defaults;
  if (const YAML::Node d = root["rotor_defaults"]) {
    std::vector<std::string> keys(kRotorKeys.begin() + 2, kRotorKeys.end());
    rd.CheckKeys(d, keys, "rotor_defaults");
    ReadRotorFields(rd, d, "rotor_defaults.", &defaults);
  }
  const YAML::Node rotors = root["rotors"];
  if (!rotors || !rotors.IsSequence()) rd.Bad("rotors", "expected a list of rotors");
  for (std::size_t i = 0; i < rotors.size(); ++i) {
    const std::string f = "rotors[" + std::to_string(i) + "].";
    const YAML::Node n = rotors[i];
    rd.CheckKeys(n, kRotorKeys, "rotors[" + std::to_string(i) + "]");
    RotorParams r = defaults;
    if (!n["p_BR_m"]) rd.Bad(f + "p_BR_m", "missing");
    r.p_BR = rd.Vec3(n["p_BR_m"], f + "p_BR_m");
    const double spin = rd.Number(n, "spin", f + "spin");
    if (spin != 1.0 && spin != -1.0) rd.Bad(f + "spin", "expected 1 or -1");
    r.spin = spin > 0 ? 1 : -1;
    ReadRotorFields(rd, n, f, &r);
    p.rotors.push_back(r);
  }
  try {
    p.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  return p;
}

QuadParams QuadParamsByName(const std::string& name, const std::string& assets_dir) {
  if (name.empty()) throw std::invalid_argument("quadrotor parameter set: empty name");
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    if (!ok)
      throw std::invalid_argument("quadrotor parameter set '" + name +
                                  "': expected [a-z0-9_] only");
  }
  return LoadQuadParams(assets_dir + "/quadrotor/" + name + ".yaml");
}

}  // namespace qs
