// hw/hidapi_transport.h without a pan-tilt controller: the framing and message functions, the
// refusals before hidapi sees a path, and enumeration on a machine that may have no HID device.
#include "hw/hidapi_transport.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <set>
#include <stdexcept>

#include "tests/hw_transport/temp_dir.h"

namespace qs {
namespace {

using test::TempDir;

const char kPermission[] =
    "permission denied on /dev/hidraw3: install the udev rule assets/udev/70-quadsight-pantilt.rules "
    "(README: Devices) and replug";

TEST(HidFraming, A64ByteReportGoesOutAs65BytesAfterAZeroReportId) {
  std::uint8_t report[kHidReportSize];
  for (std::size_t i = 0; i < kHidReportSize; ++i) report[i] = static_cast<std::uint8_t>(0xA0 + i);
  const std::vector<std::uint8_t> frame = FrameOutReport(report, kHidReportSize);
  ASSERT_EQ(frame.size(), 65u);
  EXPECT_EQ(frame[0], 0u);
  for (std::size_t i = 0; i < kHidReportSize; ++i) EXPECT_EQ(frame[i + 1], report[i]) << "byte " << i;
}

TEST(HidFraming, AShortReportIsPaddedWithZerosToTheDeviceReportSize) {
  const std::uint8_t report[3] = {0x01, 0xFF, 0x7E};
  const std::vector<std::uint8_t> frame = FrameOutReport(report, 3);
  ASSERT_EQ(frame.size(), 65u);
  EXPECT_EQ(frame[0], 0u);
  EXPECT_EQ(frame[1], 0x01u);
  EXPECT_EQ(frame[2], 0xFFu);
  EXPECT_EQ(frame[3], 0x7Eu);
  for (std::size_t i = 4; i < frame.size(); ++i) EXPECT_EQ(frame[i], 0u) << "byte " << i;
}

TEST(HidMessages, OpenErrorsNameThePathAndTheRemedy) {
  EXPECT_EQ(HidOpenErrorMessage("/dev/hidraw3", EACCES), kPermission);
  EXPECT_EQ(HidOpenErrorMessage("/dev/hidraw3", EPERM), kPermission);
  EXPECT_EQ(HidOpenErrorMessage("/dev/hidraw9", ENOENT), "no HID device at /dev/hidraw9");
  EXPECT_EQ(HidOpenErrorMessage("/dev/hidraw9", ENODEV), "no HID device at /dev/hidraw9");
  EXPECT_EQ(HidOpenErrorMessage("/dev/hidraw3", EIO), "cannot open /dev/hidraw3: Input/output error");
}

TEST(HidMessages, AnUnknownSerialListsWhatWasFound) {
  HidDeviceInfo a;
  a.path = "/dev/hidraw3";
  a.serial = "17";
  HidDeviceInfo b;
  b.path = "/dev/hidraw5";
  EXPECT_EQ(NoSuchSerialMessage(HidFilter{}, "42", {a, b}),
            "no HID device 16c0:0486 usage page 0xffab usage 0x0200 with serial 42; found: /dev/hidraw3 (serial 17), "
            "/dev/hidraw5 (no serial)");
  EXPECT_EQ(NoSuchSerialMessage(HidFilter::Any(), "42", {}), "no HID device any VID:PID with serial 42; found: none");
}

TEST(HidFilter, KeepsTheTeensyRawHidInterfaceAndDropsItsOtherInterface) {
  HidDeviceInfo raw;
  raw.vendor_id = 0x16C0;
  raw.product_id = 0x0486;
  raw.usage_page = 0xFFAB;
  raw.usage = 0x0200;
  HidDeviceInfo seremu = raw;  // the Teensy's serial-emulation interface on the same device
  seremu.usage_page = 0xFFC9;
  seremu.usage = 0x0004;
  HidDeviceInfo keyboard = raw;
  keyboard.vendor_id = 0x046D;
  HidDeviceInfo unknown_usage = raw;  // no report descriptor read: the open or the probe decides
  unknown_usage.usage_page = 0;
  unknown_usage.usage = 0;
  const HidFilter teensy;
  EXPECT_TRUE(teensy.Matches(raw));
  EXPECT_FALSE(teensy.Matches(seremu));
  EXPECT_FALSE(teensy.Matches(keyboard));
  EXPECT_TRUE(teensy.Matches(unknown_usage));
  for (const HidDeviceInfo& d : {raw, seremu, keyboard, unknown_usage}) EXPECT_TRUE(HidFilter::Any().Matches(d));
  const HidFilter vid_only{0x16C0, 0, 0, 0};
  EXPECT_TRUE(vid_only.Matches(seremu));
  EXPECT_FALSE(vid_only.Matches(keyboard));
  EXPECT_EQ(vid_only.Describe(), "16c0:*");
}

TEST(HidStrings, WideStringsBecomeUtf8) {
  EXPECT_EQ(WideToUtf8(nullptr), "");
  EXPECT_EQ(WideToUtf8(L"Teensyduino"), "Teensyduino");
  // 2-, 3- and 4-byte sequences: u with diaeresis, euro sign, an emoji.
  EXPECT_EQ(WideToUtf8(L"\u00fc \u20ac \U0001F600"), "\xC3\xBC \xE2\x82\xAC \xF0\x9F\x98\x80");
  const wchar_t bad[] = {static_cast<wchar_t>(0x110000), static_cast<wchar_t>(0xD800), 0};
  EXPECT_EQ(WideToUtf8(bad), "\xEF\xBF\xBD\xEF\xBF\xBD");  // U+FFFD twice
}

TEST(HidTarget, ParsesAPathASerialAndAuto) {
  EXPECT_EQ(ParseHidTarget("/dev/hidraw3").path, "/dev/hidraw3");
  const HidTarget by_serial = ParseHidTarget("serial:1234567");
  EXPECT_EQ(by_serial.serial, "1234567");
  EXPECT_EQ(by_serial.path, "");
  EXPECT_EQ(by_serial.filter.vendor_id, kTeensyVendorId);
  const HidTarget automatic = ParseHidTarget("auto");
  EXPECT_TRUE(automatic.path.empty() && automatic.serial.empty());
  EXPECT_EQ(HidapiConnector(by_serial).describe(), "serial 1234567 (16c0:0486 usage page 0xffab usage 0x0200)");
  EXPECT_EQ(HidapiConnector(automatic).describe(), "the only 16c0:0486 usage page 0xffab usage 0x0200 device");
  for (const char* bad : {"", "hidraw3", "serial:", "Auto"}) {
    try {
      ParseHidTarget(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("expected /dev/hidrawN, serial:SERIAL or auto"), std::string::npos)
          << e.what();
    }
  }
}

TEST(HidapiConnector, AMissingPathGivesTheNoDeviceLine) {
  TempDir dir;
  const std::string path = dir / "hidraw9";
  HidapiConnector connector(HidTarget{path, "", HidFilter{}});
  EXPECT_EQ(connector.describe(), path);
  std::string error;
  EXPECT_EQ(connector.Connect(&error), nullptr);
  EXPECT_EQ(error, "no HID device at " + path);
}

// hidapi 0.13.1's hid_open_path crashes on these; the connector must refuse them first.
TEST(HidapiConnector, RefusesNodesThatAreNotHidraw) {
  TempDir dir;
  const std::string regular = dir / "hidraw0";
  std::ofstream(regular) << "not a device\n";
  for (const std::string& path : {std::string("/dev/null"), regular, dir.path()}) {
    std::string error;
    EXPECT_EQ(HidapiTransport::Open(path, &error), nullptr) << path;
    EXPECT_EQ(error, path + " is not a hidraw device (expected /dev/hidrawN)");
    HidapiConnector connector(HidTarget{path, "", HidFilter{}});
    error.clear();
    EXPECT_EQ(connector.Connect(&error), nullptr);
    EXPECT_EQ(error, path + " is not a hidraw device (expected /dev/hidrawN)");
  }
}

// The sysfs half of the hidraw check, on a made-up /sys where /dev/null's device number is a
// hidraw node (and then a mem node, what it really is).
TEST(HidapiConnector, TheHidrawCheckReadsTheSubsystemOfTheDeviceNumber) {
  struct stat st {};
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  TempDir sys;
  const std::string number = std::to_string(major(st.st_rdev)) + ":" + std::to_string(minor(st.st_rdev));
  const std::string node_dir = sys / ("dev/char/" + number);
  std::filesystem::create_directories(node_dir);
  ASSERT_EQ(::symlink("../../../class/hidraw", (node_dir + "/subsystem").c_str()), 0);
  EXPECT_EQ(CheckHidrawNode("/dev/null", sys.path()), "");  // and root may read and write it
  ASSERT_EQ(::unlink((node_dir + "/subsystem").c_str()), 0);
  ASSERT_EQ(::symlink("../../../class/mem", (node_dir + "/subsystem").c_str()), 0);
  EXPECT_EQ(CheckHidrawNode("/dev/null", sys.path()), "/dev/null is not a hidraw device (expected /dev/hidrawN)");
  EXPECT_EQ(CheckHidrawNode("/dev/null", sys / "nothing"), "/dev/null is not a hidraw device (expected /dev/hidrawN)");
}

TEST(HidapiConnector, ASerialNobodyHasGivesTheNoDeviceLine) {
  HidapiConnector connector(HidTarget{"", "qs-no-such-serial-4242", HidFilter{}});
  std::string error;
  EXPECT_EQ(connector.Connect(&error), nullptr);
  const std::string expected =
      "no HID device 16c0:0486 usage page 0xffab usage 0x0200 with serial qs-no-such-serial-4242; found: ";
  EXPECT_EQ(error.substr(0, expected.size()), expected) << error;
  if (ListHidDevices(HidFilter{}).empty()) {
    EXPECT_EQ(error, expected + "none");
  }
}

TEST(HidapiConnector, AutoWithoutAControllerSaysToPlugItIn) {
  if (!ListHidDevices(HidFilter{}).empty()) GTEST_SKIP() << "a 16c0:0486 raw HID device is plugged in";
  HidapiConnector connector(ParseHidTarget("auto"));
  std::string error;
  EXPECT_EQ(connector.Connect(&error), nullptr);
  EXPECT_EQ(error,
            "no HID device 16c0:0486 usage page 0xffab usage 0x0200 found: plug in the pan-tilt controller "
            "(quadsight-cli devices lists what is there)");
}

TEST(ListHidDevices, RunsCleanlyOnThisMachineAndHonoursTheFilter) {
  int probes = 0;
  const std::vector<HidDeviceInfo> all = ListHidDevices(HidFilter::Any());
  const std::vector<HidDeviceInfo> ours = ListHidDevices(HidFilter{}, [&](HidTransport& t) {
    ++probes;
    EXPECT_FALSE(t.path().empty());
    return 0;
  });
  std::set<std::string> all_paths;
  for (const HidDeviceInfo& d : all) {
    EXPECT_FALSE(d.path.empty());
    all_paths.insert(d.path);
  }
  std::set<std::string> openable;
  for (const HidDeviceInfo& d : ours) {
    EXPECT_TRUE(HidFilter{}.Matches(d)) << DescribeHid(d);
    EXPECT_EQ(all_paths.count(d.path), 1u) << d.path;
    EXPECT_FALSE(d.ours) << "the probe said 0";
    if (d.error.empty()) openable.insert(d.path);
  }
  EXPECT_EQ(static_cast<std::size_t>(probes), openable.size());  // each openable node once, the others never
}

}  // namespace
}  // namespace qs
