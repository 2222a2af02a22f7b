#include "core/hw/device_info.h"

#include <cstdio>
#include <sstream>

namespace qs {
namespace {

std::string Hex4(std::uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", static_cast<unsigned>(v));
  return buf;
}

std::string Rate(double hz) {
  std::ostringstream o;
  o << hz;
  return o.str();
}

}  // namespace

std::string DescribeCamera(const CameraInfo& c) {
  std::ostringstream o;
  o << c.path << "  " << (c.name.empty() ? "(no name)" : c.name);
  if (!c.driver.empty() || !c.bus.empty()) o << " (" << c.driver << (c.driver.empty() || c.bus.empty() ? "" : ", ") << c.bus << ")";
  if (!c.error.empty()) {
    o << "  " << c.error;
    return o.str();
  }
  if (!c.capture) {
    o << "  not a capture device";
    return o.str();
  }
  // Per format: the sizes, each with its highest rate.
  std::string fourcc;
  for (const CameraMode& m : c.modes) {
    if (m.fourcc != fourcc) {
      o << (fourcc.empty() ? "  " : "; ") << m.fourcc << " ";
      fourcc = m.fourcc;
    } else {
      o << ",";
    }
    o << m.width << "x" << m.height;
    double best = 0.0;
    for (double r : m.rates_hz) best = r > best ? r : best;
    if (best > 0.0) o << "@" << Rate(best);
  }
  if (c.modes.empty()) o << "  no capture formats";
  if (!c.mjpg) o << "  (no MJPG: two cameras may not fit one USB bus)";
  return o.str();
}

std::string DescribeHid(const HidDeviceInfo& d) {
  std::ostringstream o;
  o << d.path << "  " << Hex4(d.vendor_id) << ":" << Hex4(d.product_id) << "  usage page 0x" << Hex4(d.usage_page)
    << " usage 0x" << Hex4(d.usage);
  if (d.interface_number >= 0) o << "  interface " << d.interface_number;
  if (!d.manufacturer.empty() || !d.product.empty()) o << "  " << d.manufacturer << (d.manufacturer.empty() ? "" : " ") << d.product;
  if (!d.serial.empty()) o << "  serial " << d.serial;
  if (!d.error.empty()) {
    o << "  " << d.error;
  } else if (d.ours) {
    o << "  pan-tilt protocol v" << d.protocol_version;
  } else {
    o << "  not a quadsight pan-tilt controller";
  }
  return o.str();
}

}  // namespace qs
