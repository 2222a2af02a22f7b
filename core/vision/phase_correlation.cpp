#include "core/vision/phase_correlation.h"

#include <Eigen/Dense>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

// D(x; L, N) = sin(pi L x / N) / (L sin(pi x / N)), 1 at x = 0 (and at multiples of N).
double Dirichlet(double x, int L, int N) {
  const double s = std::sin(kPi * x / N);
  if (std::abs(s) < 1e-9) return 1.0;
  return std::sin(kPi * L * x / N) / (L * s);
}

// The same for a continuous effective width L (the unused ints keep the overloads apart).
double Dirichlet(double x, int, int, double L, int N) {
  const double s = std::sin(kPi * x / N);
  if (std::abs(s) < 1e-9) return 1.0;
  return std::sin(kPi * L * x / N) / (L * s);
}

// Number of kept frequencies along an axis of n samples for the band limit.
int BandCount(int n, double band_limit, int* k_max) {
  *k_max = std::max(1, static_cast<int>(std::floor(band_limit * n / 2.0)));
  if (band_limit >= 1.0) {
    *k_max = n;  // everything
    return n;
  }
  return 2 * *k_max + 1;
}

int Wrap(int i, int n) { return ((i % n) + n) % n; }

// Normalised cross-power spectrum B conj(A) / |B conj(A)| times the band mask, in place in fb.
void CrossPower(const cv::Mat& fa, cv::Mat& fb, const cv::Mat& band) {
  for (int y = 0; y < fb.rows; ++y) {
    const cv::Vec2f* a = fa.ptr<cv::Vec2f>(y);
    cv::Vec2f* b = fb.ptr<cv::Vec2f>(y);
    const cv::Vec2f* m = band.ptr<cv::Vec2f>(y);
    for (int x = 0; x < fb.cols; ++x) {
      const float re = b[x][0] * a[x][0] + b[x][1] * a[x][1];
      const float im = b[x][1] * a[x][0] - b[x][0] * a[x][1];
      const float mag = std::sqrt(re * re + im * im);
      const float k = mag > 1e-20f ? m[x][0] / mag : 0.0f;
      b[x] = cv::Vec2f(re * k, im * k);
    }
  }
}

// Fits r(n) = alpha D(n1 - d1; l1 L1, N1) D(n2 - d2; l2 L2, N2) on the (2R+1)^2 samples around
// the integer peak d0, by damped Gauss-Newton with numerical derivatives. The widths l1, l2 (in
// (0.15, 1]) are free: apodisation and a spectrum that fades before the band edge broaden the
// peak, and a fixed-width model would pull the shift towards the integer peak.
struct PeakFit {
  bool ok = false;
  double alpha = 0;
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();
};

