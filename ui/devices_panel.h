// DevicesPanel: the ground station's live devices (issue 17). Three parts:
//   Found     the cameras and HID devices on this machine (DescribeCamera / DescribeHid), from
//             the app's enumeration callback, run once at start and on "Scan" (never per frame:
//             enumerating opens the devices), on a worker thread so the window stays live; a
//             "simulated controller" entry is always there.
//   Source    the choices (stereo pair or heads; cameras, video files, a side-by-side video or an
//             image folder; left/right camera, size, rate, FOURCC (MJPG by default), skew limit,
//             calibration file, controller) composed by ComposeSourceSpec (ui/device_choices.h)
//             into the spec that Connect sets; Disconnect goes back to the simulated source.
//   Status    RunnerStatus::devices: connected or lost, SIMULATED, frames per second, dropped,
//             rejected pairs, skew (last, max), reconnects, the last error; a pan-tilt
//             controller's joint angles and targets (deg) and faults; the details; why the
//             source is waiting; camera exposure and gain, controller torque (sent through
//             StationRunner::SetDeviceControl) and the answer (RunnerStatus::control_result).
// Owns only its choices, text fields and the last scan; Draw() returns what the operator asked
// for and the owner passes it to the runner. UI thread only (the enumeration callback runs on
// the panel's worker: it must not touch UI state).
#pragma once

#include <functional>
#include <future>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/hw/device_info.h"
#include "core/pipeline/station_runner.h"
#include "ui/device_choices.h"

namespace qs::ui {

struct DeviceLists {
  std::vector<CameraInfo> cameras;
  std::vector<HidDeviceInfo> hid;
  std::string error;  // the enumeration itself failed ("" none)
};
// The app's enumeration (hw/: ListCameras, ListHidDevices). Empty function: nothing to find.
using EnumerateDevices = std::function<DeviceLists()>;

struct DeviceControl {
  std::string device;   // DeviceStatus::name
  std::string control;  // "exposure", "gain", "torque"
  double value = 0.0;
};

struct DevicesCommand {
  std::optional<SourceSpec> connect;  // set this source
  bool disconnect = false;            // back to the default simulated source
  std::optional<DeviceControl> control;
  bool open_wizard = false;           // the calibration wizard
};

class DevicesPanel {
 public:
  explicit DevicesPanel(EnumerateDevices enumerate);
  ~DevicesPanel();  // waits for a scan in progress

  // Draws into the current window.
  DevicesCommand Draw(const RunnerStatus& runner);
  // Starts an enumeration unless one runs (the constructor starts the first).
  void Scan();
  bool scanning() const { return scan_.valid(); }
  const DeviceLists& lists() const { return lists_; }
  const DeviceChoices& choices() const { return choices_; }
  // Shows these choices (the source the app started with: ChoicesFromSpec).
  void SetChoices(const DeviceChoices& choices) { choices_ = choices; }

 private:
  void PollScan();
  void DrawFound();
  void DrawChoices(DevicesCommand* cmd, const RunnerStatus& runner);
  void DrawDevice(const DeviceStatus& d, DevicesCommand* cmd);
  // A path field with a combo of the capture cameras found beside it.
  void CameraField(const char* label, std::string* value);

  EnumerateDevices enumerate_;
  std::future<DeviceLists> scan_;
  DeviceLists lists_;
  int scans_ = 0;
  DeviceChoices choices_;
  std::string compose_error_;
  std::map<std::string, float> exposure_, gain_;  // per device: the sliders' values
};

}  // namespace qs::ui
