#include "core/sim/pair_simulator.h"

#include <Eigen/Geometry>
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

// What each camera's MJPG effect (SensorModel::jpeg_quality, 0 off) did to the pair, as a real
// MJPG camera's bytes would say (FramePair::left_jpeg_quality).
void SetJpegQualities(const std::array<SensorModel, 2>& sensor, FramePair* pair) {
  pair->left_jpeg_quality = sensor[0].jpeg_quality;
  pair->right_jpeg_quality = sensor[1].jpeg_quality;
}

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

CameraMotion CameraMotionOf(const BodyVelocity& body, const RigidTransform& X_WB, const RigidTransform& X_BC) {
  CameraMotion m;
  m.v_WC_W = body.v_WB_W + X_WB.rotation() * body.w_WB_B.cross(X_BC.translation());
  m.w_WC_C = X_BC.rotation().transpose() * body.w_WB_B;
  return m;
}

namespace {

CameraIntrinsics TrueIntrinsics(const CameraIntrinsics& nominal, const StereoRigError& e) {
  CameraIntrinsics k = nominal;
  k.fx_px *= 1.0 + e.focal_rel;
  k.fy_px *= 1.0 + e.focal_rel;
  k.cx_px += e.principal_px.x();
  k.cy_px += e.principal_px.y();
  return k;
}

Eigen::Matrix3d SmallRotation(const Eigen::Vector3d& r) {
  return (Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

}  // namespace

StereoPairSimulator::StereoPairSimulator(const StereoRig& rig, const SensorModel& sensor)
    : StereoPairSimulator(rig, sensor, StereoRigError{}) {}

StereoPairSimulator::StereoPairSimulator(const StereoRig& rig, const SensorModel& sensor, const StereoRigError& error)
    : rig_(rig), sensor_{sensor, sensor}, renderer_(TrueIntrinsics(rig.camera, error)) {
  rig_.Validate("stereo.");
  sensor.Validate();
  const double b = rig.baseline_m * (1.0 + error.baseline_rel);
  X_SCl_ = RigidTransform(Eigen::Vector3d(-0.5 * b, 0, 0));
  X_SCr_ = RigidTransform(SmallRotation(error.rotation_rad), Eigen::Vector3d(0.5 * b, 0, 0));
}

void StereoPairSimulator::set_sensors(const SensorModel& left, const SensorModel& right) {
  sensor_ = {left, right};
}

std::optional<CameraMotion> StereoPairSimulator::MotionOf(const PairExposure& e, int camera) const {
  if (!e.velocity) return std::nullopt;
  return camera == 0 ? CameraMotionOf(*e.velocity, e.X_WB_left, rig_.X_BS * X_SCl_)
                     : CameraMotionOf(*e.velocity, e.X_WB_right, rig_.X_BS * X_SCr_);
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
  truth.X_WCl = truth.X_WS * X_SCl_;
  truth.X_WCr = truth.X_WS * X_SCr_;
  renderer_.Render(scene, truth.X_WCl, sensor_[0], ImageSeed(seed, 0), &pair.left, nullptr, motion, regions[0]);
  renderer_.Render(scene, truth.X_WCr, sensor_[1], ImageSeed(seed, 1), &pair.right, nullptr, motion, regions[1]);
  SetJpegQualities(sensor_, &pair);

  FillLandmarkTruth(scene, renderer_.camera(), disk_truth_, &truth);
  // The centre's disparity from the geometry (valid whenever it is in front of both cameras).
  const Eigen::Vector3d c_W(scene.landmark.center_W.x(), scene.landmark.center_W.y(), 0.0);
  const auto pl = renderer_.camera().Project(truth.X_WCl.inverse() * c_W);
  const auto pr = renderer_.camera().Project(truth.X_WCr.inverse() * c_W);
  truth.disparity_px = (pl && pr) ? pl->x() - pr->x() : 0.0;
  pair.truth = truth;
  return pair;
}

FramePair StereoPairSimulator::Render(const Scene& scene, const PairExposure& e, std::uint64_t seed,
                                      const std::array<cv::Rect, 2>& regions) const {
  FramePair pair;
  pair.t_ns = pair.t_left_ns = e.t_left_ns;
  pair.t_right_ns = e.t_right_ns;
  pair.rig = RigKind::kStereo;
  FramePairTruth truth;
  truth.X_WB = e.X_WB_left;
  truth.X_WS = e.X_WB_left * rig_.X_BS;
  truth.X_WCl = truth.X_WS * X_SCl_;
  truth.X_WCr = e.X_WB_right * rig_.X_BS * X_SCr_;
  const std::optional<CameraMotion> ml = MotionOf(e, 0), mr = MotionOf(e, 1);
  renderer_.Render(scene, truth.X_WCl, sensor_[0], ImageSeed(seed, 0), &pair.left, nullptr, ml ? &*ml : nullptr,
                   regions[0]);
  renderer_.Render(scene, truth.X_WCr, sensor_[1], ImageSeed(seed, 1), &pair.right, nullptr, mr ? &*mr : nullptr,
                   regions[1]);
  SetJpegQualities(sensor_, &pair);
  FillLandmarkTruth(scene, renderer_.camera(), disk_truth_, &truth);
  const Eigen::Vector3d c_W(scene.landmark.center_W.x(), scene.landmark.center_W.y(), 0.0);
  const auto pl = renderer_.camera().Project(truth.X_WCl.inverse() * c_W);
  const auto pr = renderer_.camera().Project(truth.X_WCr.inverse() * c_W);
  truth.disparity_px = (pl && pr) ? pl->x() - pr->x() : 0.0;
  pair.truth = truth;
  return pair;
}

void StereoPairSimulator::RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera,
                                      cv::Mat* image, const CameraMotion* motion) const {
  renderer_.Render(scene, CameraPose(pair, camera), sensor_[camera == 0 ? 0 : 1], ImageSeed(seed, camera), image,
                   nullptr, motion);
}

VergencePairSimulator::VergencePairSimulator(const VergenceRig& rig, const SensorModel& sensor)
    : rig_(rig), sensor_{sensor, sensor}, renderer_(rig.camera) {
  rig_.Validate("vergence.");
  sensor.Validate();
}

void VergencePairSimulator::set_sensors(const SensorModel& head1, const SensorModel& head2) {
  sensor_ = {head1, head2};
}

FramePair VergencePairSimulator::Render(const Scene& scene, const RigidTransform& X_WB,
                                        const HeadAngles& true_angles, const HeadAngles& measured,
                                        std::int64_t t_ns, std::uint64_t seed,
                                        const std::array<cv::Rect, 2>& regions) const {
  return Render(scene, PairExposure::Synchronised(X_WB, t_ns), true_angles, measured, seed, regions);
}

std::optional<CameraMotion> VergencePairSimulator::MotionOf(const PairExposure& e, const HeadAngles& q,
                                                           int camera) const {
  if (!e.velocity) return std::nullopt;
  return camera == 0 ? CameraMotionOf(*e.velocity, e.X_WB_left, rig_.X_BS * rig_.head1.X_SC(q.head1))
                     : CameraMotionOf(*e.velocity, e.X_WB_right, rig_.X_BS * rig_.head2.X_SC(q.head2));
}

FramePair VergencePairSimulator::Render(const Scene& scene, const PairExposure& e, const HeadAngles& true_angles,
                                        const HeadAngles& measured, std::uint64_t seed,
                                        const std::array<cv::Rect, 2>& regions) const {
  FramePair pair;
  pair.t_ns = pair.t_left_ns = e.t_left_ns;
  pair.t_right_ns = e.t_right_ns;
  pair.rig = RigKind::kVergence;
  pair.measured = measured;
  FramePairTruth truth;
  truth.X_WB = e.X_WB_left;
  truth.X_WS = e.X_WB_left * rig_.X_BS;
  truth.X_WCl = truth.X_WS * rig_.head1.X_SC(true_angles.head1);
  truth.X_WCr = e.X_WB_right * rig_.X_BS * rig_.head2.X_SC(true_angles.head2);
  truth.heads = true_angles;
  const std::optional<CameraMotion> m1 = MotionOf(e, true_angles, 0), m2 = MotionOf(e, true_angles, 1);
  renderer_.Render(scene, truth.X_WCl, sensor_[0], ImageSeed(seed, 0), &pair.left, nullptr, m1 ? &*m1 : nullptr,
                   regions[0]);
  renderer_.Render(scene, truth.X_WCr, sensor_[1], ImageSeed(seed, 1), &pair.right, nullptr, m2 ? &*m2 : nullptr,
                   regions[1]);
  SetJpegQualities(sensor_, &pair);
  FillLandmarkTruth(scene, renderer_.camera(), disk_truth_, &truth);
  pair.truth = truth;
  return pair;
}

void VergencePairSimulator::RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera,
                                        cv::Mat* image, const CameraMotion* motion) const {
  renderer_.Render(scene, CameraPose(pair, camera), sensor_[camera == 0 ? 0 : 1], ImageSeed(seed, camera), image,
                   nullptr, motion);
}

}  // namespace qs
