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
  for (int size : {0, 1}) {
    Config config;
    if (size == 1) {
      config.camera.width_px = 800;
      config.camera.height_px = 503;
    }
    const StereoRig render_rig = config.MakeStereoRig();
    const StereoPairSimulator sim(render_rig, SensorModel::FromConfig(config.sensor));
    const FramePair p = sim.Render(Scene::FromConfig(config), BodyPoseForRigHeight(render_rig.X_BS, 0, 0, 1.0, 0, 0, 0), 0, 1);
    const ImageHeightResult r =
        StereoHeightFromImages(p.left, p.right, rig, &rectifier, config.hsv, Eigen::Matrix3d::Identity());
    if (size == 0) {
      EXPECT_FALSE(r.valid);
      EXPECT_NE(r.reason.find("calibration is for 800x503 images, these are 640x480"), std::string::npos) << r.reason;
    } else {
      // The synthetic pinhole images are not of that fisheye rig: only the size check is at stake.
      EXPECT_EQ(r.reason.find("calibration is for"), std::string::npos) << r.reason;
      EXPECT_EQ(r.reason.find("differ in size"), std::string::npos) << r.reason;
    }
  }
}

}  // namespace
}  // namespace qs
