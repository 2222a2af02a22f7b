// HidTransport: one open raw-HID device, as the pan-tilt controller's host side sees it
// (docs/pantilt_hid.md). Implemented outside core by hidapi's hidraw backend
// (hw/hidapi_transport.h) and inside the simulator by the simulated controller
// (core/sim/simulated_pantilt.h); the device client (core/hw/pantilt_device.h) only knows this.
//
// Reports are the 64 bytes of the device's IN and OUT reports, without a report ID (the
// transport adds hidapi's leading 0 byte on writes).
// Threads: Read and Write may be called from two different threads at once (a reader and a
// writer thread); nothing else is called concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace qs {

inline constexpr std::size_t kHidReportSize = 64;

class HidTransport {
 public:
  virtual ~HidTransport() = default;
  // Waits up to timeout_ms (0: do not wait) for one IN report. Returns its length (> 0), 0 on
  // timeout, -1 when the device is gone or failed (error() says why; the transport is then dead:
  // make a new one through the connector).
  virtual int Read(std::uint8_t* buffer, std::size_t size, int timeout_ms) = 0;
  // Sends one OUT report of `size` bytes. Returns size, or -1 (error() says why). May block (hidapi
  // has no write timeout): call it from a thread the frame loop does not wait on.
  virtual int Write(const std::uint8_t* report, std::size_t size) = 0;
  virtual std::string error() const = 0;
  virtual std::string path() const = 0;   // "/dev/hidraw3", "sim"
  virtual bool simulated() const { return false; }
};

// Opens (and after a disconnect, reopens) the device a user chose: by path, by serial number, or
// the simulated one. Connect returns nullptr with *error set ("no device ...", "permission
// denied on /dev/hidraw3: ...") when it cannot.
class HidConnector {
 public:
  virtual ~HidConnector() = default;
  virtual std::unique_ptr<HidTransport> Connect(std::string* error) = 0;
  virtual std::string describe() const = 0;  // what the user asked for: "/dev/hidraw3", "serial 1234", "sim"
  // The simulated controller's connector (core/sim/simulated_pantilt.h): the GUI says so.
  virtual bool simulated() const { return false; }
};

}  // namespace qs
