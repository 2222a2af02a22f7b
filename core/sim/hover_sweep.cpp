#include "core/sim/hover_sweep.h"

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

#include "core/sim/region_tracking.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Accumulator {
  int n = 0, valid = 0;
  double sum_h = 0, sum_e = 0, sum_e2 = 0, sum_s2 = 0;
  void Add(bool ok, double h, double h_true, double sigma) {
    ++n;
    if (!ok) return;
    ++valid;
    const double e = h - h_true;
    sum_h += h;
    sum_e += e;
    sum_e2 += e * e;
    sum_s2 += sigma * sigma;
  }
  SweepRow Row(const std::string& system, double h_true) const {
    SweepRow r;
    r.system = system;
    r.h_true_m = h_true;
    r.n = n;
    r.n_valid = valid;
    if (valid > 0) {
      r.mean_m = sum_h / valid;
      r.bias_m = sum_e / valid;
      r.rmse_m = std::sqrt(sum_e2 / valid);
      r.std_m = std::sqrt(std::max(0.0, sum_e2 / valid - r.bias_m * r.bias_m));
      r.sigma_reported_m = std::sqrt(sum_s2 / valid);
    }
    return r;
  }
};

std::uint64_t Mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t x = a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull + (a << 6) + (a >> 2));
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  return x;
}

}  // namespace

SweepProfile SweepProfile::Named(const std::string& name, const Config& config) {
  SweepProfile p;
  p.name = name;
  p.stereo.landmark_radius_m = config.landmark.radius_m;
  if (name == "default") {
    p.servo_profile = config.vergence.servo_profile;
    return p;
  }
  if (name == "paper") {
    p.stereo.subpixel = false;  // whole-pixel matching, no sub-pixel refinement
    p.servo_profile = "ax12";
    p.vergence_method = VergenceMethod::kClosedForm;
    return p;
  }
  throw std::invalid_argument("profile: expected default or paper, got '" + name + "'");
}

HoverMotion::HoverMotion(const RigidTransform& X_BS, double height_m, std::uint64_t seed)
    : X_BS_(X_BS), height_m_(height_m) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0, 2 * kPi);
  for (double& p : phase_) p = phase(rng);
  yaw0_ = phase(rng);
}

RigidTransform HoverMotion::X_WB(double t) const {
  const double deg = kPi / 180;
  return BodyPoseForRigHeight(X_BS_, 0.03 * std::sin(2.1 * t + phase_[0]), 0.03 * std::sin(1.7 * t + phase_[1]),
                              height_m_ + 0.01 * std::sin(2.9 * t + phase_[2]), 2 * deg * std::sin(3.3 * t + phase_[3]),
                              2 * deg * std::sin(2.7 * t + phase_[4]), yaw0_ + 0.2 * t);
}

VergenceHeadsLoop::VergenceHeadsLoop(const Config& config, const std::string& servo_profile, VergenceMethod method)
    : rig_(config.MakeVergenceRig()),
      servos_(HeadServos::FromProfile(servo_profile)),
      sim_(rig_, SensorModel::FromConfig(config.sensor)),
      estimator_(rig_, VergenceNoise::FromServo(servos_.joint[0]), [&] {
        VergenceHeightOptions o;
        o.method = method;
        o.landmark_radius_m = config.landmark.radius_m;
        return o;
      }()),
      other_(rig_, VergenceNoise::FromServo(servos_.joint[0]), [&] {
        VergenceHeightOptions o;
        o.method = method == VergenceMethod::kRefined ? VergenceMethod::kClosedForm : VergenceMethod::kRefined;
        o.landmark_radius_m = config.landmark.radius_m;
        return o;
      }()) {}

