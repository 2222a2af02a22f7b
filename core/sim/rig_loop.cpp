#include "core/sim/rig_loop.h"

#include <Eigen/Geometry>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace qs {

// One thread that runs one task at a time: Post, then Wait before anything the task reads goes.
class RigBranchWorker {
 public:
  RigBranchWorker() : thread_([this] { Loop(); }) {}
  ~RigBranchWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  RigBranchWorker(const RigBranchWorker&) = delete;
  RigBranchWorker& operator=(const RigBranchWorker&) = delete;

  void Post(std::function<void()> task) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = std::move(task);
      has_task_ = true;
      done_ = false;
    }
    wake_.notify_all();
  }
  void Wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, [&] { return done_; });
  }

 private:
  void Loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return stop_ || has_task_; });
      if (!has_task_) return;  // stopped
      std::function<void()> task = std::move(task_);
      has_task_ = false;
      lock.unlock();
      task();  // does not throw (Step's task catches)
      lock.lock();
      done_ = true;
      done_cv_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_cv_;
  std::function<void()> task_;
  bool has_task_ = false, done_ = true, stop_ = false;
  std::thread thread_;  // last: started after the members it reads
};

bool RegionHolds(const cv::Rect& rendered, const cv::Rect& read, cv::Size frame) {
  if (rendered.empty()) return true;
  const cv::Rect r = read & cv::Rect(0, 0, frame.width, frame.height);
  return (r & rendered) == r;
}

RigResult StepRenderedRig(const Pipeline& pipeline, PipelineState* state, FramePair* pair,
                          std::array<cv::Rect, 2>* rendered, const std::function<void(int, cv::Mat*)>& render_whole) {
  const PipelineState::Cameras before = state->of(pair->rig);
  RigResult r = pipeline.StepRig(*pair, state);
  // A camera rendered whole can change the other's reads (the POC windows follow both
  // centroids), so check again; after two rounds both are whole.
  for (int round = 0; round < 2; ++round) {
    bool again = false;
    for (int i = 0; i < 2; ++i) {
      cv::Rect& region = (*rendered)[static_cast<std::size_t>(i)];
      cv::Mat* image = i == 0 ? &pair->left : &pair->right;
      if (!RegionHolds(region, r.read[static_cast<std::size_t>(i)], image->size())) {
        render_whole(i, image);
        region = cv::Rect();
        again = true;
      }
    }
    if (!again) break;
    state->of(pair->rig) = before;
    r = pipeline.StepRig(*pair, state);
  }
  return r;
}

SimulatedHeads::SimulatedHeads(const VergenceRig& rig, const SensorModel& sensor, const std::string& servo_profile)
    : servos_(HeadServos::FromProfile(servo_profile)), sim_(rig, sensor) {}

SimulatedHeads::SimulatedHeads(const VergenceRig& rig, const SensorModel& sensor, const HeadServos& servos)
    : servos_(servos), sim_(rig, sensor) {
  for (std::size_t j = 0; j < 4; ++j) servos_.joint[j].Validate("heads.joint" + std::to_string(j) + ".");
}

void SimulatedHeads::Start(const RigidTransform& X_WB, const Eigen::Vector3d& c_W) {
  const VergenceRig& rig = sim_.rig();
  const Eigen::Vector3d p_SL = (X_WB * rig.X_BS).inverse() * c_W;
  const auto q1 = rig.head1.FixationAngles(p_SL), q2 = rig.head2.FixationAngles(p_SL);
  const HeadAngles q{q1 ? *q1 : JointAngles{}, q2 ? *q2 : JointAngles{}};
  heads_ = ServoHeadsAt(q);
  p1_ = p2_ = PanTiltTrackingState{};
  p1_.command = q.head1;
  p2_.command = q.head2;
}

HeadAngles SimulatedHeads::CameraAngles() const {
  HeadAngles q = TrueHeadAngles(heads_);
  q.head1.pan_rad += slip_rad_[0];
  q.head2.pan_rad += slip_rad_[1];
  return q;
}

HeadAngles SimulatedHeads::EncoderAngles() const {
  HeadAngles q = MeasuredHeadAngles(heads_, servos_);
  q.head1.pan_rad += faults_.pan_encoder_error_rad[0];
  q.head2.pan_rad += faults_.pan_encoder_error_rad[1];
  return q;
}

FramePair SimulatedHeads::Render(const Scene& scene, const RigidTransform& X_WB, std::int64_t t_ns, std::uint64_t seed,
                                 const std::array<cv::Rect, 2>& regions) const {
  return sim_.Render(scene, X_WB, CameraAngles(), EncoderAngles(), t_ns, seed, regions);
}

FramePair SimulatedHeads::Render(const Scene& scene, const PairExposure& exposure, std::uint64_t seed,
                                 const std::array<cv::Rect, 2>& regions) const {
  return sim_.Render(scene, exposure, CameraAngles(), EncoderAngles(), seed, regions);
}

