// VisualHoverController: the paper's visual servo. Holds the sensing rig over the landmark at a
// commanded height from vision outputs alone, plus the attitude and body rates an IMU gives.
//
// Inputs per step (VisualHoverInput): the latest HeightEstimate (h_m, sigma_m, valid, t_ns), the
// latest LandmarkOffset (the landmark's horizontal position relative to the rig, p_RL, in the
// world-aligned horizontal axes x_W, y_W, metres, with its own t_ns and valid flag; use
// OffsetFromBodyFrame when the vision gives it in B), and q_WB, w_WB_B. A measurement counts once,
// when its t_ns changes, so the controller may run faster than the cameras (1 kHz with 30 Hz
// frames). dt in s.
//
// It keeps a small Kalman filter per axis (position, velocity) whose prediction uses the known
// attitude and the thrust it last commanded, updates it with each new measurement (weighted by
// sigma_m), and flies the cascade's position/velocity loops on that relative estimate towards
// (0, 0, h_cmd). Output: an AttitudeSetpoint for CascadeController::AttitudeControl.
//
// On lost vision (invalid or older than loss_timeout_s): without height it holds the attitude
// level (yaw kept) and lets the thrust decay to hover thrust with thrust_decay_s, damping the
// vertical velocity the filter predicts for the first dead_reckoning_s or so; without the offset
// it holds level but keeps the height loop. The status says which. Without height for longer
// than descend_after_s it descends: level, with the thrust that brings the dead-reckoned
// vertical velocity (attitude and thrust known, no vision) to -descent_rate_mps, so a craft
// that lost its height source for good comes down slowly instead of hovering blind until the
// battery ends (status "descending"); a valid height ends the descent at once.
// Throws: the constructor validates the options (std::invalid_argument naming the field).
// Step never throws and never returns non-finite values. The controller keeps a reference to
// the CascadeController it is built with, which must outlive it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "core/control/cascade_controller.h"
#include "core/estimation/height_estimate.h"

namespace qs {

struct LandmarkOffset {
  std::int64_t t_ns = 0;
  bool valid = false;
  Eigen::Vector2d p_RL_W = Eigen::Vector2d::Zero();  // landmark minus rig, along x_W, y_W (m)
  double sigma_m = 0.01;                             // per axis (m)
};

// The offset from a vision result in the body frame: rotates p_RL_B by q_WB and keeps x, y.
LandmarkOffset OffsetFromBodyFrame(const Eigen::Vector3d& p_RL_B, const Eigen::Quaterniond& q_WB,
                                   std::int64_t t_ns, bool valid, double sigma_m);

struct VisualHoverInput {
  HeightEstimate height;
  LandmarkOffset offset;
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();
};

enum class VisualHoverStatus { kTracking, kOffsetLost, kHeightLost, kVisionLost, kDescending };
// "tracking" | "offset_lost" | "height_lost" | "vision_lost" | "descending"
const char* VisualHoverStatusName(VisualHoverStatus s);

struct VisualHoverOptions {
  double loss_timeout_s = 0.2;    // a measurement older than this counts as lost
  double thrust_decay_s = 0.15;   // time constant of the decay to hover thrust when lost
  double dead_reckoning_s = 1.0;  // how long the predicted vertical velocity is trusted when lost
  double descend_after_s = 3.0;   // without height this long: descend
  double descent_rate_mps = 0.2;  // the blind descent's vertical speed (m/s)
  double accel_noise_mps2 = 0.5;  // filter process noise: unmodelled acceleration (1 sigma)
  double min_sigma_m = 0.002;     // floor on the measurement sigma the filter trusts
  double yaw_rad = 0.0;           // heading to hold
  void Validate() const;
};

struct AxisFilter {  // position, velocity and their covariance along one axis
  double x = 0.0, v = 0.0;
  double P00 = 1.0, P01 = 0.0, P11 = 1.0;
  bool initialised = false;
};

struct VisualHoverState {
  AxisFilter fx, fy, fz;  // rig relative to the landmark: x, y in W axes, z = height
  std::int64_t last_height_t_ns = 0, last_offset_t_ns = 0;
  double height_age_s = 1e9, offset_age_s = 1e9;  // since the last valid measurement
  double thrust_N = 0.0;  // last commanded; 0 = not started (hover thrust assumed)
  VisualHoverStatus status = VisualHoverStatus::kVisionLost;
  CascadeState cascade;
};

struct VisualHoverOutput {
  AttitudeSetpoint setpoint;
  VisualHoverStatus status = VisualHoverStatus::kVisionLost;
  NavState relative_nav;  // the filter's estimate: p_WB relative to the landmark
};

class VisualHoverController {
 public:
  VisualHoverController(const CascadeController& cascade, const VisualHoverOptions& options = {});

  VisualHoverOutput Step(const VisualHoverInput& in, double h_cmd_m, double dt,
                         VisualHoverState* st) const;

 private:
  const CascadeController& cascade_;
  VisualHoverOptions opt_;
};

}  // namespace qs
