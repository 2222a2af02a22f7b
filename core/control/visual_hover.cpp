#include "core/control/visual_hover.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace qs {
namespace {

void Predict(AxisFilter* f, double accel, double dt, double q_accel) {
  if (!f->initialised || dt <= 0.0) return;
  f->x += f->v * dt + 0.5 * accel * dt * dt;
  f->v += accel * dt;
  // Discrete white-noise acceleration model.
  const double q = q_accel * q_accel;
  const double dt2 = dt * dt, dt3 = dt2 * dt, dt4 = dt3 * dt;
  const double P00 = f->P00 + dt * (2.0 * f->P01 + dt * f->P11) + 0.25 * dt4 * q;
  const double P01 = f->P01 + dt * f->P11 + 0.5 * dt3 * q;
  const double P11 = f->P11 + dt2 * q;
  f->P00 = P00;
  f->P01 = P01;
  f->P11 = P11;
}

void Update(AxisFilter* f, double z, double sigma) {
  const double r = sigma * sigma;
  if (!f->initialised) {
    f->x = z;
    f->v = 0.0;
    f->P00 = r;
    f->P01 = 0.0;
    f->P11 = 0.25;  // (0.5 m/s)^2: the craft is assumed nearly still when vision starts
    f->initialised = true;
    return;
  }
  const double s = f->P00 + r;
  const double k0 = f->P00 / s, k1 = f->P01 / s;
  const double innov = z - f->x;
  const AxisFilter before = *f;
  f->x += k0 * innov;
  f->v += k1 * innov;
  f->P00 = (1.0 - k0) * before.P00;
  f->P01 = (1.0 - k0) * before.P01;
  f->P11 = before.P11 - k1 * before.P01;
  if (!std::isfinite(f->x) || !std::isfinite(f->v) || !std::isfinite(f->P00 + f->P01 + f->P11))
    *f = AxisFilter{};
}

}  // namespace

const char* VisualHoverStatusName(VisualHoverStatus s) {
  switch (s) {
    case VisualHoverStatus::kTracking:
      return "tracking";
    case VisualHoverStatus::kOffsetLost:
      return "offset_lost";
    case VisualHoverStatus::kHeightLost:
      return "height_lost";
    case VisualHoverStatus::kVisionLost:
      return "vision_lost";
    case VisualHoverStatus::kDescending:
      return "descending";
  }
  return "unknown";
}

void VisualHoverOptions::Validate() const {
  auto positive = [](const char* field, double x) {
    if (!std::isfinite(x) || x <= 0.0) {
      throw std::invalid_argument(std::string("VisualHoverOptions.") + field +
                                  ": expected a finite value > 0");
    }
  };
  positive("loss_timeout_s", loss_timeout_s);
  positive("thrust_decay_s", thrust_decay_s);
  positive("accel_noise_mps2", accel_noise_mps2);
  positive("min_sigma_m", min_sigma_m);
  positive("dead_reckoning_s", dead_reckoning_s);
  positive("descend_after_s", descend_after_s);
  positive("descent_rate_mps", descent_rate_mps);
  if (!std::isfinite(yaw_rad))
    throw std::invalid_argument("VisualHoverOptions.yaw_rad: not finite");
}

LandmarkOffset OffsetFromBodyFrame(const Eigen::Vector3d& p_RL_B, const Eigen::Quaterniond& q_WB,
                                   std::int64_t t_ns, bool valid, double sigma_m) {
  LandmarkOffset o;
  o.t_ns = t_ns;
  const Eigen::Vector3d p_RL_W = q_WB.normalized() * p_RL_B;
  o.valid = valid && p_RL_W.allFinite();
  o.p_RL_W = o.valid ? Eigen::Vector2d(p_RL_W.head<2>()) : Eigen::Vector2d::Zero();
  o.sigma_m = sigma_m;
  return o;
}

VisualHoverController::VisualHoverController(const CascadeController& cascade,
                                             const VisualHoverOptions& options)
    : cascade_(cascade), opt_(options) {
  opt_.Validate();
}

