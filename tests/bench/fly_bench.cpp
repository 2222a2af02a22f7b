// Speed of a whole simulated flight (issue 7: a full `fly` with rendering and estimators at
// 30 Hz, real-time factor >= 10 on one core): World::StepFrame over 10 s of each scenario with
// the default configuration and the paper's parameter set, as `quadsight-cli fly` runs it (the
// CSV and PNG writing aside). The real-time factor is simulated seconds per second of the
// process's CPU time, which counts both of the World's threads: what one core would take. The
// wall-clock factor is printed beside it. Judged on the hover at 1.5 m; the staircase starts at
// 0.5 m, where the landmark fills most of the frame and every camera is rendered nearly whole.
// A simulator has no OpenCV equivalent, so no OpenCV ratio is printed.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>

#include <opencv2/core.hpp>

#include "core/io/config.h"
#include "core/sim/world.h"

namespace {

constexpr double kTargetRtf = 10.0;

struct Rtf {
  double cpu = 0.0, wall = 0.0;
};

Rtf Fly(const std::string& scenario, double duration_s) {
  const qs::Config config;
  const qs::QuadParams params = qs::QuadParamsByName("paper", std::string(QS_SOURCE_DIR) + "/assets");
  qs::WorldOptions o;
  o.scenario = scenario;
  o.duration_s = duration_s;
  qs::World world(config, params, o);
  const std::clock_t c0 = std::clock();
  const auto t0 = std::chrono::steady_clock::now();
  while (!world.done()) {
    world.StepFrame();
    world.TakeTrajectory();
  }
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return Rtf{duration_s / cpu, duration_s / wall};
}

}  // namespace

int main() {
  // OpenCV's own worker threads would spin beside the World's two and count as CPU time; the
  // World already runs its two rigs in parallel (and every bench here runs OpenCV on one thread).
  cv::setNumThreads(1);
  std::printf("fly_bench: World at 1 kHz dynamics, 30 Hz cameras, both rigs, all estimators, 10 s per scenario\n");
  std::printf("real-time factor = simulated s / s of process CPU time (one core), best of 3; wall clock beside it\n");
  std::printf("(no OpenCV equivalent exists for a simulated flight, so no OpenCV ratio is printed)\n\n");
  std::printf("%-12s %14s %14s\n", "scenario", "RTF (CPU)", "RTF (wall)");
  double hover = 0.0;
  for (const char* scenario : {"hover", "figure17", "staircase"}) {
    Rtf best;
    for (int rep = 0; rep < 3; ++rep) {
      const Rtf r = Fly(scenario, 10.0);
      best.cpu = std::max(best.cpu, r.cpu);
      best.wall = std::max(best.wall, r.wall);
    }
    std::printf("%-12s %14.1f %14.1f\n", scenario, best.cpu, best.wall);
    if (std::string(scenario) == "hover") hover = best.cpu;
  }
  std::printf("\ntarget: hover real-time factor >= %.0f on one core (CPU time): %s\n", kTargetRtf,
              hover >= kTargetRtf ? "PASS" : "FAIL");
  return 0;
}
