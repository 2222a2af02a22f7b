#include "core/sim/ahrs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.81;
constexpr double kDt = 1e-3;  // 1 kHz, the default IMU rate
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

double Deg(double rad) {
  return rad * 180.0 / kPi;
}
double Rad(double deg) {
  return deg * kPi / 180.0;
}
std::string Sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", x);
  return buf;
}

AhrsParams WithImu(const std::string& imu) {
  AhrsParams p;
  p.imu = ImuParams::Named(imu);
  return p;
}

// Attitude error as a rotation vector in W: R_est = Exp(e_W) R_true. e_W.x, e_W.y are the tilt
// (roll, pitch for a level body), e_W.z the yaw error.
Eigen::Vector3d ErrorW(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_true) {
  const Eigen::AngleAxisd aa(Eigen::Quaterniond(R_est * R_true.transpose()).normalized());
  return aa.axis() * aa.angle();
}

// Tilt error: the angle between the estimated and the true body up (R^T e_z), independent of yaw.
double TiltError(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_true) {
  const Eigen::Vector3d up_est = R_est.transpose().col(2);
  const Eigen::Vector3d up_true = R_true.transpose().col(2);
  return std::atan2(up_est.cross(up_true).norm(), up_est.dot(up_true));
}

const Eigen::Vector3d kHoverF_B(0.0, 0.0, kG);

// A tumble about all three axes with time-varying rates, drifting sideways and climbing with a
// constant vertical acceleration: jerk 0, so KinematicImu's second difference is exact, and the
// specific force stays along the vertical, so the accelerometer still measures "up" (a
// horizontal acceleration tilts it: AccelerationPullsTheTilt).
RigidTransform TumblePose(std::int64_t t_ns) {
  const double t = 1e-9 * static_cast<double>(t_ns);
  const Eigen::Matrix3d R = RotZ(0.7 * t + 0.3 * std::sin(1.3 * t)) *
                            RotY(0.5 * std::sin(0.9 * t)) * RotX(1.1 * t + 0.05 * t * t);
  const Eigen::Vector3d p(0.2 * t, -0.1 * t, 1.0 + 0.5 * t * t);
  return RigidTransform(FitToRotation(R), p);
}

TEST(AhrsParams, NamedImus) {
  const ImuParams d = ImuParams::Named("default");
  EXPECT_NEAR(d.gyro_noise_density_rad_s_rthz, Rad(0.004), 1e-12);
  EXPECT_NEAR(d.accel_noise_density_mps2_rthz, 100e-6 * 9.80665, 1e-12);
  EXPECT_NEAR(Deg(d.gyro_bias_sigma_rad_s), 0.07, 1e-12);
  EXPECT_NO_THROW(d.Validate());
  const ImuParams ideal = ImuParams::Named("ideal");
  EXPECT_EQ(ideal.gyro_noise_density_rad_s_rthz, 0.0);
  EXPECT_EQ(ideal.gyro_bias_sigma_rad_s, 0.0);
  EXPECT_EQ(ideal.accel_bias_sigma_mps2, 0.0);
  EXPECT_NO_THROW(ideal.Validate());
  try {
    ImuParams::Named("icm42688");
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("icm42688"), std::string::npos) << msg;
    EXPECT_NE(msg.find("default"), std::string::npos) << msg;
    EXPECT_NE(msg.find("ideal"), std::string::npos) << msg;
  }
}

