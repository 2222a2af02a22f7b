#include "core/vision/phase_correlation.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace qs {
namespace {

constexpr int kMinConfidentWindowPx = 16;


constexpr double kPi = 3.14159265358979323846;

// D(x; L, N) = sin(pi L x / N) / (L sin(pi x / N)), 1 at x = 0 (and at multiples of N).
double Dirichlet(double x, int L, int N) {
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
  const int K = 2 * R + 1, M = K * K;
  constexpr int kMaxK = 17;
  double obs[kMaxK * kMaxK] = {};
  for (int j = 0; j < K; ++j)
    for (int i = 0; i < K; ++i)
      obs[j * K + i] = r.at<float>(Wrap(static_cast<int>(d0.y()) + j - R, N2), Wrap(static_cast<int>(d0.x()) + i - R, N1));
  // The model is separable, alpha e1(i) e2(j): each evaluation needs 2 K one-dimensional
  // kernels, and their derivatives (by central differences) 4 K more.
  struct Axis {
    double e[kMaxK], de_dd[kMaxK], de_dl[kMaxK];
  };
  auto axis = [&](double center, double shift, double width, int L, int N, Axis* a) {
    // D = sin(A x) / (Lw sin(B x)), A = pi Lw / N, B = pi / N, Lw = width L; analytic derivatives.
    const double Lw = width * L, A = kPi * Lw / N, B = kPi / N;
    for (int k = 0; k < K; ++k) {
      const double x = center + k - R - shift;
      const double sa = std::sin(A * x), ca = std::cos(A * x), sb = std::sin(B * x), cb = std::cos(B * x);
      if (std::abs(sb) < 1e-9) {  // at the peak: D = 1, dD/dx = 0, dD/dLw = 0
        a->e[k] = 1.0;
        a->de_dd[k] = 0.0;
        a->de_dl[k] = 0.0;
        continue;
      }
      const double den = Lw * sb;
      a->e[k] = sa / den;
      const double dD_dx = (A * ca * sb - sa * B * cb) / (Lw * sb * sb);
      a->de_dd[k] = -dD_dx;                                   // x = n - shift
      const double dD_dLw = (kPi * x / N * ca * Lw - sa) / (Lw * Lw * sb);
      a->de_dl[k] = dD_dLw * L;                               // Lw = width L
    }
  };
  // Start from the closed-form shift of an ideal POC peak along each axis (r(1) / (r(0) + r(1))
  // towards the larger neighbour), so that a few iterations suffice.
  auto start = [&](double c, double left_v, double right_v) {
    if (right_v >= left_v) return right_v > 0 ? right_v / (c + right_v) : 0.0;
    return left_v > 0 ? -left_v / (c + left_v) : 0.0;
  };
  const double c0 = obs[R * K + R];
  Eigen::Matrix<double, 5, 1> q;
  q << c0, d0.x() + start(c0, obs[R * K + R - 1], obs[R * K + R + 1]),
      d0.y() + start(c0, obs[(R - 1) * K + R], obs[(R + 1) * K + R]), 1.0, 1.0;
  Axis ax, ay;
  Eigen::Matrix<double, 5, 5> JtJ;
  Eigen::Matrix<double, 5, 1> g;
  // Cost, and (when wanted) J^T J and J^T res, at parameters p.
  auto evaluate = [&](const Eigen::Matrix<double, 5, 1>& p, bool jacobian) {
    axis(d0.x(), p(1), p(3), L1, N1, &ax);
    axis(d0.y(), p(2), p(4), L2, N2, &ay);
    double cost = 0;
    if (jacobian) {
      JtJ.setZero();
      g.setZero();
    }
    for (int j = 0; j < K; ++j) {
      for (int i = 0; i < K; ++i) {
        const double e = ax.e[i] * ay.e[j];
        const double res = obs[j * K + i] - p(0) * e;
        cost += res * res;
        if (jacobian) {
          Eigen::Matrix<double, 5, 1> row;
          row << e, p(0) * ax.de_dd[i] * ay.e[j], p(0) * ax.e[i] * ay.de_dd[j], p(0) * ax.de_dl[i] * ay.e[j],
              p(0) * ax.e[i] * ay.de_dl[j];
          JtJ.noalias() += row * row.transpose();
          g.noalias() += row * res;
        }
      }
    }
    return cost;
  };
  double cost = evaluate(q, true);
  double lambda = 1e-3;
  for (int it = 0; it < 12; ++it) {
    bool improved = false;
    for (int tries = 0; tries < 6 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = JtJ;
      A.diagonal() *= 1.0 + lambda;
      const Eigen::Matrix<double, 5, 1> step = A.ldlt().solve(g);
      if (!step.allFinite()) break;
      Eigen::Matrix<double, 5, 1> qn = q + step;
      qn(1) = std::clamp(qn(1), d0.x() - 1.0, d0.x() + 1.0);
      qn(2) = std::clamp(qn(2), d0.y() - 1.0, d0.y() + 1.0);
      qn(3) = std::clamp(qn(3), 0.15, 1.0);
      qn(4) = std::clamp(qn(4), 0.15, 1.0);
      const double c = evaluate(qn, false);
      if (c < cost) {
        const double moved = (qn - q).segment<2>(1).norm();
        q = qn;
        cost = evaluate(q, true);
        lambda = std::max(1e-9, lambda * 0.3);
        improved = true;
        if (moved < 2e-4) it = 12;  // 2e-4 px: far below the errors that matter (0.002 px and up)
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  PeakFit out;
  if (!q.allFinite()) return out;
  const Eigen::Matrix<double, 5, 5> cov = JtJ.inverse() * (cost / std::max(1, M - 5));
  out.ok = true;
  out.alpha = q(0);
  out.shift = q.segment<2>(1);
  out.sigma = {std::sqrt(std::max(0.0, cov(1, 1))), std::sqrt(std::max(0.0, cov(2, 2)))};
  if (!out.sigma.allFinite()) out.sigma = {1.0, 1.0};
  return out;
}

// Divides each frequency of a packed (CCS) spectrum by its magnitude, times the packed band mask.
void NormaliseCcs(cv::Mat* spectrum, const cv::Mat& mask) {
  const int W = spectrum->cols, H = spectrum->rows;
  auto pair = [](float* re, float* im, float m) {
    const float mag = std::sqrt(*re * *re + *im * *im);
    const float k = mag > 1e-20f ? m / mag : 0.0f;
    *re *= k;
    *im *= k;
  };
  auto single = [](float* v, float m) { *v = (*v > 0 ? m : (*v < 0 ? -m : 0.0f)); };
  for (int y = 0; y < H; ++y) {
    float* row = spectrum->ptr<float>(y);
    const float* mrow = mask.ptr<float>(y);
    for (int c = 1; c + 1 < W; c += 2) pair(&row[c], &row[c + 1], mrow[c]);
  }
  for (int c : {0, W - 1}) {
    single(&spectrum->at<float>(0, c), mask.at<float>(0, c));
    for (int y = 1; y + 1 < H; y += 2) pair(&spectrum->at<float>(y, c), &spectrum->at<float>(y + 1, c), mask.at<float>(y, c));
    single(&spectrum->at<float>(H - 1, c), mask.at<float>(H - 1, c));
  }
}

// The integer peak's value over the largest value further than `exclude` samples from it
// (the neighbourhood is masked out and cv::minMaxLoc does the rest).
double PeakToSidelobe(cv::Mat& r, const cv::Point& peak, int exclude, double peak_value) {
  std::vector<std::pair<cv::Point, float>> saved;
  for (int j = -exclude; j <= exclude; ++j) {
    for (int i = -exclude; i <= exclude; ++i) {
      const cv::Point q(Wrap(peak.x + i, r.cols), Wrap(peak.y + j, r.rows));
      float& v = r.at<float>(q);
      if (v == -std::numeric_limits<float>::infinity()) continue;  // wrapped onto itself (tiny windows)
      saved.emplace_back(q, v);
      v = -std::numeric_limits<float>::infinity();
    }
  }
  double side = 0.0;
  cv::minMaxLoc(r, nullptr, &side);
  for (const auto& [q, v] : saved) r.at<float>(q) = v;
  return side > 1e-12 ? peak_value / side : 1e6;
}

// Why a peak cannot be taken as a translation, or nullptr when it can. Beyond alpha and the
// peak-to-sidelobe ratio (PocOptions), what the window itself cannot support:
//  - a window under kMinConfidentWindowPx along an axis it measures leaves too few samples for
//    either test: in 8 x 8 px the sidelobe test has almost nothing away from the peak, and
//    unrelated content (a 50 px shift, or two unrelated 8 px textures in 3 of 20 seeds) clears
//    both alpha >= 3.5 / sqrt(L1 L2) and the sidelobe ratio;
//  - unrelated windows have a highest value of about 3.5 / sqrt(L1 L2) (measured, the comment in
//    Correlate; for the 1-D POC, L2 is the number of rows averaged), so a smaller alpha is noise
//    whatever min_peak says;
//  - a peak within fit_radius + 1 of the wrap-around (|d| near N / 2) is as likely d - N: the
//    content moved by more than the window can tell.
const char* UnsupportedPeak(double alpha, double peak_to_sidelobe, const Eigen::Vector2d& d, cv::Size n, int l1, int l2,
                            const PocOptions& o, bool along_x_only) {
  if (n.width < kMinConfidentWindowPx || (!along_x_only && n.height < kMinConfidentWindowPx))
    return "window too small for a confident peak (under 16 px)";
  const double noise_floor = 3.5 / std::sqrt(static_cast<double>(l1) * l2);
  if (!(alpha >= o.min_peak) || !(alpha >= noise_floor) || !(peak_to_sidelobe >= o.min_peak_to_sidelobe) || !d.allFinite())
    return "weak peak: the windows do not agree on one translation";
  const double margin = o.fit_radius + 1;
  if (std::abs(d.x()) > 0.5 * n.width - margin || (!along_x_only && std::abs(d.y()) > 0.5 * n.height - margin))
    return "shift too large for the window: the content moved by about half the window or more";
  return nullptr;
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
  // The same mask in OpenCV's packed (CCS) layout of a real 2-D DFT, for even window sizes:
  // inner columns hold (re, im) pairs of frequency fx = (c + 1) / 2 for every row; columns 0 and
  // N1 - 1 hold the fx = 0 and fx = N1 / 2 columns packed along y (real first and last rows).
  use_ccs_ = window.width % 2 == 0 && window.height % 2 == 0;
  if (use_ccs_) {
    const int W = window.width, H = window.height;
    band_ccs_ = cv::Mat(window, CV_32FC1, cv::Scalar(0));
    auto keep = [&](int fx, int fy) {
      return options_.band_limit >= 1.0 || (std::abs(fx) <= kx && std::abs(fy) <= ky);
    };
    for (int y = 0; y < H; ++y) {
      const int fy = y <= H / 2 ? y : y - H;
      for (int c = 1; c < W - 1; ++c) band_ccs_.at<float>(y, c) = keep((c + 1) / 2, fy) ? 1.0f : 0.0f;
    }
    for (int c : {0, W - 1}) {
      const int fx = c == 0 ? 0 : W / 2;
      for (int y = 0; y < H; ++y) {
        const int fy = y == 0 ? 0 : (y == H - 1 ? H / 2 : (y + 1) / 2);
        band_ccs_.at<float>(y, c) = keep(fx, fy) ? 1.0f : 0.0f;
      }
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
  // One pass: (grey - mean) * window, in float.
  const double mean = cv::mean(grey)[0];
  cv::Mat f(size_, CV_32F);
  for (int y = 0; y < size_.height; ++y) {
    const float* w = window.ptr<float>(y);
    float* o = f.ptr<float>(y);
    if (grey.type() == CV_32FC1) {
      const float* g = grey.ptr<float>(y);
      for (int x = 0; x < size_.width; ++x) o[x] = (g[x] - static_cast<float>(mean)) * w[x];
    } else {
      const uchar* g = grey.ptr<uchar>(y);
      for (int x = 0; x < size_.width; ++x) o[x] = (static_cast<float>(g[x]) - static_cast<float>(mean)) * w[x];
    }
  }
  return f;
}

PocResult PhaseCorrelator::Correlate(const cv::Mat& a, const cv::Mat& b, cv::Mat* surface) const {
  PocResult out;
  const cv::Mat pa = Prepare(a, hann_), pb = Prepare(b, hann_);
  cv::Mat fa, fb, r;
  if (use_ccs_) {
    // Packed real transforms: half the work of complex ones.
    cv::dft(pa, fa);
    cv::dft(pb, fb);
    // Parseval: the spectrum's energy is the window's; a flat window has (almost) none.
    if (cv::norm(fa, cv::NORM_L2SQR) < 1e-6 * static_cast<double>(pa.total()) * static_cast<double>(pa.total()) ||
        cv::norm(fb, cv::NORM_L2SQR) < 1e-6 * static_cast<double>(pb.total()) * static_cast<double>(pb.total())) {
      out.reason = "flat window: no texture to correlate";
      return out;
    }
    cv::Mat prod;
    cv::mulSpectrums(fb, fa, prod, 0, true);  // B conj(A)
    NormaliseCcs(&prod, band_ccs_);
    cv::dft(prod, r, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  } else {
    if (cv::norm(pa, cv::NORM_L2SQR) < 1e-6 * pa.total() || cv::norm(pb, cv::NORM_L2SQR) < 1e-6 * pb.total()) {
      out.reason = "flat window: no texture to correlate";
      return out;
    }
    cv::dft(pa, fa, cv::DFT_COMPLEX_OUTPUT);
    cv::dft(pb, fb, cv::DFT_COMPLEX_OUTPUT);
    CrossPower(fa, fb, band_);
    cv::dft(fb, r, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  }
  // With a band limit, the peak of a perfect match is L1 L2 / (N1 N2), not 1: normalise to alpha.
  const double full = static_cast<double>(band_l_[0]) * band_l_[1] / (static_cast<double>(size_.width) * size_.height);
  if (full != 1.0) r /= full;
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
  if (const char* why = UnsupportedPeak(alpha, out.peak_to_sidelobe, d, size_, band_l_[0], band_l_[1], options_, false)) {
    out.reason = why;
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
  if (const char* why = UnsupportedPeak(alpha, out.peak_to_sidelobe, Eigen::Vector2d(d, 0.0), size_, L, size_.height, options_, true)) {
    out.reason = why;
    return out;
  }
  out.valid = true;
  return out;
}

}  // namespace qs