void VergenceHeadsLoop::Start(const RigidTransform& X_WB) {
  const Eigen::Vector3d p_SL = (X_WB * rig_.X_BS).inverse() * Eigen::Vector3d::Zero();
  const auto q1 = rig_.head1.FixationAngles(p_SL), q2 = rig_.head2.FixationAngles(p_SL);
  const HeadAngles q{q1 ? *q1 : JointAngles{}, q2 ? *q2 : JointAngles{}};
  heads_ = ServoHeadsAt(q);
  t1_ = t2_ = TrackerState{};
  p1_ = p2_ = PanTiltTrackingState{};
  p1_.command = q.head1;
  p2_.command = q.head2;
}

VergenceMeasurement VergenceHeadsLoop::Step(const Scene& scene, const LandmarkTracker& tracker, const RigidTransform& X_WB,
                                            std::int64_t t_ns, std::uint64_t seed, double dt_s, double* h_true_m,
                                            VergenceMeasurement* other_method, FramePair* pair_out) {
  const HeadAngles measured = MeasuredHeadAngles(heads_, servos_);
  // Each head is rendered only within its tracker's ROI, unless the caller wants the images.
  std::array<cv::Rect, 2> regions{};
  const cv::Size size(rig_.camera.width_px, rig_.camera.height_px);
  if (render_regions_ && !pair_out) regions = {tracker.PredictedRoi(t1_, t_ns, size), tracker.PredictedRoi(t2_, t_ns, size)};
  sim_.set_disk_truth(pair_out != nullptr);
  FramePair pair = sim_.Render(scene, X_WB, TrueHeadAngles(heads_), measured, t_ns, seed, regions);
  *h_true_m = pair.truth->height_m;
  const PairTracks tracks = TrackRenderedRegions(tracker, t_ns, &pair, &regions, &t1_, &t2_, [&](int camera, cv::Mat* image) {
    sim_.RenderWhole(scene, pair, seed, camera, image);
  });
  const TrackResult& a = tracks.left;
  const TrackResult& b = tracks.right;
  const VergenceMeasurement m = estimator_.Estimate(a.found, a.landmark, b.found, b.landmark, measured, X_WB.rotation());
  if (other_method) *other_method = other_.Estimate(a.found, a.landmark, b.found, b.landmark, measured, X_WB.rotation());
  const PinholeCamera cam(rig_.camera);
  const auto o1 = StepPanTiltTracking(&p1_, rig_.head1, cam, a.found, a.landmark.centroid_px, measured.head1, dt_s, params_);
  const auto o2 = StepPanTiltTracking(&p2_, rig_.head2, cam, b.found, b.landmark.centroid_px, measured.head2, dt_s, params_);
  heads_ = StepServoHeads(heads_, {o1.command, o2.command}, dt_s, servos_);
  if (pair_out) *pair_out = pair;
  return m;
}