TEST(AhrsParams, ValidateNamesTheField) {
  auto message = [](const AhrsParams& p) {
    try {
      p.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  AhrsParams p;
  EXPECT_EQ(message(p), "no throw");
  p.kp_per_s = 0.0;
  EXPECT_NE(message(p).find("kp_per_s"), std::string::npos);
  p = AhrsParams();
  p.ki_per_s2 = kNaN;
  EXPECT_NE(message(p).find("ki_per_s2"), std::string::npos);
  p = AhrsParams();
  p.imu.gyro_noise_density_rad_s_rthz = -1.0;
  EXPECT_NE(message(p).find("imu.gyro_noise_density_rad_s_rthz"), std::string::npos);
  p = AhrsParams();
  p.imu.accel_bias_sigma_mps2 = kInf;
  EXPECT_NE(message(p).find("imu.accel_bias_sigma_mps2"), std::string::npos);
  p = AhrsParams();
  p.imu.sample_rate_hz = 0.0;
  EXPECT_NE(message(p).find("imu.sample_rate_hz"), std::string::npos);
  p = AhrsParams();
  p.imu.gyro_range_rad_s = 0.0;
  EXPECT_THROW(SimulatedAhrs(p, 1), std::invalid_argument);

  SimulatedAhrs ahrs(AhrsParams(), 1);
  Eigen::Matrix3d not_rotation = Eigen::Matrix3d::Identity();
  not_rotation(0, 0) = 1.1;
  EXPECT_THROW(ahrs.Reset(not_rotation), std::invalid_argument);
}

// Ideal IMU: the poses of a tumbling, accelerating body through KinematicImu are tracked to
// rounding: the rate convention (interval mean, zero-order hold), the frame of f_B and the
// correction against the predicted attitude all agree; any mismatch would show as a tilt pull.
TEST(SimulatedAhrs, IdealImuTracksTumblingRotation) {
  KinematicImu imu(WithImu("ideal"), 7);
  imu.Reset(0, TumblePose(0));
  double max_error = 0.0;
  const std::int64_t frame_ns = 33333333;  // 30 Hz camera frames
  std::int64_t t_end = 0;
  for (std::int64_t t = frame_ns; t <= 20'000'000'000; t += frame_ns) {
    t_end = t;
    imu.AdvanceTo(t, TumblePose);
    const AttitudeSample s = imu.Sample();
    ASSERT_TRUE(s.valid);
    ASSERT_LE(s.t_ns, t);
    ASSERT_GT(s.t_ns, t - imu.period_ns());
    max_error = std::max(max_error, ErrorW(s.R_WB, TumblePose(s.t_ns).rotation()).norm());
  }
  EXPECT_EQ(imu.ahrs().state().steps, static_cast<std::uint64_t>(t_end / imu.period_ns()));
  EXPECT_LT(max_error, 1e-6);
  RecordProperty("max_error_rad", Sci(max_error));
  std::printf("ideal tumble from poses, 20 s: max attitude error %.3g rad\n", max_error);
}

// Ideal IMU, the rates of an analytic tumble sampled at mid-interval (not derived from poses):
// R(t) = Rz(a t) Rx(b t) has w_B = (b, a sin(b t), a cos(b t)). The midpoint sample differs from
// the interval mean by O(dt^3) per step; the accelerometer corrects the tilt of it.
TEST(SimulatedAhrs, IdealImuTracksAnalyticBodyRates) {
  const double a = 1.0, b = 2.0;
  auto R_at = [&](double t) { return Eigen::Matrix3d(RotZ(a * t) * RotX(b * t)); };
  SimulatedAhrs ahrs(WithImu("ideal"), 3);
  ahrs.Reset(R_at(0.0));
  double max_tilt = 0.0, max_error = 0.0;
  for (int k = 1; k <= 10000; ++k) {
    const double tm = (k - 0.5) * kDt;
    const Eigen::Vector3d w_B(b, a * std::sin(b * tm), a * std::cos(b * tm));
    const Eigen::Matrix3d R = R_at(k * kDt);
    ahrs.Step(w_B, R.transpose() * Eigen::Vector3d(0, 0, kG), kDt);
    const Eigen::Matrix3d R_est = ahrs.Sample(0).R_WB;
    max_tilt = std::max(max_tilt, TiltError(R_est, R));
    max_error = std::max(max_error, ErrorW(R_est, R).norm());
  }
  EXPECT_LT(max_tilt, 1e-6);
  EXPECT_LT(max_error, 1e-5);  // yaw has no correction: the O(dt^2) drift of the midpoint rule
  RecordProperty("max_tilt_rad", Sci(max_tilt));
  RecordProperty("max_error_rad", Sci(max_error));
  std::printf("ideal analytic rates, 10 s: max tilt error %.3g rad, attitude %.3g rad\n", max_tilt,
              max_error);
}

struct HoverStats {
  double tilt_rms_rad = 0.0;  // RMS of the tilt angle over the window
  double axis_sum_sq = 0.0;   // sum of e_W.x^2 + e_W.y^2 over the window
  double sigma_sum = 0.0;     // sum of the reported tilt sigma over the window
  int n = 0;
  double yaw_end_rad = 0.0;         // e_W.z at the end
  double yaw_sigma_end_rad = 0.0;   // reported at the end
  double yaw_rate_fit_rad_s = 0.0;  // least-squares slope of e_W.z over the window
};

// A level hover at rest for duration_s, statistics over [window_start_s, duration_s].
HoverStats RunHover(const AhrsParams& p, std::uint64_t seed, double duration_s,
                    double window_start_s,
                    const Eigen::Matrix3d& R_true = Eigen::Matrix3d::Identity()) {
  SimulatedAhrs ahrs(p, seed);
  ahrs.Reset(R_true);
  const Eigen::Vector3d f_B = R_true.transpose() * Eigen::Vector3d(0, 0, kG);
  HoverStats h;
  double tilt_sq = 0.0, st = 0.0, sy = 0.0, stt = 0.0, sty = 0.0;
  const int n = static_cast<int>(std::lround(duration_s / kDt));
  const int every = 10;  // sample at 100 Hz
  for (int k = 1; k <= n; ++k) {
    ahrs.Step(Eigen::Vector3d::Zero(), f_B, kDt);
    const double t = k * kDt;
    if (t < window_start_s || k % every != 0) continue;
    const AttitudeSample s = ahrs.Sample(0);
    const Eigen::Vector3d e = ErrorW(s.R_WB, R_true);
    const double tilt = TiltError(s.R_WB, R_true);
    tilt_sq += tilt * tilt;
    h.axis_sum_sq += e.x() * e.x() + e.y() * e.y();
    h.sigma_sum += s.tilt_sigma_rad;
    st += t;
    sy += e.z();
    stt += t * t;
    sty += t * e.z();
    ++h.n;
    h.yaw_end_rad = e.z();
    h.yaw_sigma_end_rad = s.yaw_sigma_rad;
  }
  h.tilt_rms_rad = std::sqrt(tilt_sq / h.n);
  h.yaw_rate_fit_rad_s = (h.n * sty - st * sy) / (h.n * stt - st * st);
  return h;
}

// Default IMU, level hover: the tilt error after the 30 s bias transient is a fraction of a
// degree and not zero, in every run; over runs, the per-axis RMS agrees with tilt_sigma_rad.
TEST(SimulatedAhrs, HoverTiltErrorIsAFractionOfADegree) {
  const AhrsParams p;
  double axis_sum_sq = 0.0, sigma_sum = 0.0, tilt_rms_sum = 0.0;
  int n = 0;
  const int runs = 40;
  for (int seed = 1; seed <= runs; ++seed) {
    const HoverStats h = RunHover(p, static_cast<std::uint64_t>(seed), 90.0, 30.0);
    EXPECT_GT(Deg(h.tilt_rms_rad), 0.005) << "seed " << seed;
    EXPECT_LT(Deg(h.tilt_rms_rad), 0.5) << "seed " << seed;
    axis_sum_sq += h.axis_sum_sq;
    sigma_sum += h.sigma_sum;
    tilt_rms_sum += h.tilt_rms_rad;
    n += h.n;
  }
  const double axis_rms = std::sqrt(axis_sum_sq / (2.0 * n));  // per axis, as the sigma is
  const double sigma = sigma_sum / n;
  EXPECT_GT(axis_rms, sigma / 2.0);
  EXPECT_LT(axis_rms, sigma * 2.0);
  RecordProperty("tilt_rms_deg_mean_over_runs", Sci(Deg(tilt_rms_sum / runs)));
  RecordProperty("axis_rms_deg", Sci(Deg(axis_rms)));
  RecordProperty("tilt_sigma_deg", Sci(Deg(sigma)));
  std::printf(
      "hover 30-90 s, %d runs: tilt RMS %.4f deg (mean of runs), per-axis RMS %.4f deg, "
      "reported tilt_sigma %.4f deg\n",
      runs, Deg(tilt_rms_sum / runs), Deg(axis_rms), Deg(sigma));
}

// The white-noise terms of the model alone (no biases, no walk): a check of the noise scaling
// (density / sqrt(dt)) and of the loop's noise gains, which the bias term would hide.
TEST(SimulatedAhrs, NoiseOnlyTiltMatchesModel) {
  AhrsParams p;
  p.imu.gyro_bias_sigma_rad_s = 0.0;
  p.imu.accel_bias_sigma_mps2 = 0.0;
  p.imu.gyro_bias_walk_rad_s2_rthz = 0.0;
  double axis_sum_sq = 0.0, sigma_sum = 0.0;
  int n = 0;
  for (int seed = 1; seed <= 8; ++seed) {
    const HoverStats h = RunHover(p, static_cast<std::uint64_t>(seed), 200.0, 20.0);
    axis_sum_sq += h.axis_sum_sq;
    sigma_sum += h.sigma_sum;
    n += h.n;
  }
  const double axis_rms = std::sqrt(axis_sum_sq / (2.0 * n));
  const double sigma = sigma_sum / n;
  EXPECT_GT(axis_rms, sigma / 1.5);
  EXPECT_LT(axis_rms, sigma * 1.5);
  std::printf("noise only: per-axis tilt RMS %.5f deg, model %.5f deg\n", Deg(axis_rms),
              Deg(sigma));
}

// Yaw has no reference: it drifts at the z gyro bias of the run (the filter cannot learn it when
// level), twice as fast with twice the bias sigma (the same draw, scaled), and over runs its
// spread matches yaw_sigma_rad.
TEST(SimulatedAhrs, YawDriftFollowsTheGyroBias) {
  AhrsParams p;
  double yaw_sq = 0.0, yaw_sigma = 0.0;
  const int runs = 30;
  for (int seed = 1; seed <= runs; ++seed) {
    SimulatedAhrs probe(p, static_cast<std::uint64_t>(seed));
    probe.Reset(Eigen::Matrix3d::Identity());
    const double b_z = probe.state().gyro_bias_B.z();
    const HoverStats h = RunHover(p, static_cast<std::uint64_t>(seed), 60.0, 10.0);
    // Slope error: the random walk over a minute (1e-5 * sqrt(60) ~ 8e-5 rad/s at 1 sigma,
    // about half of it in the fitted slope) and the angle random walk (~1e-5 rad/s).
    EXPECT_NEAR(h.yaw_rate_fit_rad_s, b_z, 2.5e-4) << "seed " << seed;
    yaw_sq += h.yaw_end_rad * h.yaw_end_rad;
    yaw_sigma += h.yaw_sigma_end_rad;
  }
  const double yaw_rms = std::sqrt(yaw_sq / runs);
  yaw_sigma /= runs;
  EXPECT_GT(yaw_rms, yaw_sigma / 2.0);
  EXPECT_LT(yaw_rms, yaw_sigma * 2.0);
  // Expectation at 60 s: sigma_b * 60 s = 1.22e-3 * 60 = 0.073 rad = 4.2 deg.
  EXPECT_NEAR(Deg(yaw_sigma), 4.2, 0.3);
  std::printf("yaw at 60 s, %d runs: RMS %.3f deg, reported yaw_sigma %.3f deg\n", runs,
              Deg(yaw_rms), Deg(yaw_sigma));

  // Scaling: no noise, no walk, so the drift is the bias alone.
  AhrsParams q = p;
  q.imu.gyro_noise_density_rad_s_rthz = 0.0;
  q.imu.accel_noise_density_mps2_rthz = 0.0;
  q.imu.gyro_bias_walk_rad_s2_rthz = 0.0;
  const HoverStats one = RunHover(q, 5, 30.0, 5.0);
  q.imu.gyro_bias_sigma_rad_s *= 2.0;
  const HoverStats two = RunHover(q, 5, 30.0, 5.0);
  ASSERT_GT(std::abs(one.yaw_rate_fit_rad_s), 1e-5);
  EXPECT_NEAR(two.yaw_rate_fit_rad_s / one.yaw_rate_fit_rad_s, 2.0, 0.01);
}

// The linear model of the tilt loop after an initial error e0 (bias estimate right):
// e'' + kp e' + ki e = 0, e(0) = e0, e'(0) = -kp e0. First time |e| <= fraction * e0.
double ModelRecoveryTime(double kp, double ki, double fraction) {
  double e = 1.0, v = -kp;  // integrated finely; the AHRS step is 1 ms
  const double h = 1e-4;
  for (int k = 1; k < 10'000'000; ++k) {
    const double acc = -kp * v - ki * e;
    v += acc * h;
    e += v * h;
    if (std::abs(e) <= fraction) return k * h;
  }
  return kInf;
}

// A body held at 10 deg roll, the filter booted 5 deg off: the accelerometer correction brings
// it back in the time the gains predict (ideal IMU: the deterministic loop), and, with the
// default IMU, to within a fraction of a degree.
TEST(SimulatedAhrs, TiltedAttitudeRecoveredAtTheRateOfKp) {
  const Eigen::Matrix3d R_true = RotX(Rad(10.0));
  const Eigen::Vector3d f_B = R_true.transpose() * Eigen::Vector3d(0, 0, kG);
  for (const char* imu : {"ideal", "default"}) {
    const AhrsParams p = WithImu(imu);
    SimulatedAhrs ahrs(p, 11);
    ahrs.Reset(RotX(Rad(15.0)));
    double t_10 = kInf;
    for (int k = 1; k <= 60000; ++k) {
      ahrs.Step(Eigen::Vector3d::Zero(), f_B, kDt);
      if (!std::isfinite(t_10) && TiltError(ahrs.Sample(0).R_WB, R_true) <= Rad(0.5))
        t_10 = k * kDt;
    }
    const double model = ModelRecoveryTime(p.kp_per_s, p.ki_per_s2, 0.1);
    // 6.5 s for kp = 0.2, ki = 0.02: damping 0.71, so no overshoot to speak of (4%); the pure
    // proportional loop would take ln(10) / kp = 11.5 s.
    if (std::string(imu) == "ideal") {
      EXPECT_NEAR(t_10, model, 0.05 * model) << imu;
    } else {
      EXPECT_NEAR(t_10, model, 0.3 * model) << imu;  // the bias transient adds or subtracts
    }
    EXPECT_LT(Deg(TiltError(ahrs.Sample(0).R_WB, R_true)), 0.5) << imu;  // after 60 s
    std::printf("%s IMU: 5 deg -> 0.5 deg in %.2f s (linear model %.2f s)\n", imu, t_10, model);
  }
}

// The accelerometer measures the apparent vertical: a sustained horizontal acceleration a pulls
// the tilt estimate to atan(a / g), as in a flight controller that has no velocity to subtract.
TEST(SimulatedAhrs, AccelerationPullsTheTilt) {
  SimulatedAhrs ahrs(WithImu("ideal"), 1);
  ahrs.Reset(Eigen::Matrix3d::Identity());
  const double a = 0.3;
  for (int k = 0; k < 120000; ++k)
    ahrs.Step(Eigen::Vector3d::Zero(), Eigen::Vector3d(a, 0, kG), kDt);
  const double tilt = TiltError(ahrs.Sample(0).R_WB, Eigen::Matrix3d::Identity());
  EXPECT_NEAR(tilt, std::atan(a / kG), 1e-3 * std::atan(a / kG));
}

TEST(SimulatedAhrs, DeterministicForASeed) {
  auto run = [](std::uint64_t seed) {
    KinematicImu imu(AhrsParams(), seed);
    imu.Reset(0, TumblePose(0));
    std::vector<AttitudeSample> out;
    for (std::int64_t t = 33333333; t <= 3'000'000'000; t += 33333333) {
      imu.AdvanceTo(t, TumblePose);
      out.push_back(imu.Sample());
    }
    return out;
  };
  const auto a = run(42), b = run(42), c = run(43);
  ASSERT_EQ(a.size(), b.size());
  bool any_differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_ns, b[i].t_ns);
    EXPECT_EQ(std::memcmp(a[i].R_WB.data(), b[i].R_WB.data(), 9 * sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&a[i].a_z_W_mps2, &b[i].a_z_W_mps2, sizeof(double)), 0) << i;
    if (a[i].R_WB != c[i].R_WB || a[i].a_z_W_mps2 != c[i].a_z_W_mps2) any_differs = true;
  }
  EXPECT_TRUE(any_differs);

  // The state is a checkpoint: a copy continues exactly as the original.
  SimulatedAhrs x(AhrsParams(), 9);
  x.Reset(Eigen::Matrix3d::Identity());
  for (int k = 0; k < 1000; ++k) x.Step(Eigen::Vector3d(0.1, 0, 0), kHoverF_B, kDt);
  SimulatedAhrs y(AhrsParams(), 1234);
  y.set_state(x.state());
  for (int k = 0; k < 1000; ++k) {
    x.Step(Eigen::Vector3d(0.1, 0, 0), kHoverF_B, kDt);
    y.Step(Eigen::Vector3d(0.1, 0, 0), kHoverF_B, kDt);
  }
  EXPECT_EQ(x.Sample(0).R_WB, y.Sample(0).R_WB);
  EXPECT_EQ(x.Sample(0).a_z_W_mps2, y.Sample(0).a_z_W_mps2);
}

