#include "core/vision/threshold_suggestion.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace qs {
namespace {

constexpr int kHueBins = 180;

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string ImageSize(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

// Visitor over SuggestOptions::Fields that throws for the first value its FieldSpec rejects.
struct RangeCheck {
  const std::string& prefix;
  void Field(const char* name, const int& x, const FieldSpec& spec) const {
    if (!spec.Accepts(static_cast<double>(x))) {
      throw std::invalid_argument(prefix + name + ": expected " + spec.Expected(true) + ", got " +
                                  std::to_string(x));
    }
  }
  void Field(const char* name, const double& x, const FieldSpec& spec) const {
    if (!spec.Accepts(x)) {
      throw std::invalid_argument(prefix + name + ": expected " + spec.Expected(false) + ", got " +
                                  Num(x));
    }
  }
};

// The region, as a centre and the half extents that normalise distances to it (d = 1 on its
// boundary); a disk has half_x = half_y = r and a Euclidean d, a rectangle a Chebyshev one.
struct RegionShape {
  double cx = 0, cy = 0, half_x = 0, half_y = 0;
  bool disk = true;
  std::string arg;  // the argument to name in messages: "center_px" or "region"
};

// The HSV pixels of the region and of its background ring, in row-major scan order.
struct Split {
  std::vector<cv::Vec3b> region;
  std::vector<cv::Vec3b> background;
};

int ClampToInt(double x, int lo, int hi) {
  if (!(x >= lo)) return lo;  // also NaN
  if (x > hi) return hi;
  return static_cast<int>(x);
}

void CheckImage(const cv::Mat& bgr) {
  if (bgr.empty()) throw std::invalid_argument("bgr: the image is empty");
  if (bgr.type() != CV_8UC3) {
    throw std::invalid_argument("bgr: expected an 8-bit 3-channel BGR image (CV_8UC3), got " +
                                cv::typeToString(bgr.type()));
  }
}

RegionShape DiskShape(const cv::Point2d& center_px, double radius_px) {
  if (!std::isfinite(center_px.x) || !std::isfinite(center_px.y)) {
    throw std::invalid_argument("center_px: expected a finite point, got (" + Num(center_px.x) +
                                ", " + Num(center_px.y) + ")");
  }
  if (!std::isfinite(radius_px) || radius_px <= 0) {
    throw std::invalid_argument("radius_px: expected a finite number > 0, got " + Num(radius_px));
  }
  return {center_px.x, center_px.y, radius_px, radius_px, true, "center_px"};
}

RegionShape RectShape(const cv::Rect& region) {
  if (region.width <= 0 || region.height <= 0) {
    throw std::invalid_argument("region: expected a rectangle with width and height > 0, got " +
                                std::to_string(region.width) + "x" + std::to_string(region.height));
  }
  return {region.x + (region.width - 1) / 2.0,
          region.y + (region.height - 1) / 2.0,
          region.width / 2.0,
          region.height / 2.0,
          false,
          "region"};
}

std::string Describe(const RegionShape& shape) {
  if (shape.disk) {
    return "the disk of radius " + Num(shape.half_x) + " px about (" + Num(shape.cx) + ", " +
           Num(shape.cy) + ")";
  }
  return "the rectangle of " + Num(2 * shape.half_x) + "x" + Num(2 * shape.half_y) +
         " px centred at (" + Num(shape.cx) + ", " + Num(shape.cy) + ")";
}

// Region: d <= 1; background: inner < d <= outer (see the header), clipped to the image. Only the
// bounding box of the background is converted to HSV.
Split MakeSplit(const cv::Mat& bgr, const RegionShape& shape, const SuggestOptions& options) {
  const double inner = options.background_inner_scale, outer = options.background_outer_scale;
  const double ext_x = outer * shape.half_x, ext_y = outer * shape.half_y;
  const int x0 = ClampToInt(std::ceil(shape.cx - ext_x), 0, bgr.cols);
  const int x1 = ClampToInt(std::floor(shape.cx + ext_x), -1, bgr.cols - 1);
  const int y0 = ClampToInt(std::ceil(shape.cy - ext_y), 0, bgr.rows);
  const int y1 = ClampToInt(std::floor(shape.cy + ext_y), -1, bgr.rows - 1);

  Split split;
  if (x0 <= x1 && y0 <= y1) {
    cv::Mat hsv;
    cv::cvtColor(bgr(cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1)), hsv, cv::COLOR_BGR2HSV);
    const double r2 = shape.half_x * shape.half_x;
    const double inner2 = inner * inner * r2, outer2 = outer * outer * r2;
    for (int y = y0; y <= y1; ++y) {
      const cv::Vec3b* row = hsv.ptr<cv::Vec3b>(y - y0);
      const double dy = y - shape.cy;
      for (int x = x0; x <= x1; ++x) {
        const double dx = x - shape.cx;
        bool in_region, in_background;
        if (shape.disk) {
          const double dist2 = dx * dx + dy * dy;
          in_region = dist2 <= r2;
          in_background = dist2 > inner2 && dist2 <= outer2;
        } else {
          const double ax = std::abs(dx), ay = std::abs(dy);
          in_region = ax <= shape.half_x && ay <= shape.half_y;
          const bool in_inner = ax <= inner * shape.half_x && ay <= inner * shape.half_y;
          const bool in_outer = ax <= outer * shape.half_x && ay <= outer * shape.half_y;
          in_background = in_outer && !in_inner;
        }
        if (in_region) split.region.push_back(row[x - x0]);
        if (in_background) split.background.push_back(row[x - x0]);
      }
    }
  }
  if (split.region.empty()) {
    throw std::invalid_argument(shape.arg + ": " + Describe(shape) +
                                " holds no pixel centre of the " + ImageSize(bgr) + " image");
  }
  if (split.background.empty()) {
    throw std::invalid_argument(std::string(shape.disk ? "radius_px" : "region") +
                                ": the background ring around " + Describe(shape) + " (" +
                                Num(inner) + " to " + Num(outer) +
                                " times its size) holds no pixel of the " + ImageSize(bgr) +
                                " image; mark a smaller region");
  }
  return split;
}

ThresholdSuggestion Score(const Split& split, const HsvThresholds& t, int min_saturation) {
  ThresholdSuggestion out;
  out.thresholds = t;
  out.region_pixels = static_cast<int>(split.region.size());
  out.background_pixels = static_cast<int>(split.background.size());
  int accepted = 0;
  for (const cv::Vec3b& p : split.region) {
    if (t.Contains(p[0], p[1], p[2])) ++accepted;
    if (p[1] >= min_saturation) ++out.region_chromatic_pixels;
  }
  int rejected = 0;
  for (const cv::Vec3b& p : split.background) {
    if (!t.Contains(p[0], p[1], p[2])) ++rejected;
  }
  out.inside_fraction = static_cast<double>(accepted) / out.region_pixels;
  out.outside_fraction = static_cast<double>(rejected) / out.background_pixels;
  out.separability = out.inside_fraction * out.outside_fraction;
  return out;
}

int Mod180(int h) {
  return ((h % kHueBins) + kHueBins) % kHueBins;
}

// How many of n pixels "coverage" asks for: ceil(coverage * n), at least 1. The small slack keeps
// 0.07 * 100 = 7.000000000000001 at 7.
std::int64_t Target(double coverage, std::int64_t n) {
  const auto t = static_cast<std::int64_t>(std::ceil(coverage * static_cast<double>(n) - 1e-6));
  return std::clamp<std::int64_t>(t, 1, n);
}

// The k-th smallest (0-based) value of a 256-bin histogram.
int KthValue(const std::array<std::int64_t, 256>& hist, std::int64_t k) {
  std::int64_t cum = 0;
  for (int v = 0; v < 256; ++v) {
    cum += hist[v];
    if (cum > k) return v;
  }
  return 255;
}

// The search state. The hue window is [lo_u, hi_u] on the unwrapped hue axis (a pixel's hue h is
// inside when (h - lo_u) mod 180 <= hi_u - lo_u), 0 <= hi_u - lo_u <= 179, so moving a hue bound
// never needs a case for the wrap.
struct Bounds {
  int lo_u = 0, hi_u = 179;
  int s_lo = 0, s_hi = 255, v_lo = 0, v_hi = 255;

