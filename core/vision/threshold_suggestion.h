// Threshold suggestion: from a region the operator marks on the landmark (a click with a radius,
// or a dragged rectangle), propose HsvThresholds that accept the region and reject the background
// around it, and score any thresholds on the same split.
//
// Inputs: an 8-bit BGR image (CV_8UC3), converted with cv::cvtColor(COLOR_BGR2HSV), so hue is on
// OpenCV's 8-bit scale (0..179, twice-degrees) and S, V on 0..255; the region in pixels, in
// OpenCV's pixel-centre convention ((0, 0) is the centre of the top-left pixel).
//
// Which pixels (d is a pixel centre's normalised distance from the region's centre):
//   disk (center c, radius r):   d = |p - c| / r                         (Euclidean)
//   rectangle (x, y, w, h):      d = max(|p.x - c.x| / (w/2), |p.y - c.y| / (h/2)),
//                                c = (x + (w - 1)/2, y + (h - 1)/2)     (so d <= 1 is the rect)
//   region     = pixels with d <= 1,
//   background = pixels with background_inner_scale < d <= background_outer_scale (defaults 1.5
//                and 3: for a disk the annulus between 1.5 r and 3 r; for a rectangle the frame
//                between the rectangle scaled by 1.5 and by 3 about its centre),
// both clipped to the image. The gap between region and background leaves room for the
// landmark's anti-aliased or blurred rim, so click with a radius of about 0.67 to 1 times the
// landmark's own: the background must lie outside the landmark.
//
// Method (SuggestThresholds), deterministic (integer counts, fixed tie-breaks, no randomness):
//  1. Hue is circular and meaningless at low saturation. The region's chromatic pixels
//     (S >= min_saturation) fill a 180-bin circular hue histogram; the shortest arc of the circle
//     that holds `coverage` of them (equivalently, the complement of the widest low gap) is the
//     hue window, widened by hue_margin bins each side; it wraps through 0 (h_lo > h_hi) when the
//     arc crosses 0, as red does. s_lo never goes below min_saturation, so the thresholds never
//     accept a pixel whose hue is noise. If fewer than half the region's pixels are chromatic the
//     region is achromatic (white, grey, black): the hue window is the whole circle and S and V
//     both get a low and a high bound.
//  2. s_lo and v_lo are the (1 - coverage) percentiles of S and V over the chromatic region
//     pixels inside the hue arc, less s_margin / v_margin (V gets the larger margin, as it is the
//     channel that changes with lighting); s_hi = v_hi = 255. (Achromatic: percentiles at both
//     ends, over all region pixels, each widened by its margin.)
//  3. These loose bounds are then only tightened against the background: a coordinate search
//     over the six bounds (h_lo, h_hi, s_lo, s_hi, v_lo, v_hi, in that order, at most
//     max_search_passes passes) sets each bound, with the other five fixed, to the value between
//     its loose start and the opposite bound that maximises separability. Among equal scores the
//     loosest value wins, so a bound moves only where background pixels sit in its margin; a
//     bound that does move goes halfway across the empty gap between the background pixels it
//     now rejects and the region pixels it keeps (the middle of the run of equal scores), not
//     right against the background. Each step is exact (integer counts) and costs one pass over
//     the pixels plus a 256-bin cumulative histogram.
//
// Scores (ScoreThresholds, and the numbers SuggestThresholds returns for its own thresholds):
// inside_fraction = accepted region pixels / region pixels (all of them, achromatic ones too);
// outside_fraction = rejected background pixels / background pixels;
// separability = inside_fraction * outside_fraction, in [0, 1]: 1 for a perfect split, and a
// window that accepts everything or nothing scores 0. Acceptance is HsvThresholds::Contains,
// which equals cv::inRange on the HSV image (two ranges OR-ed when the hue wraps).
//
// Throws std::invalid_argument whose message starts with the argument's name ("bgr: ...",
// "center_px: ...", "radius_px: ...", "region: ...", "options.coverage: ...", "thresholds.h_lo:
// ...") for: an empty image or one that is not CV_8UC3; a centre or radius that is not finite;
// radius <= 0; a rectangle with width or height <= 0; a region with no pixel inside the image;
// a background that has no pixel inside the image (the region covers it all); invalid options;
// invalid thresholds (HsvThresholds::Validate).
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <string>