// a_z_W: about 0 in a hover, about 1 m/s^2 in a climb accelerating at 1 m/s^2 (from poses), with
// the accelerometer's noise: density / sqrt(dt) per sample, 0.031 m/s^2 at 1 kHz.
TEST(SimulatedAhrs, VerticalAcceleration) {
  const AhrsParams p;
  {
    SimulatedAhrs ahrs(p, 21);
    ahrs.Reset(Eigen::Matrix3d::Identity());
    EXPECT_FALSE(ahrs.Sample(0).has_vertical_accel);
    double sum = 0.0, sum_sq = 0.0;
    const int n = 5000;
    for (int k = 0; k < n; ++k) {
      ahrs.Step(Eigen::Vector3d::Zero(), kHoverF_B, kDt);
      const AttitudeSample s = ahrs.Sample(0);
      ASSERT_TRUE(s.has_vertical_accel);
      sum += s.a_z_W_mps2;
      sum_sq += s.a_z_W_mps2 * s.a_z_W_mps2;
    }
    const double mean = sum / n;
    const double sd = std::sqrt(sum_sq / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 0.08);  // the z accelerometer bias: 0.02 m/s^2 at 1 sigma
    EXPECT_NEAR(mean, ahrs.state().accel_bias_B.z(), 0.005);
    const double expected_sd = p.imu.accel_noise_density_mps2_rthz / std::sqrt(kDt);
    EXPECT_NEAR(sd, expected_sd, 0.1 * expected_sd);
  }
  {
    KinematicImu imu(p, 22);
    auto climb = [](std::int64_t t_ns) {
      const double t = 1e-9 * static_cast<double>(t_ns);
      return RigidTransform(RotZ(0.3), Eigen::Vector3d(0.0, 0.0, 1.0 + 0.5 * 1.0 * t * t));
    };
    imu.Reset(0, climb(0));
    double sum = 0.0;
    int n = 0;
    for (std::int64_t t = 1'000'000; t <= 3'000'000'000; t += 1'000'000) {
      imu.AdvanceTo(t, climb);
      if (t <= 1'000'000) continue;  // the first step has no second difference
      sum += imu.Sample().a_z_W_mps2;
      ++n;
    }
    EXPECT_NEAR(sum / n, 1.0, 0.08);
  }
}

