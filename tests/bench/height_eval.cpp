// Every height source on rendered sequences (the vergence issue's accuracy check): the default
// scene and webcams, heights 0.5 to 4.5 m, 50 frames per height at 30 Hz, the craft hovering as
// a real hover does (HoverMotion of core/sim/hover_sweep.h: smooth, x, y 3 cm and z 1 cm
// amplitude, roll and pitch 2 deg, a slow yaw drift). Both rigs fly together:
//   stereo:     the stereo pair, StereoHeightEstimator;
//   monocular:  the same two images, MonocularHeightEstimator (both cameras combined);
//   vergence:   two vergence rigs, one with "14bit" servos (refined estimator, the default) and
//               one with "ax12" servos (the paper-like system, closed form and refined); each
//               head runs the pan-tilt visual servo on its own images and the servo model is
//               stepped between frames; the heads start at the fixation of the first pose and
//               settle for 20 frames before scoring;
//   fused:      the height filter over stereo, vergence (14bit refined) and monocular.
// Prints per source and height the bias, RMSE, RMS reported sigma and their ratio, then the
// issue's criteria as PASS/FAIL. Usage: height_eval [frames] [height step m] [seed].
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "core/estimation/fusion.h"
#include "core/estimation/monocular.h"
#include "core/estimation/stereo_height.h"
#include "core/estimation/vergence.h"
#include "core/geometry/rotation.h"
#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/hover_sweep.h"
#include "core/vision/tracker.h"

