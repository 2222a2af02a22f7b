// Cross-check of QuadModel against a real simulator's log (issue 7): RotorS (Gazebo) flying its
// asymmetric quadrotor under a Lee controller, ../shared/data/quadrotor/rotors/waypoint_example/.
// Each 0.5 s window starts from the logged state (position, attitude, world-frame linear and
// angular velocity) and drives the model open loop with the logged motor speeds (100 Hz,
// linearly interpolated to the 1 kHz step, taken as the rotors' actual speeds). Printed: the
// velocity prediction error at the end of the window and its RMS over the window, the attitude
// error, and the same error for a "velocity stays constant" predictor as a yardstick. Variants
// change one modelling choice at a time to show which differences matter.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/dynamics/quad_model.h"

namespace {

struct Row {
  double t = 0;
  Eigen::Vector3d p, v, w_W;
  Eigen::Quaterniond q;
  Eigen::Vector4d motor = Eigen::Vector4d::Zero();
};

std::vector<Row> ReadLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "rotors_crosscheck: cannot open %s\n", path.c_str());
    std::exit(2);
  }
  std::string line;
  std::getline(in, line);  // header
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<double> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell.empty() ? std::nan("") : std::stod(cell));
    if (f.size() < 18 || !std::isfinite(f[17])) continue;  // the last row has no motor speeds
    Row r;
    r.t = f[0];
    r.p = {f[1], f[2], f[3]};
    r.q = Eigen::Quaterniond(f[7], f[4], f[5], f[6]).normalized();  // file order x y z w
    r.v = {f[8], f[9], f[10]};
    r.w_W = {f[11], f[12], f[13]};
    r.motor = Eigen::Vector4d(f[14], f[15], f[16], f[17]).cwiseAbs();  // signed by spin
    rows.push_back(r);
  }
  return rows;
}

struct Result {
  double v_err_end = 0, v_err_rms = 0, att_err_deg = 0, const_v_err_end = 0;
};

// Base link to centre of mass (the model's origin), in B: from
// assets/quadrotor/asymmetric_quadrotor.yaml.
const Eigen::Vector3d kComOffsetB(0.0, 0.0, 0.0010948);

Result RunWindow(const qs::QuadModel& model, const std::vector<Row>& log, std::size_t i0,
                 double window_s, bool speeds_are_commands) {
  const Row& r0 = log[i0];
  qs::QuadState s;
  const Eigen::Matrix3d R0 = r0.q.toRotationMatrix();
  s.q_WB = r0.q;
  s.w_WB_B = R0.transpose() * r0.w_W;
  s.p_WB = r0.p + R0 * kComOffsetB;
  s.v_WB_W = r0.v + r0.w_W.cross(R0 * kComOffsetB);
  s.rotor_speed_radps = r0.motor;
  const double dt = 1e-3;
  const int steps = static_cast<int>(std::lround(window_s / dt));
  Result res;
  double se = 0.0;
  int n = 0;
  std::size_t k = i0;
  for (int i = 1; i <= steps; ++i) {
    const double t = r0.t + (i - 0.5) * dt;  // mid-step speed
    while (k + 1 < log.size() && log[k + 1].t <= t) ++k;
    const double a = std::clamp((t - log[k].t) / (log[k + 1].t - log[k].t), 0.0, 1.0);
    const Eigen::Vector4d w = (1 - a) * log[k].motor + a * log[k + 1].motor;
    if (!speeds_are_commands) s.rotor_speed_radps = w;
    model.Step(qs::RotorCommands{w}, dt, &s);
    const double t_end = r0.t + i * dt;
    // Compare at log samples.
    for (std::size_t j = i0 + 1; j < log.size() && log[j].t <= t_end + 1e-9; ++j) {
      if (std::abs(log[j].t - t_end) < 0.5 * dt) {
        const Eigen::Vector3d v_log = log[j].v + log[j].w_W.cross(log[j].q * kComOffsetB);
        const double e = (s.v_WB_W - v_log).norm();
        se += e * e;
        ++n;
        res.v_err_end = e;
        res.att_err_deg = s.q_WB.angularDistance(log[j].q) * 180.0 / 3.14159265358979;
        res.const_v_err_end = (r0.v - log[j].v).norm();
      }
    }
  }
  res.v_err_rms = n > 0 ? std::sqrt(se / n) : 0.0;
  return res;
}