void SimulatedHeads::RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera,
                                 cv::Mat* image, const CameraMotion* motion) const {
  sim_.RenderWhole(scene, pair, seed, camera, image, motion);
}

void SimulatedHeads::Control(const RigResult& heads, double dt_s) {
  const VergenceRig& rig = sim_.rig();
  const HeadAngles measured = EncoderAngles();
  const PinholeCamera cam(rig.camera);
  const TrackResult& a = heads.track_left.result;
  const TrackResult& b = heads.track_right.result;
  const auto o1 = StepPanTiltTracking(&p1_, rig.head1, cam, a.found, a.landmark.centroid_px, measured.head1, dt_s, params_);
  const auto o2 = StepPanTiltTracking(&p2_, rig.head2, cam, b.found, b.landmark.centroid_px, measured.head2, dt_s, params_);
  const ServoHeadsState before = heads_;
  heads_ = StepServoHeads(heads_, {o1.command, o2.command}, dt_s, servos_);
  for (std::size_t h = 0; h < 2; ++h) {
    if (faults_.pan_stuck[h]) heads_.joint[2 * h] = before.joint[2 * h];  // pan joints: 0 and 2
    heads_.joint[2 * h].motor_rate_rad_s = faults_.pan_stuck[h] ? 0.0 : heads_.joint[2 * h].motor_rate_rad_s;
    slip_rad_[h] += faults_.pan_slip_rate_rad_s[h] * dt_s;
  }
}

namespace {
HeadServos DrawnServos(const Config& config, const RealismDraw& draw) {
  HeadServos servos = HeadServos::FromProfile(config.vergence.servo_profile, draw.encoder_offset_rad);
  for (ServoParams& j : servos.joint) j.backlash_rad += draw.backlash_rad;
  return servos;
}
}  // namespace

SimulatedRigs::SimulatedRigs(const Config& config, const Pipeline& pipeline, const Scene& scene,
                             const RigLoopOptions& options)
    : sensor_(SensorModel::FromConfig(config.sensor)),
      pipeline_(pipeline),
      scene_(scene),
      options_(options),
      stereo_(pipeline.stereo_rig(), sensor_),
      heads_(pipeline.vergence_rig(), sensor_, config.vergence.servo_profile) {
  // The disk's exact image costs about a frame of tracking; only a display shows it.
  stereo_.set_disk_truth(options.whole_frames);
  heads_.set_disk_truth(options.whole_frames);
}

SimulatedRigs::SimulatedRigs(const Config& config, const Pipeline& pipeline, const Scene& scene,
                             const RigLoopOptions& options, const RealismProfile& realism, const RealismDraw& draw)
    : sensor_(SensorModel::FromConfig(config.sensor)),
      realism_(realism),
      draw_(draw),
      pipeline_(pipeline),
      scene_(scene),
      options_(options),
      stereo_(pipeline.stereo_rig(), sensor_, draw.stereo),
      heads_(pipeline.vergence_rig(), sensor_, DrawnServos(config, draw)) {
  realism.Validate();
  stereo_.set_disk_truth(options.whole_frames);
  heads_.set_disk_truth(options.whole_frames);
}

void SimulatedRigs::Start(const RigidTransform& X_WB) {
  heads_.Start(X_WB, Eigen::Vector3d(scene_.landmark.center_W.x(), scene_.landmark.center_W.y(), 0.0));
}

RigLoopFrame SimulatedRigs::Step(const RigidTransform& X_WB, const AttitudeSample& attitude, std::int64_t t_ns,
                                 std::uint64_t stereo_seed, std::uint64_t vergence_seed, double dt_s,
                                 PipelineState* state, const CameraMotion* motion) {
  return StepExposure(PairExposure::Synchronised(X_WB, t_ns), attitude, stereo_seed, vergence_seed, dt_s, state,
                      motion);
}

RigLoopFrame SimulatedRigs::StepFlight(const std::function<RigidTransform(double)>& pose_at,
                                       const AttitudeSample& attitude, std::int64_t t_ns, std::uint64_t stereo_seed,
                                       std::uint64_t vergence_seed, double dt_s, PipelineState* state) {
  PairExposure e;
  e.t_left_ns = t_ns;
  e.t_right_ns = t_ns + static_cast<std::int64_t>(std::llround(draw_.right_delay_s * 1e9));
  const double t_left = 1e-9 * static_cast<double>(e.t_left_ns), t_right = 1e-9 * static_cast<double>(e.t_right_ns);
  e.X_WB_left = pose_at(t_left);
  e.X_WB_right = pose_at(t_right);
  if (realism_ && (realism_->rolling_shutter.on || realism_->motion_blur.on)) {
    constexpr double h = 1e-3;
    const RigidTransform a = pose_at(t_left - h), b = pose_at(t_left + h);
    BodyVelocity v;
    v.v_WB_W = (b.translation() - a.translation()) / (2 * h);
    const Eigen::AngleAxisd d(a.rotation().transpose() * b.rotation());  // in B
    v.w_WB_B = d.axis() * d.angle() / (2 * h);
    e.velocity = v;
  }
  return StepExposure(e, attitude, stereo_seed, vergence_seed, dt_s, state, nullptr);
}

