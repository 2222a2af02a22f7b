// FrameStats: frame times of the UI loop, for the status panel and `quadsight --stats`.
// Plain data, no UI dependency; times in milliseconds as the names say.
#pragma once

#include <cstddef>
#include <vector>

namespace qs::ui {

class FrameStats {
 public:
  void Add(double frame_ms) { frames_ms_.push_back(frame_ms); }
  std::size_t count() const { return frames_ms_.size(); }
  double Percentile(double q) const;  // q in [0, 1]; 0 when empty
  double median_ms() const { return Percentile(0.5); }
  double p95_ms() const { return Percentile(0.95); }
  double last_ms() const { return frames_ms_.empty() ? 0.0 : frames_ms_.back(); }

 private:
  std::vector<double> frames_ms_;
};

}  // namespace qs::ui
