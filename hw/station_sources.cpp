#include "hw/station_sources.h"

#include "core/hw/heads_source.h"
#include "core/hw/hw_sources.h"
#include "core/hw/pantilt_probe.h"
#include "core/record/replay_source.h"
#include "core/sim/sim_sources.h"
#include "core/sim/simulated_heads.h"
#include "hw/hidapi_transport.h"
#include "hw/v4l2_devices.h"

namespace qs {

void RegisterStationSources(SourceRegistry* registry, const std::string& assets_dir) {
  RegisterSimulatedSources(registry, assets_dir);
  RegisterReplaySource(registry);
  RegisterLiveSources(registry);
}

void RegisterLiveSources(SourceRegistry* registry) {
  RegisterHardwareSources(registry);
  // After the simulated sources: this replaces their "heads" with one that also opens real
  // controllers.
  HeadsHooks hooks = SimulatedHeadsHooks();
  hooks.hid = MakeHidapiConnector;
  RegisterHeadsSource(registry, hooks);
}

DeviceLists EnumerateDevices(const std::string& dev_dir) {
  DeviceLists lists;
  lists.cameras = ListCameras(dev_dir);
  lists.hid = ListHidDevices(HidFilter{}, [](HidTransport& t) { return ProbePanTiltProtocol(t); });
  return lists;
}

}  // namespace qs
