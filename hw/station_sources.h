// Every frame source the programs offer, registered once for the CLI and the GUI: the simulator
// (core/sim), a recording (core/record), the camera-pair kinds (core/hw: cameras, videos, video,
// images) and the heads on the pan-tilt controller, simulated or real over hidapi (core/hw +
// hw/hidapi_transport.h). Outside core because the real controller needs hidapi.
//
// EnumerateDevices is what `quadsight-cli devices` and the Devices panel list: the V4L2 capture
// nodes and the HID interfaces with the controller's IDs, each of those asked to identify
// (core/hw/pantilt_probe.h). It opens devices: call it on demand, not every frame. Thread-safe.
#pragma once

#include <string>
#include <vector>

#include "core/hw/device_info.h"
#include "core/pipeline/source_registry.h"

namespace qs {

void RegisterStationSources(SourceRegistry* registry, const std::string& assets_dir);
// Only the live kinds (cameras, videos, video, images, heads), over a registry that already has
// the simulated ones (the heads' simulated controller is theirs).
void RegisterLiveSources(SourceRegistry* registry);

struct DeviceLists {
  std::vector<CameraInfo> cameras;
  std::vector<HidDeviceInfo> hid;
};
DeviceLists EnumerateDevices(const std::string& dev_dir = "/dev");

}  // namespace qs
