// FramePair: the message a frame source emits (DESIGN.md, The pipeline): a timestamped pair of
// images from one rig, the head angles the encoders measured (vergence rig), and, for simulated
// sources, the ground truth every estimator is scored against.
//
// Units: t_ns nanoseconds of source time; angles rad; lengths m; image positions px in the
// pixel-centre convention of core/geometry/camera.h. Frames as in DESIGN.md.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "core/geometry/rigid_transform.h"
#include "core/geometry/rigs.h"
#include "core/sim/truth.h"

namespace qs {

enum class RigKind { kStereo, kVergence };
const char* RigName(RigKind rig);  // "stereo" | "vergence"

struct HeadAngles {
  JointAngles head1;  // pan a1 and tilt of the head at x_S = -D/2
  JointAngles head2;  // pan a2 and tilt (the paper's a3) of the head at x_S = +D/2
};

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

struct FramePair {
  std::int64_t t_ns = 0;
  RigKind rig = RigKind::kStereo;
  cv::Mat left, right;                     // CV_8UC3 BGR (vergence: head 1, head 2)
  std::optional<HeadAngles> measured;      // encoder readings (vergence rig)
  std::optional<FramePairTruth> truth;     // simulated sources only
};

}  // namespace qs