std::size_t IndexAt(const std::vector<Row>& log, double t) {
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (log[i].t >= t - 1e-9) return i;
  }
  return log.size() - 1;
}

}  // namespace

int main() {
  const std::string data =
      std::string(QS_DATA_DIR) + "/quadrotor/rotors/waypoint_example/waypoint_example_state.csv";
  const std::string assets = std::string(QS_SOURCE_DIR) + "/assets";
  const std::vector<Row> log = ReadLog(data);
  std::printf("rotors_crosscheck: %zu log rows, %.2f-%.2f s\n", log.size(), log.front().t,
              log.back().t);

  const qs::QuadParams full = qs::QuadParamsByName("asymmetric_quadrotor", assets);
  struct Variant {
    const char* name;
    qs::QuadParams p;
    bool as_commands;
  };
  std::vector<Variant> variants;
  variants.push_back({"model (composite mass/inertia, rotor drag)", full, false});
  {
    qs::QuadParams p = full;
    for (auto& r : p.rotors) r.rotor_drag_xy = 0.0;
    variants.push_back({"  without rotor drag", p, false});
  }
  {
    qs::QuadParams p = full;  // what the Lee controller's vehicle_params.yaml believes
    p.mass_kg = 1.0;
    p.inertia_B = Eigen::Vector3d(0.01, 0.01, 0.02).asDiagonal();
    variants.push_back({"  base-link mass 1.0 kg, inertia 0.01/0.01/0.02", p, false});
  }
  {
    qs::QuadParams p = full;
    p.gravity_mps2 = 9.81;
    variants.push_back({"  gravity 9.81 instead of Gazebo's 9.8", p, false});
  }
  {
    qs::QuadParams p = full;
    for (auto& r : p.rotors) r.inertia_kgm2 = 0.0;
    variants.push_back({"  without rotor gyroscopic term (Jp = 0)", p, false});
  }
  variants.push_back({"  logged speeds as commands through the motor lag", full, true});

  struct Window {
    const char* what;
    double t0;
  };
  const Window windows[] = {
      {"hover", 20.0},  {"hover", 30.0},  {"hover", 38.0},  {"x step (cmd at 41.2 s)", 41.2},
      {"x step", 41.5}, {"x step", 41.8}, {"x step", 42.2}, {"x step", 42.8}};
  const double window_s = 0.5;
  for (const Variant& var : variants) {
    const qs::QuadModel model(var.p);
    std::printf("\n%s\n", var.name);
    std::printf("  %-24s %6s %14s %14s %12s %16s\n", "window", "t0 s", "|dv| end m/s",
                "|dv| rms m/s", "att err deg", "const-v |dv| m/s");
    double worst_hover = 0, worst_step = 0;
    for (const Window& w : windows) {
      const std::size_t i0 = IndexAt(log, w.t0);
      const Result r = RunWindow(model, log, i0, window_s, var.as_commands);
      std::printf("  %-24s %6.2f %14.4f %14.4f %12.3f %16.4f\n", w.what, log[i0].t, r.v_err_end,
                  r.v_err_rms, r.att_err_deg, r.const_v_err_end);
      double& worst = w.t0 < 41.0 ? worst_hover : worst_step;
      worst = std::max(worst, r.v_err_end);
    }
    std::printf("  worst end-of-window velocity error: hover %.4f m/s, x step %.4f m/s\n",
                worst_hover, worst_step);
  }
  return 0;
}
