// Phase-only correlation (POC): the translation between two image windows, to sub-pixel accuracy.
//
//   R(k) = B(k) conj(A(k)) / |B(k) conj(A(k))|   (normalised cross-power spectrum)
//   r(n) = IDFT(R(k) H(k))                        (H: optional band limit, Takita et al. 2003)
// For B(x) = A(x - d) the POC function is a peak at n = d whose shape, for a spectrum kept over
// L1 x L2 of the N1 x N2 frequencies, is
//   r(n) = alpha D(n1 - d1; L1, N1) D(n2 - d2; L2, N2),  D(x; L, N) = sin(pi L x / N) / (L sin(pi x / N))
// PhaseCorrelator fits that model (alpha, d1, d2) to the neighbourhood of the integer peak by
// Gauss-Newton: a model fit, not a centroid, so it is unbiased for shifts anywhere between pixels.
// alpha (in [0, 1]) is the confidence: the fraction of the windows' spectra that agree with one
// translation; it is near 1 for a clean shift and small for unrelated windows.
//
// Sign convention (DESIGN.md, `shift`): the result moves the content of A onto B, in pixels,
// x right and y down: B(x, y) = A(x - dx, y - dy). Shifts are taken modulo the window, in
// [-N/2, N/2).
// Before the transform each window loses its mean and is multiplied by a Hann window (optional),
// which keeps the border from dominating the spectrum.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace qs {

struct PocOptions {
  bool apodize = true;        // Hann window
  double band_limit = 1.0;    // keep |k_i| <= band_limit * N_i / 2 (1: the whole spectrum)
  bool subpixel = true;       // false: the integer peak only (the paper's whole-pixel matching)
  int fit_radius = 2;         // the model is fitted on (2 r + 1)^2 samples around the peak
  double min_peak = 0.06;     // a fitted alpha below this is not a confident translation...
  double min_peak_to_sidelobe = 2.0;  // ...nor is a peak less than this many times the largest
                                      // value away from it (unrelated windows give about 1.2)

  void Validate() const;      // throws std::invalid_argument naming the field
};

struct PocResult {
  bool valid = false;
  const char* reason = "";                            // why not valid ("" when valid)
  Eigen::Vector2d shift_px = Eigen::Vector2d::Zero();  // moves A's content onto B
  double peak = 0.0;                                   // fitted alpha, the confidence
  double peak_to_sidelobe = 0.0;                       // integer peak over the largest value away from it
  Eigen::Vector2d sigma_px = Eigen::Vector2d::Zero();  // standard deviation of the shift from the fit residuals
};

class PhaseCorrelator {
 public:
  // window: the size of the windows to compare (any size; DFT sizes like 32, 64, 128 are fastest).
  // Throws std::invalid_argument for a window smaller than 8 px or bad options.
  explicit PhaseCorrelator(cv::Size window, const PocOptions& options = {});

  const cv::Size& window() const { return size_; }
  const PocOptions& options() const { return options_; }

  // a and b: the window size, CV_8UC1, CV_8UC3 (taken as BGR and converted to grey) or CV_32FC1.
  // surface, when given, receives the POC function r (CV_32FC1, the window size, zero shift at
  // the centre) for display. Throws std::invalid_argument for mismatched sizes or types.
  PocResult Correlate(const cv::Mat& a, const cv::Mat& b, cv::Mat* surface = nullptr) const;

  // 1-D POC along x (the epipolar line of a rectified pair): the rows' cross-power spectra are
  // averaged into one 1-D POC function; shift_px.y() is 0.
  PocResult Correlate1D(const cv::Mat& a, const cv::Mat& b) const;

 private:
  cv::Mat Prepare(const cv::Mat& in, const cv::Mat& window) const;  // grey float, zero mean, windowed

  cv::Size size_;
  PocOptions options_;
  cv::Mat hann_;      // CV_32FC1 window (ones without apodisation)
  cv::Mat hann_1d_;   // CV_32FC1, each row the 1-D Hann along x
  cv::Mat band_;      // CV_32FC2 band mask on the spectrum (1 inside, 0 outside), both channels
  cv::Mat band_ccs_;  // the same in OpenCV's packed real-DFT layout (even window sizes)
  bool use_ccs_ = false;
  int band_l_[2] = {0, 0};  // L along x and y
};

}  // namespace qs