TEST(SimulatedAhrs, BadInputLeavesTheStateUnchanged) {
  SimulatedAhrs ahrs(AhrsParams(), 5);
  // Before Reset: nothing to step, an invalid sample with no NaN.
  ahrs.Step(Eigen::Vector3d::Zero(), kHoverF_B, kDt);
  AttitudeSample s0 = ahrs.Sample(1);
  EXPECT_FALSE(s0.valid);
  EXPECT_TRUE(s0.R_WB.allFinite());
  EXPECT_EQ(ahrs.state().steps, 0u);

  ahrs.Reset(RotY(0.2));
  for (int k = 0; k < 100; ++k) ahrs.Step(Eigen::Vector3d(0.0, 0.0, 0.1), kHoverF_B, kDt);
  const AhrsState before = ahrs.state();
  const Eigen::Vector3d nan3(kNaN, 0.0, 0.0);
  const Eigen::Vector3d inf3(0.0, kInf, 0.0);
  ahrs.Step(nan3, kHoverF_B, kDt);
  ahrs.Step(Eigen::Vector3d::Zero(), nan3, kDt);
  ahrs.Step(inf3, kHoverF_B, kDt);
  ahrs.Step(Eigen::Vector3d::Zero(), inf3, kDt);
  ahrs.Step(Eigen::Vector3d::Zero(), kHoverF_B, 0.0);
  ahrs.Step(Eigen::Vector3d::Zero(), kHoverF_B, -kDt);
  ahrs.Step(Eigen::Vector3d::Zero(), kHoverF_B, kNaN);
  ahrs.Step(Eigen::Vector3d::Zero(), kHoverF_B, kInf);
  ahrs.Step(Eigen::Vector3d::Zero(), kHoverF_B, 5.0);  // a dropped sensor, not a sample
  const AhrsState& after = ahrs.state();
  EXPECT_EQ(after.q_WB.coeffs(), before.q_WB.coeffs());
  EXPECT_EQ(after.gyro_bias_estimate_B, before.gyro_bias_estimate_B);
  EXPECT_EQ(after.gyro_bias_B, before.gyro_bias_B);
  EXPECT_EQ(after.a_z_W_mps2, before.a_z_W_mps2);
  EXPECT_EQ(after.time_since_reset_s, before.time_since_reset_s);
  EXPECT_EQ(after.steps, before.steps);
  EXPECT_EQ(after.rejected_steps, before.rejected_steps + 9);

  // Huge finite inputs saturate at the full-scale range; free fall has no correction.
  ahrs.Step(Eigen::Vector3d(1e300, -1e300, 1e300), Eigen::Vector3d(1e300, 0, 0), kDt);
  ahrs.Step(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kDt);
  const AttitudeSample s = ahrs.Sample(2);
  EXPECT_TRUE(s.valid);
  EXPECT_TRUE(s.R_WB.allFinite());
  EXPECT_TRUE(IsRotation(s.R_WB, 1e-9));
  EXPECT_TRUE(std::isfinite(s.a_z_W_mps2));
  EXPECT_TRUE(std::isfinite(s.tilt_sigma_rad) && s.tilt_sigma_rad > 0.0);
  EXPECT_TRUE(std::isfinite(s.yaw_sigma_rad) && s.yaw_sigma_rad > 0.0);
  EXPECT_EQ(ahrs.state().steps, before.steps + 2);

  // KinematicImu refuses time that does not advance.
  KinematicImu imu(AhrsParams(), 1);
  EXPECT_FALSE(imu.AddPose(1, RigidTransform()));  // before Reset
  imu.Reset(100, RigidTransform());
  EXPECT_FALSE(imu.AddPose(100, RigidTransform()));
  EXPECT_FALSE(imu.AddPose(50, RigidTransform()));
  EXPECT_TRUE(imu.AddPose(1100, RigidTransform()));
  EXPECT_EQ(imu.ahrs().state().steps, 1u);
}

