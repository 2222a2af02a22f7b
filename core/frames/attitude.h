// AttitudeSample: one attitude as an IMU/AHRS (a flight controller) reports it. The simulator
// makes it with a simulated AHRS (core/sim/ahrs.h); a live rig gets it from its flight
// controller, or has none (valid = false).
//
// Frames: R_WB maps body (x forward, y left, z up) to world (z up) coordinates. Units: rad,
// m/s^2, t_ns nanoseconds of the source's clock.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace qs {

struct AttitudeSample {
  std::int64_t t_ns = 0;                                // time of the sample
  Eigen::Matrix3d R_WB = Eigen::Matrix3d::Identity();  // body attitude
  double tilt_sigma_rad = 0.0;  // 1-sigma error of roll and pitch
  double yaw_sigma_rad = 0.0;   // 1-sigma error of yaw
  bool valid = false;
  bool has_vertical_accel = false;
  double a_z_W_mps2 = 0.0;  // vertical acceleration of B in W (gravity removed, z up), when has_vertical_accel
  // The body's angular rate (rad/s, in B) as the flight controller reports it (its gyro less its
  // bias estimate: MAVLink ATTITUDE's rollspeed, pitchspeed, yawspeed), when has_rate. The
  // estimators use it to bring the two cameras' exposures to one time (unsynchronised cameras).
  bool has_rate = false;
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();
};

}  // namespace qs
