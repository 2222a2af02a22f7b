#include "core/sim/ahrs.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
// A step longer than this is a dropped sensor, not a sample: the zero-order hold over it would
// be fiction.
constexpr double kMaxStepS = 1.0;
// Below this fraction of g the accelerometer has no usable direction (free fall).
constexpr double kMinCorrectionFraction = 0.1;

void Require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument(field + ": expected " + expected);
}

bool FiniteNonNegative(double x) {
  return std::isfinite(x) && x >= 0.0;
}

// Exp of a rotation vector as a unit quaternion. sin(x/2)/x by its series near 0, where the
// division loses digits.
Eigen::Quaterniond ExpQuaternion(const Eigen::Vector3d& phi) {
  const double angle2 = phi.squaredNorm();
  double c;
  double s_over_angle;
  if (angle2 < 1e-12) {
    c = 1.0 - angle2 / 8.0;
    s_over_angle = 0.5 - angle2 / 48.0;
  } else {
    const double angle = std::sqrt(angle2);
    c = std::cos(0.5 * angle);
    s_over_angle = std::sin(0.5 * angle) / angle;
  }
  return Eigen::Quaterniond(c, s_over_angle * phi.x(), s_over_angle * phi.y(),
                            s_over_angle * phi.z());
}

Eigen::Vector3d Clamp(const Eigen::Vector3d& v, double limit) {
  return v.cwiseMax(-limit).cwiseMin(limit);
}

// Response at t of e'' + kp e' + ki e = u to a unit step of the rate disturbance (a gyro bias):
// L^-1[1 / (s^2 + kp s + ki)](t); for ki = 0, (1 - exp(-kp t)) / kp, the error the bias holds.
double BiasStepResponse(double kp, double ki, double t) {
  if (t <= 0.0) return 0.0;
  if (ki <= 0.0) return -std::expm1(-kp * t) / kp;
  const double sigma = 0.5 * kp;
  const double disc = kp * kp - 4.0 * ki;
  if (disc < 0.0) {
    const double wd = 0.5 * std::sqrt(-disc);
    return std::exp(-sigma * t) * std::sin(wd * t) / wd;
  }
  if (disc == 0.0) return t * std::exp(-sigma * t);
  // Poles at -sigma +- root, both < 0. Written with the two decaying exponentials: sinh(root t)
  // alone would overflow on a day-long run.
  const double root = 0.5 * std::sqrt(disc);
  return 0.5 * (std::exp((root - sigma) * t) - std::exp(-(root + sigma) * t)) / root;
}

}  // namespace

ImuParams ImuParams::Named(const std::string& name) {
  ImuParams p;  // the in-class defaults are "default"
  if (name == "default") return p;
  if (name == "ideal") {
    p.gyro_noise_density_rad_s_rthz = 0.0;
    p.gyro_bias_sigma_rad_s = 0.0;
    p.gyro_bias_walk_rad_s2_rthz = 0.0;
    p.accel_noise_density_mps2_rthz = 0.0;
    p.accel_bias_sigma_mps2 = 0.0;
    p.gyro_range_rad_s = kInf;
    p.accel_range_mps2 = kInf;
    p.sample_rate_hz = 1000.0;
    return p;
  }
  throw std::invalid_argument("unknown IMU \"" + name + "\": expected one of default, ideal");
}

