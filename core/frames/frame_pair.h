// FramePair: the message every frame source emits (DESIGN.md, The pipeline): what a real rig
// delivers at one exposure, and nothing more, plus an optional ground truth.
//
//   images      left and right (vergence: head 1 and head 2), 8-bit BGR, each with the time of
//               its exposure (t_left_ns, t_right_ns; equal for a hardware-triggered pair).
//   encoders    the head encoder readings at the exposure (vergence rig only).
//   attitude    the IMU/AHRS attitude sample nearest the exposure (attitude.h); valid = false
//               when the rig has none (a bare camera pair): the estimators then assume a level
//               craft and say so.
//   truth       simulated sources only. Scoring and "true" displays read it; no estimator,
//               pipeline stage, controller input or "estimated" display does (a test strips it
//               from a recorded sequence and gets bit-identical estimates).
//
// Units: t_ns nanoseconds of the source's clock (monotonic); angles rad; lengths m; image
// positions px in the pixel-centre convention of core/geometry/camera.h. Frames as in DESIGN.md.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/frames/attitude.h"
#include "core/geometry/disk_image.h"
#include "core/geometry/rigid_transform.h"
#include "core/geometry/rigs.h"

namespace qs {

enum class RigKind { kStereo, kVergence };
const char* RigName(RigKind rig);  // "stereo" | "vergence"
// "stereo" or "vergence"; false (rig untouched) for anything else.
bool ParseRigName(const std::string& name, RigKind* rig);

// What the simulator knows and a real rig does not. Read by scoring and "true" displays only.
struct FramePairTruth {
  RigidTransform X_WB;              // body pose
  RigidTransform X_WS;              // rig pose
  RigidTransform X_WCl, X_WCr;      // left/right camera (vergence: head 1 and head 2 cameras)
  std::optional<HeadAngles> heads;  // true joint angles (vergence rig)
  DiskImage landmark_left, landmark_right;
  // Stereo: u_left - u_right of the landmark centre's projections (rectified pair: f b / Z).
  double disparity_px = 0.0;
  double height_m = 0.0;  // z_W of the rig origin
  double depth_m = 0.0;   // z_S of the landmark centre (depth along the rig's optical axes)
};

// What a simulated flight knows of the vehicle at the exposure: its true state and what the
// controller was asked and flew on. Recorded (core/record) and shown; read by no estimator.
struct VehicleSample {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();
  std::vector<double> rotor_speed_radps;
  double command_h_m = 0.0;                                      // the scenario's height command
  Eigen::Vector2d command_offset_W = Eigen::Vector2d::Zero();   // commanded rig minus landmark, x_W y_W
  std::string flown_source;      // the estimate the controller flies on ("fused", ..., "truth")
  bool flown_valid = false;
  double flown_h_m = 0.0, flown_sigma_m = 0.0;
  std::string active_faults;  // injected faults on at the exposure (core/sim/faults.h), "" none
  std::string hover_status;   // the hover controller's status ("tracking", "vision_lost", ...)
};

struct FramePair {
  std::int64_t t_ns = 0;                   // the pair's time: the left (head 1) exposure
  std::int64_t t_left_ns = 0, t_right_ns = 0;  // each camera's exposure
  RigKind rig = RigKind::kStereo;
  cv::Mat left, right;                     // CV_8UC3 BGR (vergence: head 1, head 2)
  std::optional<HeadAngles> measured;      // encoder readings at the exposure (vergence rig)
  AttitudeSample attitude;                 // valid = false: none
  std::optional<FramePairTruth> truth;     // simulated sources only (see above)
  std::optional<VehicleSample> vehicle;    // simulated flights only (see VehicleSample)
  // The camera's own compressed bytes of left/right (an MJPG camera), when it delivered them so:
  // a recorder stores these as they came instead of encoding the images again.
  std::shared_ptr<const std::vector<std::uint8_t>> left_jpeg, right_jpeg;
  // The JPEG quality each image went through before it got here (1..100, libjpeg's scale: an
  // MJPG camera's stream, a recorded or stored JPEG, the simulator's MJPG effect), read from the
  // bytes' quantisation tables where there are bytes; 0: not compressed, or not known. The
  // estimators widen their edge error with it (block artifacts move a disk's rim).
  int left_jpeg_quality = 0, right_jpeg_quality = 0;
};

// The pair without its truth (and vehicle sample): what a real rig would have delivered.
FramePair WithoutTruth(FramePair pair);

}  // namespace qs