RigLoopFrame SimulatedRigs::StepExposure(const PairExposure& e, const AttitudeSample& attitude,
                                         std::uint64_t stereo_seed, std::uint64_t vergence_seed, double dt_s,
                                         PipelineState* state, const CameraMotion* legacy_motion) {
  RigLoopFrame f;
  const std::int64_t t_ns = e.t_left_ns;
  const bool regions = options_.regions && !options_.whole_frames;
  if (realism_) {
    const SensorModel l = RealisticSensor(sensor_, *realism_, draw_, 0, 1e-9 * static_cast<double>(e.t_left_ns));
    const SensorModel r = RealisticSensor(sensor_, *realism_, draw_, 1, 1e-9 * static_cast<double>(e.t_right_ns));
    stereo_.set_sensors(l, r);
    heads_.set_sensors(l, r);
  }
  auto stereo_branch = [&] {
    std::array<cv::Rect, 2> rendered{};
    if (regions) rendered = pipeline_.PredictReads(RigKind::kStereo, *state, t_ns);
    std::array<std::optional<CameraMotion>, 2> motion{stereo_.MotionOf(e, 0), stereo_.MotionOf(e, 1)};
    if (legacy_motion) motion = {*legacy_motion, *legacy_motion};
    auto motion_of = [&](int c) { return motion[static_cast<std::size_t>(c)] ? &*motion[static_cast<std::size_t>(c)] : nullptr; };
    if (legacy_motion) {
      f.stereo_pair = stereo_.Render(scene_, e.X_WB_left, t_ns, stereo_seed, legacy_motion, rendered);
    } else {
      f.stereo_pair = stereo_.Render(scene_, e, stereo_seed, rendered);
    }
    f.stereo_pair.attitude = attitude;
    f.h_true_stereo_m = f.stereo_pair.truth->height_m;
    if (image_fault_) {
      for (int c = 0; c < 2; ++c) image_fault_(RigKind::kStereo, c, &f.stereo_pair);
    }
    f.stereo = StepRenderedRig(pipeline_, state, &f.stereo_pair, &rendered, [&](int camera, cv::Mat* image) {
      stereo_.RenderWhole(scene_, f.stereo_pair, stereo_seed, camera, image, motion_of(camera));
      if (image_fault_) image_fault_(RigKind::kStereo, camera, &f.stereo_pair);
    });
  };
  auto vergence_branch = [&] {
    std::array<cv::Rect, 2> rendered{};
    if (regions) rendered = pipeline_.PredictReads(RigKind::kVergence, *state, t_ns);
    const std::array<std::optional<CameraMotion>, 2> motion{heads_.MotionOf(e, 0), heads_.MotionOf(e, 1)};
    f.vergence_pair = heads_.Render(scene_, e, vergence_seed, rendered);
    f.vergence_pair.attitude = attitude;
    f.h_true_vergence_m = f.vergence_pair.truth->height_m;
    if (image_fault_) {
      for (int c = 0; c < 2; ++c) image_fault_(RigKind::kVergence, c, &f.vergence_pair);
    }
    f.vergence = StepRenderedRig(pipeline_, state, &f.vergence_pair, &rendered, [&](int camera, cv::Mat* image) {
      const auto& m = motion[static_cast<std::size_t>(camera)];
      heads_.RenderWhole(scene_, f.vergence_pair, vergence_seed, camera, image, m ? &*m : nullptr);
      if (image_fault_) image_fault_(RigKind::kVergence, camera, &f.vergence_pair);
    });
  };
  if (options_.stereo && options_.vergence && options_.parallel) {
    std::exception_ptr stereo_error;
    if (!worker_) worker_ = std::make_shared<RigBranchWorker>();
    worker_->Post([&] {
      try {
        stereo_branch();
      } catch (...) {
        stereo_error = std::current_exception();
      }
    });
    try {
      vergence_branch();
    } catch (...) {
      worker_->Wait();
      throw;
    }
    worker_->Wait();
    if (stereo_error) std::rethrow_exception(stereo_error);
  } else {
    if (options_.stereo) stereo_branch();
    if (options_.vergence) vergence_branch();
  }
  std::vector<const RigResult*> rigs;
  if (f.stereo) rigs.push_back(&*f.stereo);
  if (f.vergence) rigs.push_back(&*f.vergence);
  f.fusion = pipeline_.Fuse(t_ns, rigs, attitude, &state->fusion);
  if (f.vergence) heads_.Control(*f.vergence, dt_s);
  return f;
}

}  // namespace qs
