#include "core/sim/frame_source.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity = 9.81;

// 0 -> 1 over [0, 1] with zero slope at both ends.
double CosineRamp(double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  return 0.5 - 0.5 * std::cos(kPi * x);
}

double StaircaseHeight(double t_s) {
  constexpr double kLow = 0.5, kStep = 0.25, kDwell = 4.0, kRamp = 1.0;
  constexpr int kLevels = 7;                    // 0.5 .. 2.0 m
  constexpr int kSegments = 2 * (kLevels - 1);  // up 6 steps, down 6 steps
  const double cycle = kSegments * kDwell + kDwell;  // plus a dwell at the bottom
  const double t = std::fmod(t_s, cycle);
  const int seg = static_cast<int>(t / kDwell);
  const double in_seg = t - seg * kDwell;
  // The level held in segment k (k = 0 .. kSegments): 0 1 2 3 4 5 6 5 4 3 2 1 0.
  auto level = [&](int k) { return k <= kLevels - 1 ? k : kSegments - k; };
  const int from = seg == 0 ? 0 : level(seg - 1), to = level(std::min(seg, kSegments));
  return kLow + kStep * (from + (to - from) * CosineRamp(in_seg / kRamp));
}

// A critically damped second-order response: 1 - (1 + t/tau) exp(-t/tau), so that the
// velocity is continuous (a flying craft cannot jump its climb rate).
double SettledFraction(double t_s, double tau_s) {
  if (t_s <= 0.0) return 0.0;
  const double x = t_s / tau_s;
  return 1.0 - (1.0 + x) * std::exp(-x);
}

double StepHeight(double hover_m, double t_s) {
  constexpr double kUp = 3.0, kDown = 13.0, kCycle = 20.0, kTau = 0.3, kSize = 0.5;
  const double t = std::fmod(t_s, kCycle);
  if (t < kUp) {
    // Before the first step: hover; later: the previous cycle's down step, still settling.
    return t_s < kCycle ? hover_m : hover_m + kSize * (1.0 - SettledFraction(t + kCycle - kDown, kTau));
  }
  if (t < kDown) return hover_m + kSize * SettledFraction(t - kUp, kTau);
  return hover_m + kSize * (1.0 - SettledFraction(t - kDown, kTau));
}

// splitmix64: phases from the seed.
std::uint64_t Mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

const std::vector<std::string>& ScenarioNames() {
  static const std::vector<std::string> names{"hover", "staircase", "step", "figure17"};
  return names;
}

double ScenarioHeight(const std::string& scenario, double hover_height_m, double t_s) {
  const double t = std::max(0.0, t_s);
  if (scenario == "hover") return hover_height_m;
  if (scenario == "staircase") return StaircaseHeight(t);
  if (scenario == "step") return StepHeight(hover_height_m, t);
  if (scenario == "figure17") return hover_height_m + 0.1 * std::sin(2.0 * kPi * t / 20.0);
  throw std::invalid_argument("simulation.scenario: expected one of hover, staircase, step, figure17, got '" +
                              scenario + "'");
}

ScriptedFlight::ScriptedFlight(const SimulationConfig& simulation, const RigidTransform& X_BS)
    : scenario_(simulation.scenario), hover_height_m_(simulation.hover_height_m), X_BS_(X_BS) {
  ScenarioHeight(scenario_, hover_height_m_, 0.0);  // validates the name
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
  if (scenario_ == "figure17") {
    // Lemniscate of Gerono-like figure-eight: x = A sin(wt), y = B sin(2wt).
    constexpr double kA = 0.4, kB = 0.2, kPeriod = 20.0;
    const double om = w / kPeriod;
    x += kA * std::sin(om * t);
    y += kB * std::sin(2.0 * om * t);
    vx += kA * om * std::cos(om * t);
    vy += 2.0 * kB * om * std::cos(2.0 * om * t);
    ax = -kA * om * om * std::sin(om * t);
    ay = -4.0 * kB * om * om * std::sin(2.0 * om * t);
  }
  // The tilt a thrust-vectoring craft needs for the horizontal acceleration (small angles):
  // nose down (+pitch about y_B) to accelerate along +x, right side down (-roll) along +y.
  pitch += std::atan(ax / kGravity);
  roll -= std::atan(ay / kGravity);

  const double h = ScenarioHeight(scenario_, hover_height_m_, t);
  const double dt = 1e-3;
  const double vz = (ScenarioHeight(scenario_, hover_height_m_, t + dt) - h) / dt;
  FlightSample s;
  s.X_WB = BodyPoseForRigHeight(X_BS_, x, y, h + dz, roll, pitch, yaw);
  s.v_WB_W = Eigen::Vector3d(vx, vy, vz + 0.005 * w * 0.31 * std::cos(w * 0.31 * t + phase_[2]));
  s.h_setpoint_m = h;
  return s;
}

SimulatedFrameSource::SimulatedFrameSource(const Config& config, RigKind rig, std::unique_ptr<FlightPath> flight)
    : config_(config),
      rig_(rig),
      scene_(Scene::FromConfig(config)),
      sensor_(SensorModel::FromConfig(config.sensor)),
      flight_(std::move(flight)),
      servo_params_(ServoParams::Profile(config.vergence.servo_profile)) {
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

void SimulatedFrameSource::SetFlight(std::unique_ptr<FlightPath> flight) {
  if (flight) flight_ = std::move(flight);
}

std::string SimulatedFrameSource::name() const {
  return "sim:" + config_.simulation.scenario + " (" + RigName(rig_) + ")";
}

std::optional<FramePair> SimulatedFrameSource::Next() {
  const double period_s = frame_period_s();
  const double t_s = static_cast<double>(index_) * period_s;
  const std::int64_t t_ns = static_cast<std::int64_t>(std::llround(t_s * 1e9));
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
    const double cmd[4] = {q1 ? q1->pan_rad : nan, q1 ? q1->tilt_rad : nan, q2 ? q2->pan_rad : nan,
                           q2 ? q2->tilt_rad : nan};
    if (!servos_started_) {
      // Start at rest on the first fixation, as if the heads had been tracking already.
      for (int i = 0; i < 4; ++i) servos_[i] = ServoAt(std::isfinite(cmd[i]) ? cmd[i] : 0.0);
      servos_started_ = true;
    } else {
      for (int i = 0; i < 4; ++i) servos_[i] = StepServo(servos_[i], cmd[i], period_s, servo_params_);
    }
    const HeadAngles truth{{servos_[0].camera_rad, servos_[1].camera_rad}, {servos_[2].camera_rad, servos_[3].camera_rad}};
    const HeadAngles measured{{MeasuredAngle(servos_[0], servo_params_), MeasuredAngle(servos_[1], servo_params_)},
                              {MeasuredAngle(servos_[2], servo_params_), MeasuredAngle(servos_[3], servo_params_)}};
    pair = vergence_->Render(scene_, flight.X_WB, truth, measured, t_ns, seed);
  }
  last_flight_ = flight;
  ++index_;
  return pair;
}

}  // namespace qs