namespace {


struct Stats {
  int n = 0, valid = 0;
  double se = 0, sum_e = 0, s2 = 0;
  void Add(bool ok, double e, double sigma) {
    ++n;
    if (!ok) return;
    ++valid;
    se += e * e;
    sum_e += e;
    s2 += sigma * sigma;
  }
  double Rmse() const { return valid ? std::sqrt(se / valid) : NAN; }
  double Bias() const { return valid ? sum_e / valid : NAN; }
  double Sigma() const { return valid ? std::sqrt(s2 / valid) : NAN; }
};

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 50;
  const double step = argc > 2 ? std::atof(argv[2]) : 0.5;
  const std::uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 17;
  if (frames < 2 || !(step > 0)) {
    std::fprintf(stderr, "usage: height_eval [frames >= 2] [height step m > 0] [seed]\n");
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const qs::Config config;
  const qs::Scene scene = qs::Scene::FromConfig(config);
  const qs::StereoRig srig = config.MakeStereoRig();
  const qs::StereoPairSimulator ssim(srig, qs::SensorModel::FromConfig(config.sensor));
  const qs::StereoHeightEstimator stereo(srig);
  const qs::MonocularHeightEstimator mono(srig.camera);
  const qs::LandmarkTracker tracker(config.hsv);
  qs::VergenceHeadsLoop v14(config, "14bit", qs::VergenceMethod::kRefined),
      vax(config, "ax12", qs::VergenceMethod::kClosedForm);
  const qs::HeightFusionParams fusion_params;
  const double dt = 1.0 / 30.0;
  const int settle = 20;

  const std::vector<std::string> names{"stereo", "monocular", "vergence", "vergence_ax12_closed", "vergence_ax12_refined",
                                       "vergence_14bit_closed", "fused"};
  std::map<std::string, std::vector<Stats>> table;
  std::vector<double> heights;
  for (double h = 0.5; h <= 4.5 + 1e-9; h += step) heights.push_back(h);
  std::uint64_t height_index = 0;
  for (double h : heights) {
    for (const auto& n : names) table[n].emplace_back();
    const qs::HoverMotion motion(srig.X_BS, h, seed + height_index++);
    auto pose = [&](double t) { return motion.X_WB(t); };
    v14.Start(pose(0));
    vax.Start(pose(0));
    qs::TrackerState sl, sr;
    qs::HeightFusionState fusion;
    for (int i = 0; i < settle + frames; ++i) {
      const double t = i * dt;
      const std::int64_t t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
      const qs::RigidTransform X_WB = pose(t);
      const std::uint64_t frame_seed = seed * 1000003u + static_cast<std::uint64_t>(h * 1000) * 100000u + static_cast<std::uint64_t>(i) * 10u;
      const qs::FramePair pair = ssim.Render(scene, X_WB, t_ns, frame_seed);
      const qs::TrackResult tl = tracker.Step(pair.left, t_ns, &sl), tr = tracker.Step(pair.right, t_ns, &sr);
      const qs::StereoMeasurement sm =
          stereo.Estimate(pair.left, pair.right, tl.found, tl.landmark, tr.found, tr.landmark, X_WB.rotation());
      const Eigen::Matrix3d R_WS = X_WB.rotation() * srig.X_BS.rotation();
      const qs::MonocularMeasurement mm = qs::MonocularHeightEstimator::Combine(
          mono.Estimate(tl.found, tl.landmark, srig.X_SCl(), R_WS), mono.Estimate(tr.found, tr.landmark, srig.X_SCr(), R_WS));
      qs::VergenceMeasurement r14, c14, rax, cax;
      double h14 = 0, hax = 0;
      r14 = v14.Step(scene, tracker, X_WB, t_ns, frame_seed + 1, dt, &h14, &c14);
      cax = vax.Step(scene, tracker, X_WB, t_ns, frame_seed + 5, dt, &hax, &rax);
      const qs::HeightFusionOutput fo = qs::StepHeightFusion(
          &fusion, t_ns, {sm.ToHeightEstimate(t_ns), r14.ToHeightEstimate(t_ns), mm.ToHeightEstimate(t_ns)}, std::nullopt,
          fusion_params);
      if (i < settle) continue;
      const double ht = pair.truth->height_m;
      table["stereo"].back().Add(sm.valid, sm.height_m - ht, sm.sigma_height_m);
      table["monocular"].back().Add(mm.valid, mm.height_m - ht, mm.sigma_height_m);
      table["vergence"].back().Add(r14.valid, r14.height_m - h14, r14.sigma_height_m);
      table["vergence_14bit_closed"].back().Add(c14.valid, c14.height_m - h14, c14.sigma_height_m);
      table["vergence_ax12_closed"].back().Add(cax.valid, cax.height_m - hax, cax.sigma_height_m);
      table["vergence_ax12_refined"].back().Add(rax.valid, rax.height_m - hax, rax.sigma_height_m);
      table["fused"].back().Add(fo.estimate.valid, fo.estimate.h_m - ht, fo.estimate.sigma_m);
    }
  }

  std::printf("height sources on rendered hover sequences, %d frames per height (after %d to settle)\n", frames, settle);
  std::printf("%-22s %6s %7s %10s %10s %10s %7s\n", "source", "h_m", "valid", "bias_mm", "rmse_mm", "sigma_mm", "s/rmse");
  bool sigma_ok = true;
  for (const auto& n : names) {
    for (std::size_t k = 0; k < heights.size(); ++k) {
      const Stats& s = table[n][k];
      const double ratio = s.Sigma() / s.Rmse();
      const bool core_source = n == "stereo" || n == "monocular" || n == "vergence" || n == "fused" ||
                               n == "vergence_ax12_closed";
      // Below 0.1 mm (sigma and RMSE both) the errors are under what the renderer's truth was
      // verified to (0.05 px centroids; these are 0.003 px disparities): not scored.
      const bool resolvable = s.Rmse() >= 1e-4 || s.Sigma() >= 1e-4;
      const bool ok = !resolvable || (ratio >= 1 / 1.5 && ratio <= 1.5);
      if (core_source && !ok) sigma_ok = false;
      std::printf("%-22s %6.2f %3d/%-3d %10.2f %10.2f %10.2f %7.2f%s\n", n.c_str(), heights[k], s.valid, s.n, 1000 * s.Bias(),
                  1000 * s.Rmse(), 1000 * s.Sigma(), ratio, core_source && !ok ? "  <- sigma off by > 1.5x" : "");
    }
  }
  const std::size_t last = heights.size() - 1;
  const bool at45 = std::abs(heights[last] - 4.5) < 1e-9;
  const double v45 = table["vergence"][last].Rmse(), f45 = table["fused"][last].Rmse();
  bool fused_best = true;
  for (std::size_t k = 0; k < heights.size(); ++k) {
    double best = 1e9;
    for (const char* n : {"stereo", "monocular", "vergence"}) best = std::min(best, table[n][k].Rmse());
    if (!(table["fused"][k].Rmse() <= best * 1.0001)) {
      fused_best = false;
      std::printf("fused %.1f mm is worse than the best single source %.1f mm at %.2f m\n", 1000 * table["fused"][k].Rmse(),
                  1000 * best, heights[k]);
    }
  }
  bool ax12_ok = true;
  for (std::size_t k = 0; k < heights.size(); ++k) {
    const double r = table["vergence_ax12_closed"][k].Sigma() / table["vergence_ax12_closed"][k].Rmse();
    if (!(r >= 1 / 1.5 && r <= 1.5)) ax12_ok = false;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\ncriteria (vergence issue):\n");
  if (at45) {
    std::printf("  refined vergence, 14-bit, RMSE at 4.5 m <= 35 mm: %.1f mm  %s\n", 1000 * v45, v45 <= 0.035 ? "PASS" : "FAIL");
    std::printf("  fused RMSE at 4.5 m <= 20 mm: %.1f mm  %s\n", 1000 * f45, f45 <= 0.02 ? "PASS" : "FAIL");
  }
  std::printf("  closed form with ax12 within 1.5x of its analytic sigma at every height: %s\n", ax12_ok ? "PASS" : "FAIL");
  std::printf("  fused no worse than the best single source at every height: %s\n", fused_best ? "PASS" : "FAIL");
  std::printf("  reported sigma within 1.5x of the RMSE (stereo, monocular, vergence, fused, ax12 closed;\n"
              "    where sigma or RMSE >= 0.1 mm): %s\n",
              sigma_ok ? "PASS" : "FAIL");
  std::printf("paper (Fig. 15): humanoid 60 mm at 1.95 m, about 400 mm at 4.5 m.  (%.1f s)\n", secs);
  return 0;
}
