#include "core/hw/heads_source.h"

#include <algorithm>
#include <array>
#include <stdexcept>

namespace qs {

HeadsSource::HeadsSource(std::unique_ptr<FrameSource> cameras,
                         std::shared_ptr<PanTiltDevice> device, const VergenceRig& rig,
                         bool pump_device, const HeadsSourceOptions& options)
    : cameras_(std::move(cameras)),
      device_(std::move(device)),
      rig_(rig),
      pump_(pump_device),
      options_(options) {
  if (!cameras_) throw std::invalid_argument("heads source: no camera pair");
  if (!device_) throw std::invalid_argument("heads source: no pan-tilt device");
  rig_.Validate("heads source: rig.");
  options_.tracking.Validate();
}

std::string HeadsSource::name() const {
  return "heads:" + device_->name() + " + " + cameras_->name();
}

std::optional<FramePair> HeadsSource::Next() {
  if (pump_) device_->Pump();  // the targets of the last snapshot go out before the exposure
  std::optional<FramePair> pair = cameras_->Next();
  if (!pair) return std::nullopt;
  if (pump_) device_->Pump();
  pair->rig = RigKind::kVergence;
  pair->measured.reset();
  if (!pump_) device_->WaitForSample(pair->t_ns, options_.encoder_wait_s);
  if (const auto reading = device_->EncoderAt(pair->t_ns)) {
    pair->measured = reading->angles;
    last_gap_ms_ = reading->gap_ms;
  }
  return pair;
}

void HeadsSource::OnSnapshot(const PipelineSnapshot& snapshot) {
  if (snapshot.rig != RigKind::kVergence || !snapshot.measured) {
    servo_started_ = false;  // hold; start again from the angles when they come back
    last_t_ns_.reset();
    return;
  }
  const HeadAngles& measured = *snapshot.measured;
  if (!servo_started_) {
    p1_ = p2_ = PanTiltTrackingState{};
    p1_.command = measured.head1;
    p2_.command = measured.head2;
    servo_started_ = true;
  }
  double dt_s = frame_period_s();
  if (last_t_ns_ && snapshot.t_ns > *last_t_ns_)
    dt_s = static_cast<double>(snapshot.t_ns - *last_t_ns_) * 1e-9;
  last_t_ns_ = snapshot.t_ns;
  const PinholeCamera camera(rig_.camera);
  const TrackResult& a = snapshot.track_left.result;
  const TrackResult& b = snapshot.track_right.result;
  const auto o1 = StepPanTiltTracking(&p1_, rig_.head1, camera, a.found, a.landmark.centroid_px,
                                      measured.head1, dt_s, options_.tracking);
  const auto o2 = StepPanTiltTracking(&p2_, rig_.head2, camera, b.found, b.landmark.centroid_px,
                                      measured.head2, dt_s, options_.tracking);
  HeadAngles targets{o1.command, o2.command};
  // The controller's joint limits (its identify reply) bound the servo: a target past a limit is
  // held at it, and the servo goes on from there (no wind-up while the landmark is out of reach).
  if (const std::optional<pantilt::Identify> id = device_->identify()) {
    std::array<double, 4> q = JointArray(targets);
    for (std::size_t i = 0; i < 4; ++i)
      q[i] = std::clamp(q[i], static_cast<double>(id->min_urad[i]) * 1e-6, static_cast<double>(id->max_urad[i]) * 1e-6);
    targets = HeadAnglesFromArray(q);
    p1_.command = targets.head1;
    p2_.command = targets.head2;
  }
  device_->SetTargets(targets);
}

std::vector<DeviceStatus> HeadsSource::device_status() const {
  std::vector<DeviceStatus> out;
  if (const auto* reporter = dynamic_cast<const DeviceReporter*>(cameras_.get()))
    out = reporter->device_status();
  DeviceStatus s = device_->status();
  s.encoder_gap_ms = last_gap_ms_;
  s.details.emplace_back("servo head 1", HeadTrackingStatusName(p1_.status));
  s.details.emplace_back("servo head 2", HeadTrackingStatusName(p2_.status));
  out.push_back(std::move(s));
  return out;
}

std::string HeadsSource::SetControl(const std::string& device, const std::string& control,
                                    double value) {
  if (device == device_->name()) {
    if (control != "torque")
      return "pan-tilt controller: unknown control '" + control + "' (expected torque)";
    if (value != 0.0 && value != 1.0) return "pan-tilt controller: torque expects 0 or 1";
    device_->SetTorque(value != 0.0);
    return "";
  }
  if (auto* reporter = dynamic_cast<DeviceReporter*>(cameras_.get()))
    return reporter->SetControl(device, control, value);
  return "unknown device '" + device + "'";
}

const std::vector<std::string>& HeadsOptionKeys() {
  static const std::vector<std::string> keys{
      "hid", "serial", "cameras", "vid", "pid", "usage_page", "usage", "profile", "servo_wait_ms"};
  return keys;
}

void RegisterHeadsSource(SourceRegistry* registry, HeadsHooks hooks) {
  registry->Register(
      "heads",
      [registry, hooks](const SourceSpec& spec,
                        const Config& config) -> std::unique_ptr<FrameSource> {
        // The heads kind has options only (spec_options.h's examples: heads:hid=sim), so the whole
        // argument is read as the part after the items.
        const SpecOptions o = SpecOptions::Parse("heads", ";" + spec.argument);
        const std::string expected =
            "expected heads:hid=sim, heads:hid=sim;cameras=SPEC, "
            "heads:hid=/dev/hidrawN;cameras=SPEC or "
            "heads:serial=S;cameras=SPEC";
        const bool sim = o.Text("hid") == "sim";
        if (o.has("hid") && o.has("serial"))
          throw std::invalid_argument("source heads: give hid= or serial=, not both");
        if (!o.has("hid") && !o.has("serial"))
          throw std::invalid_argument("source heads: no controller; " + expected);
        if (o.has("hid") && o.Text("hid").empty())
          throw std::invalid_argument("source heads: hid= is empty; " + expected);
        if (!o.has("cameras")) {
          o.RejectUnknown(HeadsOptionKeys());
          if (!sim)
            throw std::invalid_argument("source heads: a real controller needs cameras=SPEC; " +
                                        expected);
          if (!hooks.sim_rig)
            throw std::invalid_argument("source heads:hid=sim: no simulator in this program");
          return hooks.sim_rig(o, config);
        }
        std::unique_ptr<HidConnector> connector;
        if (sim) {
          if (!hooks.sim_connector)
            throw std::invalid_argument("source heads:hid=sim: no simulator in this program");
          connector = hooks.sim_connector(o, config);
        } else {
          if (!hooks.hid)
            throw std::invalid_argument(
                "source heads: no HID support in this program (hid=sim works)");
          connector = hooks.hid(o);
        }
        // The camera pair: a full specification, or the devices of the kind "cameras", with every
        // option the heads kind does not know.
        std::string cameras = o.Text("cameras");
        if (cameras.empty())
          throw std::invalid_argument("source heads: cameras= is empty; " + expected);
        // Options not ours, in key order, go on to the camera pair.
        std::string passed = o.OptionsExcept(HeadsOptionKeys());
        if (passed.find(";calib=") != std::string::npos)
          throw std::invalid_argument(
              "source 'heads': calib= is for a stereo pair; the heads' geometry is the config's vergence rig");
        if (cameras.find(':') == std::string::npos) cameras = "cameras:" + cameras;
        // Recorded footage plays through the live path (paced, stamped with the host's clock), so
        // its frames and the controller's encoder samples share one clock.
        const std::string camera_kind = cameras.substr(0, cameras.find(':'));
        if ((camera_kind == "videos" || camera_kind == "video") && passed.find(";live=") == std::string::npos &&
            cameras.find(";live=") == std::string::npos)
          passed += ";live=1";
        // The two head cameras are a camera pair like any other (the kinds of hw_sources.h refuse a
        // vergence spec: that is this kind); the pairs go out as the vergence rig's.
        const SourceSpec camera_spec = SourceSpec::Parse(cameras + passed, RigKind::kStereo);
        std::unique_ptr<FrameSource> pair = registry->Make(camera_spec, config);
        PanTiltDeviceOptions device_options;
        auto device = std::make_shared<PanTiltDevice>(std::move(connector), device_options);
        HeadsSourceOptions options;
        options.encoder_wait_s = o.Number("servo_wait_ms", 30, 0, 1000) * 1e-3;
        return std::make_unique<HeadsSource>(std::move(pair), std::move(device),
                                             config.MakeVergenceRig(), false, options);
      });
}

}  // namespace qs
