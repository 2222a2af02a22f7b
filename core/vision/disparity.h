// Dense disparity of a rectified stereo pair, for display: one interface over three matchers.
//
//   poc   hierarchical block matching by 1-D phase-only correlation along the rows (the paper's
//         phase-based matching; Shibahara et al., "A sub-pixel stereo correspondence technique
//         based on 1D phase-only correlation", ICIP 2007), coarse to fine over an image pyramid,
//         evaluated on a grid and interpolated, with a left-right consistency check.
//   bm    OpenCV's cv::StereoBM (sum of absolute differences over a block).
//   sgbm  OpenCV's cv::StereoSGBM (semi-global matching).
//
// Inputs: a rectified pair, 8-bit grey (CV_8UC1) or BGR (CV_8UC3), both of one size and type.
// Output: the disparity of the LEFT image in pixels, float, with the sign convention of
// ../shared/data/MANIFEST.md, x_right = x_left - d (d >= 0), +inf where there is no estimate
// (occluded, textureless, failed the left-right check, outside the search range), and a
// confidence in [0, 1] (0 where invalid). No NaN anywhere in the output.
//
// POC in short (disparity.cpp has the details):
//   1. An image pyramid (cv::pyrDown), deep enough that the coarsest level's whole range fits a
//      POC window, and at least two levels.
//   2. Per row and per window position, the Hann-windowed spectrum of a poc_window_width_px wide
//      segment is kept as phasors of its lowest frequencies (the band limit). A sliding DFT makes
//      each spectrum O(bins) instead of O(N log N); rows are computed on demand into a small ring.
//   3. On a grid (every poc_grid_step_px in x and y) the phasor products of poc_window_rows rows
//      are summed into the cross-power spectrum (1-D POC along the epipolar line, averaged over
//      rows), the POC function is read over the search range and its highest peak taken; the
//      sub-pixel shift is the phase step between neighbouring bins. At finer levels the search
//      spans twice the coarser estimates of the 3 x 3 neighbourhood +-poc_search_radius_px, and
//      the other image's window is placed on the coarser estimate.
//   4. The right image's map is matched the same way; a grid point whose match there disagrees by
//      more than left_right_tolerance_px is invalid. Coarser levels fill their holes with the
//      background's value and a median before they guide the next level.
//   5. The full-resolution grid is interpolated to every pixel over its valid neighbours; across a
//      depth edge (neighbours more than 2 px apart) a pixel takes the neighbour whose 3 x 3 patch
//      matches best instead of a blend (poc_refine_edges).
// The confidence is the height of the POC peak, the fraction of the windows' spectra that agree
// with one translation (Takita et al. 2003). A map whose median peak is below 0.3 (unrelated or
// swapped images: noise peaks are 0.2 to 0.3) is reported invalid.
//
// Errors: ComputeDisparity and DisparityMatcher throw std::invalid_argument only for invalid
// options (DisparityOptions::Validate names the field). Data problems (empty images, different
// sizes or types, an unsupported type, images too small for the options, a flat image, images
// that do not match) give a DisparityMap with valid = false and a reason, and never throw.
// Threads: the POC matcher runs on the calling thread; bm and sgbm follow cv::setNumThreads.
#pragma once

#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace qs {

enum class DisparityMethod { kPoc, kBm, kSgbm };

const char* DisparityMethodName(DisparityMethod method);  // "poc", "bm", "sgbm"
std::optional<DisparityMethod> ParseDisparityMethod(std::string_view name);

struct DisparityOptions {
  DisparityMethod method = DisparityMethod::kPoc;
  int max_disparity_px = 64;  // search range [0, max_disparity_px], px of the input images
  // bm and sgbm: the matching block side (odd); 0: 9 for bm, 3 for sgbm (with the other settings
  // of OpenCV's stereo_match sample).
  int block_size_px = 0;
  bool left_right_check = true;          // invalidate where the right image's map disagrees...
  double left_right_tolerance_px = 1.0;  // ...by more than this, px

  // poc only
  int poc_window_width_px = 32;  // 1-D POC window along the rows, px (at every pyramid level)
  int poc_window_rows = 5;       // rows whose cross-power spectra are averaged (odd), taken...
  int poc_row_step = 2;          // ...every row_step rows at full resolution (1 at coarser levels)
  int poc_grid_step_px = 4;      // matches every step px in x and y, interpolated in between
  double poc_band_limit = 0.5;   // keep the frequencies |k| <= band_limit * N / 2, (0, 1]
  int poc_search_radius_px = 4;  // finer levels search this far beyond the coarser estimates
  double poc_min_confidence = 0.1;  // a POC peak below this is no match
  // Spectra are normalised as X / sqrt(|X|^2 + floor^2): weak (textureless) bins count less.
  double poc_phasor_floor = 4.0;
  bool poc_refine_edges = true;  // at depth edges, the grid neighbour whose 3 x 3 patch matches

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct DisparityMap {
  cv::Mat disparity_px;  // CV_32FC1, size of the left image, +inf where invalid
  cv::Mat confidence;    // CV_32FC1 in [0, 1], 0 where invalid (bm, sgbm: 1 where valid)
  bool valid = false;    // false: no usable map (see reason); the Mats are then all +inf / 0
  std::string reason;    // why not valid ("" when valid)
};

// One pair, one call: builds a DisparityMatcher and runs it once.
DisparityMap ComputeDisparity(const cv::Mat& left, const cv::Mat& right,
                              const DisparityOptions& options = {});

// The same matcher kept between calls, for a video loop: it keeps its scratch memory (pyramids,
// spectra, OpenCV's matcher objects), and Compute reuses out's buffers when their size fits, so
// that the large buffers are allocated once, not per frame. One matcher per thread.
class DisparityMatcher {
 public:
  explicit DisparityMatcher(
      const DisparityOptions& options = {});  // throws std::invalid_argument (Validate)
  ~DisparityMatcher();
  DisparityMatcher(DisparityMatcher&&) noexcept;
  DisparityMatcher& operator=(DisparityMatcher&&) noexcept;
  DisparityMatcher(const DisparityMatcher&) = delete;
  DisparityMatcher& operator=(const DisparityMatcher&) = delete;

  const DisparityOptions& options() const { return options_; }
  // The contract of ComputeDisparity; *out is overwritten (valid, reason and both Mats).
  void Compute(const cv::Mat& left, const cv::Mat& right, DisparityMap* out);

 private:
  struct Scratch;
  DisparityOptions options_;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace qs
