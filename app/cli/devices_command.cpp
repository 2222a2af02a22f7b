// `quadsight-cli devices [--json] [--all-hid]`: the cameras (V4L2 capture nodes) and the HID
// pan-tilt controllers found on this machine, one line each, or JSON. Each controller that passes
// the filter is opened and asked to identify (docs/pantilt_hid.md), so the list says which are
// ours and their protocol version; --all-hid lists every HID interface without opening any.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "app/cli/command.h"
#include "core/hw/device_info.h"
#include "hw/hidapi_transport.h"
#include "hw/station_sources.h"

namespace qs::cli {
namespace {

struct DevicesOptions {
  bool json = false;
  bool all_hid = false;
  std::string dev_dir = "/dev";
};

nlohmann::json CameraJson(const CameraInfo& c) {
  nlohmann::json modes = nlohmann::json::array();
  for (const CameraMode& m : c.modes)
    modes.push_back({{"fourcc", m.fourcc}, {"width", m.width}, {"height", m.height}, {"rates_hz", m.rates_hz}});
  return {{"path", c.path}, {"name", c.name},   {"driver", c.driver}, {"bus", c.bus},
          {"capture", c.capture}, {"mjpg", c.mjpg}, {"modes", modes},   {"error", c.error}};
}

std::string Hex4(std::uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", static_cast<unsigned>(v));
  return buf;
}

nlohmann::json HidJson(const HidDeviceInfo& d) {
  return {{"path", d.path},
          {"vid_pid", Hex4(d.vendor_id) + ":" + Hex4(d.product_id)},
          {"usage_page", "0x" + Hex4(d.usage_page)},
          {"usage", "0x" + Hex4(d.usage)},
          {"interface", d.interface_number},
          {"serial", d.serial},
          {"manufacturer", d.manufacturer},
          {"product", d.product},
          {"ours", d.ours},
          {"protocol_version", d.protocol_version},
          {"error", d.error}};
}

int RunDevices(const DevicesOptions& o) {
  // Only raw-HID interfaces of the controller's IDs are opened and asked (an OUT report to a
  // keyboard would set its LEDs); --all-hid opens nothing.
  const HidFilter filter = o.all_hid ? HidFilter::Any() : HidFilter{};
  DeviceLists lists = EnumerateDevices(o.dev_dir);
  if (o.all_hid) lists.hid = ListHidDevices(filter);
  const std::vector<CameraInfo>& cameras = lists.cameras;
  const std::vector<HidDeviceInfo>& hid = lists.hid;
  if (o.json) {
    nlohmann::json j = {{"cameras", nlohmann::json::array()}, {"hid", nlohmann::json::array()}};
    for (const CameraInfo& c : cameras) j["cameras"].push_back(CameraJson(c));
    for (const HidDeviceInfo& d : hid) j["hid"].push_back(HidJson(d));
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  int capture = 0;
  for (const CameraInfo& c : cameras) {
    std::cout << "camera  " << DescribeCamera(c) << "\n";
    capture += c.capture ? 1 : 0;
  }
  if (cameras.empty()) std::cout << "camera  none found (" << o.dev_dir << "/video*)\n";
  for (const HidDeviceInfo& d : hid) std::cout << "hid     " << DescribeHid(d) << "\n";
  if (hid.empty())
    std::cout << "hid     no " << (o.all_hid ? "HID device" : "pan-tilt controller (" + filter.Describe() + ")")
              << " found" << (o.all_hid ? "" : "; --all-hid lists every HID interface") << "\n";
  return 0;
}

}  // namespace

void RegisterDevicesCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<DevicesOptions>();
  CLI::App* cmd = app.add_subcommand(
      "devices", "The cameras and HID pan-tilt controllers found on this machine, one line each (or --json)");
  cmd->add_flag("--json", o->json, "print JSON: {\"cameras\": [...], \"hid\": [...]}");
  cmd->add_flag("--all-hid", o->all_hid,
                "list every HID interface (keyboards too), without opening any; default: only the "
                "controller's IDs (16c0:0486 usage page 0xffab), each asked to identify");
  cmd->add_option("--dev", o->dev_dir, "where the video nodes are (default /dev)");
  cmd->callback([&action, o] { action = [o] { return RunDevices(*o); }; });
}

}  // namespace qs::cli
