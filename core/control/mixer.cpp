#include "core/control/mixer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace qs {
namespace {

// Largest k in [0, 1] with lo <= base + k * dir <= hi for every rotor (base is within bounds).
// Divides only for a rotor that the current k would push out of bounds, which in unsaturated
// flight is none.
double FitScale(int n, const double* base, const double* dir, const double* lo,
                const double* hi) {
  double k = 1.0;
  for (int i = 0; i < n; ++i) {
    const double v = base[i] + k * dir[i];
    if (dir[i] > 0.0 && v > hi[i]) {
      k = (hi[i] - base[i]) / dir[i];
    } else if (dir[i] < 0.0 && v < lo[i]) {
      k = (lo[i] - base[i]) / dir[i];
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
  n_ = n;
  for (int r = 0; r < 4; ++r) {
    for (int i = 0; i < n; ++i) {
      pinv_[r][i] = alloc_.pseudo_inverse()(i, r);
      alloc_rows_[r][i] = alloc_.matrix()(r, i);
    }
  }
}

MixerOutput Mixer::Mix(const Eigen::Vector4d& wrench_in) const {
  Eigen::Vector4d req = wrench_in;
  for (int k = 0; k < 4; ++k) {
    if (!std::isfinite(req(k))) req(k) = 0.0;
  }
  MixerOutput out;
  const double thrust = std::clamp(req(0), t_min_, t_max_);
  out.thrust_clamped = thrust != req(0);

  // On flat tables: this runs at the rate loop's rate, and Eigen's run-time-sized vectors
  // cost more than the arithmetic here.
  const int n = n_;
  const double* lo = lo2_.data();
  const double* hi = hi2_.data();
  double base_t[kMaxRotors] = {}, rp[kMaxRotors] = {}, yaw[kMaxRotors] = {}, w2[kMaxRotors] = {};
  for (int i = 0; i < n; ++i) {
    base_t[i] = pinv_[0][i] * thrust;
    rp[i] = pinv_[1][i] * req(1) + pinv_[2][i] * req(2);
    yaw[i] = pinv_[3][i] * req(3);
  }
  out.roll_pitch_scale = FitScale(n, base_t, rp, lo, hi);
  for (int i = 0; i < n; ++i) base_t[i] += out.roll_pitch_scale * rp[i];
  out.yaw_scale = FitScale(n, base_t, yaw, lo, hi);
  out.commands.speed_radps.resize(n);
  for (int i = 0; i < n; ++i) {
    // Rounding can leave an entry a hair outside its bounds.
    w2[i] = std::min(std::max(base_t[i] + out.yaw_scale * yaw[i], lo[i]), hi[i]);
    out.commands.speed_radps(i) = std::sqrt(w2[i]);
  }
  for (int r = 0; r < 4; ++r) {
    double acc = 0.0;
    for (int i = 0; i < n; ++i) acc += alloc_rows_[r][i] * w2[i];
    out.wrench(r) = acc;
  }
  out.saturated = out.thrust_clamped || out.roll_pitch_scale < 1.0 || out.yaw_scale < 1.0;
  return out;
}

}  // namespace qs
