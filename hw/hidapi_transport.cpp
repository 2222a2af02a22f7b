#include "hw/hidapi_transport.h"

#include <hidapi.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <stdexcept>
#include <system_error>

namespace qs {
namespace {

// hid_init once per process; hidapi calls it again inside hid_enumerate and hid_open_path, which
// is harmless once the locale is set. hid_exit is never called: in the hidraw backend it only
// frees the calling thread's error text.
void EnsureHidInit() {
  static std::once_flag once;
  std::call_once(once, [] { hid_init(); });
}

std::string Hex4(std::uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", static_cast<unsigned>(v));
  return buf;
}

std::string ErrnoText(int err) { return std::error_code(err, std::generic_category()).message(); }

// The transport's text for a failed call: hidapi's, or `fallback` where it has none ("Success"
// after a poll hang-up in older hidraw backends).
std::string FailureText(const std::string& text, const char* fallback) {
  return text.empty() || text == "Success" ? std::string(fallback) : text;
}

std::string Describe(const std::vector<HidDeviceInfo>& devices) {
  if (devices.empty()) return "none";
  std::string out;
  for (const HidDeviceInfo& d : devices) {
    out += (out.empty() ? "" : ", ") + d.path + (d.serial.empty() ? " (no serial)" : " (serial " + d.serial + ")");
  }
  return out;
}

}  // namespace

bool HidFilter::Matches(const HidDeviceInfo& d) const {
  if (vendor_id != 0 && d.vendor_id != vendor_id) return false;
  if (product_id != 0 && d.product_id != product_id) return false;
  if (d.usage_page == 0 && d.usage == 0) return true;  // unknown usage: let the open or probe decide
  if (usage_page != 0 && d.usage_page != usage_page) return false;
  if (usage != 0 && d.usage != usage) return false;
  return true;
}

std::string HidFilter::Describe() const {
  std::string s;
  if (vendor_id == 0 && product_id == 0) {
    s = "any VID:PID";
  } else {
    s = (vendor_id ? Hex4(vendor_id) : "*") + ":" + (product_id ? Hex4(product_id) : "*");
  }
  if (usage_page != 0) s += " usage page 0x" + Hex4(usage_page);
  if (usage != 0) s += " usage 0x" + Hex4(usage);
  return s;
}

std::vector<std::uint8_t> FrameOutReport(const std::uint8_t* report, std::size_t size) {
  std::vector<std::uint8_t> frame(1 + kHidReportSize, 0);  // frame[0]: report ID 0 (none)
  if (report != nullptr) std::copy(report, report + std::min(size, kHidReportSize), frame.begin() + 1);
  return frame;
}

std::string HidOpenErrorMessage(const std::string& path, int err) {
  switch (err) {
    case EACCES:
    case EPERM:
      return "permission denied on " + path +
             ": install the udev rule assets/udev/70-quadsight-pantilt.rules (README: Devices) and replug";
    case ENOENT:
    case ENODEV:
    case ENXIO:
      return "no HID device at " + path;
    default:
      return "cannot open " + path + ": " + ErrnoText(err);
  }
}

std::string CheckHidrawNode(const std::string& path, const std::string& sysfs_root) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return HidOpenErrorMessage(path, errno);
  const std::string not_hidraw = path + " is not a hidraw device (expected /dev/hidrawN)";
  if (!S_ISCHR(st.st_mode)) return not_hidraw;
  // /sys/dev/char/MAJOR:MINOR/subsystem links to .../class/hidraw for a hidraw node.
  const std::string link = sysfs_root + "/dev/char/" + std::to_string(major(st.st_rdev)) + ":" +
                           std::to_string(minor(st.st_rdev)) + "/subsystem";
  char target[PATH_MAX];
  const ssize_t n = ::readlink(link.c_str(), target, sizeof target - 1);
  if (n <= 0) return not_hidraw;
  const std::string subsystem(target, static_cast<std::size_t>(n));
  const auto slash = subsystem.find_last_of('/');
  if (subsystem.substr(slash == std::string::npos ? 0 : slash + 1) != "hidraw") return not_hidraw;
  // hidapi's own text for EACCES varies by version; ask the kernel directly.
  if (::access(path.c_str(), R_OK | W_OK) != 0) return HidOpenErrorMessage(path, errno);
  return "";
}

std::string NoSuchSerialMessage(const HidFilter& filter, const std::string& serial,
                                const std::vector<HidDeviceInfo>& found) {
  return "no HID device " + filter.Describe() + " with serial " + serial + "; found: " + Describe(found);
}

std::string WideToUtf8(const wchar_t* text) {
  std::string out;
  if (text == nullptr) return out;
  for (; *text != L'\0'; ++text) {
    auto c = static_cast<std::uint32_t>(*text);
    if (c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) c = 0xFFFD;
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      out += static_cast<char>(0xE0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (c >> 18));
      out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
  }
  return out;
}

// --- HidapiTransport ----------------------------------------------------------------------------

