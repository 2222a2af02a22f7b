#include "core/sim/simulated_source.h"

#include "core/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity = 9.81;

// splitmix64: phases from the seed.
std::uint64_t Mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

ScriptedFlight::ScriptedFlight(const SimulationConfig& simulation, const RigidTransform& X_BS)
    : scenario_(simulation.scenario), hover_height_m_(simulation.hover_height_m), X_BS_(X_BS) {
  ValidateScenario(scenario_);
  std::uint64_t z = static_cast<std::uint64_t>(simulation.seed);
  for (double& p : phase_) {
    z = Mix(z);
    p = 2.0 * kPi * static_cast<double>(z >> 11) / 9007199254740992.0;
  }
}

FlightSample ScriptedFlight::At(double t_s) const {
  const double t = std::max(0.0, t_s);
  const double w = 2.0 * kPi;
  // Hover perturbations: incommensurate slow sines, a few cm and about a degree.
  double x = 0.02 * std::sin(w * 0.13 * t + phase_[0]);
  double y = 0.02 * std::sin(w * 0.17 * t + phase_[1]);
  double vx = 0.02 * w * 0.13 * std::cos(w * 0.13 * t + phase_[0]);
  double vy = 0.02 * w * 0.17 * std::cos(w * 0.17 * t + phase_[1]);
  double ax = 0.0, ay = 0.0;
  const double dz = 0.005 * std::sin(w * 0.31 * t + phase_[2]);
  double roll = (1.0 * kPi / 180.0) * std::sin(w * 0.37 * t + phase_[3]);
  double pitch = (1.0 * kPi / 180.0) * std::sin(w * 0.29 * t + phase_[4]);
  const double yaw = (2.0 * kPi / 180.0) * std::sin(w * 0.05 * t + phase_[5]);
  // The scenario's commanded offset (the figure-eight), its velocity and acceleration by
  // central differences.
  const double h_diff = 1e-3;
  auto offset = [&](double tt) { return ScenarioAt(scenario_, tt, kDefaultScenarioPeriodS, hover_height_m_).offset_W; };
  const Eigen::Vector2d o0 = offset(t), op = offset(t + h_diff), om = offset(std::max(0.0, t - h_diff));
  x += o0.x();
  y += o0.y();
  vx += (op.x() - om.x()) / (2 * h_diff);
  vy += (op.y() - om.y()) / (2 * h_diff);
  ax = (op.x() - 2 * o0.x() + om.x()) / (h_diff * h_diff);
  ay = (op.y() - 2 * o0.y() + om.y()) / (h_diff * h_diff);
  // The tilt a thrust-vectoring craft needs for the horizontal acceleration (small angles):
  // nose down (+pitch about y_B) to accelerate along +x, right side down (-roll) along +y.
  pitch += std::atan(ax / kGravity);
  roll -= std::atan(ay / kGravity);

  const double h = ScenarioSmoothHeight(scenario_, t, kDefaultScenarioPeriodS, hover_height_m_);
  const double h_diff_z = 1e-3;
  const double vz = (ScenarioSmoothHeight(scenario_, t + h_diff_z, kDefaultScenarioPeriodS, hover_height_m_) - h) / h_diff_z;
  FlightSample s;
  s.X_WB = BodyPoseForRigHeight(X_BS_, x, y, h + dz, roll, pitch, yaw);
  s.v_WB_W = Eigen::Vector3d(vx, vy, vz + 0.005 * w * 0.31 * std::cos(w * 0.31 * t + phase_[2]));
  s.h_setpoint_m = ScenarioAt(scenario_, t, kDefaultScenarioPeriodS, hover_height_m_).h_m;
  return s;
}

SimulatedFrameSource::SimulatedFrameSource(const Config& config, RigKind rig, std::unique_ptr<FlightPath> flight)
    : config_(config),
      rig_(rig),
      scene_(Scene::FromConfig(config)),
      sensor_(SensorModel::FromConfig(config.sensor)),
      flight_(std::move(flight)),
      servos_(HeadServos::FromProfile(config.vergence.servo_profile)),
      imu_(AhrsParamsForImu(config.simulation.imu), static_cast<std::uint64_t>(config.simulation.seed) ^ 0xA11CE5ull) {
  if (!(config_.simulation.camera_rate_hz > 0.0) || !std::isfinite(config_.simulation.camera_rate_hz)) {
    throw std::invalid_argument("simulation.camera_rate_hz: expected a rate > 0 Hz");
  }
  if (rig_ == RigKind::kStereo) {
    stereo_.emplace(config_.MakeStereoRig(), sensor_);
  } else {
    vergence_.emplace(config_.MakeVergenceRig(), sensor_);
  }
  if (!flight_) {
    const RigidTransform X_BS = stereo_ ? stereo_->rig().X_BS : vergence_->rig().X_BS;
    flight_ = std::make_unique<ScriptedFlight>(config_.simulation, X_BS);
  }
}

SimulatedFrameSource::~SimulatedFrameSource() = default;

std::string SimulatedFrameSource::name() const {
  return "sim:" + config_.simulation.scenario + " (" + RigName(rig_) + "), kinematic";
}

std::optional<FramePair> SimulatedFrameSource::Next() {
  const double period_s = frame_period_s();
  const double t_s = static_cast<double>(index_) * period_s;
  const std::int64_t t_ns = static_cast<std::int64_t>(std::llround(t_s * 1e9));
  // The AHRS along the flight at its IMU rate, from the first frame (where it boots on the
  // truth, as on the ground).
  if (index_ == 0) imu_.Reset(t_ns, flight_->Advance(0.0).X_WB);
  imu_.AdvanceTo(t_ns, [&](std::int64_t t) { return flight_->Advance(1e-9 * static_cast<double>(t)).X_WB; });
  const FlightSample flight = flight_->Advance(t_s);
  const std::uint64_t seed = ImageSeed(static_cast<std::uint64_t>(config_.simulation.seed), 1000 + static_cast<int>(index_ % 1000000));

  FramePair pair;
  if (stereo_) {
    CameraMotion motion;
    motion.v_WC_W = flight.v_WB_W;
    pair = stereo_->Render(scene_, flight.X_WB, t_ns, seed, config_.sensor.motion_blur ? &motion : nullptr);
  } else {
    const VergenceRig& rig = vergence_->rig();
    const Eigen::Vector3d c_W(scene_.landmark.center_W.x(), scene_.landmark.center_W.y(), 0.0);
    const Eigen::Vector3d p_SQ = (flight.X_WB * rig.X_BS).inverse() * c_W;
    const std::optional<JointAngles> q1 = rig.head1.FixationAngles(p_SQ), q2 = rig.head2.FixationAngles(p_SQ);
    // A head that cannot fixate holds its last command (NaN holds, see StepServo).
    const double nan = std::nan("");
    const HeadAngles command{{q1 ? q1->pan_rad : nan, q1 ? q1->tilt_rad : nan},
                             {q2 ? q2->pan_rad : nan, q2 ? q2->tilt_rad : nan}};
    if (index_ == 0) {
      // Start at rest on the first fixation, as if the heads had been tracking already.
      heads_ = ServoHeadsAt({q1 ? *q1 : JointAngles{}, q2 ? *q2 : JointAngles{}});
    } else {
      heads_ = StepServoHeads(heads_, command, period_s, servos_);
    }
    pair = vergence_->Render(scene_, flight.X_WB, TrueHeadAngles(heads_), MeasuredHeadAngles(heads_, servos_), t_ns, seed);
  }
  pair.attitude = imu_.Sample();
  last_flight_ = flight;
  ++index_;
  return pair;
}

}  // namespace qs