void ImuParams::Validate(const std::string& prefix) const {
  Require(FiniteNonNegative(gyro_noise_density_rad_s_rthz),
          prefix + "gyro_noise_density_rad_s_rthz", "a finite density >= 0 rad/s/sqrt(Hz)");
  Require(FiniteNonNegative(gyro_bias_sigma_rad_s), prefix + "gyro_bias_sigma_rad_s",
          "a finite sigma >= 0 rad/s");
  Require(FiniteNonNegative(gyro_bias_walk_rad_s2_rthz), prefix + "gyro_bias_walk_rad_s2_rthz",
          "a finite random walk >= 0 rad/s^2/sqrt(Hz)");
  Require(FiniteNonNegative(accel_noise_density_mps2_rthz),
          prefix + "accel_noise_density_mps2_rthz", "a finite density >= 0 m/s^2/sqrt(Hz)");
  Require(FiniteNonNegative(accel_bias_sigma_mps2), prefix + "accel_bias_sigma_mps2",
          "a finite sigma >= 0 m/s^2");
  Require(gyro_range_rad_s > 0.0, prefix + "gyro_range_rad_s", "a range > 0 rad/s (inf: none)");
  Require(accel_range_mps2 > 0.0, prefix + "accel_range_mps2", "a range > 0 m/s^2 (inf: none)");
  // At least 1 Hz: Step refuses steps over 1 s. At most 1 MHz: KinematicImu's second
  // difference loses its digits beyond.
  Require(std::isfinite(sample_rate_hz) && sample_rate_hz >= 1.0 && sample_rate_hz <= 1e6,
          prefix + "sample_rate_hz", "a rate in [1, 1e6] Hz");
}

void AhrsParams::Validate() const {
  Require(std::isfinite(kp_per_s) && kp_per_s > 0.0, "kp_per_s", "a finite gain > 0 1/s");
  Require(FiniteNonNegative(ki_per_s2), "ki_per_s2", "a finite gain >= 0 1/s^2");
  Require(std::isfinite(gyro_bias_max_rad_s) && gyro_bias_max_rad_s > 0.0, "gyro_bias_max_rad_s",
          "a finite limit > 0 rad/s");
  Require(std::isfinite(gravity_mps2) && gravity_mps2 > 0.0, "gravity_mps2",
          "a finite g > 0 m/s^2");
  imu.Validate("imu.");
}

SimulatedAhrs::SimulatedAhrs(const AhrsParams& params, std::uint64_t seed)
    : params_(params), seed_(seed) {
  params_.Validate();
  const ImuParams& imu = params_.imu;
  const double g = params_.gravity_mps2;
  const double kp = params_.kp_per_s;
  const double ki = params_.ki_per_s2;
  const double accel_bias_rad = imu.accel_bias_sigma_mps2 / g;
  const double accel_noise_rad = imu.accel_noise_density_mps2_rthz / g;
  const double gyro_noise = imu.gyro_noise_density_rad_s_rthz;
  tilt_sigma_steady2_ = accel_bias_rad * accel_bias_rad + gyro_noise * gyro_noise / (2.0 * kp) +
                        accel_noise_rad * accel_noise_rad * (kp * kp + ki) / (2.0 * kp);
  if (ki > 0.0) {
    const double walk = imu.gyro_bias_walk_rad_s2_rthz;
    tilt_sigma_steady2_ += walk * walk / (2.0 * kp * ki);
  }
  state_.rng.seed(seed_);
}

void SimulatedAhrs::Reset(const Eigen::Matrix3d& R_WB_true) {
  if (!R_WB_true.allFinite() || !IsRotation(R_WB_true, 1e-6)) {
    throw std::invalid_argument("SimulatedAhrs::Reset: R_WB_true is not a rotation");
  }
  AhrsState s;
  s.initialized = true;
  s.q_WB = Eigen::Quaterniond(R_WB_true).normalized();
  s.rng.seed(seed_);
  const ImuParams& imu = params_.imu;
  for (int i = 0; i < 3; ++i) s.gyro_bias_B[i] = imu.gyro_bias_sigma_rad_s * s.normal(s.rng);
  for (int i = 0; i < 3; ++i) s.accel_bias_B[i] = imu.accel_bias_sigma_mps2 * s.normal(s.rng);
  state_ = s;
}

AhrsParams AhrsParamsForImu(const std::string& imu) {
  AhrsParams p;
  p.imu = ImuParams::Named(imu);
  return p;
}

