// ComposeSourceSpec: the Devices panel's and `quadsight --source cameras|heads`'s choices as a
// source specification, checked by reading each one back with the grammar every live source
// parses (core/hw/spec_options.h), and every bad choice refused naming its field.
#include "ui/device_choices.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/hw/spec_options.h"

namespace qs::ui {
namespace {

std::string ErrorOf(const DeviceChoices& c) {
  try {
    ComposeSourceSpec(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(DeviceChoices, CameraPairWithCalibrationReadsBackThroughTheGrammar) {
  DeviceChoices c;
  c.left = "/dev/video0";
  c.right = "/dev/video2";
  c.calib_path = "stereo.yml";
  c.width_px = 1280;
  c.height_px = 720;
  c.fps = 15;
  const SourceSpec spec = ComposeSourceSpec(c);
  EXPECT_EQ(spec.kind, "cameras");
  EXPECT_EQ(spec.rig, RigKind::kStereo);
  EXPECT_EQ(spec.ToString(), "cameras:/dev/video0,/dev/video2;calib=stereo.yml;fourcc=MJPG;fps=15;size=1280x720");
  const SpecOptions o = SpecOptions::Parse(spec.kind, spec.argument);
  ASSERT_EQ(o.items().size(), 2u);
  EXPECT_EQ(o.items()[0], "/dev/video0");
  EXPECT_EQ(o.items()[1], "/dev/video2");
  int w = 0, h = 0;
  ASSERT_TRUE(o.Size("size", &w, &h));
  EXPECT_EQ(w, 1280);
  EXPECT_EQ(h, 720);
  EXPECT_EQ(o.Number("fps", 0, 0, 1000), 15.0);
  EXPECT_EQ(o.Text("fourcc"), "MJPG");
  EXPECT_EQ(o.Text("calib"), "stereo.yml");
  EXPECT_FALSE(o.has("max_skew_ms"));  // 0: the source's default, not written
  EXPECT_NO_THROW(o.RejectUnknown({"calib", "size", "fps", "fourcc", "max_skew_ms"}));
}

TEST(DeviceChoices, SkewLimitOnlyWhereTwoStreamsArePaired) {
  DeviceChoices c;
  c.input = PairInput::kVideos;
  c.left = "a.avi";
  c.right = "b.avi";
  c.max_skew_ms = 12.5;
  EXPECT_EQ(ComposeSourceSpec(c).ToString(), "videos:a.avi,b.avi;max_skew_ms=12.5");
  c.input = PairInput::kSideBySide;
  c.path = "sbs.mp4";
  c.calib_path = "c.yml";
  EXPECT_EQ(ComposeSourceSpec(c).ToString(), "video:sbs.mp4;calib=c.yml");
  c.input = PairInput::kImages;
  c.path = "/data/pairs";
  EXPECT_EQ(ComposeSourceSpec(c).ToString(), "images:/data/pairs;calib=c.yml");
}

TEST(DeviceChoices, SettingsLeftAtZeroAreTheSourcesDefaults) {
  // The command line's form, as `quadsight-cli record --source cameras --cameras A,B --calib F`.
  DeviceChoices c;
  c.left = "0";
  c.right = "2";
  c.calib_path = "stereo.yml";
  c.width_px = c.height_px = 0;
  c.fps = 0;
  c.fourcc = "";
  EXPECT_EQ(ComposeSourceSpec(c).ToString(), "cameras:0,2;calib=stereo.yml");
  c.height_px = 480;  // half a size is no size
  EXPECT_THROW(ComposeSourceSpec(c), std::invalid_argument);
}

TEST(DeviceChoices, HeadsAsOptionsOnly) {
  DeviceChoices c;
  c.rig = LiveRig::kHeads;
  c.calib_path = "ignored.yml";  // the heads take no stereo calibration
  SourceSpec spec = ComposeSourceSpec(c);
  EXPECT_EQ(spec.ToString(), "heads:hid=sim");
  EXPECT_EQ(spec.rig, RigKind::kVergence);
  c.hid = "/dev/hidraw3";
  c.left = "/dev/video0";
  c.right = "/dev/video2";
  spec = ComposeSourceSpec(c);
  EXPECT_EQ(spec.ToString(), "heads:cameras=/dev/video0,/dev/video2;hid=/dev/hidraw3");
  const SpecOptions o = SpecOptions::Parse("heads", spec.argument);
  EXPECT_TRUE(o.items().empty());
  EXPECT_EQ(o.Text("hid"), "/dev/hidraw3");
  EXPECT_EQ(o.Text("cameras"), "/dev/video0,/dev/video2");
  c.hid = "sim";
  c.input = PairInput::kVideos;
  c.left = "a.avi";
  c.right = "b.avi";
  EXPECT_EQ(ComposeSourceSpec(c).ToString(), "heads:cameras=videos:a.avi,b.avi;hid=sim");
}

TEST(DeviceChoices, ChoicesFromASpecComposeItAgain) {
  for (const char* text : {"cameras:/dev/video0,/dev/video2;calib=stereo.yml;fourcc=MJPG;fps=15;size=1280x720",
                           "cameras:0,2;calib=c.yml", "cameras:0,2;max_skew_ms=8", "videos:a.avi,b.avi;calib=c.yml",
                           "video:sbs.mp4", "images:/data/pairs;calib=c.yml", "heads:hid=sim",
                           "heads:cameras=/dev/video0,/dev/video2;hid=/dev/hidraw3",
                           "heads:cameras=videos:a.avi,b.avi;hid=sim"}) {
    const SourceSpec spec = SourceSpec::Parse(text);
    const std::optional<DeviceChoices> c = ChoicesFromSpec(spec);
    ASSERT_TRUE(c.has_value()) << text;
    EXPECT_EQ(ComposeSourceSpec(*c).ToString(), text);
    EXPECT_EQ(ComposeSourceSpec(*c).rig, spec.kind == "heads" ? RigKind::kVergence : RigKind::kStereo);
  }
  for (const char* text : {"sim", "replay:f.qsdb", "cameras:0", "videos:a.avi", "cameras:0,2;size=big", "heads:;cameras=sim:x"})
    EXPECT_FALSE(ChoicesFromSpec(SourceSpec::Parse(text)).has_value()) << text;
}

TEST(DeviceChoices, BadChoicesNameTheirField) {
  DeviceChoices c;
  c.left = "/dev/video0";
  EXPECT_NE(ErrorOf(c).find("right camera: expected a value"), std::string::npos) << ErrorOf(c);
  c.right = "/dev/video2";
  EXPECT_EQ(ErrorOf(c), "");
  c.calib_path = "a;b.yml";
  EXPECT_NE(ErrorOf(c).find("calibration: 'a;b.yml'"), std::string::npos) << ErrorOf(c);
  c.calib_path = "a,b.yml";  // ',' is fine in an option's value
  EXPECT_EQ(ErrorOf(c), "");
  c.right = "/dev/video2,3";
  EXPECT_NE(ErrorOf(c).find("right camera"), std::string::npos);
  c.right = "/dev/video2";
  c.fps = -1;
  EXPECT_NE(ErrorOf(c).find("fps:"), std::string::npos);
  c.fps = std::nan("");
  EXPECT_NE(ErrorOf(c).find("fps:"), std::string::npos);
  c.fps = 30;
  c.width_px = 0;  // with a height
  EXPECT_NE(ErrorOf(c).find("size:"), std::string::npos);
  c.width_px = 640;
  c.fourcc = "MJP";
  EXPECT_NE(ErrorOf(c).find("fourcc:"), std::string::npos);
  c.fourcc = "MJPG";
  c.max_skew_ms = -1;
  EXPECT_NE(ErrorOf(c).find("max skew:"), std::string::npos);
  c.max_skew_ms = INFINITY;
  EXPECT_NE(ErrorOf(c).find("max skew:"), std::string::npos);
  c.max_skew_ms = 0;
  c.rig = LiveRig::kHeads;
  c.hid = "";
  EXPECT_NE(ErrorOf(c).find("controller: expected a value"), std::string::npos);
  c.rig = LiveRig::kStereoPair;
  c.input = PairInput::kImages;
  EXPECT_NE(ErrorOf(c).find("image folder: expected a value"), std::string::npos);
}

}  // namespace
}  // namespace qs::ui