VisualHoverOutput VisualHoverController::Step(const VisualHoverInput& in, double h_cmd_m, double dt,
                                              VisualHoverState* st) const {
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 0.0;
  const double m = cascade_.params().mass_kg, g = cascade_.params().gravity_mps2;
  const double hover = m * g;
  if (!(st->thrust_N > 0.0) || !std::isfinite(st->thrust_N)) st->thrust_N = hover;
  const bool imu_ok = in.q_WB.coeffs().allFinite() && in.q_WB.norm() > 0.5 && in.w_WB_B.allFinite();
  const Eigen::Quaterniond q = imu_ok ? in.q_WB.normalized() : Eigen::Quaterniond::Identity();

  // Predict with the acceleration the last thrust gives at the current attitude.
  const Eigen::Vector3d a_W =
      q * Eigen::Vector3d(0.0, 0.0, st->thrust_N / m) - Eigen::Vector3d(0.0, 0.0, g);
  Predict(&st->fx, a_W.x(), dt, opt_.accel_noise_mps2);
  Predict(&st->fy, a_W.y(), dt, opt_.accel_noise_mps2);
  Predict(&st->fz, a_W.z(), dt, opt_.accel_noise_mps2);
  st->height_age_s += dt;
  st->offset_age_s += dt;

  const HeightEstimate& h = in.height;
  if (h.valid && h.t_ns != st->last_height_t_ns && std::isfinite(h.h_m) &&
      std::isfinite(h.sigma_m)) {
    st->last_height_t_ns = h.t_ns;
    if (st->height_age_s > opt_.loss_timeout_s) st->fz.initialised = false;  // restart after a loss
    Update(&st->fz, h.h_m, std::max(h.sigma_m, opt_.min_sigma_m));
    st->height_age_s = 0.0;
  }
  const LandmarkOffset& o = in.offset;
  if (o.valid && o.t_ns != st->last_offset_t_ns && o.p_RL_W.allFinite() &&
      std::isfinite(o.sigma_m)) {
    st->last_offset_t_ns = o.t_ns;
    if (st->offset_age_s > opt_.loss_timeout_s) st->fx.initialised = st->fy.initialised = false;
    const double s = std::max(o.sigma_m, opt_.min_sigma_m);
    // The rig relative to the landmark is minus the landmark relative to the rig.
    Update(&st->fx, -o.p_RL_W.x(), s);
    Update(&st->fy, -o.p_RL_W.y(), s);
    st->offset_age_s = 0.0;
  }
  const bool have_h = imu_ok && st->fz.initialised && st->height_age_s <= opt_.loss_timeout_s;
  const bool have_xy =
      imu_ok && st->fx.initialised && st->fy.initialised && st->offset_age_s <= opt_.loss_timeout_s;

  VisualHoverOutput out;
  NavState& nav = out.relative_nav;
  nav.p_WB = Eigen::Vector3d(st->fx.x, st->fy.x, st->fz.x);
  nav.v_WB_W = Eigen::Vector3d(st->fx.v, st->fy.v, st->fz.v);
  nav.q_WB = q;
  nav.w_WB_B = imu_ok ? in.w_WB_B : Eigen::Vector3d::Zero();

  const Eigen::Quaterniond level(Eigen::AngleAxisd(opt_.yaw_rad, Eigen::Vector3d::UnitZ()));
  if (!have_h) {
    out.status = have_xy ? VisualHoverStatus::kHeightLost : VisualHoverStatus::kVisionLost;
    // Without height there is nothing to close a loop on: level, and let the thrust settle at
    // hover so the craft neither climbs away nor drops. For a short while the filter's
    // dead-reckoned vertical velocity (attitude and thrust are known) still damps the climb or
    // descent the craft had when vision went; its weight fades as that prediction ages.
    double target = hover;
    const bool descend = st->height_age_s > opt_.descend_after_s;
    if (descend) {
      // The filter's vertical velocity is now its own prediction from the commanded thrust and
      // the attitude: driving it to the descent rate flies that rate open loop.
      out.status = VisualHoverStatus::kDescending;
      const double v = st->fz.initialised ? st->fz.v : 0.0;
      if (!st->fz.initialised) {
        st->fz.initialised = true;
        st->fz.v = 0.0;
      }
      const double push = -m * cascade_.gains().k_vel.z() * (v + opt_.descent_rate_mps);
      target += std::clamp(push, -0.1 * hover, 0.1 * hover);
    } else if (st->fz.initialised && imu_ok) {
      const double trust = std::exp(-st->height_age_s / opt_.dead_reckoning_s);
      const double damp = -m * cascade_.gains().k_vel.z() * st->fz.v * trust;
      target += std::clamp(damp, -0.3 * hover, 0.3 * hover);
    }
    const double a = dt > 0.0 ? std::exp(-dt / opt_.thrust_decay_s) : 1.0;
    st->thrust_N = target + (st->thrust_N - target) * a;
    out.setpoint = AttitudeSetpoint{level, st->thrust_N};
  } else {
    PositionSetpoint sp;
    sp.p_W = Eigen::Vector3d(0.0, 0.0, std::isfinite(h_cmd_m) ? h_cmd_m : nav.p_WB.z());
    sp.yaw_rad = opt_.yaw_rad;
    NavState nav_for_control = nav;
    if (!have_xy) {
      // No offset: no horizontal error to act on.
      sp.p_W.head<2>() = nav.p_WB.head<2>();
      nav_for_control.v_WB_W.head<2>().setZero();
    }
    out.setpoint = cascade_.PositionControl(nav_for_control, sp, dt, &st->cascade);
    if (!have_xy) out.setpoint.q_WB = level;
    out.status = have_xy ? VisualHoverStatus::kTracking : VisualHoverStatus::kOffsetLost;
    st->thrust_N = out.setpoint.thrust_N;
  }
  if (!out.setpoint.q_WB.coeffs().allFinite() || !std::isfinite(out.setpoint.thrust_N)) {
    out.setpoint = AttitudeSetpoint{level, hover};
    st->thrust_N = hover;
  }
  st->status = out.status;
  return out;
}

}  // namespace qs
