// Frame sources: where the pipeline's FramePairs come from (DESIGN.md, The pipeline). One
// interface for the simulated source (this file), and later live cameras and replay.
//
// SimulatedFrameSource plays the config's scenario (simulation.scenario: hover | staircase | step |
// figure17) with either rig, at simulation.camera_rate_hz: each Next() advances source time by one
// camera period, asks its FlightPath where the craft is, and renders the pair with ground truth.
// With the vergence rig the heads fixate the landmark through the servo model of
// vergence.servo_profile (core/sim/servo.h): the command is the exact fixation angle, the cameras
// sit where the servos got to, and the message carries the encoder readings.
//
// The flight is a FlightPath: today a kinematic script (ScriptedFlight, a smooth height profile
// per scenario plus small deterministic hover perturbations). The closed-loop dynamics world
// replaces it by implementing FlightPath (Advance steps the world up to t_s).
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
#include <vector>

#include "core/io/config.h"
#include "core/sim/frame_pair.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/scene.h"
#include "core/sim/servo.h"

namespace qs {

// The producer interface the ground station and the CLI loop over.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // "sim:hover (stereo)", "replay:<file>", ...
  virtual std::string name() const = 0;
  virtual RigKind rig() const = 0;
  // Nominal time between frames (s).
  virtual double frame_period_s() const = 0;
  // The next pair; nullopt at the end of a finite stream (a simulated source never ends).
  virtual std::optional<FramePair> Next() = 0;
};

// Where the craft is: the body state at a source time.
struct FlightSample {
  RigidTransform X_WB;                                // body pose
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();  // body velocity in W (m/s), for motion blur
  double h_setpoint_m = 0.0;                          // the scenario's commanded rig height (m)
};

// The swappable flight: a kinematic script today, the dynamics world later.
class FlightPath {
 public:
  virtual ~FlightPath() = default;
  virtual std::string name() const = 0;
  // State at t_s >= 0 (s since the first frame). Calls come with non-decreasing t_s, so a
  // simulated world may step itself forward to t_s.
  virtual FlightSample Advance(double t_s) = 0;
};

// The scenario names simulation.scenario accepts, in the order the UI lists them.
const std::vector<std::string>& ScenarioNames();

// The commanded rig height (m) of a scenario at t_s:
//   hover      hover_height_m
//   staircase  0.5 m up to 2.0 m in 0.25 m steps every 4 s, then back down (52 s cycle),
//              each step a 1 s cosine ramp
//   step       hover_height_m, +0.5 m at 3 s, back at 13 s (20 s cycle), each a critically
//              damped response 1 - (1 + t/tau) exp(-t/tau) with tau 0.3 s (continuous climb rate)
//   figure17   hover_height_m + 0.1 m sin(2 pi t / 20 s): the paper's flight test (Figure 17)
//              flies a horizontal figure-eight over the landmark at about constant height
// Throws std::invalid_argument for an unknown scenario.
double ScenarioHeight(const std::string& scenario, double hover_height_m, double t_s);

// The kinematic script: ScenarioHeight for the rig height, the scenario's horizontal path
// (figure17: a 0.4 m x 0.2 m figure-eight, 20 s per loop; otherwise near the landmark) and small
// hover perturbations (x, y +-2 cm, z +-5 mm, roll and pitch +-1 deg plus the tilt that the
// horizontal acceleration asks for, yaw +-2 deg) as sums of sines whose phases come from the seed.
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

  // Replaces the flight before the first frame (e.g. with a world that shares scene()).
  void SetFlight(std::unique_ptr<FlightPath> flight);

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
  ServoParams servo_params_;
  ServoState servos_[4];  // pan 1, tilt 1, pan 2, tilt 2
  bool servos_started_ = false;
  std::int64_t index_ = 0;
  std::optional<FlightSample> last_flight_;
};

}  // namespace qs
