// HeightEstimate: what every height source reports and what the controller flies on
// (DESIGN.md, The pipeline): the rig's height above the landmark plane with its standard
// deviation, a validity flag and the source. Never NaN: an invalid estimate carries a reason.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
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
  // The part of sigma_m (in quadrature, <= sigma_m) that is fixed over a flight: a calibration's
  // errors, which more frames do not average away (the fusion filter keeps it as a floor). 0:
  // none known.
  double sigma_systematic_m = 0.0;
};

// Beyond any room and any landmark a ground station tracks: a larger height is the product of
// absurd parameters (a focal length of 1e300 px), never a measurement.
constexpr double kMaxPlausibleHeightM = 1000.0;

// Why (h_m, sigma_m) cannot be marked valid, or "" when it can: h finite in (0, max_h_m], sigma
// finite and > 0. max_h_m: what the rig can see (below kMaxPlausibleHeightM).
inline std::string ImplausibleHeightReason(double h_m, double sigma_m, double max_h_m = kMaxPlausibleHeightM) {
  if (!std::isfinite(h_m) || !(h_m > 0.0)) return "height not finite and positive";
  if (!(h_m <= max_h_m)) {
    const auto g = [](double x) {  // 6 significant digits: "180427", "4.5", "1e+305"
      char b[32];
      std::snprintf(b, sizeof b, "%.6g", x);
      return std::string(b);
    };
    return "height " + g(h_m) + " m beyond the " + g(max_h_m) + " m this rig can measure";
  }
  if (!std::isfinite(sigma_m) || !(sigma_m > 0.0)) return "sigma not finite and positive";
  return "";
}

// The height beyond which the landmark's image is under 1 px in radius (f r / 1 px), capped.
inline double MaxVisibleHeightM(double f_px, double landmark_radius_m) {
  const double h = f_px * landmark_radius_m;
  return std::isfinite(h) && h > 0.0 ? std::min(h, kMaxPlausibleHeightM) : kMaxPlausibleHeightM;
}

// An estimate from an estimator's result: h and sigma when valid, the reason (and zeros) when not.
// A result marked valid that fails ImplausibleHeightReason is made invalid with that reason: no
// estimate carries NaN, infinity, a zero sigma or an absurd height as valid.
inline HeightEstimate MakeHeightEstimate(std::int64_t t_ns, HeightSource source, bool valid, double h_m, double sigma_m,
                                         const std::string& reason) {
  HeightEstimate e;
  e.t_ns = t_ns;
  e.source = source;
  std::string why = reason;
  if (valid) {
    why = ImplausibleHeightReason(h_m, sigma_m);
    valid = why.empty();
  }
  e.valid = valid;
  if (valid) {
    e.h_m = h_m;
    e.sigma_m = sigma_m;
  } else {
    e.reason = why;
  }
  return e;
}

}  // namespace qs