  bool HueIn(int h) const { return Mod180(h - lo_u) <= hi_u - lo_u; }

  HsvThresholds ToThresholds() const {
    HsvThresholds t;
    if (hi_u - lo_u >= kHueBins - 1) {
      t.h_lo = 0;
      t.h_hi = kHueBins - 1;
    } else {
      t.h_lo = Mod180(lo_u);
      t.h_hi = Mod180(hi_u);
    }
    t.s_lo = s_lo;
    t.s_hi = s_hi;
    t.v_lo = v_lo;
    t.v_hi = v_hi;
    return t;
  }
};

enum class Coord { kHLo, kHHi, kSLo, kSHi, kVLo, kVHi };

// Does p pass every bound except `skip` (both hue bounds are skipped together, since a hue
// coordinate's key below already encodes the fixed hue bound)?
bool PassesExcept(const cv::Vec3b& p, const Bounds& b, Coord skip) {
  const bool hue_skipped = skip == Coord::kHLo || skip == Coord::kHHi;
  if (!hue_skipped && !b.HueIn(p[0])) return false;
  if (skip != Coord::kSLo && p[1] < b.s_lo) return false;
  if (skip != Coord::kSHi && p[1] > b.s_hi) return false;
  if (skip != Coord::kVLo && p[2] < b.v_lo) return false;
  if (skip != Coord::kVHi && p[2] > b.v_hi) return false;
  return true;
}

// Every coordinate is recast as "p is accepted iff Key(p) <= limit", limit in [min, max], max the
// loosest; SetLimit writes a limit back into the bounds.
int Key(const cv::Vec3b& p, const Bounds& b, Coord c) {
  switch (c) {
    case Coord::kHLo:
      return Mod180(b.hi_u - p[0]);
    case Coord::kHHi:
      return Mod180(p[0] - b.lo_u);
    case Coord::kSLo:
      return 255 - p[1];
    case Coord::kSHi:
      return p[1];
    case Coord::kVLo:
      return 255 - p[2];
    case Coord::kVHi:
      return p[2];
  }
  return 0;
}

void LimitRange(const Bounds& b, const Bounds& loose, Coord c, int* min_limit, int* max_limit) {
  switch (c) {
    case Coord::kHLo:
      *min_limit = 0;
      *max_limit = b.hi_u - loose.lo_u;
      return;
    case Coord::kHHi:
      *min_limit = 0;
      *max_limit = loose.hi_u - b.lo_u;
      return;
    case Coord::kSLo:
      *min_limit = 255 - b.s_hi;
      *max_limit = 255 - loose.s_lo;
      return;
    case Coord::kSHi:
      *min_limit = b.s_lo;
      *max_limit = loose.s_hi;
      return;
    case Coord::kVLo:
      *min_limit = 255 - b.v_hi;
      *max_limit = 255 - loose.v_lo;
      return;
    case Coord::kVHi:
      *min_limit = b.v_lo;
      *max_limit = loose.v_hi;
      return;
  }
}

void SetLimit(Bounds* b, Coord c, int limit) {
  switch (c) {
    case Coord::kHLo:
      b->lo_u = b->hi_u - limit;
      return;
    case Coord::kHHi:
      b->hi_u = b->lo_u + limit;
      return;
    case Coord::kSLo:
      b->s_lo = 255 - limit;
      return;
    case Coord::kSHi:
      b->s_hi = limit;
      return;
    case Coord::kVLo:
      b->v_lo = 255 - limit;
      return;
    case Coord::kVHi:
      b->v_hi = limit;
      return;
  }
}

// Sets coordinate c to its best limit given the other five bounds; returns whether it changed.
// Separability is accepted * rejected / (R * B), so comparing the integer products is exact.
bool ImproveCoordinate(const Split& split, const Bounds& loose, Coord c, Bounds* b) {
  std::array<std::int64_t, 256> in_hist{}, bg_hist{};
  for (const cv::Vec3b& p : split.region) {
    if (PassesExcept(p, *b, c)) ++in_hist[Key(p, *b, c)];
  }
  for (const cv::Vec3b& p : split.background) {
    if (PassesExcept(p, *b, c)) ++bg_hist[Key(p, *b, c)];
  }
  int min_limit = 0, max_limit = 0;
  LimitRange(*b, loose, c, &min_limit, &max_limit);
  // Cumulative counts up to each limit.
  std::array<std::int64_t, 256> in_cum{}, bg_cum{};
  std::int64_t in_sum = 0, bg_sum = 0;
  for (int k = 0; k < 256; ++k) {
    in_sum += in_hist[k];
    bg_sum += bg_hist[k];
    in_cum[k] = in_sum;
    bg_cum[k] = bg_sum;
  }
  const auto background = static_cast<std::int64_t>(split.background.size());
  int best_limit = max_limit;
  std::int64_t best = -1;
  for (int limit = max_limit; limit >= min_limit; --limit) {  // loosest first: ties keep it
    const std::int64_t score = in_cum[limit] * (background - bg_cum[limit]);
    if (score > best) {
      best = score;
      best_limit = limit;
    }
  }
  // Where the background forced the bound in, centre it in the run of equally good limits below,
  // i.e. halfway across the empty gap between the background it now rejects and the region
  // pixels it keeps, rather than right against the background.
  if (best_limit < max_limit) {
    int tight_end = best_limit;
    while (tight_end > min_limit &&
           in_cum[tight_end - 1] * (background - bg_cum[tight_end - 1]) == best) {
      --tight_end;
    }
    best_limit = (tight_end + best_limit + 1) / 2;
  }
  Bounds next = *b;
  SetLimit(&next, c, best_limit);
  const bool changed = next.lo_u != b->lo_u || next.hi_u != b->hi_u || next.s_lo != b->s_lo ||
                       next.s_hi != b->s_hi || next.v_lo != b->v_lo || next.v_hi != b->v_hi;
  *b = next;
  return changed;
}

// Steps 1 and 2 of the method: the loose bounds from the region alone. Sets *chromatic.
Bounds LooseBounds(const Split& split, const SuggestOptions& options, bool* chromatic) {
  std::array<std::int64_t, kHueBins> hue_hist{};
  std::int64_t n_chromatic = 0;
  for (const cv::Vec3b& p : split.region) {
    if (p[1] >= options.min_saturation) {
      ++hue_hist[p[0] % kHueBins];
      ++n_chromatic;
    }
  }
  const auto n_region = static_cast<std::int64_t>(split.region.size());
  *chromatic = 2 * n_chromatic >= n_region && n_chromatic > 0;

  Bounds b;
  if (!*chromatic) {
    // Hue is noise for most of the region: whole hue circle, S and V windowed at both ends.
    std::array<std::int64_t, 256> s_hist{}, v_hist{};
    for (const cv::Vec3b& p : split.region) {
      ++s_hist[p[1]];
      ++v_hist[p[2]];
    }
    const std::int64_t k_hi = Target(options.coverage, n_region) - 1;
    const std::int64_t k_lo = n_region - 1 - k_hi;
    b.s_lo = std::max(0, KthValue(s_hist, k_lo) - options.s_margin);
    b.s_hi = std::min(255, KthValue(s_hist, k_hi) + options.s_margin);
    b.v_lo = std::max(0, KthValue(v_hist, k_lo) - options.v_margin);
    b.v_hi = std::min(255, KthValue(v_hist, k_hi) + options.v_margin);
    return b;
  }

  // The shortest arc holding `target` chromatic pixels; among arcs of that length the fullest,
  // then the lowest start. prefix[i] = pixels in bins [0, i) of the doubled circle.
  const std::int64_t target = Target(options.coverage, n_chromatic);
  std::array<std::int64_t, 2 * kHueBins + 1> prefix{};
  for (int i = 0; i < 2 * kHueBins; ++i) prefix[i + 1] = prefix[i] + hue_hist[i % kHueBins];
  int arc_start = 0, arc_length = kHueBins;
  for (int length = 1; length <= kHueBins; ++length) {
    std::int64_t best = -1;
    for (int start = 0; start < kHueBins; ++start) {
      const std::int64_t count = prefix[start + length] - prefix[start];
      if (count > best) {
        best = count;
        arc_start = start;
      }
    }
    if (best >= target) {
      arc_length = length;
      break;
    }
  }

  // S and V percentiles over the chromatic pixels the arc holds.
  std::array<std::int64_t, 256> s_hist{}, v_hist{};
  std::int64_t n_arc = 0;
  for (const cv::Vec3b& p : split.region) {
    if (p[1] >= options.min_saturation && Mod180(p[0] - arc_start) < arc_length) {
      ++s_hist[p[1]];
      ++v_hist[p[2]];
      ++n_arc;
    }
  }
  const std::int64_t k_lo = n_arc - Target(options.coverage, n_arc);
  b.s_lo = std::max(options.min_saturation, KthValue(s_hist, k_lo) - options.s_margin);
  b.v_lo = std::max(0, KthValue(v_hist, k_lo) - options.v_margin);
  b.s_hi = 255;
  b.v_hi = 255;

  const int lo_u = arc_start - options.hue_margin;
  const int hi_u = arc_start + arc_length - 1 + options.hue_margin;
  if (hi_u - lo_u >= kHueBins - 1) {
    b.lo_u = 0;
    b.hi_u = kHueBins - 1;
  } else {
    b.lo_u = Mod180(lo_u);
    b.hi_u = b.lo_u + (hi_u - lo_u);
  }
  return b;
}

ThresholdSuggestion Suggest(const cv::Mat& bgr, const RegionShape& shape,
                            const SuggestOptions& options) {
  const Split split = MakeSplit(bgr, shape, options);
  bool chromatic = false;
  const Bounds loose = LooseBounds(split, options, &chromatic);

  // Step 3: tighten against the background. In an achromatic region the hue stays whole.
  static constexpr Coord kAll[] = {Coord::kHLo, Coord::kHHi, Coord::kSLo,
                                   Coord::kSHi, Coord::kVLo, Coord::kVHi};
  Bounds b = loose;
  for (int pass = 0; pass < options.max_search_passes; ++pass) {
    bool changed = false;
    for (const Coord c : kAll) {
      if (!chromatic && (c == Coord::kHLo || c == Coord::kHHi)) continue;
      changed = ImproveCoordinate(split, loose, c, &b) || changed;
    }
    if (!changed) break;
  }
  return Score(split, b.ToThresholds(), options.min_saturation);
}

}  // namespace

