#include "core/sim/simulated_heads.h"

#include <stdexcept>

namespace qs {

SimulatedHeadCameras::SimulatedHeadCameras(const Config& config,
                                           std::shared_ptr<SimulatedPanTilt> controller)
    : config_(config),
      controller_(std::move(controller)),
      scene_(Scene::FromConfig(config)),
      sim_(config.MakeVergenceRig(), SensorModel::FromConfig(config.sensor)),
      flight_(config.simulation, config.MakeVergenceRig().X_BS) {
  if (!controller_) throw std::invalid_argument("sim head cameras: no controller");
  sim_.set_disk_truth(false);
}

HeadAngles SimulatedHeadCameras::FixationAt(double t_s) const {
  const VergenceRig& rig = sim_.rig();
  const RigidTransform X_WB = BodyPose(t_s);
  const Eigen::Vector3d c_W(scene_.landmark.center_W.x(), scene_.landmark.center_W.y(), 0.0);
  const Eigen::Vector3d p_SL = (X_WB * rig.X_BS).inverse() * c_W;
  const auto q1 = rig.head1.FixationAngles(p_SL), q2 = rig.head2.FixationAngles(p_SL);
  return HeadAngles{q1 ? *q1 : JointAngles{}, q2 ? *q2 : JointAngles{}};
}

std::optional<FramePair> SimulatedHeadCameras::Next() {
  controller_->Advance(frame_period_s());  // a manual clock: one camera period (real time: ignored)
  const std::int64_t t_ns = controller_->now_ns();
  if (!t0_ns_) t0_ns_ = t_ns;
  const double t_s = static_cast<double>(t_ns - *t0_ns_) * 1e-9;
  const HeadAngles q = controller_->TrueAngles();
  FramePair pair = sim_.Render(scene_, BodyPose(t_s), q, q, t_ns,
                               static_cast<std::uint64_t>(config_.simulation.seed) * 7919u +
                                   static_cast<std::uint64_t>(index_));
  ++index_;
  pair.measured.reset();  // the device's encoders fill it (HeadsSource), not the truth
  return pair;
}

namespace {

std::shared_ptr<SimulatedPanTilt> RealTimeController(const Config& config,
                                                     const std::string& profile,
                                                     const HeadAngles& initial) {
  SimulatedPanTiltOptions o;
  o.profile = profile.empty() ? config.vergence.servo_profile : profile;
  o.real_time = true;
  o.initial = initial;
  o.seed = static_cast<std::uint64_t>(config.simulation.seed);
  return SimulatedPanTilt::Create(o);
}

std::string ProfileOption(const SpecOptions& o) {
  const std::string p = o.Text("profile");
  if (!p.empty() && p != "14bit" && p != "ax12" && p != "ideal") {
    throw std::invalid_argument("source heads: profile=" + p + ": expected 14bit, ax12 or ideal");
  }
  return p;
}

}  // namespace

std::unique_ptr<HeadsSource> MakeSimulatedHeadsRig(const Config& config,
                                                   const std::string& profile) {
  // The heads were tracking before the start: power up fixating the landmark. A manual
  // controller stands in to compute the pose (the cameras' script is pure).
  auto probe = SimulatedPanTilt::Create();
  const HeadAngles initial = SimulatedHeadCameras(config, probe).FixationAt(0.0);
  auto controller = RealTimeController(config, profile, initial);
  auto cameras = std::make_unique<SimulatedHeadCameras>(config, controller);
  PanTiltDeviceOptions device_options;
  device_options.threaded = true;
  auto device = std::make_shared<PanTiltDevice>(
      std::make_unique<SimulatedPanTiltConnector>(controller), device_options);
  return std::make_unique<HeadsSource>(std::move(cameras), std::move(device),
                                       config.MakeVergenceRig(), false);
}

HeadsHooks SimulatedHeadsHooks() {
  HeadsHooks h;
  h.sim_connector = [](const SpecOptions& o,
                       const Config& config) -> std::unique_ptr<HidConnector> {
    return std::make_unique<SimulatedPanTiltConnector>(
        RealTimeController(config, ProfileOption(o), HeadAngles{}));
  };
  h.sim_rig = [](const SpecOptions& o, const Config& config) -> std::unique_ptr<FrameSource> {
    return MakeSimulatedHeadsRig(config, ProfileOption(o));
  };
  return h;
}

}  // namespace qs
