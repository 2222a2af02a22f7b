// Simulated AHRS: a MEMS IMU (gyro and accelerometer with white noise, a per-run bias and a gyro
// bias random walk, saturation at the full-scale range) feeding a Mahony complementary filter,
// as a flight controller runs it. The estimators get its AttitudeSample instead of the
// simulator's true attitude, so they see the fraction of a degree of tilt error, and the drifting
// yaw, that a real flight controller hands them.
//
// Inputs (one IMU sample per Step): the true angular velocity w_WB_B (rad/s, B expressed in B)
// and the true specific force f_B = R_WB^T (a_W - g_W) (m/s^2, in B) with g_W = (0, 0, -g):
// a level body at rest reads f_B = (0, 0, +g). Output: AttitudeSample (core/frames/attitude.h)
// with the filter's R_WB, the vertical acceleration a_z_W = (R_WB f_B_measured).z - g and the
// 1-sigma errors of the model below.
//
// The filter (Mahony, Hamel, Pflimlin, "Nonlinear complementary filters on the special
// orthogonal group", IEEE TAC 53(5), 2008, the passive filter with bias estimation), per step:
//   1. measured w = w_true + b_g + n_g, f = f_true + b_a + n_a, clamped to the full-scale range;
//   2. predict: q <- q * Exp((w - b_hat) dt). The sample is held over dt (zero-order hold, as a
//      flight controller integrates its latest gyro sample), so w should be the mean rate over
//      the step; KinematicImu gives exactly that;
//   3. correct, against the predicted attitude (accelerometer and attitude then refer to the same
//      instant): v = f / |f| (measured up in B), v_hat = R_WB^T e_z (estimated up in B),
//      e = v x v_hat, q <- q * Exp(kp e dt), b_hat <- b_hat - ki e dt, clamped to
//      +-gyro_bias_max_rad_s. The accelerometer is taken to measure -gravity: acceleration of the
//      craft pulls the tilt estimate, as in a flight controller without a GPS velocity to
//      subtract. e is orthogonal to up, so yaw has no correction and drifts with the z bias.
//      No correction while |f| < 0.1 g (free fall: no direction).
//
// Error model reported in each sample (t = time since Reset; per axis; measured against the
// simulation in tests/sim/ahrs_test.cpp, the linearised loop e'' + kp e' + ki e = input):
//   tilt_sigma^2 = (accel_bias_sigma / g)^2                        accelerometer bias: the
//                                                                  filter aligns with it
//                + gyro_noise^2 / (2 kp)                           gyro white noise
//                + (accel_noise / g)^2 (kp^2 + ki) / (2 kp)        accelerometer white noise
//                + gyro_bias_sigma^2 h(t)^2                        transient until ki has
//                                                                  learnt the gyro bias
//                + gyro_bias_walk^2 / (2 kp ki)                    bias random walk (ki > 0;
//                                                                  t / kp^2 when ki = 0)
//   with h(t) the response of the loop to a unit gyro bias step, L^-1[1 / (s^2 + kp s + ki)];
//   yaw_sigma^2  = gyro_bias_sigma^2 t^2 + gyro_noise^2 t + gyro_bias_walk^2 t^3 / 3, at most pi.
// Noise densities are the continuous-time intensities (Kalibr's convention): a sample over dt
// has the standard deviation density / sqrt(dt).
// At the defaults the steady tilt sigma is 0.115 deg per axis, almost all of it the accelerometer
// bias (the white noise alone: 0.0067 deg); the gyro bias transient adds up to 0.23 deg, 8 s
// after Reset, and is gone after 30 s; yaw drifts by 4.2 deg in a minute at 1 sigma. Measured by
// the tests (1 kHz, level hover): per-axis tilt RMS over 30-90 s of 40 runs 0.113 deg; white
// noise alone 0.0070 deg; yaw RMS at 60 s over 30 runs 4.0 deg.
//
// State lives in AhrsState, a plain copyable struct (the random engine included): a caller can
// checkpoint and restore a run. Deterministic for a seed on one standard library
// (std::mt19937_64 and std::normal_distribution). Step does not allocate.
//
// Throws: ImuParams::Named, ImuParams::Validate, AhrsParams::Validate, the constructors (which
// validate) and SimulatedAhrs::Reset (a non-rotation) throw std::invalid_argument. Step and
// KinematicImu::AddPose never throw: a non-finite input, dt <= 0 or dt > 1 s (a dropped sensor,
// not a sample) leaves the state unchanged and counts a rejected step; a step before Reset is
// ignored.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <string>

