// The pan-tilt controller's raw-HID transport on Linux, over hidapi's hidraw backend (library
// quadsight_hidapi, outside core because it includes hidapi; core only knows HidTransport and
// HidConnector, core/hw/hid_transport.h). Also the HID device list behind `quadsight-cli devices`.
//
// - HidapiTransport: one open hidraw node. Reports are the device's 64-byte reports without a
//   report ID; Write sends hidapi's leading 0 byte first (FrameOutReport), Read returns the report.
// - HidapiConnector: opens the device the user chose, by path (/dev/hidraw3) or by serial number
//   among the devices that pass a HidFilter (VID/PID and usage page/usage; a Teensy exposes a
//   second HID interface, hence the usage filter). Every failure is one line for the operator.
// - ListHidDevices: what hid_enumerate finds, with an optional probe that asks each device its
//   protocol version (the codec is core's: core/hw/pantilt_protocol.h).
//
// Threads: the transport's Read and Write may run at once on two threads (HidTransport's
// contract). hidapi 0.13's hidraw backend rewrites a per-device error string in both hid_read and
// hid_write (libusb/hidapi PR #721 made reads independent only later), so the transport opens the
// node twice: one hid_device for reading, one for writing; they share no hidapi state (the kernel
// queues IN reports per open file: the writer's queue is never read and stops at 64). hid_init
// runs once (std::call_once). Enumeration and Connect may be called from any thread (hidapi keeps
// its open/enumerate error text per thread).
// Errors: nothing here throws for a device problem; they come back as text (Connect's *error,
// error(), HidDeviceInfo::error). A path that is not a hidraw node is refused before hidapi sees
// it: hidapi 0.13.1's hid_open_path crashes on a regular file or /dev/null.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/hw/device_info.h"
#include "core/hw/hid_transport.h"
#include "core/hw/spec_options.h"

struct hid_device_;  // hidapi's opaque device (typedef hid_device); hidapi.h stays out of this header

namespace qs {

// Teensy raw HID (PaulStoffregen/cores, usb_desc.h): the defaults of HidFilter.
inline constexpr std::uint16_t kTeensyVendorId = 0x16C0;
inline constexpr std::uint16_t kTeensyRawHidProductId = 0x0486;
inline constexpr std::uint16_t kTeensyRawHidUsagePage = 0xFFAB;
inline constexpr std::uint16_t kTeensyRawHidUsage = 0x0200;

// Which HID interfaces count as a pan-tilt controller. 0 in a field: any value.
struct HidFilter {
  std::uint16_t vendor_id = kTeensyVendorId;
  std::uint16_t product_id = kTeensyRawHidProductId;
  std::uint16_t usage_page = kTeensyRawHidUsagePage;
  std::uint16_t usage = kTeensyRawHidUsage;

  static HidFilter Any() { return HidFilter{0, 0, 0, 0}; }
  // A device whose usage page and usage are both 0 (the kernel gave no report descriptor) passes
  // the usage part: it may still be ours, and the probe or the open will say.
  bool Matches(const HidDeviceInfo& device) const;
  // "16c0:0486 usage page 0xffab usage 0x0200", "any VID:PID", for messages.
  std::string Describe() const;
};

// --- Pure helpers (tested without a device) ---------------------------------------------------

// The bytes hid_write gets for one OUT report of a device without numbered reports: a 0 report-ID
// byte, then the report, zero-padded to kHidReportSize (the device's OUT report is that long):
// 65 bytes. size must be in [1, kHidReportSize] (the transport checks it before).
std::vector<std::uint8_t> FrameOutReport(const std::uint8_t* report, std::size_t size);

// The one line for a hidraw node that could not be opened with errno err:
//   EACCES/EPERM  "permission denied on /dev/hidraw3: install the udev rule
//                  assets/udev/70-quadsight-pantilt.rules (README: Devices) and replug"
//   ENOENT/ENODEV/ENXIO  "no HID device at /dev/hidraw9"
//   else          "cannot open /dev/hidraw3: <strerror>"
std::string HidOpenErrorMessage(const std::string& path, int err);

// "" when path is a hidraw character device this process may read and write; else the line
// (HidOpenErrorMessage, or "/dev/null is not a hidraw device (expected /dev/hidrawN)").
// sysfs_root: where /sys is (tests).
std::string CheckHidrawNode(const std::string& path, const std::string& sysfs_root = "/sys");

// The line for a serial number no filtered device has:
//   "no HID device 16c0:0486 usage page 0xffab usage 0x0200 with serial 42; found: /dev/hidraw3
//    (serial 17), /dev/hidraw5 (no serial)"  ("found: none" for an empty list).
std::string NoSuchSerialMessage(const HidFilter& filter, const std::string& serial,
                                const std::vector<HidDeviceInfo>& found);

// hidapi's wide strings (UTF-32 on Linux) as UTF-8; nullptr gives "".
std::string WideToUtf8(const wchar_t* text);

// --- The transport ----------------------------------------------------------------------------

// The hidapi calls the transport makes: the library's own by default (Real()); the tests put a
// fake device behind them to check the transport's framing, its errors and that a read does not
// hold up a write.
struct HidapiCalls {
  std::function<hid_device_*(const char* path)> open_path;
  std::function<void(hid_device_*)> close;
  std::function<int(hid_device_*, unsigned char* data, std::size_t size, int timeout_ms)> read_timeout;
  std::function<int(hid_device_*, const unsigned char* data, std::size_t size)> write;
  std::function<std::string(hid_device_*)> error;  // hid_error as UTF-8; nullptr: the last open's
  static const HidapiCalls& Real();
};

class HidapiTransport final : public HidTransport {
 public:
  // Opens a hidraw node (checked with CheckHidrawNode first). nullptr with *error set on failure.
  static std::unique_ptr<HidapiTransport> Open(const std::string& path, std::string* error);
  // Opens `path` twice through `calls`, without the hidraw check (tests: a fake device).
  static std::unique_ptr<HidapiTransport> OpenWith(const std::string& path, HidapiCalls calls, std::string* error);
  ~HidapiTransport() override;
  HidapiTransport(const HidapiTransport&) = delete;
  HidapiTransport& operator=(const HidapiTransport&) = delete;

