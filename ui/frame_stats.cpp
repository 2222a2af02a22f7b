#include "ui/frame_stats.h"

#include <algorithm>
#include <cmath>

namespace qs::ui {

double FrameStats::Percentile(double q) const {
  if (frames_ms_.empty()) return 0.0;
  std::vector<double> sorted = frames_ms_;
  std::sort(sorted.begin(), sorted.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, sorted.size() - 1);
  return sorted[i] + (pos - static_cast<double>(i)) * (sorted[j] - sorted[i]);
}

}  // namespace qs::ui
