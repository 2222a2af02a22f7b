#include "core/sim/pair_simulator.h"

#include <cmath>
#include <stdexcept>

#include "core/geometry/rotation.h"

namespace qs {


std::uint64_t ImageSeed(std::uint64_t seed, int index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(index) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

RigidTransform BodyPoseForRigHeight(const RigidTransform& X_BS, double x_m, double y_m, double height_m,
                                    double roll_rad, double pitch_rad, double yaw_rad) {
  for (double v : {x_m, y_m, height_m, roll_rad, pitch_rad, yaw_rad}) {
    if (!std::isfinite(v)) throw std::invalid_argument("pose: expected finite position and attitude");
  }
  if (!(height_m > 0)) throw std::invalid_argument("pose: expected a height > 0 m above the floor");
  const Eigen::Matrix3d R_WB = RotationFromEulerZyx({roll_rad, pitch_rad, yaw_rad});
  const Eigen::Vector3d offset_W = R_WB * X_BS.translation();
  return RigidTransform(R_WB, Eigen::Vector3d(x_m - offset_W.x(), y_m - offset_W.y(), height_m - offset_W.z()));
}

namespace {

// The landmark's image in both cameras, the rig's height and the landmark's depth: the parts
// of the truth both rigs share (the camera poses must already be set).
void FillLandmarkTruth(const Scene& scene, const PinholeCamera& camera, bool disk_truth, FramePairTruth* truth) {
  const Eigen::Vector3d c_W(scene.landmark.center_W.x(), scene.landmark.center_W.y(), 0.0);
  if (disk_truth) {
    truth->landmark_left = ImageOfDisk(camera, truth->X_WCl, c_W, scene.landmark.radius_m);
    truth->landmark_right = ImageOfDisk(camera, truth->X_WCr, c_W, scene.landmark.radius_m);
  }
  truth->height_m = truth->X_WS.translation().z();
  truth->depth_m = (truth->X_WS.inverse() * c_W).z();
}

const RigidTransform& CameraPose(const FramePair& pair, int camera) {
  if (!pair.truth || (camera != 0 && camera != 1))
    throw std::invalid_argument("RenderWhole: expected a pair from Render (with its truth) and camera 0 or 1");
  return camera == 0 ? pair.truth->X_WCl : pair.truth->X_WCr;
}

}  // namespace

StereoPairSimulator::StereoPairSimulator(const StereoRig& rig, const SensorModel& sensor)
    : rig_(rig), sensor_(sensor), renderer_(rig.camera) {
  rig_.Validate("stereo.");
  sensor_.Validate();
}

FramePair StereoPairSimulator::Render(const Scene& scene, const RigidTransform& X_WB, std::int64_t t_ns,
                                      std::uint64_t seed, const CameraMotion* motion,
                                      const std::array<cv::Rect, 2>& regions) const {
  FramePair pair;
  pair.t_ns = pair.t_left_ns = pair.t_right_ns = t_ns;  // one trigger for both cameras
  pair.rig = RigKind::kStereo;
  FramePairTruth truth;
  truth.X_WB = X_WB;
  truth.X_WS = X_WB * rig_.X_BS;
  truth.X_WCl = truth.X_WS * rig_.X_SCl();
  truth.X_WCr = truth.X_WS * rig_.X_SCr();
  renderer_.Render(scene, truth.X_WCl, sensor_, ImageSeed(seed, 0), &pair.left, nullptr, motion, regions[0]);
  renderer_.Render(scene, truth.X_WCr, sensor_, ImageSeed(seed, 1), &pair.right, nullptr, motion, regions[1]);

  FillLandmarkTruth(scene, renderer_.camera(), disk_truth_, &truth);
  // The centre's disparity from the geometry (valid whenever it is in front of both cameras).
  const Eigen::Vector3d c_W(scene.landmark.center_W.x(), scene.landmark.center_W.y(), 0.0);
  const StereoRig::PixelPair px = rig_.Project(truth.X_WS.inverse() * c_W);
  truth.disparity_px = (px.left && px.right) ? px.left->x() - px.right->x() : 0.0;
  pair.truth = truth;
  return pair;
}

void StereoPairSimulator::RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera,
                                      cv::Mat* image, const CameraMotion* motion) const {
  renderer_.Render(scene, CameraPose(pair, camera), sensor_, ImageSeed(seed, camera), image, nullptr, motion);
}

VergencePairSimulator::VergencePairSimulator(const VergenceRig& rig, const SensorModel& sensor)
    : rig_(rig), sensor_(sensor), renderer_(rig.camera) {
  rig_.Validate("vergence.");
  sensor_.Validate();
}

FramePair VergencePairSimulator::Render(const Scene& scene, const RigidTransform& X_WB,
                                        const HeadAngles& true_angles, const HeadAngles& measured,
                                        std::int64_t t_ns, std::uint64_t seed,
                                        const std::array<cv::Rect, 2>& regions) const {
  FramePair pair;
  pair.t_ns = pair.t_left_ns = pair.t_right_ns = t_ns;  // one trigger for both cameras
  pair.rig = RigKind::kVergence;
  pair.measured = measured;
  FramePairTruth truth;
  truth.X_WB = X_WB;
  truth.X_WS = X_WB * rig_.X_BS;
  truth.X_WCl = truth.X_WS * rig_.head1.X_SC(true_angles.head1);
  truth.X_WCr = truth.X_WS * rig_.head2.X_SC(true_angles.head2);
  truth.heads = true_angles;
  renderer_.Render(scene, truth.X_WCl, sensor_, ImageSeed(seed, 0), &pair.left, nullptr, nullptr, regions[0]);
  renderer_.Render(scene, truth.X_WCr, sensor_, ImageSeed(seed, 1), &pair.right, nullptr, nullptr, regions[1]);
  FillLandmarkTruth(scene, renderer_.camera(), disk_truth_, &truth);
  pair.truth = truth;
  return pair;
}

void VergencePairSimulator::RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera,
                                        cv::Mat* image) const {
  renderer_.Render(scene, CameraPose(pair, camera), sensor_, ImageSeed(seed, camera), image);
}

}  // namespace qs
