#include "core/sim/hover_sweep.h"

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <thread>

#include "core/sim/ahrs.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/rig_loop.h"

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
  if (name == "default") {
    p.servo_profile = config.vergence.servo_profile;
    return p;
  }
  if (name == "paper") {
    p.stereo_subpixel = false;  // whole-pixel matching, no sub-pixel refinement
    p.servo_profile = "ax12";
    p.vergence_method = VergenceMethod::kClosedForm;
    return p;
  }
  if (name == "realistic") {
    p.servo_profile = config.vergence.servo_profile;
    p.realism = RealismProfile::Realistic();
    // 10 flights of 5 settling frames each (the trackers lock on in 1-2 frames, the heads start
    // fixating): 10 draws of the calibration error per height, and 5 scored frames each from
    // the default 50 (the time budget: 17 heights x 50 frames in <= 60 s on two cores).
    p.flights = 10;
    p.settle_frames = 5;
    p.realistic_imu = true;  // a real rig's attitude is an AHRS's, in every run of the budget
    return p;
  }
  throw std::invalid_argument("profile: expected default, paper or realistic, got '" + name + "'");
}

PipelineOptions SweepProfile::pipeline_options() const {
  PipelineOptions o;
  o.dense_disparity = false;
  o.poc_surface = false;
  o.stereo_subpixel = stereo_subpixel;
  o.vergence_method = vergence_method;
  ApplyRealismCalibration(realism, servo_profile, &o);
  return o;
}

Config SweepProfile::Apply(const Config& config) const {
  Config c = config;
  c.vergence.servo_profile = servo_profile;
  if (realistic_imu) c.simulation.imu = "default";
  return c;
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

std::vector<SweepRow> RunSweepHeight(const Config& base_config, const Scene& scene, const SweepProfile& profile,
                                     double height_m, const SweepOptions& options) {
  const Config config = profile.Apply(base_config);
  const Pipeline pipeline(config, profile.pipeline_options());
  RigLoopOptions rig_options;
  rig_options.parallel = false;  // the sweep runs its heights in parallel instead
  const double dt = 1.0 / options.camera_rate_hz;
  const std::uint64_t height_seed = Mix(options.seed, static_cast<std::uint64_t>(std::llround(height_m * 1e6)));
  const int flights = std::max(1, std::min(profile.flights, options.frames));
  const int settle = profile.settle_frames >= 0 ? profile.settle_frames : options.settle_frames;
  const bool realistic = profile.realism.AnyOn() || profile.flights > 1;
  Accumulator acc[4];
  for (int flight = 0; flight < flights; ++flight) {
    // One flight is the old sweep exactly (its seed is the height's); more flights each get
    // their own hover, noise and draw of the fixed errors.
    const std::uint64_t flight_seed = flights == 1 ? height_seed : Mix(height_seed, 0xF117u + static_cast<std::uint64_t>(flight));
    const int frames = options.frames / flights + (flight < options.frames % flights ? 1 : 0);
    const RealismDraw draw = DrawRealism(profile.realism, dt, Mix(flight_seed, 0xD7A3ull));
    std::optional<SimulatedRigs> rigs;
    if (realistic) {
      rigs.emplace(config, pipeline, scene, rig_options, profile.realism, draw);
    } else {
      rigs.emplace(config, pipeline, scene, rig_options);
    }
    const HoverMotion motion(pipeline.stereo_rig().X_BS, height_m, flight_seed);
    // The AHRS flies along the hover's own motion from 30 s before the first frame, so that its
    // filter has settled (the gyro bias learnt) as a flight controller's has by the time a hover
    // is measured.
    KinematicImu imu(AhrsParamsForImu(config.simulation.imu), Mix(flight_seed, 0xA11CE5ull));
    imu.Reset(-30'000'000'000, motion.X_WB(-30.0));
    auto pose_at = [&](std::int64_t t) { return motion.X_WB(1e-9 * static_cast<double>(t)); };
    auto pose_at_s = [&](double t) { return motion.X_WB(t); };

    rigs->Start(motion.X_WB(0));
    PipelineState state;
    for (int i = 0; i < settle + frames; ++i) {
      const double t = i * dt;
      const std::int64_t t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
      imu.AdvanceTo(t_ns, pose_at);
      const std::uint64_t seed = Mix(flight_seed, static_cast<std::uint64_t>(i));
      const RigLoopFrame f = realistic ? rigs->StepFlight(pose_at_s, imu.Sample(), t_ns, seed, Mix(seed, 7), dt, &state)
                                       : rigs->Step(motion.X_WB(t), imu.Sample(), t_ns, seed, Mix(seed, 7), dt, &state);
      if (i < settle) continue;
      const double ht = f.h_true_stereo_m;
      // Every source is scored at the stereo rig's origin, as fused (the vergence rig's estimate
      // moved there with the attitude), except the vergence rig's own, against its own truth.
      for (const HeightEstimate& e : f.fusion.inputs) {
        if (e.source == HeightSource::kStereo) acc[0].Add(e.valid, e.h_m, ht, e.sigma_m);
        if (e.source == HeightSource::kMonocular) acc[2].Add(e.valid, e.h_m, ht, e.sigma_m);
      }
      bool vergence_scored = false;
      for (const HeightEstimate& e : f.vergence->estimates) {
        if (e.source != HeightSource::kVergence) continue;
        acc[1].Add(e.valid, e.h_m, f.h_true_vergence_m, e.sigma_m);
        vergence_scored = true;
      }
      if (!vergence_scored) acc[1].Add(false, 0.0, f.h_true_vergence_m, 0.0);
      acc[3].Add(f.fusion.fused.valid, f.fusion.fused.h_m, ht, f.fusion.fused.sigma_m);
    }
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
      if (options.stop && options.stop()) {  // left out: counted as done, no rows
        {
          const std::lock_guard<std::mutex> lock(m);
          ++done;
        }
        cv.notify_one();
        continue;
      }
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

namespace qs {

std::vector<std::string> BudgetEffects() {
  std::vector<std::string> e{"ideal"};
  for (const std::string& n : RealismProfile::EffectNames()) e.push_back(n);
  e.push_back("all");
  return e;
}

std::vector<BudgetRow> RunErrorBudget(const Config& config, const std::vector<double>& heights_m,
                                      const SweepOptions& options, int threads,
                                      const std::function<void(int, int)>& progress) {
  const std::vector<std::string> effects = BudgetEffects();
  const int total = static_cast<int>(effects.size() * heights_m.size());
  std::vector<BudgetRow> out;
  int base = 0;
  for (const std::string& effect : effects) {
    SweepProfile profile = SweepProfile::Named("realistic", config);
    profile.realism = effect == "ideal" ? RealismProfile::Ideal()
                      : effect == "all" ? RealismProfile::Realistic()
                                        : RealismProfile::Only(effect);
    const std::vector<SweepRow> rows = RunSweep(config, profile, heights_m, options, threads, [&](int done, int) {
      if (progress) progress(base + done, total);
    });
    for (const SweepRow& r : rows) out.push_back({effect, r});
    base += static_cast<int>(heights_m.size());
    if (options.stop && options.stop()) break;
  }
  return out;
}

}  // namespace qs