const HidapiCalls& HidapiCalls::Real() {
  static const HidapiCalls real{
      [](const char* path) {
        EnsureHidInit();
        return hid_open_path(path);
      },
      [](hid_device* device) { hid_close(device); },
      [](hid_device* device, unsigned char* data, std::size_t size, int timeout_ms) {
        return hid_read_timeout(device, data, size, timeout_ms);
      },
      [](hid_device* device, const unsigned char* data, std::size_t size) { return hid_write(device, data, size); },
      [](hid_device* device) { return WideToUtf8(hid_error(device)); }};
  return real;
}

std::unique_ptr<HidapiTransport> HidapiTransport::Open(const std::string& path, std::string* error) {
  const std::string check = CheckHidrawNode(path);
  if (!check.empty()) {
    if (error != nullptr) *error = check;
    return nullptr;
  }
  return OpenWith(path, HidapiCalls::Real(), error);
}

std::unique_ptr<HidapiTransport> HidapiTransport::OpenWith(const std::string& path, HidapiCalls calls,
                                                           std::string* error) {
  auto fail = [&](const std::string& text) {
    if (error != nullptr) *error = "cannot open " + path + ": " + FailureText(text, "hid_open_path failed");
    return std::unique_ptr<HidapiTransport>();
  };
  hid_device* reader = calls.open_path(path.c_str());
  if (reader == nullptr) return fail(calls.error(nullptr));
  hid_device* writer = calls.open_path(path.c_str());
  if (writer == nullptr) {
    const std::string text = calls.error(nullptr);
    calls.close(reader);
    return fail(text);
  }
  return std::unique_ptr<HidapiTransport>(new HidapiTransport(path, std::move(calls), reader, writer));
}

HidapiTransport::HidapiTransport(std::string path, HidapiCalls calls, hid_device_* reader, hid_device_* writer)
    : path_(std::move(path)), calls_(std::move(calls)), reader_(reader), writer_(writer) {}

HidapiTransport::~HidapiTransport() {
  calls_.close(reader_);
  calls_.close(writer_);
}

int HidapiTransport::Fail(const std::string& what) {
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (error_.empty()) error_ = what;  // the first cause; a second thread's failure follows from it
  }
  dead_ = true;
  return -1;
}

int HidapiTransport::Read(std::uint8_t* buffer, std::size_t size, int timeout_ms) {
  if (dead_) return -1;
  if (buffer == nullptr || size == 0) return Fail(path_ + ": read into an empty buffer");
  const int n = calls_.read_timeout(reader_, buffer, size, std::max(timeout_ms, 0));
  if (n < 0) return Fail(path_ + ": " + FailureText(calls_.error(reader_), "device disconnected"));
  return n;
}

int HidapiTransport::Write(const std::uint8_t* report, std::size_t size) {
  if (dead_) return -1;
  if (report == nullptr || size == 0 || size > kHidReportSize) {
    return Fail(path_ + ": an OUT report of " + std::to_string(size) + " bytes (expected 1 to " +
                std::to_string(kHidReportSize) + ")");
  }
  const std::vector<std::uint8_t> frame = FrameOutReport(report, size);
  const int n = calls_.write(writer_, frame.data(), frame.size());
  if (n < 0) return Fail(path_ + ": " + FailureText(calls_.error(writer_), "device disconnected"));
  if (static_cast<std::size_t>(n) != frame.size()) {
    return Fail(path_ + ": wrote " + std::to_string(n) + " of " + std::to_string(frame.size()) + " bytes");
  }
  return static_cast<int>(size);
}

std::string HidapiTransport::error() const {
  std::lock_guard<std::mutex> lock(error_mutex_);
  return error_;
}

// --- HidTarget and HidapiConnector -----------------------------------------------------------

namespace {

// vid=, pid=, usage_page=, usage=: "0x16c0" or "5824".
std::uint16_t IdOption(const SpecOptions& o, const std::string& key, std::uint16_t fallback) {
  if (!o.has(key)) return fallback;
  const std::string text = o.Text(key);
  const bool hex = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
  const std::string digits = hex ? text.substr(2) : text;
  bool ok = !digits.empty() && digits.size() <= (hex ? 4u : 5u);
  unsigned long value = 0;
  for (char c : digits) {
    const int d = (c >= '0' && c <= '9') ? c - '0'
                  : hex && c >= 'a' && c <= 'f' ? c - 'a' + 10
                  : hex && c >= 'A' && c <= 'F' ? c - 'A' + 10
                                                : -1;
    ok = ok && d >= 0;
    value = value * (hex ? 16 : 10) + static_cast<unsigned long>(d < 0 ? 0 : d);
  }
  if (!ok || value > 0xFFFF) {
    throw std::invalid_argument("source 'heads': option " + key + "='" + text +
                                "': expected a USB ID from 0 to 0xffff (0x-prefixed hex or decimal)");
  }
  return static_cast<std::uint16_t>(value);
}

}  // namespace

