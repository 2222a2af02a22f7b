// SimulatedFrameSource: the kinematic simulated source. It plays the config's scenario
// (scenario.h) with either rig at simulation.camera_rate_hz: each Next() advances source time by
// one camera period, asks its FlightPath where the craft is, and renders the pair with ground
// truth. The pair carries what a real rig delivers: the images with their exposure times, the
// attitude of a simulated AHRS fed by the flight's own motion (ahrs.h), and with the vergence rig
// the encoder readings. Its heads are pointed at the landmark by the script through the servo
// model of vergence.servo_profile (1 ms sub-steps, as the world's): a kinematic stand-in, not a
// visual servo.
//
// The ground station flies the closed-loop world instead (WorldFrameSource in world.h); this
// source is its fallback when no parameter set loads, and a fixture for tests that need a
// flight without dynamics.
//
// Units: s, m, rad; t_ns nanoseconds of source time from 0 at the first frame. Frames as in
// DESIGN.md. Deterministic: a config (its seed) gives the same frames, byte for byte.
// Threads: a source is used by one thread at a time (the pipeline's).
// Throws: the constructors throw std::invalid_argument (bad scenario, rig, sensor or scene);
// Next() throws std::invalid_argument only if the flight takes a camera to or below the floor.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/config/config.h"
#include "core/frames/frame_pair.h"
#include "core/frames/frame_source.h"
#include "core/sim/ahrs.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/scene.h"
#include "core/sim/servo_heads.h"

namespace qs {

// Where the craft is: the body state at a source time.
struct FlightSample {
  RigidTransform X_WB;                                // body pose
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();  // body velocity in W (m/s), for motion blur
  double h_setpoint_m = 0.0;                          // the scenario's commanded rig height (m)
};

// The swappable flight of the kinematic source.
class FlightPath {
 public:
  virtual ~FlightPath() = default;
  virtual std::string name() const = 0;
  // State at t_s >= 0 (s since the first frame). Calls come with non-decreasing t_s.
  virtual FlightSample Advance(double t_s) = 0;
};

// The kinematic script: the scenario's commanded rig height and horizontal offset (ScenarioAt
// over the default period), plus small hover perturbations (x, y +-2 cm, z +-5 mm, roll and
// pitch +-1 deg plus the tilt that the horizontal acceleration asks for, yaw +-2 deg) as sums of
// sines whose phases come from the seed.
class ScriptedFlight : public FlightPath {
 public:
  // X_BS: the rig on the body, so that the rig's (not the body's) height follows the script.
  ScriptedFlight(const SimulationConfig& simulation, const RigidTransform& X_BS);  // throws on a bad scenario

  std::string name() const override { return "scripted:" + scenario_; }
  FlightSample Advance(double t_s) override { return At(t_s); }
  FlightSample At(double t_s) const;  // pure: the same t_s gives the same sample

 private:
  std::string scenario_;
  double hover_height_m_;
  RigidTransform X_BS_;
  double phase_[6];  // of the perturbations x, y, z, roll, pitch, yaw (rad)
};

class SimulatedFrameSource : public FrameSource {
 public:
  // flight: nullptr for the config's ScriptedFlight.
  SimulatedFrameSource(const Config& config, RigKind rig, std::unique_ptr<FlightPath> flight = nullptr);
  ~SimulatedFrameSource() override;

  std::string name() const override;
  RigKind rig() const override { return rig_; }
  double frame_period_s() const override { return 1.0 / config_.simulation.camera_rate_hz; }
  std::optional<FramePair> Next() override;

  std::int64_t frames_emitted() const { return index_; }
  // The flight at the last emitted frame (nullopt before the first).
  const std::optional<FlightSample>& last_flight() const { return last_flight_; }
  const Config& config() const { return config_; }
  const Scene& scene() const { return scene_; }

 private:
  Config config_;
  RigKind rig_;
  Scene scene_;
  SensorModel sensor_;
  std::unique_ptr<FlightPath> flight_;
  std::optional<StereoPairSimulator> stereo_;
  std::optional<VergencePairSimulator> vergence_;
  HeadServos servos_;
  ServoHeadsState heads_;
  KinematicImu imu_;
  std::int64_t index_ = 0;
  std::optional<FlightSample> last_flight_;
};

}  // namespace qs