#include "core/base/field_spec.h"
#include "core/vision/hsv_thresholds.h"

namespace qs {

// How SuggestThresholds estimates, and which pixels it compares. Defaults suit a saturated
// landmark clicked with about 0.7 of its radius.
struct SuggestOptions {
  double coverage = 0.99;      // fraction of the region's chromatic pixels the hue arc holds, and
                               // 1 - coverage is the S / V percentile of the low bounds
  int min_saturation = 40;     // S below this: hue is noise, left out of the hue arc (0..255)
  int hue_margin = 2;          // bins added to each end of the hue arc (OpenCV hue, 2 deg each)
  int s_margin = 20;           // subtracted from the S percentile (0..255 levels)
  int v_margin = 30;           // subtracted from the V percentile (0..255 levels)
  int max_search_passes = 10;  // passes of the background coordinate search; 0: loose bounds only
  double background_inner_scale = 1.5;  // background starts beyond this many region radii
  double background_outer_scale = 3.0;  // and ends here (> inner)

  // Throws std::invalid_argument("<prefix>coverage: expected ...") for the first bad field.
  void Validate(const std::string& prefix = "") const;

  template <class V>
  void Fields(V& v) {
    v.Field(
        "coverage", coverage,
        FieldSpec::Closed(0.5, 1, "fraction of the region's chromatic pixels the hue arc holds"));
    v.Field("min_saturation", min_saturation,
            FieldSpec::Closed(0, 255, "lowest saturation with a meaningful hue (0..255)"));
    v.Field("hue_margin", hue_margin,
            FieldSpec::Closed(0, 89, "bins added to each end of the hue arc (OpenCV hue)"));
    v.Field("s_margin", s_margin,
            FieldSpec::Closed(0, 255, "levels below the S percentile for s_lo"));
    v.Field("v_margin", v_margin,
            FieldSpec::Closed(0, 255, "levels below the V percentile for v_lo"));
    v.Field("max_search_passes", max_search_passes,
            FieldSpec::Closed(0, 1000, "passes of the background coordinate search; 0: none"));
    v.Field("background_inner_scale", background_inner_scale,
            FieldSpec::Closed(1, 1e6, "background starts beyond this many region radii"));
    v.Field("background_outer_scale", background_outer_scale,
            FieldSpec::Closed(1, 1e6, "background ends at this many region radii (> inner)"));
  }
};

struct ThresholdSuggestion {
  HsvThresholds thresholds;
  double inside_fraction = 0;       // fraction of the region's pixels the thresholds accept
  double outside_fraction = 0;      // fraction of the background pixels they reject
  double separability = 0;          // inside_fraction * outside_fraction, in [0, 1]
  int region_pixels = 0;            // pixels in the region (clipped to the image)
  int background_pixels = 0;        // pixels in the background ring (clipped to the image)
  int region_chromatic_pixels = 0;  // region pixels with S >= options.min_saturation
};

// Region: the disk of radius_px about center_px (pixels), see the header comment.
ThresholdSuggestion SuggestThresholds(const cv::Mat& bgr, const cv::Point2d& center_px,
                                      double radius_px, const SuggestOptions& options = {});
// Region: the rectangle (clipped to the image).
ThresholdSuggestion SuggestThresholds(const cv::Mat& bgr, const cv::Rect& region,
                                      const SuggestOptions& options = {});

// Scores t on the same region / background split as SuggestThresholds (the UI shows the current
// thresholds' score). Only options.background_*_scale are used.
ThresholdSuggestion ScoreThresholds(const cv::Mat& bgr, const cv::Point2d& center_px,
                                    double radius_px, const HsvThresholds& t,
                                    const SuggestOptions& options = {});
ThresholdSuggestion ScoreThresholds(const cv::Mat& bgr, const cv::Rect& region,
                                    const HsvThresholds& t, const SuggestOptions& options = {});

}  // namespace qs