PeakFit FitPeak(const cv::Mat& r, const Eigen::Vector2d& d0, int R, int L1, int L2) {
  const int N1 = r.cols, N2 = r.rows;
  const int M = (2 * R + 1) * (2 * R + 1);
  Eigen::VectorXd obs(M);
  {
    int k = 0;
    for (int j = -R; j <= R; ++j)
      for (int i = -R; i <= R; ++i, ++k)
        obs(k) = r.at<float>(Wrap(static_cast<int>(d0.y()) + j, N2), Wrap(static_cast<int>(d0.x()) + i, N1));
  }
  auto model = [&](const Eigen::Matrix<double, 5, 1>& q, Eigen::VectorXd* out) {
    int k = 0;
    for (int j = -R; j <= R; ++j) {
      const double e2 = Dirichlet(d0.y() + j - q(2), 1, 1, q(4) * L2, N2);
      for (int i = -R; i <= R; ++i, ++k) (*out)(k) = q(0) * Dirichlet(d0.x() + i - q(1), 1, 1, q(3) * L1, N1) * e2;
    }
  };
  Eigen::Matrix<double, 5, 1> q;
  q << obs((M - 1) / 2), d0.x(), d0.y(), 1.0, 1.0;
  Eigen::VectorXd f(M), fp(M);
  Eigen::MatrixXd J(M, 5);
  double lambda = 1e-3;
  model(q, &f);
  double cost = (obs - f).squaredNorm();
  for (int it = 0; it < 30; ++it) {
    for (int c = 0; c < 5; ++c) {
      Eigen::Matrix<double, 5, 1> qh = q;
      const double h = c == 0 ? 1e-6 : 1e-6;
      qh(c) += h;
      model(qh, &fp);
      J.col(c) = (fp - f) / h;
    }
    const Eigen::Matrix<double, 5, 5> JtJ = J.transpose() * J;
    const Eigen::Matrix<double, 5, 1> g = J.transpose() * (obs - f);
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = JtJ;
      A.diagonal() *= 1.0 + lambda;
      const Eigen::Matrix<double, 5, 1> step = A.ldlt().solve(g);
      if (!step.allFinite()) break;
      Eigen::Matrix<double, 5, 1> qn = q + step;
      qn(1) = std::clamp(qn(1), d0.x() - 1.0, d0.x() + 1.0);
      qn(2) = std::clamp(qn(2), d0.y() - 1.0, d0.y() + 1.0);
      qn(3) = std::clamp(qn(3), 0.15, 1.0);
      qn(4) = std::clamp(qn(4), 0.15, 1.0);
      model(qn, &fp);
      const double c = (obs - fp).squaredNorm();
      if (c < cost) {
        const double moved = (qn - q).tail<4>().norm();
        q = qn;
        f = fp;
        cost = c;
        lambda = std::max(1e-9, lambda * 0.3);
        improved = true;
        if (moved < 1e-8) it = 30;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  PeakFit out;
  if (!q.allFinite()) return out;
  for (int c = 0; c < 5; ++c) {
    Eigen::Matrix<double, 5, 1> qh = q;
    qh(c) += 1e-6;
    model(qh, &fp);
    J.col(c) = (fp - f) / 1e-6;
  }
  const Eigen::Matrix<double, 5, 5> cov = (J.transpose() * J).inverse() * (cost / std::max(1, M - 5));
  out.ok = true;
  out.alpha = q(0);
  out.shift = q.segment<2>(1);
  out.sigma = {std::sqrt(std::max(0.0, cov(1, 1))), std::sqrt(std::max(0.0, cov(2, 2)))};
  if (!out.sigma.allFinite()) out.sigma = {1.0, 1.0};
  return out;
}

// The integer peak's value over the largest value further than `exclude` samples from it.
double PeakToSidelobe(const cv::Mat& r, const cv::Point& peak, int exclude, double peak_value) {
  double side = 0.0;
  for (int y = 0; y < r.rows; ++y) {
    int dy = std::abs(y - peak.y);
    dy = std::min(dy, r.rows - dy);
    const float* row = r.ptr<float>(y);
    for (int x = 0; x < r.cols; ++x) {
      int dx = std::abs(x - peak.x);
      dx = std::min(dx, r.cols - dx);
      if (dx <= exclude && dy <= exclude) continue;
      side = std::max(side, static_cast<double>(row[x]));
    }
  }
  return side > 1e-12 ? peak_value / side : 1e6;
}

}  // namespace

void PocOptions::Validate() const {
  if (!(band_limit > 0 && band_limit <= 1)) throw std::invalid_argument("poc.band_limit: expected a value in (0, 1]");
  if (fit_radius < 1 || fit_radius > 8) throw std::invalid_argument("poc.fit_radius: expected an integer in [1, 8]");
  if (!(min_peak >= 0 && min_peak < 1)) throw std::invalid_argument("poc.min_peak: expected a value in [0, 1)");
  if (!(min_peak_to_sidelobe >= 1)) throw std::invalid_argument("poc.min_peak_to_sidelobe: expected a value >= 1");
}

PhaseCorrelator::PhaseCorrelator(cv::Size window, const PocOptions& options) : size_(window), options_(options) {
  options_.Validate();
  if (window.width < 8 || window.height < 8) {
    throw std::invalid_argument("PhaseCorrelator: expected a window of at least 8 x 8 px, got " +
                                std::to_string(window.width) + " x " + std::to_string(window.height));
  }
  // Hann windows, w(i) = 0.5 (1 - cos(2 pi i / (N - 1))): hann_ the 2-D product, hann_1d_ along x only.
  auto hann = [](int n) {
    cv::Mat w(1, n, CV_32F);
    for (int i = 0; i < n; ++i) w.at<float>(0, i) = static_cast<float>(0.5 * (1.0 - std::cos(2.0 * kPi * i / (n - 1))));
    return w;
  };
  if (options_.apodize) {
    const cv::Mat wx = hann(window.width), wy = hann(window.height);
    hann_ = wy.t() * wx;
    hann_1d_ = cv::repeat(wx, window.height, 1);
  } else {
    hann_ = cv::Mat::ones(window, CV_32F);
    hann_1d_ = cv::Mat::ones(window, CV_32F);
  }
  int kx = 0, ky = 0;
  band_l_[0] = BandCount(window.width, options_.band_limit, &kx);
  band_l_[1] = BandCount(window.height, options_.band_limit, &ky);
  band_ = cv::Mat(window, CV_32FC2, cv::Scalar(0, 0));
  for (int y = 0; y < window.height; ++y) {
    const int fy = y <= window.height / 2 ? y : y - window.height;
    for (int x = 0; x < window.width; ++x) {
      const int fx = x <= window.width / 2 ? x : x - window.width;
      const bool keep = (options_.band_limit >= 1.0) || (std::abs(fx) <= kx && std::abs(fy) <= ky);
      if (keep) band_.at<cv::Vec2f>(y, x) = cv::Vec2f(1, 1);
    }
  }
}

cv::Mat PhaseCorrelator::Prepare(const cv::Mat& in, const cv::Mat& window) const {
  if (in.size() != size_) {
    throw std::invalid_argument("PhaseCorrelator: expected windows of " + std::to_string(size_.width) + " x " +
                                std::to_string(size_.height) + " px, got " + std::to_string(in.cols) + " x " +
                                std::to_string(in.rows));
  }
  cv::Mat grey;
  if (in.type() == CV_8UC3) {
    cv::cvtColor(in, grey, cv::COLOR_BGR2GRAY);
  } else if (in.type() == CV_8UC1 || in.type() == CV_32FC1) {
    grey = in;
  } else {
    throw std::invalid_argument("PhaseCorrelator: expected CV_8UC1, CV_8UC3 or CV_32FC1 windows");
  }
  cv::Mat f;
  grey.convertTo(f, CV_32F);
  f -= cv::mean(f)[0];
  return f.mul(window);
}

PocResult PhaseCorrelator::Correlate(const cv::Mat& a, const cv::Mat& b, cv::Mat* surface) const {
  PocResult out;
  const cv::Mat pa = Prepare(a, hann_), pb = Prepare(b, hann_);
  if (cv::norm(pa, cv::NORM_L2SQR) < 1e-6 * pa.total() || cv::norm(pb, cv::NORM_L2SQR) < 1e-6 * pb.total()) {
    out.reason = "flat window: no texture to correlate";
    return out;
  }
  cv::Mat fa, fb, r;
  cv::dft(pa, fa, cv::DFT_COMPLEX_OUTPUT);
  cv::dft(pb, fb, cv::DFT_COMPLEX_OUTPUT);
  CrossPower(fa, fb, band_);
  cv::dft(fb, r, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  // With a band limit, the peak of a perfect match is L1 L2 / (N1 N2), not 1: normalise to alpha.
  const double full = static_cast<double>(band_l_[0]) * band_l_[1] / (static_cast<double>(size_.width) * size_.height);
  r /= full;
  if (surface) {
    // Zero shift at the centre, as people read correlation surfaces.
    const int cx = size_.width / 2, cy = size_.height / 2;
    surface->create(size_, CV_32F);
    for (int y = 0; y < size_.height; ++y)
      for (int x = 0; x < size_.width; ++x)
        surface->at<float>(Wrap(y + cy, size_.height), Wrap(x + cx, size_.width)) = r.at<float>(y, x);
  }

  cv::Point best;
  double max_value = 0;
  cv::minMaxLoc(r, nullptr, &max_value, nullptr, &best);
  const int N1 = size_.width, N2 = size_.height;
  Eigen::Vector2d d(best.x >= (N1 + 1) / 2 ? best.x - N1 : best.x, best.y >= (N2 + 1) / 2 ? best.y - N2 : best.y);
  double alpha = max_value;

  if (options_.subpixel) {
    const PeakFit fit = FitPeak(r, d, options_.fit_radius, band_l_[0], band_l_[1]);
    if (fit.ok) {
      alpha = fit.alpha;
      d = fit.shift;
      out.sigma_px = fit.sigma;
    }
  } else {
    out.sigma_px = {1.0 / std::sqrt(12.0), 1.0 / std::sqrt(12.0)};  // rounding to whole pixels
  }
  out.shift_px = d;
  out.peak = alpha;
  // Unrelated windows still have a highest POC value (about 3.5 / sqrt(L1 L2)), but it does not
  // stand out: the peak must also clear the largest value away from it.
  out.peak_to_sidelobe = PeakToSidelobe(r, best, options_.fit_radius + 1, max_value);
  if (!(alpha >= options_.min_peak) || !(out.peak_to_sidelobe >= options_.min_peak_to_sidelobe) || !d.allFinite()) {
    out.reason = "weak peak: the windows do not agree on one translation";
    return out;
  }
  out.valid = true;
  return out;
}

PocResult PhaseCorrelator::Correlate1D(const cv::Mat& a, const cv::Mat& b) const {
  PocResult out;
  const cv::Mat pa = Prepare(a, hann_1d_), pb = Prepare(b, hann_1d_);
  if (cv::norm(pa, cv::NORM_L2SQR) < 1e-6 * pa.total() || cv::norm(pb, cv::NORM_L2SQR) < 1e-6 * pb.total()) {
    out.reason = "flat window: no texture to correlate";
    return out;
  }
  cv::Mat fa, fb;
  cv::dft(pa, fa, cv::DFT_COMPLEX_OUTPUT | cv::DFT_ROWS);
  cv::dft(pb, fb, cv::DFT_COMPLEX_OUTPUT | cv::DFT_ROWS);
  const int N = size_.width;
  int kx = 0;
  const int L = BandCount(N, options_.band_limit, &kx);
  cv::Mat band_row(1, N, CV_32FC2, cv::Scalar(0, 0));
  for (int x = 0; x < N; ++x) {
    const int fx = x <= N / 2 ? x : x - N;
    if (options_.band_limit >= 1.0 || std::abs(fx) <= kx) band_row.at<cv::Vec2f>(0, x) = cv::Vec2f(1, 1);
  }
  const cv::Mat band = cv::repeat(band_row, size_.height, 1);
  CrossPower(fa, fb, band);
  cv::Mat mean_spectrum;
  cv::reduce(fb, mean_spectrum, 0, cv::REDUCE_AVG);
  cv::Mat r;
  cv::dft(mean_spectrum, r, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  r *= static_cast<double>(N) / L;
  cv::Point best;
  double max_value = 0;
  cv::minMaxLoc(r, nullptr, &max_value, nullptr, &best);
  double d = best.x >= (N + 1) / 2 ? best.x - N : best.x;
  double alpha = max_value;
  if (options_.subpixel) {
    const int R = options_.fit_radius;
    const double d0 = d;
    Eigen::Vector2d p(alpha, d);
    const int M = 2 * R + 1;
    Eigen::VectorXd res(M);
    Eigen::MatrixXd J(M, 2);
    double ssr = 0;
    for (int it = 0; it < 15; ++it) {
      ssr = 0;
      for (int i = -R; i <= R; ++i) {
        const double n = d0 + i;
        const double obs = r.at<float>(0, Wrap(static_cast<int>(n), N));
        const double e = Dirichlet(n - p(1), L, N);
        constexpr double h = 1e-5;
        res(i + R) = obs - p(0) * e;
        J(i + R, 0) = e;
        J(i + R, 1) = p(0) * (Dirichlet(n - p(1) - h, L, N) - Dirichlet(n - p(1) + h, L, N)) / (2 * h);
        ssr += res(i + R) * res(i + R);
      }
      const Eigen::Vector2d step = (J.transpose() * J).ldlt().solve(J.transpose() * res);
      if (!step.allFinite()) break;
      p += step;
      p(1) = std::clamp(p(1), d0 - 1.0, d0 + 1.0);
      if (std::abs(step(1)) < 1e-7) break;
    }
    const Eigen::Matrix2d cov = (J.transpose() * J).inverse() * (ssr / std::max(1, M - 2));
    if (p.allFinite()) {
      alpha = p(0);
      d = p(1);
      out.sigma_px = {std::sqrt(std::max(0.0, cov(1, 1))), 0.0};
    }
  } else {
    out.sigma_px = {1.0 / std::sqrt(12.0), 0.0};
  }
  out.shift_px = {d, 0.0};
  out.peak = alpha;
  out.peak_to_sidelobe = PeakToSidelobe(r, best, options_.fit_radius + 1, max_value);
  if (!(alpha >= options_.min_peak) || !(out.peak_to_sidelobe >= options_.min_peak_to_sidelobe)) {
    out.reason = "weak peak: the windows do not agree on one translation";
    return out;
  }
  out.valid = true;
  return out;
}

}  // namespace qs
