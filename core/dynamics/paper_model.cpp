#include "core/dynamics/paper_model.h"

#include <cmath>

namespace qs {

PaperHybridState PaperHybridDerivative(const PaperHybridState& s,
                                       const Eigen::Vector4d& omega_radps,
                                       const PaperPlusParams& p) {
  const Eigen::Vector4d o2 = omega_radps.cwiseAbs2();
  // Eq. 19.
  const double U1 = p.b * o2.sum();
  const double U2 = p.b * p.arm_m * (o2(3) - o2(1));
  const double U3 = p.b * p.arm_m * (o2(2) - o2(0));
  const double U4 = p.d * (o2(1) + o2(3) - o2(0) - o2(2));
  const double omega_r = omega_radps(0) - omega_radps(1) + omega_radps(2) - omega_radps(3);

  const double phi = s.rpy(0), theta = s.rpy(1), psi = s.rpy(2);
  const double cphi = std::cos(phi), sphi = std::sin(phi), cth = std::cos(theta),
               sth = std::sin(theta);
  const double cpsi = std::cos(psi), spsi = std::sin(psi);
  const double P = s.w_B(0), Q = s.w_B(1), Rr = s.w_B(2);

  PaperHybridState d;
  d.p_W = s.v_W;
  // Eq. 25, translational lines (the third column of the Z-Y-X rotation times U1 / m).
  d.v_W << (cphi * sth * cpsi + sphi * spsi) * U1 / p.mass_kg,
      (cphi * sth * spsi - sphi * cpsi) * U1 / p.mass_kg,
      -p.gravity_mps2 + cth * cphi * U1 / p.mass_kg;
  // Eq. 8: Euler-angle rates from body rates.
  d.rpy << P + sphi * sth / cth * Q + cphi * sth / cth * Rr, cphi * Q - sphi * Rr,
      sphi / cth * Q + cphi / cth * Rr;
  // Eq. 25, rotational lines, corrected (see the header).
  d.w_B << ((p.Iyy - p.Izz) * Q * Rr - p.jp * Q * omega_r + U2) / p.Ixx,
      ((p.Izz - p.Ixx) * P * Rr + p.jp * P * omega_r + U3) / p.Iyy,
      ((p.Ixx - p.Iyy) * P * Q + U4) / p.Izz;
  return d;
}

void PaperHybridStep(const Eigen::Vector4d& omega_radps, const PaperPlusParams& p, double dt,
                     PaperHybridState* s) {
  auto add = [](const PaperHybridState& x, const PaperHybridState& k, double h) {
    PaperHybridState y;
    y.p_W = x.p_W + h * k.p_W;
    y.v_W = x.v_W + h * k.v_W;
    y.rpy = x.rpy + h * k.rpy;
    y.w_B = x.w_B + h * k.w_B;
    return y;
  };
  const PaperHybridState k1 = PaperHybridDerivative(*s, omega_radps, p);
  const PaperHybridState k2 = PaperHybridDerivative(add(*s, k1, 0.5 * dt), omega_radps, p);
  const PaperHybridState k3 = PaperHybridDerivative(add(*s, k2, 0.5 * dt), omega_radps, p);
  const PaperHybridState k4 = PaperHybridDerivative(add(*s, k3, dt), omega_radps, p);
  const double h6 = dt / 6.0;
  s->p_W += h6 * (k1.p_W + 2.0 * k2.p_W + 2.0 * k3.p_W + k4.p_W);
  s->v_W += h6 * (k1.v_W + 2.0 * k2.v_W + 2.0 * k3.v_W + k4.v_W);
  s->rpy += h6 * (k1.rpy + 2.0 * k2.rpy + 2.0 * k3.rpy + k4.rpy);
  s->w_B += h6 * (k1.w_B + 2.0 * k2.w_B + 2.0 * k3.w_B + k4.w_B);
}

}  // namespace qs