void SuggestOptions::Validate(const std::string& prefix) const {
  SuggestOptions copy = *this;  // Fields() takes its members by non-const reference
  RangeCheck check{prefix};
  copy.Fields(check);
  if (!(background_outer_scale > background_inner_scale)) {
    throw std::invalid_argument(
        prefix + "background_outer_scale: expected a number greater than background_inner_scale (" +
        Num(background_inner_scale) + "), got " + Num(background_outer_scale));
  }
}

ThresholdSuggestion SuggestThresholds(const cv::Mat& bgr, const cv::Point2d& center_px,
                                      double radius_px, const SuggestOptions& options) {
  CheckImage(bgr);
  const RegionShape shape = DiskShape(center_px, radius_px);
  options.Validate("options.");
  return Suggest(bgr, shape, options);
}

ThresholdSuggestion SuggestThresholds(const cv::Mat& bgr, const cv::Rect& region,
                                      const SuggestOptions& options) {
  CheckImage(bgr);
  const RegionShape shape = RectShape(region);
  options.Validate("options.");
  return Suggest(bgr, shape, options);
}

ThresholdSuggestion ScoreThresholds(const cv::Mat& bgr, const cv::Point2d& center_px,
                                    double radius_px, const HsvThresholds& t,
                                    const SuggestOptions& options) {
  CheckImage(bgr);
  const RegionShape shape = DiskShape(center_px, radius_px);
  t.Validate("thresholds.");
  options.Validate("options.");
  return Score(MakeSplit(bgr, shape, options), t, options.min_saturation);
}

ThresholdSuggestion ScoreThresholds(const cv::Mat& bgr, const cv::Rect& region,
                                    const HsvThresholds& t, const SuggestOptions& options) {
  CheckImage(bgr);
  const RegionShape shape = RectShape(region);
  t.Validate("thresholds.");
  options.Validate("options.");
  return Score(MakeSplit(bgr, shape, options), t, options.min_saturation);
}

}  // namespace qs
