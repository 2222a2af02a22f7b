// Height fusion: one Kalman filter over every height source, whose output is the HeightEstimate
// the controller flies on (source "fused").
//
// State x = (h, v, b): the height of the rig origin (m), its rate (m/s), and the bias of the
// monocular source (m): the size-based height carries a systematic error (the image area of a
// disk is biased by about a pixel squared, see monocular.h), which the filter learns while
// stereo or vergence are valid and removes, instead of letting it pull the fused height.
// b starts at 0 with the first monocular sigma (times monocular_bias_prior) as its standard
// deviation and walks with monocular_bias_drift of that sigma per sqrt(s). Prediction over dt:
// constant velocity with white acceleration noise of accel_sigma_m_s2, or, when the dynamics (an
// IMU) provide the vertical acceleration a, x += (a dt^2 / 2, a dt) with the smaller noise of
// that measurement, accel_input_sigma_m_s2. Q = sigma_a^2 [dt^4/4, dt^3/2; dt^3/2, dt^2].
// Updates: each valid source in turn, z = h_m (monocular: z = h + b) with R = sigma_m^2, in Joseph form (P stays
// symmetric positive definite). A measurement whose normalised innovation y^2 / S exceeds
// gate_sigma^2 is rejected as an outlier; after reset_after_rejections steps in a row in which
// every measurement was rejected, the filter restarts from the measurements (a real jump, or a
// diverged filter). Two sources of one step disagree when they differ by more than
// disagreement_sigma combined sigmas; the output says which.
// Systematic errors (HeightEstimate::sigma_systematic_m: a calibration's, fixed over a flight)
// are not averaged away. The filter runs on each source's random part, R = sigma_m^2 -
// sigma_systematic_m^2, so P_hh is the fused random variance and shrinks with frames as before;
// beside it the filter carries W (HeightFusionState::W_sys), how much of each source's
// systematic error every state component holds: start W_h = the start's weights; predict W <- F
// W; update with source j and gain K, W <- (I - K H) W + K e_j^T (exact for the linear filter:
// a bias of b_j in every measurement of source j moves the state by W e_j b_j). The fused
// systematic sigma is sqrt(sum_j (W_hj sys_j)^2), the sources' errors independent, sys_j the
// latest of source j: one source gives W_hj = 1, its whole systematic sigma, however many frames.
// The fused sigma_m is both in quadrature; the gate adds the innovation's systematic variance
// sum_i ((e_j - H W)_i sys_i)^2. With no systematic part the filter is exactly the one above.
// All sources must refer to the same point (the rigs' origins coincide in the default mounts;
// otherwise the caller moves each to a common point first).
//
// The output is valid once initialised and while the last accepted update is at most
// max_coast_s old; sigma_m = sqrt(P_hh). While every source is out (invalid or rejected), the
// prediction's process noise grows sigma_m each step (coasting); after max_coast_s the estimate
// goes invalid, its reason naming how long and why each source was out. Each SourceReport says
// whether the source was used and, if not, why. State lives in HeightFusionState (owned by the caller);
// StepHeightFusion never throws and never stores a non-finite value (a non-finite input is
// ignored, a time going backwards only updates).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/estimation/height_estimate.h"

namespace qs {

struct HeightFusionParams {
  double accel_sigma_m_s2 = 3.0;        // vertical acceleration noise without an IMU
  double accel_input_sigma_m_s2 = 0.2;  // with the acceleration as an input
  double gate_sigma = 4.0;
  double disagreement_sigma = 4.0;
  double max_coast_s = 0.5;
  double initial_velocity_sigma_m_s = 1.0;
  int reset_after_rejections = 5;
  // The sources' errors are partly correlated from frame to frame (a hovering craft sees nearly
  // the same pixels for a second; the monocular size error is a bias), so averaging frames beats
  // them down less than a white-noise filter claims. P_hh is floored at
  // (correlated_error_fraction)^2 / sum(1 / sigma_i^2), the accepted measurements of this step
  // combined: 1 credits no averaging at all, 0 is the textbook filter (right for errors white in
  // time, and what the NEES test checks). 0.85 is measured, not derived: on the rendered hover
  // sequences of tests/bench/height_eval, the fused RMSE is 0.75 to 0.95 of the best single
  // source's.
  double correlated_error_fraction = 0.85;
  double monocular_bias_prior = 1.0;   // prior sigma of b, in monocular sigmas
  double monocular_bias_drift = 0.2;   // random walk of b, in monocular sigmas per sqrt(s)

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct HeightFusionState {
  bool initialized = false;
  std::int64_t t_ns = 0;                 // time of x
  Eigen::Vector3d x = Eigen::Vector3d::Zero();   // h, v, monocular bias
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
  bool bias_initialized = false;                  // b has its prior (a monocular source was seen)
  double monocular_sigma_m = 0.0;                 // latest monocular sigma, scales b's random walk
  std::int64_t last_update_ns = 0;
  int rejected_steps = 0;                // consecutive steps with every measurement rejected
  // How much of each source's systematic error (columns: HeightSource stereo, vergence,
  // monocular, fused) each state component (h, v, b) holds, and each source's latest systematic
  // sigma (m); see the header.
  Eigen::Matrix<double, 3, 4> W_sys = Eigen::Matrix<double, 3, 4>::Zero();
  Eigen::Vector4d sigma_sys_m = Eigen::Vector4d::Zero();
};

struct SourceReport {
  HeightSource source = HeightSource::kStereo;
  bool valid = false;     // the source's own validity
  bool used = false;      // accepted by the gate
  double nis = 0.0;       // y^2 / S (0 when not valid)
  // Why it was not used ("" when used): the source's own reason when invalid, or
  // "rejected: N sigma from the prediction" by the gate.
  std::string reason;
};

struct HeightFusionOutput {
  HeightEstimate estimate;          // source kFused
  double velocity_m_s = 0.0;
  std::vector<SourceReport> sources;
  bool disagreement = false;
  bool reset = false;               // the filter (re)started from the measurements this step
  std::string warning;              // "" or what went wrong (disagreement, outliers)
};

HeightFusionOutput StepHeightFusion(HeightFusionState* state, std::int64_t t_ns,
                                    const std::vector<HeightEstimate>& measurements,
                                    const std::optional<double>& vertical_accel_m_s2, const HeightFusionParams& params);

}  // namespace qs
