// A real calibration from ../shared/data with `height`'s in-process path: accepted for images of
// its size (the pair is rectified through it), rejected with a clear reason for another size.
#include <gtest/gtest.h>

#include "core/io/image_height.h"
#include "core/config/config.h"
#include "core/sim/pair_simulator.h"

namespace qs {
namespace {

std::string Data(const std::string& rel) { return std::string(QS_DATA_DIR) + "/" + rel; }

TEST(ImageHeightData, ARosCalibrationIsUsedAtItsSizeAndRejectedAtAnother) {
  const std::string dir = "calibration/ros_image_pipeline_fisheye_stereo/";
  const StereoCalibration calib = LoadRosStereoCalibration(Data(dir + "left.yaml"), Data(dir + "right.yaml"));
  const StereoRectifier rectifier(calib);
  const StereoRig rig = RectifiedStereoRig(calib);
  {
    // Images of another size are refused, naming both sizes.
    const Config config;
    const StereoRig render_rig = config.MakeStereoRig();
    const StereoPairSimulator sim(render_rig, SensorModel::FromConfig(config.sensor));
    const FramePair p = sim.Render(Scene::FromConfig(config), BodyPoseForRigHeight(render_rig.X_BS, 0, 0, 1.0, 0, 0, 0), 0, 1);
    const ImageHeightResult r =
        StereoHeightFromImages(p.left, p.right, rig, &rectifier, config.hsv, Eigen::Matrix3d::Identity());
    EXPECT_FALSE(r.valid);
    EXPECT_NE(r.reason.find("calibration is for 800x503 images, these are 640x480"), std::string::npos) << r.reason;
  }
  {
    // A pair as that rig sees it after rectification (its rectified camera: focal length and an
    // off-centre principal point from P1, its baseline from P2) gives the true height.
    Config config;
    const StereoPairSimulator sim(rig, SensorModel::FromConfig(config.sensor));
    const Scene scene = Scene::FromConfig(config);
    for (double h : {0.8, 1.6}) {
      // This rig's rectified principal point is far off the image centre (cx = -66 px): move the
      // craft sideways until the landmark is in both images, near the middle of the left one.
      const double lateral = (0.5 * rig.camera.width_px - rig.camera.cx_px) * h / rig.camera.fx_px;
      FramePair p;
      bool found = false;
      for (const Eigen::Vector2d& d : {Eigen::Vector2d(lateral, 0), Eigen::Vector2d(-lateral, 0),
                                       Eigen::Vector2d(0, lateral), Eigen::Vector2d(0, -lateral)}) {
        p = sim.Render(scene, BodyPoseForRigHeight(rig.X_BS, d.x(), d.y(), h, 0, 0, 0), 0, 3);
        if (p.truth->landmark_left.in_image && p.truth->landmark_right.in_image) {
          found = true;
          break;
        }
      }
      ASSERT_TRUE(found) << "no pose puts the landmark in both images at h " << h;
      const ImageHeightResult r = StereoHeightFromImages(p.left, p.right, rig, nullptr, config.hsv, Eigen::Matrix3d::Identity());
      ASSERT_TRUE(r.valid) << r.reason;
      EXPECT_NEAR(r.h_m, p.truth->height_m, 0.01 * h) << "h " << h;
      ASSERT_TRUE(r.disparity_px);
      EXPECT_NEAR(*r.disparity_px, p.truth->disparity_px, 0.2);
    }
  }
}

}  // namespace
}  // namespace qs