#include "core/frames/attitude.h"
#include "core/geometry/rigid_transform.h"

namespace qs {

// One 6-axis MEMS IMU. The defaults ("default") are the TDK InvenSense ICM-20602, the IMU of many
// small flight controllers (Matek's H743 boards among them): datasheet DS-000176 revision 1.0
// (2016-10-03). Datasheet values are typical, at 25 C.
struct ImuParams {
  // Gyro rate noise spectral density: 0.004 dps/sqrt(Hz) (the "gyroscope noise 4 mdps/sqrt(Hz)"
  // of the datasheet's front page, and Table 1, Gyroscope Specifications, "Rate Noise Spectral
  // Density"). 0.004 * pi / 180 rad/s/sqrt(Hz).
  double gyro_noise_density_rad_s_rthz = 0.004 * 3.14159265358979323846 / 180.0;
  // 1-sigma of the gyro bias left after the flight controller's boot calibration, constant per
  // run, drawn from the seed per axis. The datasheet's initial zero-rate offset (Table 1,
  // "Initial ZRO Tolerance", +-1 dps) is what the boot calibration removes: PX4 and ArduPilot
  // average the gyro at rest at every boot, to 0.004 dps / sqrt(2 s) = 0.003 dps of noise.
  // What remains is the drift of the offset between that calibration and the flight: the
  // board warms by a degree or two (regulator, ESCs, airflow), and the ZRO moves by a few
  // hundredths of a dps per degree C (Table 1, "ZRO Variation Over Temperature"), so 0.05 to
  // 0.1 dps. We take 0.07 dps (1.2 mrad/s). An assumption from the datasheet's order of
  // magnitude, not a measurement.
  double gyro_bias_sigma_rad_s = 0.07 * 3.14159265358979323846 / 180.0;
  // Random walk of the gyro bias (rad/s per sqrt(s) = rad/s^2/sqrt(Hz)). The datasheet gives no
  // bias instability or Allan deviation; 1e-5 is an assumption of the size Kalibr-style IMU
  // models of consumer MEMS gyros use (EuRoC's ADIS16448: 1.9e-5): 0.06 dps after 3 h, 0.17 dps
  // after 24 h, small next to the residual bias, which dominates the yaw drift.
  double gyro_bias_walk_rad_s2_rthz = 1e-5;
  // Accelerometer noise spectral density: 100 ug/sqrt(Hz) (front page, and Table 2,
  // Accelerometer Specifications, "Noise Power Spectral Density"), g = 9.80665 m/s^2.
  double accel_noise_density_mps2_rthz = 100e-6 * 9.80665;
  // 1-sigma of the accelerometer bias left after the flight controller's accelerometer (six
  // position) and level-horizon calibration, constant per run, drawn from the seed per axis.
  // The datasheet's zero-g initial tolerance (Table 2, "Initial Tolerance", +-25 mg) is what
  // that calibration removes; a residual of about 2 mg (temperature drift of the zero-g level
  // since the calibration, and the calibration's own error) remains. 2 mg is an assumption;
  // it gives the 0.1 deg tilt error a real flight controller shows.
  double accel_bias_sigma_mps2 = 0.002 * 9.80665;
  // Full-scale ranges: +-2000 dps and +-16 g, the largest (Table 1 FS_SEL = 3, Table 2
  // ACCEL_FS_SEL = 3), the ranges flight-controller drivers select. Measurements saturate there.
  double gyro_range_rad_s = 2000.0 * 3.14159265358979323846 / 180.0;
  double accel_range_mps2 = 16.0 * 9.80665;
  // Rate at which the filter runs (Hz), in [1, 1e6]: 1 kHz, the rate of a flight controller's
  // estimator loop and of the world's dynamics step. KinematicImu samples poses at this rate;
  // Step takes any dt.
  double sample_rate_hz = 1000.0;