void SimulatedAhrs::Step(const Eigen::Vector3d& w_WB_B_true, const Eigen::Vector3d& f_B_true,
                         double dt_s) {
  AhrsState& s = state_;
  if (!s.initialized) return;  // no estimate to step; Sample says valid = false
  if (!(dt_s > 0.0 && dt_s <= kMaxStepS) || !w_WB_B_true.allFinite() || !f_B_true.allFinite()) {
    ++s.rejected_steps;
    return;
  }
  const ImuParams& imu = params_.imu;
  const double g = params_.gravity_mps2;

  // Sensor. A group with no noise draws nothing, so "ideal" costs no random numbers. The bias
  // walks before the sample: its increment belongs to this interval.
  Eigen::Vector3d gyro_bias_B = s.gyro_bias_B;
  if (imu.gyro_bias_walk_rad_s2_rthz > 0.0) {
    const double step = imu.gyro_bias_walk_rad_s2_rthz * std::sqrt(dt_s);
    for (int i = 0; i < 3; ++i) gyro_bias_B[i] += step * s.normal(s.rng);
  }
  Eigen::Vector3d w_B = w_WB_B_true + gyro_bias_B;
  if (imu.gyro_noise_density_rad_s_rthz > 0.0) {
    const double sigma = imu.gyro_noise_density_rad_s_rthz / std::sqrt(dt_s);
    for (int i = 0; i < 3; ++i) w_B[i] += sigma * s.normal(s.rng);
  }
  Eigen::Vector3d f_B = f_B_true + s.accel_bias_B;
  if (imu.accel_noise_density_mps2_rthz > 0.0) {
    const double sigma = imu.accel_noise_density_mps2_rthz / std::sqrt(dt_s);
    for (int i = 0; i < 3; ++i) f_B[i] += sigma * s.normal(s.rng);
  }
  // Saturation; it also keeps a huge but finite input from overflowing the filter.
  w_B = Clamp(w_B, imu.gyro_range_rad_s);
  f_B = Clamp(f_B, imu.accel_range_mps2);

  s.w_B_measured = w_B - s.gyro_bias_estimate_B;
  // Filter: predict with the gyro, then correct the predicted attitude with the accelerometer.
  Eigen::Quaterniond q = s.q_WB * ExpQuaternion((w_B - s.gyro_bias_estimate_B) * dt_s);
  q.normalize();
  Eigen::Vector3d bias_estimate_B = s.gyro_bias_estimate_B;
  const double f_norm = f_B.norm();
  if (f_norm > kMinCorrectionFraction * g) {
    const Eigen::Vector3d up_measured_B = f_B / f_norm;
    const Eigen::Vector3d up_estimated_B = q.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d e_B = up_measured_B.cross(up_estimated_B);
    bias_estimate_B =
        Clamp(bias_estimate_B - params_.ki_per_s2 * dt_s * e_B, params_.gyro_bias_max_rad_s);
    // kp dt |e| <= 2e-4 rad at the defaults: the first-order quaternion is exact to 1e-12.
    const Eigen::Vector3d half = 0.5 * params_.kp_per_s * dt_s * e_B;
    q = q * Eigen::Quaterniond(1.0, half.x(), half.y(), half.z());
    q.normalize();
  }
  const double a_z_W = (q * f_B).z() - g;

  if (!q.coeffs().allFinite() || !bias_estimate_B.allFinite() || !gyro_bias_B.allFinite() ||
      !std::isfinite(a_z_W)) {
    ++s.rejected_steps;  // cannot happen with finite, clamped inputs; a real-time loop checks
    return;
  }
  s.q_WB = q;
  s.gyro_bias_estimate_B = bias_estimate_B;
  s.gyro_bias_B = gyro_bias_B;
  s.f_B_measured = f_B;
  s.a_z_W_mps2 = a_z_W;
  s.time_since_reset_s += dt_s;
  ++s.steps;
}

