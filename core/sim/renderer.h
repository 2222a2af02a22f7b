// CameraRenderer: exact-geometry images of the floor scene for one camera model, then the
// sensor (vignetting, shot and read noise, optional motion blur, defocus, rolling shutter,
// per-channel gain and MJPG compression).
//
// Geometry: each pixel's ray (from the undistorted normalized coordinates, precomputed per
// camera, so distortion is applied exactly as core/geometry/camera.h models it) meets the floor
// plane z_W = 0. The floor texture is sampled bilinearly from the mip level that matches the
// pixel's footprint; pixels whose footprint straddles the edge of a patch (the landmark or a
// distractor) are supersampled ss x ss (SensorModel::supersampling, >= 4) to the exact coverage.
// Rays that miss the floor (above the horizon) see a dark background.
//
// Radiometry (linear, 8-bit digital numbers DN):
//   DN = 255 * exposure * (albedo * illumination * (1 + gradient . p_W) + haze) * vignette(u, v)
//   vignette = 1 - vignetting * (r / r_corner)^2, r the distance to the principal point
//   noise: Gaussian with variance read_noise_dn^2 + shot_noise_dn * DN (Poisson-Gaussian model)
// Deterministic: the same scene, pose, sensor and seed give the same bytes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"
#include "core/sim/scene.h"

namespace qs {

struct SensorConfig;

struct SensorModel {
  double exposure = 1.0;         // radiance to DN gain
  double read_noise_dn = 1.0;    // Gaussian sigma (DN)
  double shot_noise_dn = 0.04;   // variance per DN of signal
  double vignetting = 0.15;      // relative loss in the corners
  int jpeg_quality = 0;          // 1..100 compresses like an MJPG webcam, 0 = off
  bool motion_blur = false;
  double exposure_time_s = 0.008;
  int supersampling = 8;         // samples per axis at patch edges
  // Realistic-rig effects (core/sim/realism.h); the defaults are off.
  double row_time_s = 0.0;        // rolling shutter: row v exposes v * row_time_s after row 0 (needs a motion)
  double defocus_sigma_px = 0.0;  // Gaussian point-spread function before the noise; 0 = sharp
  cv::Vec3d channel_gain_bgr{1.0, 1.0, 1.0};  // white balance: per-channel gain on top of exposure

  static SensorModel FromConfig(const SensorConfig& config);
  // No noise, no vignetting, no compression: the exact image, for geometry tests.
  static SensorModel Ideal();
  void Validate() const;  // throws std::invalid_argument naming the field
};

// Velocity of the camera during the exposure, for motion blur and the rolling shutter.
struct CameraMotion {
  Eigen::Vector3d v_WC_W = Eigen::Vector3d::Zero();  // m/s, expressed in W
  Eigen::Vector3d w_WC_C = Eigen::Vector3d::Zero();  // rad/s, expressed in C
};

class CameraRenderer {
 public:
  explicit CameraRenderer(const CameraIntrinsics& intrinsics);

  const PinholeCamera& camera() const { return camera_; }

  // Renders `scene` seen from X_WC into *image (CV_8UC3 BGR, width x height of the camera).
  // landmark_coverage, when given, receives the fraction of each pixel covered by the landmark
  // (CV_32F, before sensor effects): the ground-truth mask. motion is used when
  // sensor.motion_blur is set, and for a rolling shutter (sensor.row_time_s > 0): X_WC is then
  // the pose of row 0's exposure and row v is rendered from X_WC moved on with `motion` for
  // v * row_time_s (velocity and angular velocity constant over the readout). region, when not empty, renders only the pixels in it (its
  // columns grown out to multiples of 16 px), with exactly the bytes a
  // whole-frame render gives them, and leaves the rest of the image (and of the coverage) zero:
  // for consumers that read only part of the frame, such as a tracker on its ROI. With motion
  // blur, defocus or compression the region is rendered with a margin (the filters' support, the
  // MJPG 16-px blocks and their neighbours) that is then cleared: its bytes are a whole frame's
  // but where the filters' float rounding differs (at most 1 DN, rarely). A region outside the
  // image renders the whole frame. Throws std::invalid_argument when the
  // camera is not above the floor (p_WC.z <= 0) or the sensor is invalid.
  void Render(const Scene& scene, const RigidTransform& X_WC, const SensorModel& sensor,
              std::uint64_t seed, cv::Mat* image, cv::Mat* landmark_coverage = nullptr,
              const CameraMotion* motion = nullptr, const cv::Rect& region = cv::Rect()) const;

 private:
  PinholeCamera camera_;
  cv::Mat ray_xy_;  // CV_32FC2: undistorted normalized (x, y) of each pixel centre; NaN: no ray
};

}  // namespace qs
