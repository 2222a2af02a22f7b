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

// The heads kind's argument is options only: it is parsed as what follows the items.
SpecOptions HeadsOptions(const std::string& argument) { return SpecOptions::Parse("heads", ";" + argument); }
HidTarget Target(const std::string& argument) { return HidTargetFromOptions(HeadsOptions(argument)); }

std::string TargetError(const std::string& argument) {
  try {
    Target(argument);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(HidTarget, FromTheHeadsOptionsAPathASerialOrAuto) {
  const HidTarget by_path = Target("hid=/dev/hidraw3;cameras=/dev/video0,/dev/video2;calib=stereo.yml");
  EXPECT_EQ(by_path.path, "/dev/hidraw3");
  EXPECT_EQ(by_path.serial, "");
  const HidTarget by_serial = Target("serial=1234567;cameras=videos:l.avi,r.avi");
  EXPECT_EQ(by_serial.serial, "1234567");
  EXPECT_EQ(by_serial.path, "");
  EXPECT_EQ(by_serial.filter.vendor_id, kTeensyVendorId);
  EXPECT_EQ(by_serial.filter.product_id, kTeensyRawHidProductId);
  EXPECT_EQ(by_serial.filter.usage_page, kTeensyRawHidUsagePage);
  EXPECT_EQ(by_serial.filter.usage, kTeensyRawHidUsage);
  const HidTarget automatic = Target("hid=auto");
  EXPECT_TRUE(automatic.path.empty() && automatic.serial.empty());
  EXPECT_EQ(HidapiConnector(by_serial).describe(), "serial 1234567 (16c0:0486 usage page 0xffab usage 0x0200)");
  EXPECT_EQ(HidapiConnector(automatic).describe(), "the only 16c0:0486 usage page 0xffab usage 0x0200 device");
  EXPECT_EQ(MakeHidapiConnector(HeadsOptions("hid=/dev/hidraw3"))->describe(), "/dev/hidraw3");
}

TEST(HidTarget, TheFilterTakesHexOrDecimalIds) {
  // 0x0483:0x5750 is an STM32 custom HID; 1155 == 0x0483; 0: any usage.
  const HidTarget t = Target("serial=9;vid=0x0483;pid=0X5750;usage_page=65280;usage=0");
  EXPECT_EQ(t.filter.vendor_id, 0x0483);
  EXPECT_EQ(t.filter.product_id, 0x5750);
  EXPECT_EQ(t.filter.usage_page, 0xFF00);
  EXPECT_EQ(t.filter.usage, 0);
  EXPECT_EQ(t.filter.Describe(), "0483:5750 usage page 0xff00");
  EXPECT_EQ(Target("hid=auto;vid=1155").filter.vendor_id, 0x0483);
}

TEST(HidTarget, BadOptionsGiveOneLineNamingTheOption) {
  const std::string expected = "expected hid=/dev/hidrawN, hid=auto or serial=SERIAL";
  EXPECT_EQ(TargetError("hid=hidraw3"), "source 'heads': option hid='hidraw3': " + expected);
  EXPECT_EQ(TargetError("hid="), "source 'heads': option hid='': " + expected);
  EXPECT_EQ(TargetError("cameras=/dev/video0"), "source 'heads': no controller given; " + expected);
  EXPECT_EQ(TargetError("serial="), "source 'heads': serial= is empty; " + expected);
  EXPECT_EQ(TargetError("hid=/dev/hidraw3;serial=1"), "source 'heads': give hid= or serial=, not both");
  const std::string id = "': expected a USB ID from 0 to 0xffff (0x-prefixed hex or decimal)";
  EXPECT_EQ(TargetError("hid=auto;vid=0x10000"), "source 'heads': option vid='0x10000" + id);
  EXPECT_EQ(TargetError("hid=auto;pid=65536"), "source 'heads': option pid='65536" + id);
  EXPECT_EQ(TargetError("hid=auto;usage=0x"), "source 'heads': option usage='0x" + id);
  EXPECT_EQ(TargetError("hid=auto;usage_page=ffab"), "source 'heads': option usage_page='ffab" + id);
  EXPECT_EQ(TargetError("hid=auto;vid=-1"), "source 'heads': option vid='-1" + id);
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
  HidapiConnector connector(Target("hid=auto"));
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
