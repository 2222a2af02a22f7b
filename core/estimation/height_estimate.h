// HeightEstimate: what every height source reports and what the controller flies on
// (DESIGN.md, The pipeline): the rig's height above the landmark plane with its standard
// deviation, a validity flag and the source. Never NaN: an invalid estimate carries a reason.
#pragma once

#include <cstdint>
#include <string>

namespace qs {

enum class HeightSource { kStereo, kVergence, kMonocular, kFused };
const char* HeightSourceName(HeightSource s);  // "stereo" | "vergence" | "monocular" | "fused"

struct HeightEstimate {
  std::int64_t t_ns = 0;
  HeightSource source = HeightSource::kStereo;
  bool valid = false;
  double h_m = 0.0;      // z_W of the rig origin (m); 0 when invalid
  double sigma_m = 0.0;  // standard deviation (m); 0 when invalid
  std::string reason;    // why invalid ("" when valid)
};

// An estimate from an estimator's result: h and sigma when valid, the reason (and zeros) when not.
inline HeightEstimate MakeHeightEstimate(std::int64_t t_ns, HeightSource source, bool valid, double h_m, double sigma_m,
                                         const std::string& reason) {
  HeightEstimate e;
  e.t_ns = t_ns;
  e.source = source;
  e.valid = valid;
  if (valid) {
    e.h_m = h_m;
    e.sigma_m = sigma_m;
  } else {
    e.reason = reason;
  }
  return e;
}

}  // namespace qs
