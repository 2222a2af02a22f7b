// Visual servo of one pan-tilt head: keeps the landmark on the camera's optical axis.
//
// Each frame, from the landmark's centroid and the encoders' angles at the exposure:
//   1. the target direction: the ray through the centroid, posed by the measured angles, as the
//      joint angles that fixate it (PanTiltHead::FixationAngles of a point assumed_range_m along
//      the ray; exact for any range when the camera sits on the pivot). desired - measured is
//      the image error as joint angles, whatever the encoder's quantisation.
//   2. the motion vector (the paper's eqs. 1-3, motion_vector.h) of the centroid, reported; its
//      joint-space counterpart, the rate of the target direction, is low-pass filtered
//      (rate_filter_alpha per frame) and led by feedforward frames, so a moving landmark is
//      followed without lag.
//   3. the law: command += gain (desired - measured) + feedforward rate dt, an integrator on the
//      image error (it converges to a centred landmark even with an encoder offset or
//      backlash), with a dead band (no correction while the error is below dead_band_px and
//      the target is still), a slew limit of max_rate_rad_s, and anti-windup: the command
//      stays within windup_margin_rad of the target direction (a slow servo would otherwise
//      let the integrator run far ahead and overshoot). The feedforward is used only above
//      moving_px_per_frame: below it the rate estimate is mostly quantisation and backlash.
// The loop is stable for 0 < gain < 2 when the servo settles within a frame; with the servo
// models' lag (tau 20-30 ms at 30 Hz) 0.6 converges to a pixel in about 10 frames.
// Status: searching before the first detection; tracking while found; settled after
// settle_frames frames within settle_px; lost after lost_after_frames misses (the command then
// holds, and a detection resumes tracking).
//
// Units: rad, px, s. State lives in PanTiltTrackingState (one per head). Never throws; a
// non-finite input is treated as a miss.
#pragma once

#include <Eigen/Core>

#include "core/geometry/camera.h"
#include "core/geometry/rigs.h"
#include "core/vision/motion_vector.h"

namespace qs {

enum class HeadTrackingStatus { kSearching, kTracking, kSettled, kLost };
const char* HeadTrackingStatusName(HeadTrackingStatus s);  // "searching" | "tracking" | "settled" | "lost"

struct PanTiltTrackingParams {
  double gain = 0.6;
  double feedforward_frames = 1.0;
  double rate_filter_alpha = 0.3;
  double max_rate_rad_s = 3.0;
  double dead_band_px = 0.25;
  double moving_px_per_frame = 3.0;   // feedforward only above this image rate of the target
  double windup_margin_rad = 0.012;   // the command stays within this of the target direction
  double settle_px = 1.0;
  int settle_frames = 3;
  int lost_after_frames = 10;
  double assumed_range_m = 2.0;

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct PanTiltTrackingState {
  HeadTrackingStatus status = HeadTrackingStatus::kSearching;
  JointAngles command;                 // the last command sent
  bool has_target = false;             // last_* are valid
  JointAngles last_desired;
  Eigen::Vector2d last_centroid_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d target_rate_rad_s = Eigen::Vector2d::Zero();  // pan, tilt
  int settled_frames = 0;
  int missed_frames = 0;
};

struct PanTiltTrackingOutput {
  JointAngles command;
  HeadTrackingStatus status = HeadTrackingStatus::kSearching;
  double error_px = 0.0;     // distance of the centroid from the principal point
  MotionVector motion;       // of the centroid since the last detection
};

// state->command must hold the head's current command (e.g. the measured angles) before the
// first step.
PanTiltTrackingOutput StepPanTiltTracking(PanTiltTrackingState* state, const PanTiltHead& head, const PinholeCamera& camera,
                                          bool found, const Eigen::Vector2d& centroid_px, const JointAngles& measured,
                                          double dt_s, const PanTiltTrackingParams& params);

}  // namespace qs