  // A negative timeout counts as 0: hidapi's "wait forever" could hang a reader thread on join.
  int Read(std::uint8_t* buffer, std::size_t size, int timeout_ms) override;
  // size in [1, kHidReportSize]; a shorter report is zero-padded (FrameOutReport).
  int Write(const std::uint8_t* report, std::size_t size) override;
  std::string error() const override;
  std::string path() const override { return path_; }

 private:
  HidapiTransport(std::string path, HidapiCalls calls, hid_device_* reader, hid_device_* writer);
  int Fail(const std::string& what);  // records the first fatal error, marks the transport dead

  const std::string path_;
  const HidapiCalls calls_;
  hid_device_* const reader_;  // only Read uses it
  hid_device_* const writer_;  // only Write uses it
  std::atomic<bool> dead_{false};
  mutable std::mutex error_mutex_;
  std::string error_;
};

// --- Opening the device a user chose ----------------------------------------------------------

// What the user asked for: a path, or a serial number among the filtered devices, or (both empty)
// the only filtered device there is.
struct HidTarget {
  std::string path;    // "/dev/hidraw3"
  std::string serial;  // "1234567"
  HidFilter filter;
};

// The target of a "heads" source specification (core/hw/heads_source.h; grammar spec_options.h):
//   hid=/dev/hidraw3   that node (the number may change on replug)
//   serial=1234567     the filtered device with that serial number (stable)
//   hid=auto           the only filtered device there is
// and the filter: vid=, pid=, usage_page=, usage= (0x-prefixed hex or decimal, 0 to 0xffff; 0:
// any), defaults the Teensy's. Other keys are the caller's business (cameras=, ...). hid=sim is
// the caller's too and refused here. Throws std::invalid_argument with one line naming the option.
HidTarget HidTargetFromOptions(const SpecOptions& options);

class HidapiConnector final : public HidConnector {
 public:
  explicit HidapiConnector(HidTarget target);
  std::unique_ptr<HidTransport> Connect(std::string* error) override;
  // "/dev/hidraw3", "serial 1234567 (16c0:0486 usage page 0xffab usage 0x0200)", "the only
  // 16c0:0486 usage page 0xffab usage 0x0200 device"
  std::string describe() const override;

 private:
  HidTarget target_;
};

// HeadsHooks::hid of core/hw/heads_source.h: HidapiConnector(HidTargetFromOptions(options)).
std::unique_ptr<HidConnector> MakeHidapiConnector(const SpecOptions& options);

// --- The device list --------------------------------------------------------------------------

// Asks an open device for its pan-tilt protocol version: > 0 ours, 0 not ours (or no answer).
using HidProbe = std::function<int(HidTransport&)>;

// The HID interfaces that pass `filter` (default: the Teensy raw-HID interface; HidFilter::Any()
// for every HID device, keyboards included), in hid_enumerate's order with
// path, IDs, usage, interface, strings. With a probe, each node is opened and probed once (hidapi
// lists a node once per top-level usage): `ours` and protocol_version come from it, and a device
// that cannot be opened gets error = the open message (permission denied ...); a probe that
// throws gives error "probe failed: ...". Without a probe nothing is opened (ours stays false),
// but a node this process may not read and write still gets the permission message. No devices:
// empty. The probe runs on the calling thread and may Read and Write the transport it is given;
// a probe writes to the device, so pair it with a filter that selects raw-HID interfaces only
// (an OUT report to a keyboard sets its LEDs).
std::vector<HidDeviceInfo> ListHidDevices(const HidFilter& filter = HidFilter{},
                                          const HidProbe& probe = {});

}  // namespace qs
