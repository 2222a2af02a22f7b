// CascadeController: position -> velocity -> attitude -> body rates -> mixer, PX4-style, with
// take-off and landing (DESIGN.md, The pipeline: the controller that flies the dynamics).
//
// Inputs are explicit each step: the navigation state (NavState: p_WB, v_WB_W in W, q_WB,
// w_WB_B in B; an estimate: the simulated AHRS in simulation), a setpoint, dt (s) and the controller's
// CascadeState, which holds everything that persists (integrators, flight phase, ramps).
// The stages can be used alone: PositionControl gives an AttitudeSetpoint (attitude + collective
// thrust), AttitudeControl turns one into rotor commands; VisualHoverController (visual_hover.h)
// produces AttitudeSetpoints too.
//
// Gains are in closed-loop units, independent of the vehicle: the rate loop commands an angular
// acceleration k_rate (w_sp - w) that the inertia turns into torque, the position loops command
// accelerations that the mass turns into force. Rates in 1/s, integrator gains in 1/s^2.
//
// Units: SI; yaw in rad (Z-Y-X, rotation.h). Frames: W z up, B x forward, y left, z up.
// Throws: the constructor validates the parameters and the gains (std::invalid_argument
// naming the field). The step functions never throw; integrators keep only finite values, a
// dt <= 0 or not finite integrates nothing, and a non-finite navigation state yields a level,
// hover-thrust attitude setpoint with input_ok = false.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/control/mixer.h"
#include "core/dynamics/quad_model.h"
#include "core/dynamics/quad_params.h"

namespace qs {

struct NavState {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();
};
NavState NavFromQuadState(const QuadState& s);

struct PositionSetpoint {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();     // m
  Eigen::Vector3d v_ff_W = Eigen::Vector3d::Zero();  // velocity feed-forward (m/s)
  double yaw_rad = 0.0;
};

struct AttitudeSetpoint {
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  double thrust_N = 0.0;  // collective, along +z_B
};

struct CascadeGains {
  Eigen::Vector3d k_pos{1.5, 1.5, 2.0};   // velocity per position error (1/s)
  Eigen::Vector3d k_vel{3.0, 3.0, 4.0};   // acceleration per velocity error (1/s)
  Eigen::Vector3d ki_vel{0.5, 0.5, 1.0};  // (1/s^2)
  double vel_integral_limit_mps2 = 2.0;   // per axis
  double max_speed_xy_mps = 2.0;
  double max_speed_z_mps = 1.5;
  double max_tilt_rad = 0.6;
  Eigen::Vector3d k_att{8.0, 8.0, 4.0};  // rate per attitude error (1/s)
  Eigen::Vector3d max_rate_radps{4.0, 4.0, 2.0};
  Eigen::Vector3d k_rate{25.0, 25.0, 12.0};  // angular acceleration per rate error (1/s)
  Eigen::Vector3d ki_rate{10.0, 10.0, 5.0};  // (1/s^2)
  double rate_integral_limit_radps2 = 5.0;   // per axis
  double takeoff_speed_mps = 0.6;
  double landing_speed_mps = 0.4;
  double land_detect_s = 0.3;  // slow and unable to descend for this long: landed

  void Validate() const;  // throws std::invalid_argument naming the field
};

enum class FlightMode { kIdle, kFly, kLand };  // what the caller asks for
enum class FlightPhase { kLanded, kTakingOff, kFlying, kLanding };
const char* FlightPhaseName(FlightPhase p);  // "landed" | "taking_off" | "flying" | "landing"

struct FlightCommand {
  // kIdle: motors off now. kFly: take off if landed (climbing at takeoff_speed_mps), then track
  // the setpoint. kLand: descend at landing_speed_mps where the craft is, motors off on the floor.
  FlightMode mode = FlightMode::kFly;
  PositionSetpoint setpoint;
};

struct CascadeState {
  FlightPhase phase = FlightPhase::kLanded;
  Eigen::Vector3d vel_integral_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_integral_radps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d ramp_p_W = Eigen::Vector3d::Zero();  // take-off / landing moving setpoint
  double land_timer_s = 0.0;
  // cos and sin of the last yaw setpoint, so a constant yaw costs no trigonometry per step.
  double yaw_cache_rad = 0.0, cos_yaw = 1.0, sin_yaw = 0.0;
};

struct ControlOutput {
  RotorCommands commands;
  AttitudeSetpoint attitude_sp;
  Eigen::Vector3d rate_sp_B = Eigen::Vector3d::Zero();
  Eigen::Vector4d wrench = Eigen::Vector4d::Zero();  // delivered by the mixer
  bool saturated = false;
  bool input_ok = true;
  FlightPhase phase = FlightPhase::kLanded;
};

class CascadeController {
 public:
  CascadeController(const QuadParams& params, const CascadeGains& gains = {});

  const QuadParams& params() const { return params_; }
  const CascadeGains& gains() const { return gains_; }
  const Mixer& mixer() const { return mixer_; }
  double hover_thrust_N() const { return params_.mass_kg * params_.gravity_mps2; }

  // Position and velocity loops (PI on velocity), tilt and speed limited.
  AttitudeSetpoint PositionControl(const NavState& nav, const PositionSetpoint& sp, double dt,
                                   CascadeState* st) const;

  // Attitude (P on the quaternion error) and rate (PI) loops, then the mixer.
  ControlOutput AttitudeControl(const NavState& nav, const AttitudeSetpoint& sp, double dt,
                                CascadeState* st) const;

  // Flight phases around both loops.
  ControlOutput Step(const NavState& nav, const FlightCommand& cmd, double dt,
                     CascadeState* st) const;

  // Level attitude with the yaw of q, for fallbacks.
  static Eigen::Quaterniond LevelAttitude(const Eigen::Quaterniond& q);

 private:
  // The loops proper, for a navigation state already known to be finite.
  AttitudeSetpoint PositionLoops(const NavState& nav, const PositionSetpoint& sp, double dt,
                                 CascadeState* st) const;
  ControlOutput AttitudeLoops(const NavState& nav, const AttitudeSetpoint& sp, double dt,
                              CascadeState* st) const;
  // Hover thrust, no torque, input_ok = false: the answer to a state or setpoint it cannot use.
  ControlOutput HoverFallback(FlightPhase phase) const;

  QuadParams params_;
  CascadeGains gains_;
  Mixer mixer_;
  double tan_max_tilt_ = 0.0;
};

}  // namespace qs