double SimulatedAhrs::TiltSigma(double t_s) const {
  const double kp = params_.kp_per_s;
  const double ki = params_.ki_per_s2;
  const double t = std::max(t_s, 0.0);
  const double bias_error = params_.imu.gyro_bias_sigma_rad_s * BiasStepResponse(kp, ki, t);
  double var = tilt_sigma_steady2_ + bias_error * bias_error;
  if (ki <= 0.0) {
    const double walk = params_.imu.gyro_bias_walk_rad_s2_rthz;
    var += walk * walk * t / (kp * kp);
  }
  return std::min(std::sqrt(var), kPi);
}

double SimulatedAhrs::YawSigma(double t_s) const {
  const ImuParams& imu = params_.imu;
  const double t = std::max(t_s, 0.0);
  const double b = imu.gyro_bias_sigma_rad_s;
  const double n = imu.gyro_noise_density_rad_s_rthz;
  const double w = imu.gyro_bias_walk_rad_s2_rthz;
  const double var = b * b * t * t + n * n * t + w * w * t * t * t / 3.0;
  return std::min(std::sqrt(var), kPi);
}

AttitudeSample SimulatedAhrs::Sample(std::int64_t t_ns) const {
  AttitudeSample out;
  out.t_ns = t_ns;
  if (!state_.initialized) return out;  // valid = false, identity
  out.valid = true;
  out.R_WB = state_.q_WB.toRotationMatrix();
  out.tilt_sigma_rad = TiltSigma(state_.time_since_reset_s);
  out.yaw_sigma_rad = YawSigma(state_.time_since_reset_s);
  out.has_vertical_accel = state_.steps > 0;
  out.a_z_W_mps2 = state_.a_z_W_mps2;
  out.has_rate = state_.steps > 0;
  out.w_WB_B = state_.w_B_measured;
  return out;
}

KinematicImu::KinematicImu(const AhrsParams& params, std::uint64_t seed)
    : ahrs_(params, seed),
      period_ns_(std::max<std::int64_t>(1, std::llround(1e9 / ahrs_.params().imu.sample_rate_hz))) {
}

void KinematicImu::Reset(std::int64_t t_ns, const RigidTransform& X_WB) {
  ahrs_.Reset(X_WB.rotation());
  has_pose_ = true;
  has_velocity_ = false;
  t_last_ns_ = t_ns;
  dt_prev_s_ = 0.0;
  R_WB_last_ = X_WB.rotation();
  p_WB_last_ = X_WB.translation();
  v_prev_W_.setZero();
}

bool KinematicImu::AddPose(std::int64_t t_ns, const RigidTransform& X_WB) {
  if (!has_pose_ || t_ns <= t_last_ns_) return false;
  const double dt_s = 1e-9 * static_cast<double>(t_ns - t_last_ns_);
  const Eigen::Matrix3d& R_WB = X_WB.rotation();
  const Eigen::Vector3d& p_WB = X_WB.translation();

  // Mean rate over the interval: the relative rotation's axis-angle over dt.
  const Eigen::AngleAxisd delta(Eigen::Quaterniond(R_WB_last_.transpose() * R_WB).normalized());
  const Eigen::Vector3d w_WB_B = delta.axis() * (delta.angle() / dt_s);

  const Eigen::Vector3d v_W = (p_WB - p_WB_last_) / dt_s;  // mean velocity of the interval
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();
  if (has_velocity_) a_W = (v_W - v_prev_W_) / (0.5 * (dt_s + dt_prev_s_));
  const double g = ahrs_.params().gravity_mps2;
  const Eigen::Vector3d f_B = R_WB.transpose() * (a_W + Eigen::Vector3d(0.0, 0.0, g));

  ahrs_.Step(w_WB_B, f_B, dt_s);

  t_last_ns_ = t_ns;
  dt_prev_s_ = dt_s;
  R_WB_last_ = R_WB;
  p_WB_last_ = p_WB;
  v_prev_W_ = v_W;
  has_velocity_ = true;
  return true;
}

}  // namespace qs
