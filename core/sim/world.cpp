#include "core/sim/world.h"

#include <cmath>
#include <stdexcept>

#include <algorithm>
#include <array>
#include <deque>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "core/control/cascade_controller.h"
#include "core/control/visual_hover.h"
#include "core/pipeline/pipeline.h"
#include "core/sim/ahrs.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/rig_loop.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::uint64_t FrameSeed(std::uint64_t seed, std::int64_t frame, int camera) {
  std::uint64_t x = seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(frame) * 0xBF58476D1CE4E5B9ull +
                    static_cast<std::uint64_t>(camera);
  x ^= x >> 31;
  return x * 0x94D049BB133111EBull;
}

}  // namespace

const char* VisionModeName(VisionMode m) {
  switch (m) {
    case VisionMode::kStereo: return "stereo";
    case VisionMode::kVergence: return "vergence";
    case VisionMode::kFused: return "fused";
    case VisionMode::kTruth: return "truth";
  }
  return "?";
}

bool ParseVisionMode(const std::string& s, VisionMode* m) {
  for (VisionMode v : {VisionMode::kStereo, VisionMode::kVergence, VisionMode::kFused, VisionMode::kTruth})
    if (s == VisionModeName(v)) {
      *m = v;
      return true;
    }
  return false;
}

void WorldOptions::Validate() const {
  ValidateScenario(scenario);
  if (!(std::isfinite(duration_s) && duration_s > 0 && duration_s <= 24 * 3600))
    throw std::invalid_argument("duration: expected a duration in (0, 86400] s");
  if (!(std::isfinite(scenario_period_s) && scenario_period_s >= 0))
    throw std::invalid_argument("scenario_period_s: expected a period >= 0 s (0: the default)");
}

namespace {

// What the flight's pipeline is told: what a calibration of the flown rig would say.
PipelineOptions FlightPipelineOptions(const Config& c, const RealismProfile& realism) {
  PipelineOptions o;
  o.dense_disparity = false;  // display extras: the flight needs neither
  o.poc_surface = false;
  ApplyRealismCalibration(realism, c.vergence.servo_profile, &o);
  return o;
}

// The ideal rig is the plain SimulatedRigs (every earlier flight, bit for bit); any effect on,
// the realistic rig's, with this flight's draw.
SimulatedRigs FlightRigs(const Config& c, const Pipeline& pipeline, const Scene& scene, const RigLoopOptions& options,
                         const RealismProfile& realism, const RealismDraw& draw) {
  if (!realism.AnyOn()) return SimulatedRigs(c, pipeline, scene, options);
  return SimulatedRigs(c, pipeline, scene, options, realism, draw);
}

// The seed of a flight's draw of the fixed errors (calibration, delay, mismatch, flicker phase).
std::uint64_t RealismSeed(std::int64_t seed) { return FrameSeed(static_cast<std::uint64_t>(seed) ^ 0xD7A3ull, -1, 2); }

RigLoopOptions FlightRigOptions(const WorldOptions& o) {
  RigLoopOptions r;
  r.regions = o.render_regions;
  r.whole_frames = o.keep_images;
  return r;
}

constexpr double kGravity = 9.81;

}  // namespace

struct World::Impl {
  // An estimate on its way to the controller (vision latency).
  struct InFlight {
    std::int64_t arrives_ns = 0;
    HeightEstimate height;
    LandmarkOffset offset;
  };

  Config config;
  WorldOptions options;
  QuadModel model;
  CascadeController cascade;
  VisualHoverController hover;
  VisualHoverState hover_state;
  std::unique_ptr<const Scene> own_scene;  // unless a shared one was given
  const Scene& scene;
  RealismProfile realism;    // simulation.realism
  RealismDraw realism_draw;  // this flight's fixed errors (neutral for the ideal rig)
  Pipeline pipeline;
  PipelineState pipeline_state;
  SimulatedRigs rigs;
  SimulatedAhrs ahrs;

