// Faults in flight: what can go wrong on a real rig, injected where the rig would suffer it,
// never by telling an estimator the truth (docs/faults.md has the outcome of each).
//
// A fault is a kind, a start time, a duration, a target (a camera or a head joint) and a
// magnitude. Written as
//     KIND@START[+DURATION][:TARGET][=MAGNITUDE]      e.g. frame_freeze@2+1:left, encoder_glitch@3+0.3:head1=0.4
// (times in s; DURATION default 1 s; several faults separated by ',' in simulation.faults and one
// per `fly --fault`). Kinds, their default target and magnitude, and where each is applied:
//
//   frame_drop        left      -       the camera delivers no frame (an empty image)
//   frame_freeze      left      -       the camera repeats its last frame (content and timestamp)
//   camera_dark       left      0.03    the image times this gain (a closed iris, a covered lens)
//   camera_saturated  left      8       the image times this gain, clipped (sun in the lens)
//   servo_stuck       head1     -       the head's pan servo stops moving (the encoder reads it truly)
//   servo_slip        head1     0.2     the camera slips on the pan shaft at this rate (rad/s); the
//                                       encoder does not see it, and the offset stays afterwards
//   encoder_glitch    head1     0.39    the pan encoder reads this much more (rad; 0.39 rad is bit
//                                       10 of a 14-bit encoder); the camera does not move
//   occlusion         all       1.6     a grey card over the landmark, this many landmark radii wide
//   second_landmark   all       0.25    a second red disk this far from the landmark along x_W (m)
//   lighting_jump     all       0.5     every image times this gain from START on for DURATION
//   attitude_loss     -         -       the AHRS stops delivering: its last sample, stale, is sent
//
// Targets: left, right (stereo rig), head1, head2 (vergence rig's cameras, or their pan joints),
// all (every camera). The world applies the faults (world.h); the pipeline and the fusion must
// find them from what they are given (core/pipeline/pipeline.h, core/estimation/fusion.h).
//
// Units: s, rad, m. ParseFault/ParseFaults throw std::invalid_argument with a one-line message
// naming what was expected.
#pragma once

#include "core/config/config.h"

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/frames/frame_pair.h"
#include "core/geometry/camera.h"

namespace qs {

enum class FaultKind {
  kFrameDrop,
  kFrameFreeze,
  kCameraDark,
  kCameraSaturated,
  kServoStuck,
  kServoSlip,
  kEncoderGlitch,
  kOcclusion,
  kSecondLandmark,
  kLightingJump,
  kAttitudeLoss,
};

const char* FaultKindName(FaultKind k);
const std::vector<FaultKind>& AllFaultKinds();
std::optional<FaultKind> ParseFaultKind(const std::string& s);

enum class FaultTarget { kLeft, kRight, kHead1, kHead2, kAll, kNone };
const char* FaultTargetName(FaultTarget t);

struct Fault {
  FaultKind kind = FaultKind::kFrameDrop;
  double start_s = 0.0;
  double duration_s = 1.0;
  FaultTarget target = FaultTarget::kLeft;
  double magnitude = 0.0;  // the kind's unit (see above); DefaultMagnitude when not given

  bool ActiveAt(double t_s) const { return t_s >= start_s && t_s < start_s + duration_s; }
  // Whether it hits camera `camera` (0 left / head 1, 1 right / head 2) of `rig`.
  bool HitsCamera(RigKind rig, int camera) const;
  std::string ToString() const;  // in the KIND@START+DURATION:TARGET=MAGNITUDE form
};

double DefaultMagnitude(FaultKind k);
FaultTarget DefaultTarget(FaultKind k);

Fault ParseFault(const std::string& spec);
// Comma-separated; empty or blank: none.
std::vector<Fault> ParseFaults(const std::string& specs);

// The config layer cannot see this grammar: whoever loads a config for the simulated world
// (config check, every CLI command, the GUI) calls this after LoadConfig. Throws ConfigError
// naming source and simulation.faults when a fault does not parse.
void CheckConfigFaults(const Config& config, const std::string& source);

// What a ground station shows while faults are on: "frame_freeze:left, occlusion:all" ("" none).
std::string ActiveFaultsText(const std::vector<Fault>& faults, double t_s);

// The landmark as one camera images it, for the faults drawn in the image (occlusion, a second
// disk). From the pair's truth: the injector is the world, not an estimator.
struct LandmarkInImage {
  bool visible = false;
  cv::Point2d center_px;
  double radius_px = 0.0;
};
LandmarkInImage ProjectFloorDisk(const PinholeCamera& camera, const RigidTransform& X_WC, const Eigen::Vector2d& c_W,
                                 double radius_m);

// Pixel faults on one image (dark, saturated, lighting): each channel times gain, clipped.
void ApplyGain(cv::Mat* bgr, double gain);

}  // namespace qs