// The error model: the tilt sigma starts at its steady terms, rises with the bias transient and
// settles back; the yaw sigma grows and stops at pi.
TEST(SimulatedAhrs, ErrorModelShape) {
  SimulatedAhrs ahrs(AhrsParams(), 1);
  const double s0 = ahrs.TiltSigma(0.0);
  const double s8 = ahrs.TiltSigma(8.0);
  const double s100 = ahrs.TiltSigma(100.0);
  EXPECT_GT(s8, 1.5 * s0);
  EXPECT_NEAR(s100, s0, 0.01 * s0);
  EXPECT_GT(Deg(s0), 0.05);
  EXPECT_LT(Deg(s0), 0.3);
  EXPECT_LT(ahrs.YawSigma(10.0), ahrs.YawSigma(20.0));
  EXPECT_EQ(ahrs.YawSigma(1e9), kPi);
  // Finite on a day-long run, for an overdamped loop too (kp^2 > 4 ki).
  AhrsParams overdamped;
  overdamped.kp_per_s = 1.0;
  overdamped.ki_per_s2 = 0.01;
  const SimulatedAhrs od(overdamped, 1);
  for (double t : {0.0, 1.0, 100.0, 86400.0, 1e7}) {
    EXPECT_TRUE(std::isfinite(od.TiltSigma(t))) << t;
    EXPECT_TRUE(std::isfinite(ahrs.TiltSigma(t))) << t;
  }
  EXPECT_NEAR(od.TiltSigma(86400.0), od.TiltSigma(5000.0), 1e-12);
  SimulatedAhrs ideal(WithImu("ideal"), 1);
  EXPECT_EQ(ideal.TiltSigma(10.0), 0.0);
  EXPECT_EQ(ideal.YawSigma(10.0), 0.0);
}

}  // namespace
}  // namespace qs
