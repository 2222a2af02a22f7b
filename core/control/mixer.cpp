#include "core/control/mixer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace qs {
namespace {

// Largest k in [0, 1] with lo <= base + k * dir <= hi for every rotor (base is within bounds).
double FitScale(const RotorVector& base, const RotorVector& dir, const RotorVector& lo,
                const RotorVector& hi) {
  double k = 1.0;
  for (int i = 0; i < base.size(); ++i) {
    if (dir(i) > 0.0) {
      k = std::min(k, (hi(i) - base(i)) / dir(i));
    } else if (dir(i) < 0.0) {
      k = std::min(k, (lo(i) - base(i)) / dir(i));
    }
  }
  return std::max(k, 0.0);
}

}  // namespace

Mixer::Mixer(const QuadParams& params) : alloc_(params) {
  const int n = alloc_.rotor_count();
  lo2_.resize(n);
  hi2_.resize(n);
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = params.rotors[static_cast<std::size_t>(i)];
    lo2_(i) = r.min_speed_radps * r.min_speed_radps;
    hi2_(i) = r.max_speed_radps * r.max_speed_radps;
  }
  // Thrust interval along the zero-torque direction a = A+ e_thrust: lo <= T a <= hi.
  const RotorVector a = alloc_.pseudo_inverse().col(0);
  t_min_ = 0.0;
  t_max_ = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (a(i) > 0.0) {
      t_min_ = std::max(t_min_, lo2_(i) / a(i));
      t_max_ = std::min(t_max_, hi2_(i) / a(i));
    }
  }
  if (!(t_max_ >= t_min_)) t_max_ = t_min_;
}

MixerOutput Mixer::Mix(const Eigen::Vector4d& wrench_in) const {
  Eigen::Vector4d req = wrench_in;
  for (int k = 0; k < 4; ++k) {
    if (!std::isfinite(req(k))) req(k) = 0.0;
  }
  MixerOutput out;
  const double thrust = std::clamp(req(0), t_min_, t_max_);
  out.thrust_clamped = thrust != req(0);

  const auto& Ap = alloc_.pseudo_inverse();
  const RotorVector base_t = Ap.col(0) * thrust;
  const RotorVector rp = Ap.col(1) * req(1) + Ap.col(2) * req(2);
  const RotorVector yaw = Ap.col(3) * req(3);
  out.roll_pitch_scale = FitScale(base_t, rp, lo2_, hi2_);
  const RotorVector base_rp = base_t + out.roll_pitch_scale * rp;
  out.yaw_scale = FitScale(base_rp, yaw, lo2_, hi2_);
  RotorVector w2 = base_rp + out.yaw_scale * yaw;
  // Rounding can leave an entry a hair outside its bounds.
  w2 = w2.cwiseMax(lo2_).cwiseMin(hi2_);
  out.commands.speed_radps = w2.cwiseSqrt();
  // Written out: a 4 x n product with run-time n would go through Eigen's general GEMV.
  const auto& A = alloc_.matrix();
  for (int r = 0; r < 4; ++r) {
    double acc = 0.0;
    for (int i = 0; i < w2.size(); ++i) acc += A(r, i) * w2(i);
    out.wrench(r) = acc;
  }
  out.saturated = out.thrust_clamped || out.roll_pitch_scale < 1.0 || out.yaw_scale < 1.0;
  return out;
}

}  // namespace qs
