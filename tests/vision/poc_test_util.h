// Test helpers for phase correlation: exact sub-pixel translations by the Fourier shift theorem.
#pragma once

#include <cmath>
#include <opencv2/core.hpp>

namespace qs::testing_util {

// The image whose content is `img` moved by (dx, dy) px (x right, y down), periodic:
// B(x) = A(x - d), computed as IDFT(DFT(A) exp(-2 pi i k.d / N)).
inline cv::Mat FourierShift(const cv::Mat& img, double dx, double dy) {
  cv::Mat f, spectrum;
  img.convertTo(f, CV_64F);
  cv::dft(f, spectrum, cv::DFT_COMPLEX_OUTPUT);
  const int w = spectrum.cols, h = spectrum.rows;
  for (int y = 0; y < h; ++y) {
    const int ky = y <= h / 2 ? y : y - h;
    for (int x = 0; x < w; ++x) {
      const int kx = x <= w / 2 ? x : x - w;
      const double phase = -2.0 * 3.14159265358979323846 * (kx * dx / w + ky * dy / h);
      cv::Vec2d& c = spectrum.at<cv::Vec2d>(y, x);
      const double re = c[0] * std::cos(phase) - c[1] * std::sin(phase);
      const double im = c[0] * std::sin(phase) + c[1] * std::cos(phase);
      c = cv::Vec2d(re, im);
    }
  }
  cv::Mat out;
  cv::dft(spectrum, out, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  out.convertTo(out, CV_32F);
  return out;
}

}  // namespace qs::testing_util