  QuadState state;
  std::int64_t t_ns = 0, frame_period_ns = 0, dynamics_dt_ns = 0, end_ns = 0, latency_ns = 0;
  std::int64_t frame_index = 0, frame_count = 0;
  double camera_rate_hz = 30.0;
  std::int64_t FrameTimeNs(std::int64_t k) const {
    return static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / camera_rate_hz));
  }
  std::deque<InFlight> in_flight;
  HeightEstimate flown;   // what the controller has now
  LandmarkOffset offset;
  WorldFrame frame;
  std::vector<std::pair<double, QuadState>> trajectory;
  std::int64_t log_period_ns = 10'000'000, next_log_ns = 0;

  // Faults and their memory: the last frame of each camera (a frozen camera repeats it) and the
  // last attitude sample delivered (an attitude_loss repeats it).
  std::vector<Fault> faults;
  struct CameraMemory {
    cv::Mat image;
    std::int64_t t_ns = 0;
  };
  std::array<std::array<CameraMemory, 2>, 2> last_image;  // [rig][camera]
  AttitudeSample last_attitude;
  bool has_attitude = false;
  double fault_t_s = 0.0;  // the frame's time, for the image hook

  static std::vector<Fault> FaultsOf(const Config& c) {
    try {
      return ParseFaults(c.simulation.faults);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("simulation.faults: ") + e.what());
    }
  }

  void ApplyImageFault(RigKind rig, int camera, FramePair* pair) {
    cv::Mat& image = camera == 0 ? pair->left : pair->right;
    std::int64_t& t_cam = camera == 0 ? pair->t_left_ns : pair->t_right_ns;
    if (t_cam == 0) t_cam = pair->t_ns;
    CameraMemory& memory = last_image[rig == RigKind::kStereo ? 0 : 1][static_cast<std::size_t>(camera)];
    bool frozen = false;
    for (const Fault& f : faults) {
      if (!f.ActiveAt(fault_t_s) || !f.HitsCamera(rig, camera) || !pair->truth) continue;
      const RigidTransform& X_WC = camera == 0 ? pair->truth->X_WCl : pair->truth->X_WCr;
      const CameraIntrinsics& k = rig == RigKind::kStereo ? pipeline.stereo_rig().camera : pipeline.vergence_rig().camera;
      switch (f.kind) {
        case FaultKind::kFrameDrop:
          image = cv::Mat();
          return;
        case FaultKind::kFrameFreeze:
          if (!memory.image.empty()) {
            image = memory.image.clone();  // a copy: a later render into the pair must not reach the memory
            t_cam = memory.t_ns;
            frozen = true;
          }
          break;
        case FaultKind::kCameraDark:
        case FaultKind::kCameraSaturated:
        case FaultKind::kLightingJump:
          ApplyGain(&image, f.magnitude);
          break;
        case FaultKind::kOcclusion: {
          const LandmarkInImage l = ProjectFloorDisk(PinholeCamera(k), X_WC, scene.landmark.center_W, scene.landmark.radius_m);
          if (l.visible && !image.empty())
            cv::circle(image, l.center_px, static_cast<int>(std::ceil(f.magnitude * l.radius_px)), cv::Scalar(105, 110, 112),
                       cv::FILLED, cv::LINE_AA);
          break;
        }
        case FaultKind::kSecondLandmark: {
          // A copy of the landmark's own image, where a second disk on the floor would appear.
          const PinholeCamera cam(k);
          const LandmarkInImage a = ProjectFloorDisk(cam, X_WC, scene.landmark.center_W, scene.landmark.radius_m);
          const LandmarkInImage b = ProjectFloorDisk(
              cam, X_WC, scene.landmark.center_W + Eigen::Vector2d(f.magnitude, 0.0), scene.landmark.radius_m);
          if (!a.visible || !b.visible || image.empty()) break;
          const int half = static_cast<int>(std::ceil(1.15 * a.radius_px)) + 1;
          const cv::Rect bounds(0, 0, image.cols, image.rows);
          const cv::Rect from(static_cast<int>(std::lround(a.center_px.x)) - half,
                              static_cast<int>(std::lround(a.center_px.y)) - half, 2 * half + 1, 2 * half + 1);
          const cv::Rect to(static_cast<int>(std::lround(b.center_px.x)) - half,
                            static_cast<int>(std::lround(b.center_px.y)) - half, 2 * half + 1, 2 * half + 1);
          if ((from & bounds) != from || (to & bounds) != to) break;
          cv::Mat mask(from.size(), CV_8UC1, cv::Scalar(0));
          cv::circle(mask, cv::Point(half, half), static_cast<int>(std::ceil(1.1 * a.radius_px)), cv::Scalar(255), cv::FILLED);
          const cv::Mat patch = image(from).clone();
          patch.copyTo(image(to), mask);
          break;
        }
        default:
          break;
      }
    }
    if (!frozen && !image.empty() && std::any_of(faults.begin(), faults.end(), [](const Fault& f) {
          return f.kind == FaultKind::kFrameFreeze;
        })) {
      memory.image = image.clone();
      memory.t_ns = t_cam;
    }
  }

  HeadFaults HeadFaultsAt(double t_s) const {
    HeadFaults h;
    for (const Fault& f : faults) {
      if (!f.ActiveAt(t_s)) continue;
      const std::size_t i = f.target == FaultTarget::kHead2 ? 1 : 0;
      if (f.kind == FaultKind::kServoStuck) h.pan_stuck[i] = true;
      if (f.kind == FaultKind::kServoSlip) h.pan_slip_rate_rad_s[i] = f.magnitude;
      if (f.kind == FaultKind::kEncoderGlitch) h.pan_encoder_error_rad[i] = f.magnitude;
    }
    return h;
  }

  AttitudeSample AttitudeAt(std::int64_t t) {
    const double t_s = 1e-9 * static_cast<double>(t);
    const bool lost = std::any_of(faults.begin(), faults.end(), [&](const Fault& f) {
      return f.kind == FaultKind::kAttitudeLoss && f.ActiveAt(t_s);
    });
    if (lost && has_attitude) return last_attitude;  // the link repeats the last sample it had
    last_attitude = ahrs.Sample(t);
    has_attitude = true;
    return last_attitude;
  }

  Impl(const Config& c, const QuadParams& p, const WorldOptions& o, const Scene* shared_scene)
      : config(c),
        options(o),
        model(p),
        cascade(p),
        hover(cascade, VisualHoverOptions{}),
        own_scene(shared_scene ? nullptr : std::make_unique<const Scene>(Scene::FromConfig(c))),
        scene(shared_scene ? *shared_scene : *own_scene),
        realism(RealismOfConfig(c)),
        realism_draw(DrawRealism(realism, 1.0 / c.simulation.camera_rate_hz, RealismSeed(c.simulation.seed))),
        pipeline(c, FlightPipelineOptions(c, realism)),
        rigs(FlightRigs(c, pipeline, scene, FlightRigOptions(o), realism, realism_draw)),
        ahrs(AhrsParamsForImu(c.simulation.imu), static_cast<std::uint64_t>(c.simulation.seed) ^ 0xA11CE5ull),
        faults(FaultsOf(c)) {
    options.Validate();
    if (!faults.empty()) rigs.set_image_fault([this](RigKind rig, int camera, FramePair* pair) { ApplyImageFault(rig, camera, pair); });
    const double cam_hz = c.simulation.camera_rate_hz, dyn_hz = c.simulation.dynamics_rate_hz;
    if (!(cam_hz > 0 && cam_hz <= dyn_hz))
      throw std::invalid_argument("simulation.camera_rate_hz: expected a rate in (0, dynamics_rate_hz]");
    frame_period_ns = static_cast<std::int64_t>(std::llround(1e9 / cam_hz));
    dynamics_dt_ns = static_cast<std::int64_t>(std::llround(1e9 / dyn_hz));
    end_ns = static_cast<std::int64_t>(std::llround(options.duration_s * 1e9));
    latency_ns = static_cast<std::int64_t>(std::llround(c.simulation.vision_latency_s * 1e9));
    camera_rate_hz = cam_hz;
    frame_count = static_cast<std::int64_t>(std::ceil(options.duration_s * cam_hz - 1e-6));
    const ScenarioCommand c0 = ScenarioAt(options.scenario, 0.0, options.scenario_period_s, c.simulation.hover_height_m);
    const RigidTransform X_WB = BodyPoseForRigHeight(pipeline.stereo_rig().X_BS, c0.offset_W.x(), c0.offset_W.y(), c0.h_m, 0, 0, 0);
    state = model.HoverState(X_WB.translation(), 0.0);
    rigs.Start(X_WB);
    ahrs.Reset(X_WB.rotation());
  }

  RigidTransform X_WB() const { return RigidTransform(state.q_WB.toRotationMatrix(), state.p_WB); }

  void RunDynamicsUntil(std::int64_t until_ns) {
    const double dt = 1e-9 * static_cast<double>(dynamics_dt_ns);
    while (t_ns < until_ns) {
      while (!in_flight.empty() && in_flight.front().arrives_ns <= t_ns) {
        flown = in_flight.front().height;
        offset = in_flight.front().offset;
        in_flight.pop_front();
      }
      const ScenarioCommand cmd =
          ScenarioAt(options.scenario, 1e-9 * static_cast<double>(t_ns), options.scenario_period_s,
                     config.simulation.hover_height_m);
      // The controller knows what the flight controller's IMU and the vision give it.
      VisualHoverInput in;
      in.height = flown;
      in.offset = offset;
      in.q_WB = ahrs.state().q_WB;
      in.w_WB_B = ahrs.state().w_B_measured;
      const VisualHoverOutput vo = hover.Step(in, cmd.h_m, dt, &hover_state);
      NavState nav;
      nav.q_WB = in.q_WB;
      nav.w_WB_B = in.w_WB_B;
      const ControlOutput co = cascade.AttitudeControl(nav, vo.setpoint, dt, &hover_state.cascade);
      const Eigen::Vector3d v0 = state.v_WB_W;
      model.Step(co.commands, dt, &state);
      t_ns += dynamics_dt_ns;
      // The IMU samples the step: the mean acceleration over it, and the rates at its end.
      const Eigen::Vector3d a_W = (state.v_WB_W - v0) / dt;
      const Eigen::Vector3d f_B = state.q_WB.conjugate() * (a_W + Eigen::Vector3d(0, 0, kGravity));
      ahrs.Step(state.w_WB_B, f_B, dt);
      if (t_ns >= next_log_ns) {
        trajectory.emplace_back(1e-9 * static_cast<double>(t_ns), state);
        next_log_ns += log_period_ns;
      }
    }
  }

  void ProcessFrame() {
    const double t = 1e-9 * static_cast<double>(t_ns);
    const ScenarioCommand cmd = ScenarioAt(options.scenario, t, options.scenario_period_s, config.simulation.hover_height_m);
    const RigidTransform X_WB_now = X_WB();
    frame = WorldFrame{};
    frame.t_ns = t_ns;
    frame.state = state;
    frame.command = cmd;
    frame.attitude = AttitudeAt(t_ns);
    fault_t_s = t;
    frame.active_faults = ActiveFaultsText(faults, t);
    frame.hover_status = hover_state.status;
    if (!faults.empty()) rigs.set_head_faults(HeadFaultsAt(t));
    const std::uint64_t stereo_seed = FrameSeed(config.simulation.seed, frame_index, 0);
    const std::uint64_t vergence_seed = FrameSeed(config.simulation.seed, frame_index, 1);
    const double period_s = 1e-9 * static_cast<double>(frame_period_ns);
    RigLoopFrame f;
    if (realism.AnyOn()) {
      // The realistic rig exposes the right camera (head 2) up to a frame period after the left
      // and reads rows over ~15 ms: it needs the body's pose within the frame, which the world
      // has not integrated yet. Over less than a frame period the craft's velocity changes by
      // a few mm/s (hover accelerations ~0.1 m/s^2), so the pose is extrapolated from the state
      // at the frame time at constant linear and angular velocity.
      const Eigen::Vector3d p_WB = state.p_WB, v_WB_W = state.v_WB_W, w_WB_B = state.w_WB_B;
      const Eigen::Matrix3d R_WB = state.q_WB.toRotationMatrix();
      auto pose_at = [&](double t_s) {
        const double dt = t_s - t;
        const double angle = w_WB_B.norm() * dt;
        const Eigen::Matrix3d R_dt =
            angle == 0.0 ? Eigen::Matrix3d::Identity()
                         : Eigen::AngleAxisd(angle, w_WB_B.normalized()).toRotationMatrix();  // about w in B
        return RigidTransform(R_WB * R_dt, p_WB + v_WB_W * dt);
      };
      f = rigs.StepFlight(pose_at, frame.attitude, t_ns, stereo_seed, vergence_seed, period_s, &pipeline_state);
    } else {
      f = rigs.Step(X_WB_now, frame.attitude, t_ns, stereo_seed, vergence_seed, period_s, &pipeline_state);
    }
    auto stages_ms = [](const std::optional<RigResult>& r) {
      double ms = 0.0;
      if (r) {
        for (const StageLatency& l : r->latencies) ms += l.ms;
      }
      return ms;
    };
    frame.pipeline_ms = std::max(stages_ms(f.stereo), stages_ms(f.vergence)) + f.fusion.ms;
    frame.h_true_m = f.h_true_stereo_m;
    // A source that did not run this frame is invalid under its own name.
    frame.stereo = MakeHeightEstimate(t_ns, HeightSource::kStereo, false, 0, 0, "not estimated");
    frame.vergence = MakeHeightEstimate(t_ns, HeightSource::kVergence, false, 0, 0, "not estimated");
    frame.monocular = MakeHeightEstimate(t_ns, HeightSource::kMonocular, false, 0, 0, "not estimated");
    // The fusion's inputs are the rigs' estimates at the reference (stereo) rig's origin, in
    // the order stereo, vergence, monocular.
    for (const HeightEstimate& e : f.fusion.inputs) {
      if (e.source == HeightSource::kStereo) frame.stereo = e;
      if (e.source == HeightSource::kVergence) frame.vergence = e;
      if (e.source == HeightSource::kMonocular) frame.monocular = e;
    }
    frame.fused = f.fusion.fused;
    frame.fusion_sources = f.fusion.sources;
    frame.fusion_warning = f.fusion.warning;
    for (const std::optional<RigResult>* r : {&f.stereo, &f.vergence}) {
      if (*r) frame.warnings.insert(frame.warnings.end(), (*r)->warnings.begin(), (*r)->warnings.end());
    }
    if (!f.fusion.warning.empty()) frame.warnings.push_back("fusion: " + f.fusion.warning);
    // The landmark's offset from the stereo rig, from stereo or else the vergence rig, through
    // the attitude the AHRS gives.
    const Eigen::Quaterniond q_att(frame.attitude.R_WB);
    const RigidTransform& X_BS_stereo = pipeline.stereo_rig().X_BS;
    auto offset_from = [&](const std::optional<Eigen::Vector3d>& p_SL, const RigidTransform& X_BS, double sigma) {
      const Eigen::Vector3d p = p_SL ? *p_SL : Eigen::Vector3d::Zero();
      const Eigen::Vector3d p_RL_B = X_BS.rotation() * p + X_BS.translation() - X_BS_stereo.translation();
      return OffsetFromBodyFrame(p_RL_B, q_att, t_ns, p_SL.has_value(), std::max(0.002, sigma));
    };
    const LandmarkOffset off_stereo =
        offset_from(f.stereo ? f.stereo->p_SL : std::nullopt, X_BS_stereo, frame.stereo.sigma_m);
    const LandmarkOffset off_verg =
        offset_from(f.vergence ? f.vergence->p_SL : std::nullopt, pipeline.vergence_rig().X_BS, frame.vergence.sigma_m);
    InFlight next;
    next.arrives_ns = t_ns + latency_ns;
    switch (options.vision) {
      case VisionMode::kStereo:
        next.height = frame.stereo;
        next.offset = off_stereo;
        break;
      case VisionMode::kVergence:
        next.height = frame.vergence;
        next.offset = off_verg;
        break;
      case VisionMode::kFused:
        next.height = frame.fused;
        next.offset = off_stereo.valid ? off_stereo : off_verg;
        break;
      case VisionMode::kTruth: {
        // The reference flight: the true rig height and offset, as if vision were perfect.
        next.height = MakeHeightEstimate(t_ns, HeightSource::kFused, true, frame.h_true_m, 0.001, "");
        const Eigen::Vector3d p_WS = (X_WB_now * X_BS_stereo).translation();
        next.offset.t_ns = t_ns;
        next.offset.valid = true;
        next.offset.p_RL_W = -p_WS.head<2>();
        next.offset.sigma_m = 0.001;
        break;
      }
    }
    // The controller drives the rig to the landmark; a commanded offset shifts where that is.
    if (next.offset.valid) next.offset.p_RL_W += cmd.offset_W;
    frame.flown = next.height;
    in_flight.push_back(next);
    if (options.keep_images) {
      frame.stereo_pair = std::move(f.stereo_pair);
      frame.vergence_pair = std::move(f.vergence_pair);
    }
  }
};