HidTarget HidTargetFromOptions(const SpecOptions& o) {
  const std::string expected = "expected hid=/dev/hidrawN, hid=auto or serial=SERIAL";
  HidTarget target;
  target.filter.vendor_id = IdOption(o, "vid", kTeensyVendorId);
  target.filter.product_id = IdOption(o, "pid", kTeensyRawHidProductId);
  target.filter.usage_page = IdOption(o, "usage_page", kTeensyRawHidUsagePage);
  target.filter.usage = IdOption(o, "usage", kTeensyRawHidUsage);
  if (o.has("hid") && o.has("serial")) throw std::invalid_argument("source 'heads': give hid= or serial=, not both");
  if (o.has("serial")) {
    target.serial = o.Text("serial");
    if (target.serial.empty()) throw std::invalid_argument("source 'heads': serial= is empty; " + expected);
    return target;
  }
  if (!o.has("hid")) throw std::invalid_argument("source 'heads': no controller given; " + expected);
  const std::string hid = o.Text("hid");
  if (hid == "auto") return target;
  if (hid.empty() || hid[0] != '/') throw std::invalid_argument("source 'heads': option hid='" + hid + "': " + expected);
  target.path = hid;
  return target;
}

std::unique_ptr<HidConnector> MakeHidapiConnector(const SpecOptions& options) {
  return std::make_unique<HidapiConnector>(HidTargetFromOptions(options));
}

HidapiConnector::HidapiConnector(HidTarget target) : target_(std::move(target)) {}

std::string HidapiConnector::describe() const {
  if (!target_.path.empty()) return target_.path;
  if (!target_.serial.empty()) return "serial " + target_.serial + " (" + target_.filter.Describe() + ")";
  return "the only " + target_.filter.Describe() + " device";
}

std::unique_ptr<HidTransport> HidapiConnector::Connect(std::string* error) {
  std::string message;
  std::unique_ptr<HidTransport> transport;
  if (!target_.path.empty()) {
    transport = HidapiTransport::Open(target_.path, &message);
  } else {
    const std::vector<HidDeviceInfo> found = ListHidDevices(target_.filter);
    if (!target_.serial.empty()) {
      const auto it = std::find_if(found.begin(), found.end(),
                                   [&](const HidDeviceInfo& d) { return d.serial == target_.serial; });
      if (it == found.end()) {
        message = NoSuchSerialMessage(target_.filter, target_.serial, found);
      } else {
        transport = HidapiTransport::Open(it->path, &message);
      }
    } else if (found.empty()) {
      message = "no HID device " + target_.filter.Describe() +
                " found: plug in the pan-tilt controller (quadsight-cli devices lists what is there)";
    } else if (found.size() > 1) {
      message = "several HID devices " + target_.filter.Describe() +
                ": choose one with serial=SERIAL or hid=/dev/hidrawN; found: " + Describe(found);
    } else {
      transport = HidapiTransport::Open(found.front().path, &message);
    }
  }
  if (!transport && error != nullptr) *error = message;
  return transport;
}

// --- ListHidDevices ---------------------------------------------------------------------------

std::vector<HidDeviceInfo> ListHidDevices(const HidFilter& filter, const HidProbe& probe) {
  EnsureHidInit();
  std::vector<HidDeviceInfo> out;
  hid_device_info* const list = hid_enumerate(filter.vendor_id, filter.product_id);
  for (const hid_device_info* e = list; e != nullptr; e = e->next) {
    HidDeviceInfo d;
    d.path = e->path != nullptr ? e->path : "";
    d.vendor_id = e->vendor_id;
    d.product_id = e->product_id;
    d.usage_page = e->usage_page;
    d.usage = e->usage;
    d.interface_number = e->interface_number;
    d.serial = WideToUtf8(e->serial_number);
    d.manufacturer = WideToUtf8(e->manufacturer_string);
    d.product = WideToUtf8(e->product_string);
    if (!filter.Matches(d)) continue;
    d.error = CheckHidrawNode(d.path);
    if (d.error.empty() && probe) {
      // hidapi lists a node once per top-level usage: ask each node once.
      const auto seen = std::find_if(out.begin(), out.end(), [&](const HidDeviceInfo& o) { return o.path == d.path; });
      if (seen != out.end()) {
        d.ours = seen->ours;
        d.protocol_version = seen->protocol_version;
        d.error = seen->error;
      } else {
        std::string open_error;
        std::unique_ptr<HidapiTransport> transport = HidapiTransport::Open(d.path, &open_error);
        if (!transport) {
          d.error = open_error;
        } else {
          try {
            const int version = probe(*transport);
            d.ours = version > 0;
            d.protocol_version = std::max(version, 0);
          } catch (const std::exception& ex) {
            d.error = "probe failed: " + std::string(ex.what());
          }
        }
      }
    }
    out.push_back(std::move(d));
  }
  hid_free_enumeration(list);
  return out;
}

}  // namespace qs
