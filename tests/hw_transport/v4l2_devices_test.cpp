// hw/v4l2_devices.h without a camera: the pure helpers, the real /dev of this machine, and a
// made-up device folder whose video nodes are not cameras.
#include "hw/v4l2_devices.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>

#include "tests/hw_transport/temp_dir.h"

namespace qs {
namespace {

using test::TempDir;

TEST(V4l2Helpers, FourccTextOfTheFormatsWebcamsOffer) {
  EXPECT_EQ(FourccText(V4L2_PIX_FMT_MJPEG), "MJPG");
  EXPECT_EQ(FourccText(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(FourccText(V4L2_PIX_FMT_GREY), "GREY");
  EXPECT_EQ(FourccText(V4L2_PIX_FMT_Y16), "Y16");  // "Y16 ": the padding space goes
  EXPECT_EQ(FourccText(v4l2_fourcc('A', 1, 'B', 0x7F)), "A?B?");
}

TEST(V4l2Helpers, OnlyVideoNodeNamesCount) {
  EXPECT_EQ(VideoNodeNumber("video0"), 0);
  EXPECT_EQ(VideoNodeNumber("video2"), 2);
  EXPECT_EQ(VideoNodeNumber("video63"), 63);
  for (const char* name : {"video", "video01", "videoX", "video1a", "vbi0", "v4l-subdev0", "Video0", "video1234567"})
    EXPECT_EQ(VideoNodeNumber(name), -1) << name;
}

TEST(V4l2Helpers, PermissionDeniedSaysWhichGroup) {
  EXPECT_EQ(CameraOpenErrorMessage("/dev/video0", EACCES),
            "permission denied on /dev/video0: add the user to group video (sudo usermod -aG video $USER), then log "
            "out and in");
  EXPECT_EQ(CameraOpenErrorMessage("/dev/video0", EBUSY), "cannot open /dev/video0: Device or resource busy");
}

TEST(ListCameras, RunsCleanlyOnThisMachineSortedByNumber) {
  const std::vector<CameraInfo> cameras = ListCameras();
  int previous = -1;
  for (const CameraInfo& c : cameras) {
    ASSERT_EQ(c.path.rfind("/dev/video", 0), 0u) << c.path;
    const int number = VideoNodeNumber(c.path.substr(5));
    EXPECT_GT(number, previous) << c.path;
    previous = number;
    // Either it was queried (a driver name) or it says why not.
    EXPECT_TRUE(!c.error.empty() || !c.driver.empty()) << DescribeCamera(c);
    if (!c.capture) {
      EXPECT_TRUE(c.modes.empty()) << DescribeCamera(c);
    }
    for (const CameraMode& m : c.modes) {
      EXPECT_GT(m.width, 0);
      EXPECT_GT(m.height, 0);
      for (double hz : m.rates_hz) EXPECT_GT(hz, 0.0);
    }
  }
}

TEST(ListCameras, AMissingFolderGivesNoCameras) {
  TempDir dir;
  EXPECT_TRUE(ListCameras(dir / "no-such-dir").empty());
  EXPECT_TRUE(ListCameras(dir.path()).empty());
}

TEST(ListCameras, NodesThatAreNotCamerasAreReportedNotOpenedBlindly) {
  TempDir dir;
  std::ofstream(dir / "video0") << "a regular file\n";
  ASSERT_EQ(::symlink("/dev/null", (dir / "video1").c_str()), 0);             // a character device, not V4L2
  ASSERT_EQ(::symlink((dir / "gone").c_str(), (dir / "video2").c_str()), 0);  // dangling
  std::ofstream(dir / "video10") << "x";
  std::ofstream(dir / "video01") << "x";  // not a node name: left out
  std::ofstream(dir / "vbi0") << "x";

  const std::vector<CameraInfo> cameras = ListCameras(dir.path());
  ASSERT_EQ(cameras.size(), 4u);
  EXPECT_EQ(cameras[0].path, dir / "video0");
  EXPECT_EQ(cameras[1].path, dir / "video1");
  EXPECT_EQ(cameras[2].path, dir / "video2");
  EXPECT_EQ(cameras[3].path, dir / "video10");  // by number, not by name
  EXPECT_EQ(cameras[0].error, "not a V4L2 device (not a character device)");
  EXPECT_EQ(cameras[1].error, "not a V4L2 device (VIDIOC_QUERYCAP: Inappropriate ioctl for device)");
  EXPECT_EQ(cameras[2].error, "cannot open " + (dir / "video2") + ": No such file or directory");
  EXPECT_EQ(cameras[3].error, "not a V4L2 device (not a character device)");
  for (const CameraInfo& c : cameras) {
    EXPECT_FALSE(c.capture);
    EXPECT_FALSE(c.mjpg);
    EXPECT_TRUE(c.modes.empty());
    // The Devices list shows the reason on the camera's line.
    EXPECT_NE(DescribeCamera(c).find(c.error), std::string::npos) << DescribeCamera(c);
  }
}

}  // namespace
}  // namespace qs