  // "default": the ICM-20602 above. "ideal": no noise, no bias, no random walk, no saturation
  // (ranges infinite); sample rate 1 kHz. Throws std::invalid_argument naming the valid names.
  static ImuParams Named(const std::string& name);

  // Throws std::invalid_argument("<prefix>field: expected ...") for the first bad field:
  // densities, sigmas and walk finite and >= 0; ranges > 0 (inf allowed); sample rate in
  // [1, 1e6] Hz.
  void Validate(const std::string& prefix = "") const;
};

struct AhrsParams {
  // Mahony gains. Defaults: PX4's attitude_estimator_q (ATT_W_ACC = 0.2, ATT_W_GYRO_BIAS = 0.1).
  // PX4 integrates its bias as bias += corr * ATT_W_GYRO_BIAS * dt with corr = ATT_W_ACC * e,
  // so its integral gain on e is 0.2 * 0.1 = 0.02. The loop e'' + kp e' + ki e then has
  // wn = 0.14 rad/s, damping 0.71: an initial tilt error falls to a tenth in 6.5 s (envelope
  // time constant 10 s), slowly enough that a short manoeuvring acceleration pulls the estimate
  // by little (a sustained one by atan(a / g)).
  // Madgwick's reference MahonyAHRS.c uses kp = 0.5, ki = 0.
  double kp_per_s = 0.2;    // > 0 (rad/s of correction per rad of error)
  double ki_per_s2 = 0.02;  // >= 0 (rad/s^2 of bias correction per rad of error)
  // |b_hat| limit per axis (rad/s): PX4's ATT_BIAS_MAX, 0.05 rad/s.
  double gyro_bias_max_rad_s = 0.05;
  // g in g_W = (0, 0, -g), as QuadParams::gravity_mps2 (m/s^2).
  double gravity_mps2 = 9.81;
  ImuParams imu;

  // Throws std::invalid_argument naming the first bad field ("imu." for the IMU's).
  void Validate() const;
};

// The whole state of one simulated AHRS: sensor, filter and random engine.
struct AhrsState {
  bool initialized = false;                                        // Reset has been called
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();        // the filter's R_WB
  Eigen::Vector3d gyro_bias_estimate_B = Eigen::Vector3d::Zero();  // b_hat (rad/s)
  Eigen::Vector3d gyro_bias_B = Eigen::Vector3d::Zero();   // the sensor's true bias b_g (rad/s)
  Eigen::Vector3d accel_bias_B = Eigen::Vector3d::Zero();  // the sensor's true bias b_a (m/s^2)
  Eigen::Vector3d f_B_measured = Eigen::Vector3d::Zero();  // last accelerometer sample (m/s^2)
  // Last gyro sample less the filter's bias estimate: the rates a flight controller's rate loop
  // flies on (rad/s).
  Eigen::Vector3d w_B_measured = Eigen::Vector3d::Zero();
  double a_z_W_mps2 = 0.0;  // (R_WB f_B_measured).z - g of the last step
  double time_since_reset_s = 0.0;
  std::uint64_t steps = 0;           // accepted steps since Reset
  std::uint64_t rejected_steps = 0;  // steps that changed nothing (bad input)
  std::mt19937_64 rng;
  std::normal_distribution<double> normal;  // N(0, 1); holds a cached value, part of the state
};

// The AHRS of config.simulation.imu: ImuParams::Named(imu) with the default filter gains.
AhrsParams AhrsParamsForImu(const std::string& imu);

class SimulatedAhrs {
 public:
  // Throws std::invalid_argument when params are invalid.
  SimulatedAhrs(const AhrsParams& params, std::uint64_t seed);

  // Boot: the estimate at R_WB_true (the filter has converged on the ground), b_hat = 0 (the boot
  // calibration removed what it could measure), the sensor biases drawn from the seed, and the
  // random engine re-seeded, so every Reset starts the same run. Throws std::invalid_argument
  // unless R_WB_true is a rotation (IsRotation to 1e-6).
  void Reset(const Eigen::Matrix3d& R_WB_true);

  // One IMU sample over dt_s (see the header comment). Never throws; bad input changes nothing.
  void Step(const Eigen::Vector3d& w_WB_B_true, const Eigen::Vector3d& f_B_true, double dt_s);

