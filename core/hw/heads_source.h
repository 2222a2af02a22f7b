// HeadsSource: the vergence rig live (issue 17): a camera pair on the two pan-tilt heads of the
// HID controller (pantilt_device.h), as one FrameSource.
//
//   Next()        the wrapped camera pair's next pair, with rig = kVergence and `measured` = the
//                 head encoders interpolated to the pair's exposure time (PanTiltDevice::
//                 EncoderAt at t_ns). While the controller is away, or no encoder sample is near
//                 enough, the pair carries no `measured`: the pipeline's vergence estimate is then
//                 absent with a warning ("the pair carries no head angles"), never a stale angle.
//   OnSnapshot()  the visual servo (StepPanTiltTracking, control/pantilt_tracking.h) of each head
//                 on the snapshot's tracks and measured angles; the commands go to the device
//                 (latest wins, never blocking). Without measured angles the heads hold; when
//                 they come back the servo starts again from them.
//   device_status()  the wrapped source's devices (when it is a DeviceReporter), then the
//                 controller's, with the last pair's encoder gap.
//   SetControl(<controller's name>, "torque", 0|1); anything else goes to the wrapped source.
//
// Registration (kind "heads", argument grammar spec_options.h):
//   heads:hid=sim                      the whole rig simulated (core/sim: SimulatedHeadsHooks)
//   heads:hid=sim;cameras=SPEC         the simulated controller, cameras from the registry
//   heads:hid=/dev/hidraw3;cameras=/dev/video0,/dev/video2;calib=stereo.yml
//   heads:serial=1234;cameras=videos:l.avi,r.avi
// cameras=: a full source specification when it holds ':', else the devices of the kind
// "cameras"; every option the heads kind does not know is passed on to it. Options of the heads
// kind: hid, serial, cameras, vid, pid, usage_page, usage (hex or decimal, for the app's hidapi
// connector), profile (the simulated servo model), servo_wait_ms.
//
// Units: rad, ns, s. Threads: one thread at a time (the runner's loop), as every FrameSource;
// the device runs its own threads. Throws: the constructor std::invalid_argument for a null
// camera source or device; Next() what the wrapped source throws (FrameTimeout included).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/control/pantilt_tracking.h"
#include "core/frames/frame_source.h"
#include "core/hw/hid_transport.h"
#include "core/hw/pantilt_device.h"
#include "core/hw/spec_options.h"
#include "core/pipeline/devices.h"
#include "core/pipeline/source_registry.h"

namespace qs {

struct HeadsSourceOptions {
  PanTiltTrackingParams tracking;
  // Threaded device: how long Next() waits for an encoder sample at or after the exposure, so
  // that the reading is interpolated rather than held (s).
  double encoder_wait_s = 0.03;
};

class HeadsSource : public FrameSource, public DeviceReporter, public RigFeedback {
 public:
  // rig: the vergence rig's geometry the servo steers (the pipeline's). The device may be
  // threaded or not; a non-threaded one is pumped by Next().
  HeadsSource(std::unique_ptr<FrameSource> cameras, std::shared_ptr<PanTiltDevice> device,
              const VergenceRig& rig, bool pump_device, const HeadsSourceOptions& options = {});

  std::string name() const override;
  RigKind rig() const override { return RigKind::kVergence; }
  double frame_period_s() const override { return cameras_->frame_period_s(); }
  double pacing_period_s() const override { return cameras_->pacing_period_s(); }
  std::optional<FramePair> Next() override;

  std::vector<DeviceStatus> device_status() const override;
  std::string SetControl(const std::string& device, const std::string& control,
                         double value) override;
  void OnSnapshot(const PipelineSnapshot& snapshot) override;

  PanTiltDevice& device() { return *device_; }
  const PanTiltTrackingState& tracking(int head) const { return head == 1 ? p1_ : p2_; }  // 1 or 2
  FrameSource& cameras() { return *cameras_; }

 private:
  std::unique_ptr<FrameSource> cameras_;
  std::shared_ptr<PanTiltDevice> device_;
  VergenceRig rig_;
  bool pump_;
  HeadsSourceOptions options_;
  PanTiltTrackingState p1_, p2_;
  bool servo_started_ = false;
  std::optional<std::int64_t> last_t_ns_;
  double last_gap_ms_ = 0.0;
};

// What the "heads" kind needs from the layers above core/hw.
struct HeadsHooks {
  // hid=PATH or serial=S: the app's hidapi connector (hw/hidapi_transport.h); empty: such a
  // specification is refused with "no HID support in this program".
  std::function<std::unique_ptr<HidConnector>(const SpecOptions&)> hid;
  // hid=sim with cameras=: the simulated controller (real time) and its connector.
  std::function<std::unique_ptr<HidConnector>(const SpecOptions&, const Config&)> sim_connector;
  // hid=sim alone: the whole simulated rig (controller and head cameras), as a HeadsSource.
  std::function<std::unique_ptr<FrameSource>(const SpecOptions&, const Config&)> sim_rig;
};

// Registers (replaces) the kind "heads". registry must outlive the sources it makes (the camera
// sources of cameras= are made through it).
void RegisterHeadsSource(SourceRegistry* registry, HeadsHooks hooks);

// The option keys of the heads kind (the rest is passed to cameras=).
const std::vector<std::string>& HeadsOptionKeys();

}  // namespace qs