World::World(const Config& config, const QuadParams& params, const WorldOptions& options, const Scene* scene)
    : impl_(std::make_unique<Impl>(config, params, options, scene)) {}
World::~World() = default;

bool World::done() const { return impl_->frame_index >= impl_->frame_count; }

const WorldFrame& World::StepFrame() {
  Impl& w = *impl_;
  w.RunDynamicsUntil(w.FrameTimeNs(w.frame_index));
  w.ProcessFrame();
  ++w.frame_index;
  if (done()) w.RunDynamicsUntil(w.end_ns);  // the last frame's interval, to the end
  return w.frame;
}

std::vector<std::pair<double, QuadState>> World::TakeTrajectory() {
  std::vector<std::pair<double, QuadState>> out;
  out.swap(impl_->trajectory);
  return out;
}

double World::time_s() const { return 1e-9 * static_cast<double>(impl_->t_ns); }
const RealismProfile& World::realism() const { return impl_->realism; }
const RealismDraw& World::realism_draw() const { return impl_->realism_draw; }
const QuadParams& World::params() const { return impl_->model.params(); }

namespace {
WorldOptions SourceOptions(const Config& config, VisionMode vision) {
  WorldOptions o;
  o.scenario = config.simulation.scenario;
  o.duration_s = 24 * 3600;
  o.vision = vision;
  o.keep_images = true;  // the station shows the pair the world flew on
  return o;
}
}  // namespace

