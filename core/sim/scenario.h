// The flight scenarios, defined once: the GUI's simulated source, `quadsight-cli fly`, the
// kinematic script and the tests all command these setpoints (simulated_source_test checks that
// the GUI's source and fly's world command the same ones).
//
// The command at time t of a scenario whose cycle is period_s (the default 36 s; t is taken
// modulo the period, so an open-ended run repeats the scenario):
//   hover      h = hover_height_m, over the landmark;
//   staircase  0.5 to 4.5 m in 0.5 m steps, nine equal dwells over the period;
//   step       hover_height_m, +0.5 m from a third of the period to its end;
//   figure17   like the paper's flight test (Fig. 17): at hover_height_m, a figure eight of
//              0.4 m by 0.2 m around the landmark, 20 s a loop, after 2 s of hover (not periodic).
// The names are those config.simulation.scenario accepts (ScenarioNames() in core/config).
//
// Units: s, m; offsets in W. Throws std::invalid_argument naming the valid scenarios.
#pragma once

#include <Eigen/Core>
#include <string>

namespace qs {

constexpr double kDefaultScenarioPeriodS = 36.0;

struct ScenarioCommand {
  double h_m = 1.5;                                     // commanded height of the rig origin
  Eigen::Vector2d offset_W = Eigen::Vector2d::Zero();  // commanded rig minus landmark, x_W y_W (m)
};

ScenarioCommand ScenarioAt(const std::string& scenario, double t_s, double period_s, double hover_height_m);

// The commanded height with each change spread over a cosine ramp of ramp_s (C1: no jump in
// position or velocity), for a kinematic flight that follows the command itself. The ramp
// starts at the change, so the first ramp_s after it lag the command.
double ScenarioSmoothHeight(const std::string& scenario, double t_s, double period_s, double hover_height_m,
                            double ramp_s = 1.0);

// Throws std::invalid_argument("scenario: expected one of ..., got '...'") for an unknown name.
void ValidateScenario(const std::string& scenario);

}  // namespace qs
