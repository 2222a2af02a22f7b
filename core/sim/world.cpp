#include "core/sim/world.h"

#include <cmath>
#include <stdexcept>
#include <thread>

#include "core/control/cascade_controller.h"
#include "core/control/visual_hover.h"
#include "core/estimation/fusion.h"
#include "core/estimation/monocular.h"
#include "core/estimation/stereo_height.h"
#include "core/sim/hover_sweep.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/region_tracking.h"
#include "core/vision/tracker.h"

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
  if (scenario != "hover" && scenario != "staircase" && scenario != "step" && scenario != "figure17")
    throw std::invalid_argument("scenario: expected hover, staircase, step or figure17, got '" + scenario + "'");
  if (!(std::isfinite(duration_s) && duration_s > 0 && duration_s <= 24 * 3600))
    throw std::invalid_argument("duration: expected a duration in (0, 86400] s");
  if (!(std::isfinite(scenario_period_s) && scenario_period_s >= 0))
    throw std::invalid_argument("scenario_period_s: expected a period >= 0 s (0: the duration)");
}

ScenarioCommand ScenarioAt(const std::string& scenario, double t, double timeline_s, double hover_height_m) {
  ScenarioCommand c;
  c.h_m = hover_height_m;
  const double t_rep = timeline_s > 0 ? std::fmod(std::max(0.0, t), timeline_s) : t;
  if (scenario == "staircase") {
    const double dwell = std::max(2.0, timeline_s / 9.0);
    const int k = std::min(8, static_cast<int>(std::floor(t_rep / dwell)));
    c.h_m = 0.5 + 0.5 * k;
  } else if (scenario == "step") {
    if (t_rep >= timeline_s / 3.0) c.h_m = hover_height_m + 0.5;
  } else if (scenario == "figure17") {
    // A figure eight (lemniscate of Gerono) around the landmark, starting over it; the first
    // 2 s hold still so the loops start from a settled hover.
    const double s = std::max(0.0, t - 2.0) * 2 * kPi / 20.0;
    c.offset_W = Eigen::Vector2d(0.4 * std::sin(s), 0.2 * std::sin(s) * std::cos(s));
  }
  return c;
}

struct World::Impl {
  Config config;
  WorldOptions options;
  QuadModel model;
  CascadeController cascade;
  VisualHoverController hover;
  VisualHoverState hover_state;
  std::unique_ptr<const Scene> own_scene;  // unless a shared one was given
  const Scene& scene;
  StereoRig srig;
  StereoPairSimulator ssim;
  StereoHeightEstimator stereo;
  MonocularHeightEstimator mono;
  LandmarkTracker tracker;
  VergenceHeadsLoop heads;
  TrackerState sl, sr;
  HeightFusionState fusion;
  HeightFusionParams fusion_params;

