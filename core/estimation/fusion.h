// Height fusion: one Kalman filter over every height source, whose output is the HeightEstimate
// the controller flies on (source "fused").
//
// State x = (h, v, b, b_s, b_v): the height of the rig origin (m), its rate (m/s), the bias of
// the monocular source (m), and the biases of stereo and vergence (below). The monocular source: the size-based height carries a systematic error (the image area of a
// disk is biased by about a pixel squared, see monocular.h), which the filter learns while
// stereo or vergence are valid and removes, instead of letting it pull the fused height.
// b starts at 0 with the first monocular sigma (times monocular_bias_prior) as its standard
// deviation, or with the source's systematic sigma when it reports one (the focal length's, the
// JPEG rim's: then it is scaled with it as b_s and b_v are, below), and walks with
// monocular_bias_drift of that sigma per sqrt(s). Prediction over dt:
// constant velocity with white acceleration noise of accel_sigma_m_s2, or, when the dynamics (an
// IMU) provide the vertical acceleration a, x += (a dt^2 / 2, a dt) with the smaller noise of
// that measurement, accel_input_sigma_m_s2. Q = sigma_a^2 [dt^4/4, dt^3/2; dt^3/2, dt^2].
// Updates: each valid source in turn, z = h_m (monocular: z = h + b) with R = sigma_m^2, in Joseph
// form (P stays symmetric positive definite). A measurement whose normalised innovation y^2 / S
// exceeds gate_sigma^2 is rejected as an outlier; after reset_after_rejections steps in a row in
// which every measurement was rejected, the filter restarts from the measurements (a real jump, or
// a diverged filter). Two sources of one step disagree when they differ by more than
// disagreement_sigma combined sigmas; the output says which.
// Systematic errors (HeightEstimate::sigma_systematic_m: a calibration's, fixed over a flight)
// are not averaged away, and they are what a rig's sources differ in most: on the realistic rig
// (docs/error_budget.md) stereo at 4.5 m has millimetres of noise and centimetres of calibration
// bias, the monocular height the reverse. Each of stereo and vergence therefore has a bias state
// too, b_s and b_v (m), measured as z = h + b_j with R = sigma_m^2 - sigma_systematic_m^2 (the
// random part). b_j starts at 0 with the source's systematic sigma as its standard deviation,
// and stays a constant of the flight in its own units: a calibration error moves a source by
// its sensitivity at the present geometry (stereo's disparity offset by Z^2 / (f b)), which is
// what its systematic sigma follows, so when that sigma goes from s to s' the bias and its
// covariance are scaled by s' / s. A source without a systematic part keeps b_j = 0 exactly (the
// filter is then the one above). Averaging frames shrinks the random parts; what is left in
// P_hh is what the biases allow: the filter weighs the sources by their total errors, learns
// each bias against the others where they overlap (the stereo disparity offset against the
// monocular range, the vergence encoder offsets against stereo), and never claims less than a
// perfect mix of the biases while the geometry stays (a climb makes biases that scale unlike,
// Z^2 and Z, separable). SourceReport carries each bias estimate and its sigma. The fused
// estimate's sigma_systematic_m is that floor, 1 / sqrt(sum_j 1 / sys_j^2) over the sources
// used this step (0 when one of them has no systematic part), at most sigma_m.
// All sources must refer to the same point (the rigs' origins coincide in the default mounts;
// otherwise the caller moves each to a common point first).
//
// The output is valid once initialised and while the last accepted update is at most
// max_coast_s old; sigma_m = sqrt(P_hh). While every source is out (invalid or rejected), the
// prediction's process noise grows sigma_m each step (coasting); after max_coast_s the estimate
// goes invalid, its reason naming how long and why each source was out. Each SourceReport says
// whether the source was used and, if not, why. State lives in HeightFusionState (owned by the
// caller); StepHeightFusion never throws and never stores a non-finite value (a non-finite input is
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
  // (correlated_error_fraction)^2 / sum(1 / R_i), the random parts of the accepted measurements
  // of this step combined (the biases are states: their uncertainty is in P already; a
  // monocular bias still on its first sigma's prior counts its variance in R_i as before):
  // 1 credits no averaging at all, 0 is the textbook filter (right for errors white in
  // time, and what the NEES test checks). 0.85 is measured, not derived: on the rendered hover
  // sequences of tests/bench/height_eval, the fused RMSE is 0.75 to 0.95 of the best single
  // source's.
  double correlated_error_fraction = 0.85;
  double monocular_bias_prior = 1.0;  // prior sigma of b, in monocular sigmas
  double monocular_bias_drift = 0.2;  // random walk of b per sqrt(s), in monocular sigmas (systematic ones when given)

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct HeightFusionState {
  // The state's components.
  static constexpr int kH = 0, kV = 1, kMonocularBias = 2, kStereoBias = 3, kVergenceBias = 4,
                       kN = 5;
  using Vector = Eigen::Matrix<double, kN, 1>;
  using Matrix = Eigen::Matrix<double, kN, kN>;
  bool initialized = false;
  std::int64_t t_ns = 0;      // time of x
  Vector x = Vector::Zero();  // h, v, monocular bias, stereo bias, vergence bias (m)
  Matrix P = Matrix::Identity();
  bool bias_initialized = false;   // b has its prior (a monocular source was seen)
  double monocular_sigma_m = 0.0;  // latest monocular sigma, scales b's random walk
  std::int64_t last_update_ns = 0;
  int rejected_steps = 0;  // consecutive steps with every measurement rejected
  // The systematic sigma (m) each of b, b_s and b_v was last scaled to; 0: that source has not
  // reported one (stereo, vergence: no bias state, b and its rows of P are 0; monocular: the
  // prior of its first sigma, if bias_initialized).
  Eigen::Vector3d bias_scale_m = Eigen::Vector3d::Zero();
};

struct SourceReport {
  HeightSource source = HeightSource::kStereo;
  bool valid = false;  // the source's own validity
  bool used = false;   // accepted by the gate
  double nis = 0.0;    // y^2 / S (0 when not valid)
  // Why it was not used ("" when used): the source's own reason when invalid, or
  // "rejected: N sigma from the prediction" by the gate.
  std::string reason;
  // The filter's estimate of this source's fixed error after this step (m: what it adds to the
  // height) and its standard deviation; both 0 for a source without a bias state.
  double bias_m = 0.0, bias_sigma_m = 0.0;
};

struct HeightFusionOutput {
  HeightEstimate estimate;  // source kFused
  double velocity_m_s = 0.0;
  std::vector<SourceReport> sources;
  bool disagreement = false;
  bool reset = false;   // the filter (re)started from the measurements this step
  std::string warning;  // "" or what went wrong (disagreement, outliers)
};

HeightFusionOutput StepHeightFusion(HeightFusionState* state, std::int64_t t_ns,
                                    const std::vector<HeightEstimate>& measurements,
                                    const std::optional<double>& vertical_accel_m_s2,
                                    const HeightFusionParams& params);

}  // namespace qs
