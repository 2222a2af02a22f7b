// Every height source on rendered hover sequences, through the one pipeline (the sweep's
// RunSweep: SimulatedRigs and the simulated AHRS, core/sim/hover_sweep.h): the default scene and
// webcams, heights 0.5 to 4.5 m, 50 frames per height at 30 Hz after 20 to settle, the craft
// hovering as a real hover does (HoverMotion: smooth, x, y 3 cm and z 1 cm amplitude, roll and
// pitch 2 deg, a slow yaw drift). Both rigs fly together; the fused estimate is the filter over
// stereo, vergence and monocular.
//   default:                 sub-pixel stereo, 14-bit heads, refined vergence; the attitude from
//                            the simulated AHRS (simulation.imu "default": ICM-20602 noise);
//   same with an ideal IMU:  the AHRS with no noise or bias: what the attitude error costs;
//   vergence variants:       14-bit closed form, AX-12 closed form (the paper's), AX-12 refined.
// Prints per source and height the bias, RMSE, RMS reported sigma and their ratio, the AHRS's
// cost (RMSE with the default IMU minus with the ideal one), then the vergence issue's criteria
// as PASS/FAIL. Usage: height_eval [frames] [height step m] [seed].
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "core/config/config.h"
#include "core/sim/hover_sweep.h"

namespace {

using Rows = std::vector<qs::SweepRow>;

// rows[height][system] of one sweep.
std::map<std::string, std::vector<qs::SweepRow>> BySystem(const Rows& rows) {
  std::map<std::string, std::vector<qs::SweepRow>> out;
  for (const qs::SweepRow& r : rows) out[r.system].push_back(r);
  return out;
}

qs::SweepProfile Variant(const std::string& name, const std::string& servo, qs::VergenceMethod method) {
  qs::SweepProfile p;
  p.name = name;
  p.servo_profile = servo;
  p.vergence_method = method;
  return p;
}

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
  qs::Config config;
  std::vector<double> heights;
  for (double h = 0.5; h <= 4.5 + 1e-9; h += step) heights.push_back(h);
  qs::SweepOptions o;
  o.frames = frames;
  o.settle_frames = 20;
  o.seed = seed;
  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  const auto main_rows = BySystem(qs::RunSweep(config, qs::SweepProfile::Named("default", config), heights, o, threads));
  qs::Config ideal = config;
  ideal.simulation.imu = "ideal";
  const auto ideal_rows = BySystem(qs::RunSweep(ideal, qs::SweepProfile::Named("default", ideal), heights, o, threads));
  qs::SweepOptions vo = o;
  vo.systems = {qs::HeightSource::kVergence};
  std::map<std::string, std::vector<qs::SweepRow>> variants;
  for (const qs::SweepProfile& p : {Variant("vergence_14bit_closed", "14bit", qs::VergenceMethod::kClosedForm),
                                    Variant("vergence_ax12_closed", "ax12", qs::VergenceMethod::kClosedForm),
                                    Variant("vergence_ax12_refined", "ax12", qs::VergenceMethod::kRefined)}) {
    variants[p.name] = qs::RunSweep(config, p, heights, vo, threads);
  }

  std::printf("height sources on rendered hover sequences through the pipeline, %d frames per height (after %d to settle)\n",
              frames, o.settle_frames);
  std::printf("attitude from the simulated AHRS (ICM-20602 noise, Mahony filter); 'ahrs' = RMSE minus that with an ideal IMU\n");
  std::printf("%-22s %6s %7s %10s %10s %10s %7s %10s\n", "source", "h_m", "valid", "bias_mm", "rmse_mm", "sigma_mm", "s/rmse",
              "ahrs_mm");
  bool sigma_ok = true;
  auto print = [&](const std::string& n, const std::vector<qs::SweepRow>& rows, const std::vector<qs::SweepRow>* ideal_of,
                   bool core_source) {
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const qs::SweepRow& s = rows[k];
      const double ratio = s.rmse_m > 0 ? s.sigma_reported_m / s.rmse_m : NAN;
      // Below 0.1 mm (sigma and RMSE both) the errors are under what the renderer's truth was
      // verified to (0.05 px centroids; these are 0.003 px disparities): not scored.
      const bool resolvable = s.rmse_m >= 1e-4 || s.sigma_reported_m >= 1e-4;
      const bool ok = !resolvable || (ratio >= 1 / 1.5 && ratio <= 1.5);
      if (core_source && !ok) sigma_ok = false;
      char ahrs[32] = "";
      if (ideal_of) std::snprintf(ahrs, sizeof ahrs, "%10.2f", 1000 * (s.rmse_m - (*ideal_of)[k].rmse_m));
      std::printf("%-22s %6.2f %3d/%-3d %10.2f %10.2f %10.2f %7.2f %s%s\n", n.c_str(), s.h_true_m, s.n_valid, s.n,
                  1000 * s.bias_m, 1000 * s.rmse_m, 1000 * s.sigma_reported_m, ratio, ahrs,
                  core_source && !ok ? "  <- sigma off by > 1.5x" : "");
    }
  };
  for (const char* n : {"stereo", "monocular", "vergence", "fused"}) print(n, main_rows.at(n), &ideal_rows.at(n), true);
  for (const auto& [n, rows] : variants) print(n, rows, nullptr, n == "vergence_ax12_closed");

  const std::size_t last = heights.size() - 1;
  const bool at45 = std::abs(heights[last] - 4.5) < 1e-9;
  const double v45 = main_rows.at("vergence")[last].rmse_m, f45 = main_rows.at("fused")[last].rmse_m;
  bool fused_best = true;
  for (std::size_t k = 0; k < heights.size(); ++k) {
    double best = 1e9;
    for (const char* n : {"stereo", "monocular", "vergence"}) best = std::min(best, main_rows.at(n)[k].rmse_m);
    if (!(main_rows.at("fused")[k].rmse_m <= best * 1.0001)) {
      fused_best = false;
      std::printf("fused %.1f mm is worse than the best single source %.1f mm at %.2f m\n",
                  1000 * main_rows.at("fused")[k].rmse_m, 1000 * best, heights[k]);
    }
  }
  bool ax12_ok = true;
  for (const qs::SweepRow& r : variants["vergence_ax12_closed"]) {
    const double ratio = r.sigma_reported_m / r.rmse_m;
    if (!(ratio >= 1 / 1.5 && ratio <= 1.5)) ax12_ok = false;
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