  QuadState state;
  RotorCommands last_commands;
  std::int64_t t_ns = 0, frame_period_ns = 0, dynamics_dt_ns = 0, end_ns = 0;
  std::int64_t frame_index = 0, frame_count = 0;
  double camera_rate_hz = 30.0;
  std::int64_t FrameTimeNs(std::int64_t k) const {
    return static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / camera_rate_hz));
  }
  HeightEstimate flown;
  LandmarkOffset offset;
  WorldFrame frame;
  std::vector<std::pair<double, QuadState>> trajectory;
  std::int64_t log_period_ns = 10'000'000, next_log_ns = 0;

  Impl(const Config& c, const QuadParams& p, const WorldOptions& o, const Scene* shared_scene)
      : config(c),
        options(o),
        model(p),
        cascade(p),
        hover(cascade, [] {
          VisualHoverOptions vo;
          return vo;
        }()),
        own_scene(shared_scene ? nullptr : std::make_unique<const Scene>(Scene::FromConfig(c))),
        scene(shared_scene ? *shared_scene : *own_scene),
        srig(c.MakeStereoRig()),
        ssim(srig, SensorModel::FromConfig(c.sensor)),
        stereo(srig, [&] {
          StereoHeightOptions so;
          so.landmark_radius_m = c.landmark.radius_m;
          return so;
        }()),
        mono(srig.camera, [&] {
          MonocularHeightOptions mo;
          mo.landmark_radius_m = c.landmark.radius_m;
          return mo;
        }()),
        tracker(c.hsv),
        heads(c, c.vergence.servo_profile, VergenceMethod::kRefined) {
    options.Validate();
    ssim.set_disk_truth(options.keep_images);  // the flight is scored on the height truth only
    heads.set_render_regions(options.render_regions);
    const double cam_hz = c.simulation.camera_rate_hz, dyn_hz = c.simulation.dynamics_rate_hz;
    if (!(cam_hz > 0 && cam_hz <= dyn_hz))
      throw std::invalid_argument("simulation.camera_rate_hz: expected a rate in (0, dynamics_rate_hz]");
    frame_period_ns = static_cast<std::int64_t>(std::llround(1e9 / cam_hz));
    dynamics_dt_ns = static_cast<std::int64_t>(std::llround(1e9 / dyn_hz));
    end_ns = static_cast<std::int64_t>(std::llround(options.duration_s * 1e9));
    camera_rate_hz = cam_hz;
    frame_count = static_cast<std::int64_t>(std::ceil(options.duration_s * cam_hz - 1e-6));
    const ScenarioCommand c0 = ScenarioAt(options.scenario, 0.0, options.timeline_s(), c.simulation.hover_height_m);
    const RigidTransform X_WB = BodyPoseForRigHeight(srig.X_BS, c0.offset_W.x(), c0.offset_W.y(), c0.h_m, 0, 0, 0);
    state = model.HoverState(X_WB.translation(), 0.0);
    last_commands = model.HoverCommands();
    heads.Start(X_WB);
  }

  RigidTransform X_WB() const { return RigidTransform(state.q_WB.toRotationMatrix(), state.p_WB); }

  void RunDynamicsUntil(std::int64_t until_ns) {
    const double dt = 1e-9 * static_cast<double>(dynamics_dt_ns);
    while (t_ns < until_ns) {
      const ScenarioCommand cmd =
          ScenarioAt(options.scenario, 1e-9 * static_cast<double>(t_ns), options.timeline_s(),
                     config.simulation.hover_height_m);
      VisualHoverInput in;
      in.height = flown;
      in.offset = offset;
      in.q_WB = state.q_WB;
      in.w_WB_B = state.w_WB_B;
      const VisualHoverOutput vo = hover.Step(in, cmd.h_m, dt, &hover_state);
      NavState nav = NavFromQuadState(state);
      const ControlOutput co = cascade.AttitudeControl(nav, vo.setpoint, dt, &hover_state.cascade);
      last_commands = co.commands;
      model.Step(co.commands, dt, &state);
      t_ns += dynamics_dt_ns;
      if (t_ns >= next_log_ns) {
        trajectory.emplace_back(1e-9 * static_cast<double>(t_ns), state);
        next_log_ns += log_period_ns;
      }
    }
  }

  void ProcessFrame() {
    const double t = 1e-9 * static_cast<double>(t_ns);
    const ScenarioCommand cmd = ScenarioAt(options.scenario, t, options.timeline_s(), config.simulation.hover_height_m);
    const RigidTransform X_WB_now = X_WB();
    const Eigen::Matrix3d R_WB = X_WB_now.rotation();
    frame = WorldFrame{};
    frame.t_ns = t_ns;
    frame.state = state;
    frame.command = cmd;
    // The two rigs are independent until fusion: the stereo branch (render, track, stereo and
    // monocular) runs on a second thread while this one runs the vergence heads.
    FramePair pair;
    StereoMeasurement sm;
    MonocularMeasurement mm;
    auto stereo_branch = [&] {
      // Rendered only where the trackers and POC read, unless the caller keeps the images.
      StereoFrame sf = RenderTrackStereo(ssim, scene, X_WB_now, t_ns, FrameSeed(config.simulation.seed, frame_index, 0),
                                         tracker, stereo, &sl, &sr, options.render_regions && !options.keep_images);
      pair = std::move(sf.pair);
      const TrackResult &tl = sf.tracks.left, &tr = sf.tracks.right;
      sm = sf.measurement;
      const Eigen::Matrix3d R_WS = R_WB * srig.X_BS.rotation();
      mm = MonocularHeightEstimator::Combine(mono.Estimate(tl.found, tl.landmark, srig.X_SCl(), R_WS),
                                             mono.Estimate(tr.found, tr.landmark, srig.X_SCr(), R_WS));
    };
    std::thread stereo_thread(stereo_branch);
    double hv_true = 0.0;
    FramePair vpair;
    VergenceMeasurement vm;
    try {
      vm = heads.Step(scene, tracker, X_WB_now, t_ns, FrameSeed(config.simulation.seed, frame_index, 1),
                      1e-9 * static_cast<double>(frame_period_ns), &hv_true, nullptr, options.keep_images ? &vpair : nullptr);
    } catch (...) {
      stereo_thread.join();
      throw;
    }
    stereo_thread.join();
    frame.h_true_m = pair.truth->height_m;
    frame.stereo = sm.ToHeightEstimate(t_ns);
    frame.monocular = mm.ToHeightEstimate(t_ns);
    const double mount_dz = (R_WB * (srig.X_BS.translation() - heads.rig().X_BS.translation())).z();
    frame.vergence = vm.ToHeightEstimate(t_ns);
    if (frame.vergence.valid) frame.vergence.h_m += mount_dz;
    // Fusion, with the vertical acceleration an IMU would give.
    const double a_z = model.Derivative(state, last_commands).v_dot_W.z();
    frame.fused = StepHeightFusion(&fusion, t_ns, {frame.stereo, frame.vergence, frame.monocular}, a_z, fusion_params).estimate;
    // The landmark's offset from the stereo rig, from stereo or else the vergence rig.
    auto offset_from = [&](bool valid, const Eigen::Vector3d& p_SL, const RigidTransform& X_BS, double sigma) {
      const Eigen::Vector3d p_RL_B = X_BS.rotation() * p_SL + X_BS.translation() - srig.X_BS.translation();
      return OffsetFromBodyFrame(p_RL_B, state.q_WB, t_ns, valid, std::max(0.002, sigma));
    };
    LandmarkOffset off_stereo = offset_from(sm.valid, sm.p_SL, srig.X_BS, sm.sigma_height_m);
    LandmarkOffset off_verg = offset_from(vm.valid, vm.p_SL, heads.rig().X_BS, vm.sigma_height_m);
    switch (options.vision) {
      case VisionMode::kStereo:
        flown = frame.stereo;
        offset = off_stereo;
        break;
      case VisionMode::kVergence:
        flown = frame.vergence;
        offset = off_verg;
        break;
      case VisionMode::kFused:
        flown = frame.fused;
        offset = off_stereo.valid ? off_stereo : off_verg;
        break;
      case VisionMode::kTruth: {
        flown = MakeHeightEstimate(t_ns, HeightSource::kFused, true, frame.h_true_m, 0.001, "");
        const Eigen::Vector3d p_WS = (X_WB_now * srig.X_BS).translation();
        offset.t_ns = t_ns;
        offset.valid = true;
        offset.p_RL_W = -p_WS.head<2>();
        offset.sigma_m = 0.001;
        break;
      }
    }
    // The controller drives the rig to the landmark; a commanded offset shifts where that is.
    if (offset.valid) offset.p_RL_W += cmd.offset_W;
    frame.flown = flown;
    if (options.keep_images) {
      frame.stereo_pair = pair;
      frame.vergence_pair = vpair;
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
const QuadParams& World::params() const { return impl_->model.params(); }

namespace {
WorldOptions FlightOptions(const Config& config, VisionMode vision) {
  WorldOptions o;
  o.scenario = config.simulation.scenario;
  o.duration_s = 24 * 3600;
  o.scenario_period_s = 36.0;  // the staircase's 4 s steps, then again; the step at 12 s
  o.vision = vision;
  return o;
}
}  // namespace

WorldFlight::WorldFlight(const Config& config, const QuadParams& params, VisionMode vision, const Scene* scene)
    : scenario_(config.simulation.scenario), vision_(vision), world_(config, params, FlightOptions(config, vision), scene) {}

std::string WorldFlight::name() const { return std::string("dynamics:") + scenario_ + " on " + VisionModeName(vision_); }

FlightSample WorldFlight::Advance(double t_s) {
  while (!world_.done() && (!started_ || world_.time_s() + 1e-9 < t_s)) {
    const WorldFrame& f = world_.StepFrame();
    started_ = true;
    last_.X_WB = RigidTransform(f.state.q_WB.toRotationMatrix(), f.state.p_WB);
    last_.v_WB_W = f.state.v_WB_W;
    last_.h_setpoint_m = f.command.h_m;
    world_.TakeTrajectory();  // the display does not keep the 100 Hz log
  }
  return last_;
}

}  // namespace qs
