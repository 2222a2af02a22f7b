#include "core/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/config/config.h"

namespace qs {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

void ValidateScenario(const std::string& scenario) {
  const std::vector<std::string>& names = ScenarioNames();
  if (std::find(names.begin(), names.end(), scenario) != names.end()) return;
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i) list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  throw std::invalid_argument("scenario: expected " + list + ", got '" + scenario + "'");
}

ScenarioCommand ScenarioAt(const std::string& scenario, double t, double period_s, double hover_height_m) {
  ValidateScenario(scenario);
  ScenarioCommand c;
  c.h_m = hover_height_m;
  const double period = period_s > 0 ? period_s : kDefaultScenarioPeriodS;
  const double t_rep = std::fmod(std::max(0.0, t), period);
  if (scenario == "staircase") {
    const double dwell = period / 9.0;
    const int k = std::min(8, static_cast<int>(std::floor(t_rep / dwell)));
    c.h_m = 0.5 + 0.5 * k;
  } else if (scenario == "step") {
    if (t_rep >= period / 3.0) c.h_m = hover_height_m + 0.5;
  } else if (scenario == "figure17") {
    // A figure eight (lemniscate of Gerono) around the landmark, starting over it; the first
    // 2 s hold still so the loops start from a settled hover.
    const double s = std::max(0.0, t - 2.0) * 2 * kPi / 20.0;
    c.offset_W = Eigen::Vector2d(0.4 * std::sin(s), 0.2 * std::sin(s) * std::cos(s));
  }
  return c;
}

double ScenarioSmoothHeight(const std::string& scenario, double t, double period_s, double hover_height_m,
                            double ramp_s) {
  const double h = ScenarioAt(scenario, t, period_s, hover_height_m).h_m;
  if (scenario != "staircase" && scenario != "step") return h;
  const double period = period_s > 0 ? period_s : kDefaultScenarioPeriodS;
  const double t0 = std::max(0.0, t);
  const double cycle_start = std::floor(t0 / period) * period;
  const double t_rep = t0 - cycle_start;
  // The last change at or before t: the start of the dwell (staircase) or of the step's half.
  double t_change = 0.0;
  if (scenario == "staircase") {
    const double dwell = period / 9.0;
    t_change = cycle_start + std::min(8.0, std::floor(t_rep / dwell)) * dwell;
  } else {
    t_change = cycle_start + (t_rep >= period / 3.0 ? period / 3.0 : 0.0);
  }
  if (t_change <= 0.0 || t0 - t_change >= ramp_s) return h;
  const double before = ScenarioAt(scenario, t_change - 1e-9 * period, period, hover_height_m).h_m;
  const double x = (t0 - t_change) / ramp_s;
  return before + (h - before) * (0.5 - 0.5 * std::cos(kPi * x));
}

}  // namespace qs