WorldFrameSource::WorldFrameSource(const Config& config, const QuadParams& params, RigKind rig, VisionMode vision)
    : scenario_(config.simulation.scenario),
      rig_(rig),
      vision_(vision),
      period_s_(1.0 / config.simulation.camera_rate_hz),
      world_(config, params, SourceOptions(config, vision)) {
  if (world_.realism().calibration.on) {
    calibrated_rig_ = config.MakeStereoRig();
    uncertainty_ = world_.realism().StereoUncertainty();
  }
}

std::string WorldFrameSource::name() const {
  std::string n = std::string("sim:") + scenario_ + " (" + RigName(rig_) + "), dynamics on " + VisionModeName(vision_);
  if (world_.realism().AnyOn()) n += ", rig " + world_.realism().Name();
  return n;
}

VehicleSample VehicleSampleOf(const WorldFrame& f, VisionMode vision) {
  VehicleSample v;
  v.p_WB = f.state.p_WB;
  v.v_WB_W = f.state.v_WB_W;
  v.q_WB = f.state.q_WB;
  v.w_WB_B = f.state.w_WB_B;
  v.rotor_speed_radps.assign(f.state.rotor_speed_radps.data(), f.state.rotor_speed_radps.data() + f.state.rotor_speed_radps.size());
  v.command_h_m = f.command.h_m;
  v.command_offset_W = f.command.offset_W;
  v.flown_source = VisionModeName(vision);
  v.flown_valid = f.flown.valid;
  v.flown_h_m = f.flown.h_m;
  v.flown_sigma_m = f.flown.sigma_m;
  v.active_faults = f.active_faults;
  v.hover_status = VisualHoverStatusName(f.hover_status);
  return v;
}

std::optional<FramePair> WorldFrameSource::Next() {
  if (world_.done()) return std::nullopt;
  last_ = world_.StepFrame();
  has_frame_ = true;
  world_.TakeTrajectory();  // the station does not keep the 100 Hz log
  FramePair pair = rig_ == RigKind::kStereo ? last_.stereo_pair : last_.vergence_pair;
  pair.vehicle = VehicleSampleOf(last_, vision_);
  return pair;
}

}  // namespace qs