  // The estimate, stamped t_ns. valid once Reset; has_vertical_accel once a step was accepted.
  // Never NaN.
  AttitudeSample Sample(std::int64_t t_ns) const;

  // The error model of the header comment at t_s after Reset (rad, per axis).
  double TiltSigma(double t_s) const;
  double YawSigma(double t_s) const;

  const AhrsParams& params() const { return params_; }
  std::uint64_t seed() const { return seed_; }
  const AhrsState& state() const { return state_; }
  void set_state(const AhrsState& s) { state_ = s; }  // restore a checkpoint of this AHRS

 private:
  AhrsParams params_;
  std::uint64_t seed_;
  AhrsState state_;
  double tilt_sigma_steady2_ = 0.0;  // the time-independent terms of tilt_sigma^2
};

// For simulations that have only poses: derives the IMU's inputs from successive body poses
// X_WB (B in W) by finite differences and steps a SimulatedAhrs with them.
//   w_WB_B over (t_prev, t] = Log(R_WB_prev^T R_WB) / dt: the mean rate of the interval, which
//     is what the filter's zero-order hold integrates: exact for any spacing, provided the body
//     turns by less than pi between samples.
//   f_B at t = R_WB(t)^T (a_W + (0, 0, g)), with a_W the second difference of the last three
//     positions (non-uniform spacing allowed), which is centred one interval back: the
//     acceleration lags by one sample, an error of about jerk * dt (1 mm/s^2 at 1 m/s^3 and
//     1 kHz, 0.006 deg of tilt), plus dt^2/12 of the fourth derivative. The first step after
//     Reset has no second difference and uses a_W = 0.
// Spacing: sample at the IMU rate, ImuParams::sample_rate_hz (1 kHz), the rate the filter runs
// at in a flight controller; AdvanceTo does. Not much faster: the second difference loses about
// 4 |p_WB| eps / dt^2 to rounding (1e-8 m/s^2 at 10 m and 1 kHz, 1e-2 at 1 MHz). Not much
// slower: the filter's step and the acceleration's lag grow with dt. The poses must be smooth
// (twice differentiable) at that spacing: poses interpolated linearly between coarser steps
// put impulses into f_B at the knots.
class KinematicImu {
 public:
  // Throws std::invalid_argument when params are invalid.
  KinematicImu(const AhrsParams& params, std::uint64_t seed);

  // Boots the AHRS at X_WB's attitude (SimulatedAhrs::Reset) at time t_ns.
  void Reset(std::int64_t t_ns, const RigidTransform& X_WB);

  // The pose at t_ns: one IMU sample over (last time, t_ns]. Returns false and changes nothing
  // before Reset or unless t_ns is after the last pose's time. Never throws.
  bool AddPose(std::int64_t t_ns, const RigidTransform& X_WB);

  // Adds the poses X_WB_at(t) (a callable std::int64_t -> RigidTransform) at every tick of the
  // IMU's grid (Reset time + k / sample_rate_hz, in whole ns) up to and including t_ns. Between
  // 30 Hz camera frames at 1 kHz: about 33 samples. The last sample is up to one period before
  // t_ns, as the latest IMU sample is when a camera frame arrives.
  template <class PoseAt>
  void AdvanceTo(std::int64_t t_ns, const PoseAt& X_WB_at) {
    if (!has_pose_) return;
    while (t_last_ns_ <= t_ns - period_ns_) {
      const std::int64_t t = t_last_ns_ + period_ns_;
      AddPose(t, X_WB_at(t));
    }
  }

  // The estimate at the last pose's time.
  AttitudeSample Sample() const { return ahrs_.Sample(t_last_ns_); }

  const SimulatedAhrs& ahrs() const { return ahrs_; }
  std::int64_t last_t_ns() const { return t_last_ns_; }
  std::int64_t period_ns() const { return period_ns_; }

 private:
  SimulatedAhrs ahrs_;
  std::int64_t period_ns_;
  bool has_pose_ = false;
  bool has_velocity_ = false;  // v_prev_W_ holds the previous interval's mean velocity
  std::int64_t t_last_ns_ = 0;
  double dt_prev_s_ = 0.0;  // length of the previous interval
  Eigen::Matrix3d R_WB_last_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_WB_last_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_prev_W_ = Eigen::Vector3d::Zero();
};

}  // namespace qs