std::vector<SweepRow> RunSweepHeight(const Config& config, const Scene& scene, const SweepProfile& profile,
                                     double height_m, const SweepOptions& options) {
  const StereoRig srig = config.MakeStereoRig();
  StereoPairSimulator ssim(srig, SensorModel::FromConfig(config.sensor));
  ssim.set_disk_truth(false);  // scored on the height truth only
  const StereoHeightEstimator stereo(srig, profile.stereo);
  MonocularHeightOptions mo;
  mo.landmark_radius_m = config.landmark.radius_m;
  const MonocularHeightEstimator mono(srig.camera, mo);
  const LandmarkTracker tracker(config.hsv);
  VergenceHeadsLoop heads(config, profile.servo_profile, profile.vergence_method);
  const HeightFusionParams fusion_params;
  const double dt = 1.0 / options.camera_rate_hz;
  const std::uint64_t height_seed = Mix(options.seed, static_cast<std::uint64_t>(std::llround(height_m * 1e6)));
  const HoverMotion motion(srig.X_BS, height_m, height_seed);

  heads.Start(motion.X_WB(0));
  TrackerState sl, sr;
  HeightFusionState fusion;
  Accumulator acc[4];
  for (int i = 0; i < options.settle_frames + options.frames; ++i) {
    const double t = i * dt;
    const std::int64_t t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    const RigidTransform X_WB = motion.X_WB(t);
    const std::uint64_t seed = Mix(height_seed, static_cast<std::uint64_t>(i));
    const StereoFrame frame = RenderTrackStereo(ssim, scene, X_WB, t_ns, seed, tracker, stereo, &sl, &sr, true);
    const FramePair& pair = frame.pair;
    const TrackResult &tl = frame.tracks.left, &tr = frame.tracks.right;
    const StereoMeasurement& sm = frame.measurement;
    const Eigen::Matrix3d R_WS = X_WB.rotation() * srig.X_BS.rotation();
    const MonocularMeasurement mm = MonocularHeightEstimator::Combine(
        mono.Estimate(tl.found, tl.landmark, srig.X_SCl(), R_WS), mono.Estimate(tr.found, tr.landmark, srig.X_SCr(), R_WS));
    double hv_true = 0.0;
    const VergenceMeasurement vm = heads.Step(scene, tracker, X_WB, t_ns, Mix(seed, 7), dt, &hv_true);
    // The two rigs share their origin in the default mounts; with other mounts the vergence
    // estimate is moved to the stereo rig's origin before fusion.
    HeightEstimate ve = vm.ToHeightEstimate(t_ns);
    if (ve.valid) ve.h_m += pair.truth->height_m - hv_true;
    const HeightFusionOutput fo = StepHeightFusion(
        &fusion, t_ns, {sm.ToHeightEstimate(t_ns), ve, mm.ToHeightEstimate(t_ns)}, std::nullopt, fusion_params);
    if (i < options.settle_frames) continue;
    const double ht = pair.truth->height_m;
    acc[0].Add(sm.valid, sm.height_m, ht, sm.sigma_height_m);
    acc[1].Add(vm.valid, vm.height_m, hv_true, vm.sigma_height_m);
    acc[2].Add(mm.valid, mm.height_m, ht, mm.sigma_height_m);
    acc[3].Add(fo.estimate.valid, fo.estimate.h_m, ht, fo.estimate.sigma_m);
  }
  std::vector<SweepRow> rows;
  for (HeightSource s : options.systems) {
    const int k = s == HeightSource::kStereo ? 0 : s == HeightSource::kVergence ? 1 : s == HeightSource::kMonocular ? 2 : 3;
    rows.push_back(acc[k].Row(HeightSourceName(s), height_m));
  }
  return rows;
}

std::vector<SweepRow> RunSweep(const Config& config, const SweepProfile& profile, const std::vector<double>& heights_m,
                               const SweepOptions& options, int threads, const std::function<void(int, int)>& progress) {
  const int n = static_cast<int>(heights_m.size());
  const Scene scene = Scene::FromConfig(config);
  std::vector<std::vector<SweepRow>> per(heights_m.size());
  std::atomic<int> next{0};
  std::mutex m;
  std::condition_variable cv;
  int done = 0;
  std::exception_ptr error;
  auto worker = [&] {
    for (int i; (i = next++) < n;) {
      try {
        per[static_cast<std::size_t>(i)] = RunSweepHeight(config, scene, profile, heights_m[static_cast<std::size_t>(i)], options);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m);
        if (!error) error = std::current_exception();
      }
      {
        const std::lock_guard<std::mutex> lock(m);
        ++done;
      }
      cv.notify_one();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  {
    std::unique_lock<std::mutex> lock(m);
    int reported = 0;
    while (reported < n) {
      cv.wait(lock, [&] { return done > reported; });
      reported = done;
      if (progress) {
        lock.unlock();
        progress(reported, n);
        lock.lock();
      }
    }
  }
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  std::vector<SweepRow> rows;
  for (auto& v : per) rows.insert(rows.end(), v.begin(), v.end());
  return rows;
}

}  // namespace qs
