// End-to-end stereo height on rendered pairs (the stereo issue's accuracy check): the default
// webcam rig (640x480, 60 deg, b = 0.15 m) over the default scene, 50 frames per height at 0.5,
// 1.65, 3.0 and 4.5 m, the craft hovering with small attitude and position perturbations
// (roll and pitch sigma 1.5 deg, yaw anywhere, x and y sigma 3 cm). Each frame: render the pair
// with the default sensor (noise, vignetting), track the landmark in each image (one tracker
// per camera, kept across the frames of a height), estimate the height with the true attitude
// (as an IMU would give it), compare with the truth. Prints, per height and mode, the bias,
// the RMSE, the mean reported sigma and their ratio, and PASS/FAIL against the targets.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/estimation/stereo_height.h"
#include "core/geometry/rotation.h"
#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/vision/tracker.h"

namespace {

struct Row {
  double h = 0, bias = 0, rmse = 0, sigma = 0;
  int n = 0, valid = 0;
};

Row Evaluate(const qs::Config& config, const qs::Scene& scene, double h, int frames, const qs::StereoHeightOptions& opt,
             std::uint32_t seed) {
  const qs::StereoRig rig = config.MakeStereoRig();
  const qs::StereoPairSimulator sim(rig, qs::SensorModel::FromConfig(config.sensor));
  const qs::LandmarkTracker tracker(config.hsv);
  const qs::StereoHeightEstimator estimator(rig, opt);
  qs::TrackerState sl, sr;
  std::mt19937 rng(seed);
  std::normal_distribution<double> att(0.0, 1.5 * 3.14159265358979 / 180.0), pos(0.0, 0.03);
  std::uniform_real_distribution<double> yaw(-3.14159265358979, 3.14159265358979);
  Row row;
  row.h = h;
  double se = 0, sum_e = 0, sum_sigma = 0;
  for (int i = 0; i < frames; ++i) {
    const qs::RigidTransform X_WB = qs::BodyPoseForRigHeight(rig.X_BS, pos(rng), pos(rng), h, att(rng), att(rng), yaw(rng));
    const std::int64_t t_ns = static_cast<std::int64_t>(i * 1e9 / 30);
    const qs::FramePair pair = sim.Render(scene, X_WB, t_ns, seed * 1000u + static_cast<std::uint32_t>(i));
    const qs::TrackResult tl = tracker.Step(pair.left, t_ns, &sl), tr = tracker.Step(pair.right, t_ns, &sr);
    const qs::StereoMeasurement m =
        estimator.Estimate(pair.left, pair.right, tl.found, tl.landmark, tr.found, tr.landmark, X_WB.rotation());
    ++row.n;
    if (!m.valid) continue;
    ++row.valid;
    const double e = m.height_m - pair.truth->height_m;
    se += e * e;
    sum_e += e;
    sum_sigma += m.sigma_height_m;
  }
  if (row.valid > 0) {
    row.rmse = std::sqrt(se / row.valid);
    row.bias = sum_e / row.valid;
    row.sigma = sum_sigma / row.valid;
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(1, std::atoi(argv[1])) : 50;
  const qs::Config config;
  const qs::Scene scene = qs::Scene::FromConfig(config);
  struct Mode {
    const char* name;
    qs::StereoHeightOptions options;
  };
  qs::StereoHeightOptions fused, poc, centroids, whole;
  poc.combine = false;
  centroids.use_poc = false;
  whole.subpixel = false;
  const Mode modes[] = {{"poc+centroids (def.)", fused}, {"poc only", poc}, {"centroids only", centroids},
                        {"whole-pixel (paper)", whole}};
  const double heights[] = {0.5, 1.65, 3.0, 4.5};
  std::printf("stereo height, %d frames per height, default rig and scene, hover perturbations\n", frames);
  std::printf("%-20s %6s %5s %10s %10s %10s %8s  %s\n", "mode", "h_m", "valid", "bias_mm", "rmse_mm", "sigma_mm",
              "sig/rmse", "target");
  bool all_pass = true;
  const auto t0 = std::chrono::steady_clock::now();
  for (const Mode& mode : modes) {
    for (double h : heights) {
      const Row r = Evaluate(config, scene, h, frames, mode.options, static_cast<std::uint32_t>(h * 100));
      const double ratio = r.rmse > 0 ? r.sigma / r.rmse : 0;
      std::string verdict = "-";
      if (&mode == &modes[0]) {
        const double target = h == 4.5 ? 0.02 : (h == 1.65 ? 0.005 : 1e9);
        const bool ok = r.valid == r.n && r.rmse <= target && ratio >= 1 / 1.5 && ratio <= 1.5;
        verdict = (target < 1e8 ? std::string(ok ? "PASS" : "FAIL") + " (rmse <= " + std::to_string(target * 1000).substr(0, 4) + " mm, sigma/rmse in [0.67, 1.5])"
                                : std::string(ratio >= 1 / 1.5 && ratio <= 1.5 ? "PASS" : "FAIL") + " (sigma/rmse in [0.67, 1.5])");
        all_pass = all_pass && (target < 1e8 ? ok : (ratio >= 1 / 1.5 && ratio <= 1.5));
      }
      std::printf("%-20s %6.2f %2d/%-2d %10.2f %10.2f %10.2f %8.2f  %s\n", mode.name, h, r.valid, r.n, 1000 * r.bias,
                  1000 * r.rmse, 1000 * r.sigma, ratio, verdict.c_str());
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("paper (Fig. 15): 70 mm at 4.5 m, 7 mm at 1.65 m.  %s  (%.1f s)\n", all_pass ? "ALL PASS" : "SOME FAIL", s);
  return 0;
}
