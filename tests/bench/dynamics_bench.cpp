// Speed of the dynamics plus controller alone (issue 7: real-time factor >= 5000 on one core):
// simulated seconds per wall-clock second of QuadModel::Step (RK4, 1 kHz) driven by the cascade
// controller at the same rate, for each parameter set, the same with the visual hover controller
// in the loop (vision faked as perfect, 30 Hz), and with the cascade at 250 Hz. The target is
// judged on the 1 kHz cascade. There is no OpenCV equivalent of a
// rigid-body simulator, so unlike the other benchmarks this one prints no OpenCV ratio; it prints
// the real-time factor and PASS/FAIL against the target.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "core/control/cascade_controller.h"
#include "core/control/visual_hover.h"
#include "core/dynamics/quad_model.h"

namespace {

constexpr double kDt = 1e-3;
constexpr double kTargetRtf = 5000.0;

enum class Loop { kDynamicsOnly, kCascade, kVisualHover, kCascade250 };

// CPU time of this thread: on a shared machine the wall clock also counts the time other
// processes hold the core, which says nothing about our code.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Rtf {
  double wall = 0.0, cpu = 0.0;
};

// Flies a repeating 1 m square for sim_s seconds; returns the real-time factors.
Rtf Run(const qs::QuadParams& p, Loop loop, double sim_s, double* sink) {
  const qs::QuadModel model(p);
  const qs::CascadeController ctl(p);
  const qs::VisualHoverController hover(ctl);
  qs::QuadState s = model.HoverState({0, 0, 1}, 0.0);
  qs::CascadeState cs;
  cs.phase = qs::FlightPhase::kFlying;
  qs::VisualHoverState vs;
  qs::VisualHoverInput in;
  qs::FlightCommand cmd;
  const qs::RotorCommands hover_cmd = model.HoverCommands();
  qs::RotorCommands u = hover_cmd;
  const int n = static_cast<int>(sim_s / kDt);
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = ThreadCpuSeconds();
  for (int i = 0; i < n; ++i) {
    const int leg = (i / 3000) % 4;
    cmd.setpoint.p_W = {leg == 1 || leg == 2 ? 1.0 : 0.0, leg >= 2 ? 1.0 : 0.0, 1.0};
    switch (loop) {
      case Loop::kDynamicsOnly:
        model.Step(hover_cmd, kDt, &s);
        break;
      case Loop::kCascade:
        model.Step(ctl.Step(qs::NavFromQuadState(s), cmd, kDt, &cs).commands, kDt, &s);
        break;
      case Loop::kCascade250: {
        // The controller at 250 Hz, its command held over four dynamics steps.
        if (i % 4 == 0) u = ctl.Step(qs::NavFromQuadState(s), cmd, 4 * kDt, &cs).commands;
        model.Step(u, kDt, &s);
        break;
      }
      case Loop::kVisualHover: {
        if (i % 33 == 0) {
          in.height = qs::HeightEstimate{static_cast<std::int64_t>(i) * 1000000,
                                         qs::HeightSource::kFused,
                                         true,
                                         s.p_WB.z(),
                                         0.01,
                                         ""};
          in.offset.t_ns = in.height.t_ns;
          in.offset.valid = true;
          in.offset.p_RL_W = -s.p_WB.head<2>() + cmd.setpoint.p_W.head<2>();
        }
        in.q_WB = s.q_WB;
        in.w_WB_B = s.w_WB_B;
        const qs::VisualHoverOutput out = hover.Step(in, 1.5, kDt, &vs);
        model.Step(
            ctl.AttitudeControl(qs::NavFromQuadState(s), out.setpoint, kDt, &vs.cascade).commands,
            kDt, &s);
        break;
      }
    }
  }
  const double cpu = ThreadCpuSeconds() - c0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  *sink += s.p_WB.sum();
  return Rtf{sim_s / wall, sim_s / cpu};
}

}  // namespace

int main() {
  const std::string assets = std::string(QS_SOURCE_DIR) + "/assets";
  double sink = 0.0;
  bool all_pass = true;
  std::printf(
      "dynamics_bench: RK4 at 1 kHz, one thread; real-time factor = simulated s / s, best of 3 x "
      "200 s,\n"
      "by the thread's CPU time (and by the wall clock, which on a shared machine also counts "
      "other load)\n");
  std::printf(
      "(no OpenCV equivalent exists for a rigid-body simulator, so no OpenCV ratio is "
      "printed)\n\n");
  std::printf("%-22s %22s %24s %24s %24s\n", "set", "dynamics only", "dynamics + cascade",
              "dynamics + visual hover", "cascade at 250 Hz");
  for (const char* name : {"paper", "cf2x", "hummingbird", "asymmetric_quadrotor"}) {
    const qs::QuadParams p = qs::QuadParamsByName(name, assets);
    Rtf best[4];
    for (int k = 0; k < 4; ++k) {
      for (int rep = 0; rep < 3; ++rep) {
        const Rtf r = Run(p, static_cast<Loop>(k), 200.0, &sink);
        best[k].wall = std::max(best[k].wall, r.wall);
        best[k].cpu = std::max(best[k].cpu, r.cpu);
      }
    }
    std::printf(
        "%-22s %10.0f (wall %6.0f) %12.0f (wall %6.0f) %12.0f (wall %6.0f) %12.0f (wall %6.0f)\n",
        name, best[0].cpu, best[0].wall, best[1].cpu, best[1].wall, best[2].cpu, best[2].wall,
        best[3].cpu, best[3].wall);
    all_pass = all_pass && best[1].cpu >= kTargetRtf;
  }
  std::printf("\ntarget: dynamics + cascade controller real-time factor >= %.0f (CPU time): %s\n",
              kTargetRtf, all_pass ? "PASS" : "FAIL");
  std::printf("(sink %.3f)\n", sink);
  return 0;
}
