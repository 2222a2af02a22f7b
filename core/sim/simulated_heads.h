// The vergence rig's head cameras over the simulated pan-tilt controller (simulated_pantilt.h):
// the "heads:hid=sim" source, a fully simulated live rig that goes through the same protocol,
// device client and HeadsSource (core/hw/heads_source.h) as the real one.
//
// SimulatedHeadCameras renders the two head cameras at the controller's true joint angles
// (after the servo model's backlash) over the config's scene, with the craft flying the
// kinematic script (ScriptedFlight) of the config's scenario. A manual-clock controller is
// advanced by one camera period per Next() (tests: deterministic); a real-time one is read at
// the steady clock's now, and the source paces at the camera rate. The pair's `measured` is left
// empty: the HeadsSource fills it from the device, as it does for real cameras. The truth
// (true head angles, poses, height) rides along for scoring and display only.
//
// Units: s, m, rad; t_ns: the controller's now_ns() (manual: from 0; real time: steady_clock ns).
// Threads: one at a time (a FrameSource). Throws std::invalid_argument for a bad config.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "core/config/config.h"
#include "core/frames/frame_source.h"
#include "core/hw/heads_source.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/scene.h"
#include "core/sim/simulated_pantilt.h"
#include "core/sim/simulated_source.h"

namespace qs {

class SimulatedHeadCameras : public FrameSource {
 public:
  SimulatedHeadCameras(const Config& config, std::shared_ptr<SimulatedPanTilt> controller);

  std::string name() const override { return "sim head cameras"; }
  RigKind rig() const override { return RigKind::kVergence; }
  double frame_period_s() const override { return 1.0 / config_.simulation.camera_rate_hz; }
  std::optional<FramePair> Next() override;

  const Scene& scene() const { return scene_; }
  const VergenceRig& rig_geometry() const { return sim_.rig(); }
  // The body pose at source time t_s (s since the first frame).
  RigidTransform BodyPose(double t_s) const { return flight_.At(t_s).X_WB; }
  // The joint angles that fixate the landmark from the pose at t_s (a controller's power-up pose).
  HeadAngles FixationAt(double t_s) const;

 private:
  Config config_;
  std::shared_ptr<SimulatedPanTilt> controller_;
  Scene scene_;
  VergencePairSimulator sim_;
  ScriptedFlight flight_;
  std::optional<std::int64_t> t0_ns_;
  std::int64_t index_ = 0;
};

// The "heads" kind's simulator hooks: hid=sim (optionally profile=14bit|ax12|ideal, default the
// config's vergence.servo_profile) as a real-time controller, alone or with cameras=.
HeadsHooks SimulatedHeadsHooks();

// The whole simulated rig: a real-time controller powered up fixating the landmark, a threaded
// device client, the head cameras. profile "": the config's.
std::unique_ptr<HeadsSource> MakeSimulatedHeadsRig(const Config& config,
                                                   const std::string& profile = "");

}  // namespace qs
