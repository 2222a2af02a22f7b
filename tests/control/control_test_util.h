// Closed-loop helpers for the control tests: step a QuadModel under a controller at 1 kHz and
// measure a step response.
#pragma once

#include <cmath>
#include <vector>

namespace qs::testing_util {

struct StepMetrics {
  double rise_s = -1.0;      // 10 % to 90 % of the step
  double overshoot = 0.0;    // fraction of the step beyond the target
  double settling_s = -1.0;  // last time outside +-2 % of the step
};

// y: samples at dt of the response, from y0 towards y1.
inline StepMetrics Measure(const std::vector<double>& y, double y0, double y1, double dt) {
  StepMetrics m;
  const double span = y1 - y0;
  double t10 = -1, t90 = -1, peak = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double f = (y[i] - y0) / span;
    if (t10 < 0 && f >= 0.1) t10 = i * dt;
    if (t90 < 0 && f >= 0.9) t90 = i * dt;
    peak = std::max(peak, f - 1.0);
    if (std::abs(f - 1.0) > 0.02) m.settling_s = (i + 1) * dt;
  }
  m.rise_s = t10 >= 0 && t90 >= 0 ? t90 - t10 : -1.0;
  m.overshoot = peak;
  return m;
}

}  // namespace qs::testing_util
