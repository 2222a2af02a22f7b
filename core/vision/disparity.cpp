#include "core/vision/disparity.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kMaxBins = 16;            // most frequencies a POC window keeps (bins 1..kb)
constexpr double kMinMedianPeak = 0.3;  // a POC map whose median peak is lower is no match at all

int Reflect101(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

// ------------------------------------------------------------------------------------------------
// POC: per-row spectra of every window position, kept as unit phasors.
//
// A window at position p of a row covers columns [p - N/2, p + N/2) (reflected at the ends). Its
// raw DFT X_p(k) = sum_n x(p - N/2 + n) e^{-2 pi i k n / N} follows from the previous position's
// by the sliding DFT X_p(k) = e^{2 pi i k / N} (X_{p-1}(k) + x_new - x_old); it is recomputed
// directly every kReinit positions so that float rounding cannot drift. The periodic Hann window
// w(n) = 0.5 - 0.5 cos(2 pi n / N) is applied in the frequency domain as the three-tap
// convolution 0.5 X(k) - 0.25 (X(k - 1) + X(k + 1)); the mean is removed by taking X(0) = 0. Bins
// 1..kb (the band limit) are then stored as X / sqrt(|X|^2 + floor^2): the phase, with weak bins
// (textureless rows) fading out instead of contributing noise of full weight.

struct PocSetup {
  int n = 32;       // window width N
  int kb = 8;       // bins kept (1..kb)
  int kbp = 8;      // kb rounded up to a multiple of 4: the stride of the re and im halves
  int stride = 16;  // floats per window position: kbp re, then kbp im
  float floor = 4.0f;
  // Raw bins computed, 1..kraw: kbp + 4, as the windowing needs bin kb + 1 and SIMD groups of 4.
  int kraw = 12;
  float rot_re[kMaxBins + 5] = {}, rot_im[kMaxBins + 5] = {};  // e^{+2 pi i k / N}, k = 0..kraw
  std::vector<float> dft_re, dft_im;  // [k * N + n]: cos, -sin (2 pi k n / N), k = 0..kraw
  // [(s + N/2) * kbp + j]: cos, sin (2 pi (j + 1) s / N), for the shifts s in [-N/2, N/2].
  std::vector<float> shift_re, shift_im;
};

PocSetup MakePocSetup(const DisparityOptions& o) {
  PocSetup s;
  s.n = o.poc_window_width_px;
  s.kb = std::clamp(static_cast<int>(std::floor(o.poc_band_limit * s.n / 2.0)), 1,
                    std::min(kMaxBins, s.n / 2 - 1));
  s.kbp = (s.kb + 3) / 4 * 4;
  s.stride = 2 * s.kbp;
  s.floor = static_cast<float>(o.poc_phasor_floor);
  s.kraw = s.kbp + 4;
  const int kc = s.kraw + 1;
  s.dft_re.resize(static_cast<std::size_t>(kc) * s.n);
  s.dft_im.resize(s.dft_re.size());
  for (int k = 0; k < kc; ++k) {
    s.rot_re[k] = static_cast<float>(std::cos(2 * kPi * k / s.n));
    s.rot_im[k] = static_cast<float>(std::sin(2 * kPi * k / s.n));
    for (int i = 0; i < s.n; ++i) {
      const double a = 2 * kPi * ((static_cast<long>(k) * i) % s.n) / s.n;
      s.dft_re[static_cast<std::size_t>(k) * s.n + i] = static_cast<float>(std::cos(a));
      s.dft_im[static_cast<std::size_t>(k) * s.n + i] = static_cast<float>(-std::sin(a));
    }
  }
  s.shift_re.assign(static_cast<std::size_t>(s.n + 1) * s.kbp, 0.0f);
  s.shift_im.assign(s.shift_re.size(), 0.0f);
  for (int sh = -s.n / 2; sh <= s.n / 2; ++sh) {
    for (int j = 0; j < s.kb; ++j) {
      const double a = 2 * kPi * (j + 1) * sh / s.n;
      s.shift_re[static_cast<std::size_t>(sh + s.n / 2) * s.kbp + j] =
          static_cast<float>(std::cos(a));
      s.shift_im[static_cast<std::size_t>(sh + s.n / 2) * s.kbp + j] =
          static_cast<float>(std::sin(a));
    }
  }
  return s;
}

[[maybe_unused]] void RowSpectraScalar(const unsigned char* row, int w, const PocSetup& s,
                                       std::vector<float>& buf, float* out) {
  constexpr int kReinit = 128;
  const int n = s.n, half = n / 2, kc = s.kb + 2;
  const float floor2 = s.floor * s.floor;
  buf.resize(static_cast<std::size_t>(w + n));
  for (int j = 0; j < w + n; ++j) buf[j] = row[Reflect101(j - half, w)];
  float xr[kMaxBins + 2] = {}, xi[kMaxBins + 2] = {};  // raw bins 0..kb + 1 (bin 0 stays 0)
  for (int p = 0; p < w; ++p) {
    if (p % kReinit == 0) {
      const float* x = buf.data() + p;
      for (int k = 1; k < kc; ++k) {
        const float* cr = s.dft_re.data() + static_cast<std::size_t>(k) * n;
        const float* ci = s.dft_im.data() + static_cast<std::size_t>(k) * n;
        float ar = 0, ai = 0;
        for (int i = 0; i < n; ++i) {
          ar += x[i] * cr[i];
          ai += x[i] * ci[i];
        }
        xr[k] = ar;
        xi[k] = ai;
      }
    } else {
      const float d = buf[p - 1 + n] - buf[p - 1];
      for (int k = 1; k < kc; ++k) {
        const float re = xr[k] + d, im = xi[k];
        xr[k] = re * s.rot_re[k] - im * s.rot_im[k];
        xi[k] = re * s.rot_im[k] + im * s.rot_re[k];
      }
    }
    float* o = out + static_cast<std::size_t>(p) * s.stride;
    for (int k = 1; k <= s.kb; ++k) {
      const float wr = 0.5f * xr[k] - 0.25f * (xr[k - 1] + xr[k + 1]);
      const float wi = 0.5f * xi[k] - 0.25f * (xi[k - 1] + xi[k + 1]);
      const float g = 1.0f / std::sqrt(wr * wr + wi * wi + floor2);
      o[k - 1] = wr * g;
      o[s.kbp + k - 1] = wi * g;
    }
    for (int k = s.kb; k < s.kbp; ++k) o[k] = o[s.kbp + k] = 0.0f;
  }
}

#if defined(__SSE2__)
// The same with the bins in groups of four SSE lanes: group g holds raw bins 4g + 1 .. 4g + 4.
// The normalisation uses the approximate reciprocal square root (relative error < 4e-4 on the
// magnitude; the phase is exact).
void RowSpectraSse2(const unsigned char* row, int w, const PocSetup& s, std::vector<float>& buf,
                    float* out) {
  constexpr int kReinit = 128;
  constexpr int kMaxGroups = kMaxBins / 4 + 1;
  const int n = s.n, half = n / 2, out_groups = s.kbp / 4, groups = out_groups + 1;
  buf.resize(static_cast<std::size_t>(w + n));
  for (int j = 0; j < w + n; ++j) buf[j] = row[Reflect101(j - half, w)];
  __m128 xr[kMaxGroups], xi[kMaxGroups], cr[kMaxGroups], ci[kMaxGroups], mask[kMaxGroups];
  for (int g = 0; g < groups; ++g) {
    cr[g] = _mm_loadu_ps(s.rot_re + 1 + 4 * g);
    ci[g] = _mm_loadu_ps(s.rot_im + 1 + 4 * g);
    alignas(16) float m[4];
    for (int l = 0; l < 4; ++l) m[l] = 4 * g + l + 1 <= s.kb ? 1.0f : 0.0f;
    mask[g] = _mm_load_ps(m);
    xr[g] = xi[g] = _mm_setzero_ps();
  }
  const __m128 v_half = _mm_set1_ps(0.5f), v_quarter = _mm_set1_ps(0.25f),
               v_floor2 = _mm_set1_ps(s.floor * s.floor);
  const __m128 zero = _mm_setzero_ps();
  // [a3 b0 b1 b2] and [b1 b2 b3 c0]: the neighbouring bins k - 1 and k + 1 of group b.
  auto prev = [](__m128 a, __m128 b) {
    const __m128 t = _mm_shuffle_ps(a, b, _MM_SHUFFLE(0, 0, 3, 3));
    return _mm_shuffle_ps(t, b, _MM_SHUFFLE(2, 1, 2, 0));
  };
  auto next = [](__m128 b, __m128 c) {
    const __m128 t = _mm_shuffle_ps(b, c, _MM_SHUFFLE(0, 0, 3, 3));
    return _mm_shuffle_ps(b, t, _MM_SHUFFLE(2, 0, 2, 1));
  };
  for (int p = 0; p < w; ++p) {
    if (p % kReinit == 0) {
      alignas(16) float tr[4 * kMaxGroups], ti[4 * kMaxGroups];
      const float* x = buf.data() + p;
      for (int k = 1; k <= 4 * groups; ++k) {
        const float* dr = s.dft_re.data() + static_cast<std::size_t>(k) * n;
        const float* di = s.dft_im.data() + static_cast<std::size_t>(k) * n;
        float ar = 0, ai = 0;
        for (int i = 0; i < n; ++i) {
          ar += x[i] * dr[i];
          ai += x[i] * di[i];
        }
        tr[k - 1] = ar;
        ti[k - 1] = ai;
      }
      for (int g = 0; g < groups; ++g) {
        xr[g] = _mm_load_ps(tr + 4 * g);
        xi[g] = _mm_load_ps(ti + 4 * g);
      }
    } else {
      const __m128 d = _mm_set1_ps(buf[p - 1 + n] - buf[p - 1]);
      for (int g = 0; g < groups; ++g) {
        const __m128 re = _mm_add_ps(xr[g], d), im = xi[g];
        xr[g] = _mm_sub_ps(_mm_mul_ps(re, cr[g]), _mm_mul_ps(im, ci[g]));
        xi[g] = _mm_add_ps(_mm_mul_ps(re, ci[g]), _mm_mul_ps(im, cr[g]));
      }
    }
    float* o = out + static_cast<std::size_t>(p) * s.stride;
    for (int g = 0; g < out_groups; ++g) {
      const __m128 pr = prev(g ? xr[g - 1] : zero, xr[g]), nr = next(xr[g], xr[g + 1]);
      const __m128 pi = prev(g ? xi[g - 1] : zero, xi[g]), ni = next(xi[g], xi[g + 1]);
      const __m128 wr =
          _mm_sub_ps(_mm_mul_ps(v_half, xr[g]), _mm_mul_ps(v_quarter, _mm_add_ps(pr, nr)));
      const __m128 wi =
          _mm_sub_ps(_mm_mul_ps(v_half, xi[g]), _mm_mul_ps(v_quarter, _mm_add_ps(pi, ni)));
      const __m128 m2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(wr, wr), _mm_mul_ps(wi, wi)), v_floor2);
      const __m128 gain = _mm_mul_ps(_mm_rsqrt_ps(m2), mask[g]);
      _mm_storeu_ps(o + 4 * g, _mm_mul_ps(wr, gain));
      _mm_storeu_ps(o + s.kbp + 4 * g, _mm_mul_ps(wi, gain));
    }
  }
}
#endif

// Spectra of every window position p in [0, w) of one row into out (w * stride floats).
void RowSpectra(const unsigned char* row, int w, const PocSetup& s, std::vector<float>& buf,
                float* out) {
#if defined(__SSE2__)
  RowSpectraSse2(row, w, s, buf, out);
#else
  RowSpectraScalar(row, w, s, buf, out);
#endif
}

// The spectra of the rows a band of grid points needs: a ring of `capacity` rows, row y in slot
// y % capacity, each computed when first asked for as the matching moves down the image (rows no
// window uses are never computed; a whole level's spectra would be 20 MB at 640 x 480, the ring
// stays in the cache).
class SpectraRing {
 public:
  void Reset(const cv::Mat& grey, int capacity, const PocSetup& s) {
    grey_ = &grey;
    setup_ = &s;
    w_ = grey.cols;
    capacity_ = std::max(1, std::min(capacity, grey.rows));
    stride_ = s.stride;
    const std::size_t need = static_cast<std::size_t>(capacity_) * w_ * stride_;
    if (data_.size() < need) data_.resize(need);
    slot_row_.assign(static_cast<std::size_t>(capacity_), -1);
  }
  // The spectra of row y (window positions 0..w-1), computed on first use.
  const float* Row(int y) {
    const int slot = y % capacity_;
    float* row = data_.data() + static_cast<std::size_t>(slot) * w_ * stride_;
    if (slot_row_[static_cast<std::size_t>(slot)] != y) {
      RowSpectra(grey_->ptr<unsigned char>(y), w_, *setup_, buf_, row);
      slot_row_[static_cast<std::size_t>(slot)] = y;
    }
    return row;
  }
  int w() const { return w_; }
  int h() const { return grey_->rows; }
  int stride() const { return stride_; }

 private:
  const cv::Mat* grey_ = nullptr;
  const PocSetup* setup_ = nullptr;
  int w_ = 0, capacity_ = 1, stride_ = 0;
  std::vector<float> data_, buf_;
  std::vector<int> slot_row_;
};

// ------------------------------------------------------------------------------------------------
// Grid of matches at one pyramid level: points at x = step/2 + i step (and the same in y).

struct GridMap {
  int w = 0, h = 0, step = 4, gw = 0, gh = 0;
  std::vector<float> d;           // disparity, level px (finite everywhere)
  std::vector<float> conf;        // POC peak height
  std::vector<unsigned char> ok;  // 1 = a match
  std::vector<float> d_lo,
      d_hi;  // after Propagate: smallest and largest d of the 3 x 3 neighbourhood

  void Init(int width, int height, int grid_step) {
    w = width;
    h = height;
    step = grid_step;
    gw = std::max(1, (w - 1 - step / 2) / step + 1);
    gh = std::max(1, (h - 1 - step / 2) / step + 1);
    d.assign(static_cast<std::size_t>(gw) * gh, 0.0f);
    conf.assign(d.size(), 0.0f);
    ok.assign(d.size(), 0);
  }
  int X(int i) const { return std::min(i * step + step / 2, w - 1); }
  int Y(int j) const { return std::min(j * step + step / 2, h - 1); }
  std::size_t Index(int i, int j) const { return static_cast<std::size_t>(j) * gw + i; }
  // Bilinear sample of a grid field at level pixel (x, y), clamped to the grid.
  float Sample(const std::vector<float>& f, float x, float y) const {
    const float u = std::clamp((x - step / 2) / step, 0.0f, static_cast<float>(gw - 1));
    const float v = std::clamp((y - step / 2) / step, 0.0f, static_cast<float>(gh - 1));
    const int i0 = std::min(static_cast<int>(u), gw - 1),
              j0 = std::min(static_cast<int>(v), gh - 1);
    const int i1 = std::min(i0 + 1, gw - 1), j1 = std::min(j0 + 1, gh - 1);
    const float fu = u - i0, fv = v - j0;
    const float a = f[Index(i0, j0)] + fu * (f[Index(i1, j0)] - f[Index(i0, j0)]);
    const float b = f[Index(i0, j1)] + fu * (f[Index(i1, j1)] - f[Index(i0, j1)]);
    return a + fv * (b - a);
  }
};

struct MatchParams {
  int rows_half = 4;  // rows y + row_step * t, |t| <= rows_half
  int row_step = 1;
  int max_disparity = 64;  // at this level
  int search_radius = 4;   // beyond the coarser estimates
  float min_confidence = 0.1f;
};

// atan2 to about 1e-5 rad (a polynomial for atan on [0, 1]); std::atan2 costs more than the rest
// of a match.
float FastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx, q = a * a;
  float r =
      a * (0.9998660f + q * (-0.3302995f + q * (0.1801410f + q * (-0.0851330f + q * 0.0208351f))));
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0) r = 3.14159274f - r;
  return y < 0 ? -r : r;
}

// Matches the grid points of row j of `ref` against `other`. sign = +1: ref is the left image and
// the match of x is x - d in other; sign = -1: ref is the right image, the match is x + d. With
// `coarse` (the level above, same sign) the range spans twice the coarser estimates of the
// neighbourhood, +-search_radius; without, it is the whole range. KBP: the setup's kbp.
template <int KBP>
void MatchRow(int j, SpectraRing& ref, SpectraRing& other, int sign, const GridMap* coarse,
              const PocSetup& s, const MatchParams& mp, GridMap* out) {
  const int n = s.n, kb = s.kb;
  const float to_px = static_cast<float>(n / (2 * kPi));
  const int y = out->Y(j);
  const float* ref_rows[64];
  const float* other_rows[64];
  int nrows = 0;
  for (int t = -mp.rows_half; t <= mp.rows_half; ++t) {
    const int yy = y + t * mp.row_step;
    if (yy < 0 || yy >= ref.h()) continue;
    ref_rows[nrows] = ref.Row(yy);
    other_rows[nrows++] = other.Row(yy);
  }
  const std::size_t stride = static_cast<std::size_t>(ref.stride());
  const float norm = 1.0f / (static_cast<float>(nrows) * static_cast<float>(kb));
  float r[132];  // r(sh) for sh in [s_lo - 1, s_hi + 1]: at most N - 1 values
  for (int i = 0; i < out->gw; ++i) {
    const int x = out->X(i);
    // The other window sits at the expected match (the coarser estimate): POC is least biased
    // for windows that already nearly overlap.
    int dlo = 0, dhi = mp.max_disparity, dc = (dlo + dhi + 1) / 2;
    if (coarse) {
      const float lo = coarse->Sample(coarse->d_lo, 0.5f * x, 0.5f * y);
      const float hi = coarse->Sample(coarse->d_hi, 0.5f * x, 0.5f * y);
      dlo = std::clamp(static_cast<int>(std::floor(2.0f * lo)) - mp.search_radius, 0,
                       mp.max_disparity);
      dhi = std::clamp(static_cast<int>(std::ceil(2.0f * hi)) + mp.search_radius, 0,
                       mp.max_disparity);
      dc = std::clamp(
          static_cast<int>(std::lround(2.0f * coarse->Sample(coarse->d, 0.5f * x, 0.5f * y))), dlo,
          dhi);
    }
    const int po = std::clamp(x - sign * dc, 0, other.w() - 1);
    // The shift of the content from ref's window to other's is sh = x - po - sign d.
    int s_lo = x - po - sign * dlo, s_hi = x - po - sign * dhi;
    if (s_lo > s_hi) std::swap(s_lo, s_hi);
    s_lo = std::max(s_lo, -n / 2 + 2);
    s_hi = std::min(s_hi, n / 2 - 2);
    const std::size_t gi = out->Index(i, j);
    out->ok[gi] = 0;
    out->conf[gi] = 0.0f;
    out->d[gi] = static_cast<float>(dc);
    if (s_lo > s_hi) continue;

    // Cross-power spectrum, summed over the rows: other conj(ref) (unit phasors each).
    float cr[KBP] = {}, ci[KBP] = {};
    for (int t = 0; t < nrows; ++t) {
      const float* a = ref_rows[t] + static_cast<std::size_t>(x) * stride;
      const float* b = other_rows[t] + static_cast<std::size_t>(po) * stride;
      for (int k = 0; k < KBP; ++k) {
        cr[k] += b[k] * a[k] + b[KBP + k] * a[KBP + k];
        ci[k] += b[KBP + k] * a[k] - b[k] * a[KBP + k];
      }
    }
    // POC function over the range: r(sh) = sum_k Re(C(k) e^{2 pi i k sh / N}).
    int best = s_lo;
    float best_v = -1e30f;
    for (int sh = s_lo - 1; sh <= s_hi + 1; ++sh) {
      const float* tr = s.shift_re.data() + static_cast<std::size_t>(sh + n / 2) * KBP;
      const float* ti = s.shift_im.data() + static_cast<std::size_t>(sh + n / 2) * KBP;
      float acc[KBP];
      for (int k = 0; k < KBP; ++k) acc[k] = cr[k] * tr[k] - ci[k] * ti[k];
      float v = 0.0f;
      for (int k = 0; k < KBP; ++k) v += acc[k];
      r[sh - s_lo + 1] = v;
      if (sh >= s_lo && sh <= s_hi && v > best_v) {
        best_v = v;
        best = sh;
      }
    }
    // Sub-pixel: the phase step between neighbouring bins, sum C(k + 1) conj(C(k)) ~ e^{-2 pi i sh
    // / N}, taken relative to the integer peak (exact for a pure shift, weighted by the bins'
    // coherence).
    float zr = 0, zi = 0;
    for (int k = 0; k + 1 < kb; ++k) {
      zr += cr[k + 1] * cr[k] + ci[k + 1] * ci[k];
      zi += ci[k + 1] * cr[k] - cr[k + 1] * ci[k];
    }
    const std::size_t b1 =
        static_cast<std::size_t>(best + n / 2) * KBP;  // bin 1 of the table: e^{2 pi i best / N}
    const float c0 = s.shift_re[b1], s0 = s.shift_im[b1];
    float delta = -FastAtan2(zr * s0 + zi * c0, zr * c0 - zi * s0) * to_px;
    const float rm = r[best - s_lo], r0 = r[best - s_lo + 1], rp = r[best - s_lo + 2];
    const float curv = rm - 2 * r0 + rp;
    if (!(std::abs(delta) <= 1.0f))
      delta = curv < 0 ? std::clamp(0.5f * (rm - rp) / curv, -0.5f, 0.5f) : 0.0f;
    // Peak height (parabola through the three samples), normalised: 1 for identical windows.
    const float peak = (curv < 0 ? r0 - 0.125f * (rm - rp) * (rm - rp) / curv : r0) * norm;
    const float disp = static_cast<float>(sign) *
                       (static_cast<float>(x - po) - (static_cast<float>(best) + delta));
    out->conf[gi] = std::clamp(peak, 0.0f, 1.0f);
    if (peak >= mp.min_confidence && disp >= dlo - 1.0f && disp <= dhi + 1.0f &&
        std::isfinite(disp)) {
      out->d[gi] = std::clamp(disp, 0.0f, static_cast<float>(mp.max_disparity));
      out->ok[gi] = 1;
    }
  }
}

void MatchGridRow(int j, SpectraRing& ref, SpectraRing& other, int sign, const GridMap* coarse,
                  const PocSetup& s, const MatchParams& mp, GridMap* out) {
  switch (s.kbp) {
    case 4:
      return MatchRow<4>(j, ref, other, sign, coarse, s, mp, out);
    case 8:
      return MatchRow<8>(j, ref, other, sign, coarse, s, mp, out);
    case 12:
      return MatchRow<12>(j, ref, other, sign, coarse, s, mp, out);
    default:
      return MatchRow<16>(j, ref, other, sign, coarse, s, mp, out);
  }
}

// Left-right check on the grids: a left point x with d must find d again (within tolerance) at
// one of the two right grid points around x - d, and likewise for the right map at x + d.
void CrossCheck(GridMap* left, GridMap* right, float tolerance) {
  auto agrees = [tolerance](const GridMap& other, int j, float x_other, float d) {
    const float u = (x_other - other.step / 2) / other.step;
    if (u < -0.5f || u > other.gw - 0.5f) return false;
    const int i0 = std::clamp(static_cast<int>(std::floor(u)), 0, other.gw - 1);
    const int i1 = std::min(i0 + 1, other.gw - 1);
    const std::size_t g0 = other.Index(i0, j), g1 = other.Index(i1, j);
    // Between two valid points of one surface, their interpolation (slanted surfaces); else either.
    if (other.ok[g0] && other.ok[g1]) {
      const float f = std::clamp(u - static_cast<float>(i0), 0.0f, 1.0f);
      if (std::abs(other.d[g0] + f * (other.d[g1] - other.d[g0]) - d) <= tolerance) return true;
    }
    return (other.ok[g0] && std::abs(other.d[g0] - d) <= tolerance) ||
           (other.ok[g1] && std::abs(other.d[g1] - d) <= tolerance);
  };
  std::vector<unsigned char> keep_left(left->ok.size()), keep_right(right->ok.size());
  for (int j = 0; j < left->gh; ++j) {
    for (int i = 0; i < left->gw; ++i) {
      const std::size_t g = left->Index(i, j);
      keep_left[g] =
          left->ok[g] && agrees(*right, j, static_cast<float>(left->X(i)) - left->d[g], left->d[g]);
      keep_right[g] = right->ok[g] &&
                      agrees(*left, j, static_cast<float>(right->X(i)) + right->d[g], right->d[g]);
    }
  }
  left->ok.swap(keep_left);
  right->ok.swap(keep_right);
}

// Prepares a level's grid as the next level's initial guess: invalid points take, along their
// row, the smaller (farther) of the nearest valid values on either side (occlusions belong to the
// background), rows without any the nearest row with some; a 3 x 3 median removes outliers; and
// d_lo, d_hi keep the neighbourhood's extremes so that the finer search spans both sides of an
// edge.
void Propagate(GridMap* g) {
  std::vector<float> from_left(static_cast<std::size_t>(g->gw)),
      from_right(static_cast<std::size_t>(g->gw));
  std::vector<unsigned char> row_has(static_cast<std::size_t>(g->gh), 0);
  for (int j = 0; j < g->gh; ++j) {
    float* d = g->d.data() + g->Index(0, j);
    const unsigned char* ok = g->ok.data() + g->Index(0, j);
    float last = kInf;
    for (int i = 0; i < g->gw; ++i)
      from_left[static_cast<std::size_t>(i)] = last = ok[i] ? d[i] : last;
    last = kInf;
    for (int i = g->gw - 1; i >= 0; --i)
      from_right[static_cast<std::size_t>(i)] = last = ok[i] ? d[i] : last;
    for (int i = 0; i < g->gw; ++i) {
      if (ok[i]) {
        row_has[static_cast<std::size_t>(j)] = 1;
      } else {
        const float v = std::min(from_left[static_cast<std::size_t>(i)],
                                 from_right[static_cast<std::size_t>(i)]);
        d[i] = std::isfinite(v) ? v : 0.0f;
      }
    }
  }
  for (int j = 0; j < g->gh; ++j) {
    if (row_has[static_cast<std::size_t>(j)]) continue;
    for (int dj = 1; dj < g->gh; ++dj) {
      int src = -1;
      if (j - dj >= 0 && row_has[static_cast<std::size_t>(j - dj)])
        src = j - dj;
      else if (j + dj < g->gh && row_has[static_cast<std::size_t>(j + dj)])
        src = j + dj;
      if (src < 0) continue;
      std::copy_n(g->d.begin() + static_cast<std::ptrdiff_t>(g->Index(0, src)), g->gw,
                  g->d.begin() + static_cast<std::ptrdiff_t>(g->Index(0, j)));
      break;
    }
  }
  cv::Mat m(g->gh, g->gw, CV_32F, g->d.data()), med;
  cv::medianBlur(m, med, 3);
  med.copyTo(m);
  g->d_lo.resize(g->d.size());
  g->d_hi.resize(g->d.size());
  cv::Mat lo(g->gh, g->gw, CV_32F, g->d_lo.data()), hi(g->gh, g->gw, CV_32F, g->d_hi.data());
  cv::erode(m, lo, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::dilate(m, hi, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
}

// Sum of absolute differences of the 3 x 3 patches around (x, y) in a and (x - d, y) in b.
int Sad3x3(const unsigned char* const a[3], const unsigned char* const b[3], int x, int d, int w) {
  int cost = 0;
  if (x >= 1 && x + 1 < w && x - d >= 1 && x - d + 1 < w) {
    for (int r = 0; r < 3; ++r) {
      const unsigned char* pa = a[r] + x - 1;
      const unsigned char* pb = b[r] + x - d - 1;
      cost += std::abs(pa[0] - pb[0]) + std::abs(pa[1] - pb[1]) + std::abs(pa[2] - pb[2]);
    }
    return cost;
  }
  for (int r = 0; r < 3; ++r) {
    for (int u = -1; u <= 1; ++u) {
      const int xa = std::clamp(x + u, 0, w - 1), xb = std::clamp(x + u - d, 0, w - 1);
      cost += std::abs(a[r][xa] - b[r][xb]);
    }
  }
  return cost;
}

// Level-0 grid to every pixel: bilinear over the valid grid neighbours (a pixel whose valid
// neighbours carry less than half the bilinear weight is invalid). Where the neighbours disagree
// by more than kEdgeSpreadPx (a depth edge runs through the cell), the bilinear value would blend
// the two sides; with refine_edges the pixel instead takes the neighbour's value (or the blend)
// whose 3 x 3 patch matches best, which puts the edge where the image has it.
void Upsample(const GridMap& g, const cv::Mat& left, const cv::Mat& right, int sign,
              bool refine_edges, cv::Mat* disparity, cv::Mat* confidence) {
  constexpr float kEdgeSpreadPx = 2.0f;
  disparity->create(g.h, g.w, CV_32F);
  confidence->create(g.h, g.w, CV_32F);
  std::vector<int> col_i0(static_cast<std::size_t>(g.w)), col_i1(static_cast<std::size_t>(g.w));
  std::vector<float> col_fu(static_cast<std::size_t>(g.w));
  for (int x = 0; x < g.w; ++x) {
    const float u = std::clamp((x - g.step / 2) / static_cast<float>(g.step), 0.0f,
                               static_cast<float>(g.gw - 1));
    col_i0[static_cast<std::size_t>(x)] = std::min(static_cast<int>(u), g.gw - 1);
    col_i1[static_cast<std::size_t>(x)] =
        std::min(col_i0[static_cast<std::size_t>(x)] + 1, g.gw - 1);
    col_fu[static_cast<std::size_t>(x)] = u - col_i0[static_cast<std::size_t>(x)];
  }
  for (int y = 0; y < g.h; ++y) {
    const float v = std::clamp((y - g.step / 2) / static_cast<float>(g.step), 0.0f,
                               static_cast<float>(g.gh - 1));
    const int j0 = std::min(static_cast<int>(v), g.gh - 1), j1 = std::min(j0 + 1, g.gh - 1);
    const float fv = v - j0;
    const unsigned char* a[3];
    const unsigned char* b[3];
    for (int r = 0; r < 3; ++r) {
      const int yy = std::clamp(y + r - 1, 0, g.h - 1);
      a[r] = left.ptr<unsigned char>(yy);
      b[r] = right.ptr<unsigned char>(yy);
    }
    float* dd = disparity->ptr<float>(y);
    float* cc = confidence->ptr<float>(y);
    for (int x = 0; x < g.w; ++x) {
      const int i0 = col_i0[static_cast<std::size_t>(x)], i1 = col_i1[static_cast<std::size_t>(x)];
      const float fu = col_fu[static_cast<std::size_t>(x)];
      const std::size_t idx[4] = {g.Index(i0, j0), g.Index(i1, j0), g.Index(i0, j1),
                                  g.Index(i1, j1)};
      const float wt[4] = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
      float sw = 0, sd = 0, sc = 0, lo = kInf, hi = -kInf;
      for (int q = 0; q < 4; ++q) {
        if (!g.ok[idx[q]]) continue;
        const float dq = g.d[idx[q]];
        sw += wt[q];
        sd += wt[q] * dq;
        sc += wt[q] * g.conf[idx[q]];
        lo = std::min(lo, dq);
        hi = std::max(hi, dq);
      }
      if (sw < 0.5f) {
        dd[x] = kInf;
        cc[x] = 0.0f;
        continue;
      }
      float best_d = sd / sw;
      cc[x] = std::clamp(sc / sw, 0.0f, 1.0f);
      if (refine_edges && hi - lo > kEdgeSpreadPx) {
        int best_cost = Sad3x3(a, b, x, sign * static_cast<int>(std::lround(best_d)), g.w);
        for (int q = 0; q < 4; ++q) {
          if (!g.ok[idx[q]]) continue;
          const int cost = Sad3x3(a, b, x, sign * static_cast<int>(std::lround(g.d[idx[q]])), g.w);
          if (cost < best_cost) {
            best_cost = cost;
            best_d = g.d[idx[q]];
          }
        }
      }
      dd[x] = best_d;
    }
  }
}

// Everything the POC matcher allocates, kept between calls of one DisparityMatcher.
struct PocScratch {
  std::vector<cv::Mat> left, right;  // pyramids, level 0 first
  GridMap coarse_left, coarse_right, map_left, map_right;
  SpectraRing ring_left, ring_right;
};

void PocDisparity(const cv::Mat& left_grey, const cv::Mat& right_grey, const DisparityOptions& o,
                  const PocSetup& setup, PocScratch* ws, DisparityMap* out) {
  // Levels: halve until the whole range fits the coarsest window (|shift| <= N/2 - 2), and at
  // least once, so that full resolution always starts from an estimate and places its windows on
  // it (POC is biased towards the windows' offset); while the images still hold a window.
  const int full_search = setup.n / 2 - 2;
  ws->left.resize(1);
  ws->right.resize(1);
  ws->left[0] = left_grey;
  ws->right[0] = right_grey;
  for (std::size_t l = 0;; ++l) {
    if (l > 0 && ((o.max_disparity_px + (1 << l) - 1) >> l) <= full_search) break;
    const cv::Size half((ws->left[l].cols + 1) / 2, (ws->left[l].rows + 1) / 2);
    if (half.width < setup.n || half.height < o.poc_window_rows) break;
    ws->left.resize(l + 2);
    ws->right.resize(l + 2);
    cv::pyrDown(ws->left[l], ws->left[l + 1], half);
    cv::pyrDown(ws->right[l], ws->right[l + 1], half);
  }
  const int levels = static_cast<int>(ws->left.size());
  GridMap& map_left = ws->map_left;
  GridMap& map_right = ws->map_right;
  for (int l = levels - 1; l >= 0; --l) {
    const cv::Mat& a = ws->left[static_cast<std::size_t>(l)];
    const cv::Mat& b = ws->right[static_cast<std::size_t>(l)];
    MatchParams mp;
    mp.rows_half = o.poc_window_rows / 2;
    mp.row_step = l == 0 ? o.poc_row_step : 1;
    mp.max_disparity = (o.max_disparity_px + (1 << l) - 1) >> l;
    mp.search_radius = o.poc_search_radius_px;
    mp.min_confidence = static_cast<float>(o.poc_min_confidence);
    // Grid rows are step apart and use rows +-rows_half * row_step: the ring holds them all.
    const int ring_rows = 2 * mp.rows_half * mp.row_step + 1 + o.poc_grid_step_px;
    ws->ring_left.Reset(a, ring_rows, setup);
    ws->ring_right.Reset(b, ring_rows, setup);
    const bool top = l == levels - 1;
    const bool need_right = o.left_right_check || l > 0;
    map_left.Init(a.cols, a.rows, o.poc_grid_step_px);
    if (need_right) map_right.Init(b.cols, b.rows, o.poc_grid_step_px);
    for (int j = 0; j < map_left.gh; ++j) {
      MatchGridRow(j, ws->ring_left, ws->ring_right, +1, top ? nullptr : &ws->coarse_left, setup,
                   mp, &map_left);
      if (need_right) {
        MatchGridRow(j, ws->ring_right, ws->ring_left, -1, top ? nullptr : &ws->coarse_right, setup,
                     mp, &map_right);
      }
    }
    if (o.left_right_check) {
      // Coarser levels check at 1 level px at least: they only guide the finer search.
      const float tol = static_cast<float>(l == 0 ? o.left_right_tolerance_px
                                                  : std::max(1.0, o.left_right_tolerance_px));
      CrossCheck(&map_left, &map_right, tol);
    }
    if (l > 0) {
      Propagate(&map_left);
      Propagate(&map_right);
      std::swap(ws->coarse_left, map_left);
      std::swap(ws->coarse_right, map_right);
    }
  }
  Upsample(map_left, left_grey, right_grey, +1, o.poc_refine_edges, &out->disparity_px,
           &out->confidence);
  out->valid = true;
  out->reason.clear();
}

// ------------------------------------------------------------------------------------------------
// OpenCV matchers: fixed point (1/16 px) output, negative where they found nothing. Settings of
// OpenCV's stereo_match sample (samples/cpp/stereo_match.cpp).

int OpenCvNumDisparities(const DisparityOptions& o) {
  return (o.max_disparity_px + 1 + 15) / 16 * 16;
}
int OpenCvDisp12MaxDiff(const DisparityOptions& o) {
  return o.left_right_check ? std::max(1, static_cast<int>(std::lround(o.left_right_tolerance_px)))
                            : -1;
}

void FixedToFloat(const cv::Mat& fixed, DisparityMap* out) {
  out->disparity_px.create(fixed.size(), CV_32F);
  out->confidence.create(fixed.size(), CV_32F);
  for (int y = 0; y < fixed.rows; ++y) {
    const short* f = fixed.ptr<short>(y);
    float* d = out->disparity_px.ptr<float>(y);
    float* c = out->confidence.ptr<float>(y);
    for (int x = 0; x < fixed.cols; ++x) {
      const bool ok = f[x] >= 0;
      d[x] = ok ? static_cast<float>(f[x]) / 16.0f : kInf;
      c[x] = ok ? 1.0f : 0.0f;
    }
  }
  out->valid = true;
  out->reason.clear();
}

// Median confidence of the pixels with an estimate (histogram of 1/256 bins).
double MedianConfidence(const DisparityMap& m) {
  std::vector<long long> hist(257, 0);
  long long count = 0;
  for (int y = 0; y < m.confidence.rows; ++y) {
    const float* c = m.confidence.ptr<float>(y);
    const float* d = m.disparity_px.ptr<float>(y);
    for (int x = 0; x < m.confidence.cols; ++x) {
      if (!(d[x] < kInf)) continue;
      ++hist[static_cast<std::size_t>(std::clamp(c[x], 0.0f, 1.0f) * 256.0f)];
      ++count;
    }
  }
  long long seen = 0;
  for (std::size_t b = 0; b < hist.size(); ++b) {
    seen += hist[b];
    if (2 * seen >= count) return (static_cast<double>(b) + 0.5) / 256.0;
  }
  return 1.0;
}

void SetInvalid(const cv::Mat& left, std::string reason, DisparityMap* out) {
  const cv::Size size = left.empty() ? cv::Size() : left.size();
  out->disparity_px.create(size, CV_32F);
  out->disparity_px.setTo(cv::Scalar(kInf));
  out->confidence.create(size, CV_32F);
  out->confidence.setTo(cv::Scalar(0));
  out->valid = false;
  out->reason = std::move(reason);
}

}  // namespace

struct DisparityMatcher::Scratch {
  PocSetup setup;
  PocScratch poc;
  cv::Mat left_grey, right_grey, fixed;
  cv::Ptr<cv::StereoBM> bm;
  cv::Ptr<cv::StereoSGBM> sgbm;
};

const char* DisparityMethodName(DisparityMethod method) {
  switch (method) {
    case DisparityMethod::kPoc:
      return "poc";
    case DisparityMethod::kBm:
      return "bm";
    case DisparityMethod::kSgbm:
      return "sgbm";
  }
  return "?";
}

std::optional<DisparityMethod> ParseDisparityMethod(std::string_view name) {
  if (name == "poc") return DisparityMethod::kPoc;
  if (name == "bm") return DisparityMethod::kBm;
  if (name == "sgbm") return DisparityMethod::kSgbm;
  return std::nullopt;
}

void DisparityOptions::Validate() const {
  if (method != DisparityMethod::kPoc && method != DisparityMethod::kBm &&
      method != DisparityMethod::kSgbm) {
    throw std::invalid_argument("method: expected poc, bm or sgbm");
  }
  if (max_disparity_px < 1 || max_disparity_px > 1024) {
    throw std::invalid_argument("max_disparity_px: expected an integer in [1, 1024], got " +
                                std::to_string(max_disparity_px));
  }
  if (block_size_px != 0) {
    const int lo = method == DisparityMethod::kBm ? 5 : 1;
    if (block_size_px < lo || block_size_px > 255 || block_size_px % 2 == 0) {
      throw std::invalid_argument("block_size_px: expected 0 or an odd integer in [" +
                                  std::to_string(lo) + ", 255], got " +
                                  std::to_string(block_size_px));
    }
  }
  if (!(left_right_tolerance_px >= 0 && left_right_tolerance_px <= 64)) {
    throw std::invalid_argument("left_right_tolerance_px: expected a value in [0, 64]");
  }
  if (poc_window_width_px < 8 || poc_window_width_px > 128) {
    throw std::invalid_argument("poc_window_width_px: expected an integer in [8, 128], got " +
                                std::to_string(poc_window_width_px));
  }
  if (poc_window_rows < 1 || poc_window_rows > 63 || poc_window_rows % 2 == 0) {
    throw std::invalid_argument("poc_window_rows: expected an odd integer in [1, 63], got " +
                                std::to_string(poc_window_rows));
  }
  if (poc_row_step < 1 || poc_row_step > 8) {
    throw std::invalid_argument("poc_row_step: expected an integer in [1, 8], got " +
                                std::to_string(poc_row_step));
  }
  if (poc_grid_step_px < 1 || poc_grid_step_px > 32) {
    throw std::invalid_argument("poc_grid_step_px: expected an integer in [1, 32], got " +
                                std::to_string(poc_grid_step_px));
  }
  if (!(poc_band_limit > 0 && poc_band_limit <= 1))
    throw std::invalid_argument("poc_band_limit: expected a value in (0, 1]");
  if (poc_search_radius_px < 1 || poc_search_radius_px > poc_window_width_px / 2 - 2) {
    throw std::invalid_argument(
        "poc_search_radius_px: expected an integer in [1, poc_window_width_px / 2 - 2], got " +
        std::to_string(poc_search_radius_px));
  }
  if (!(poc_min_confidence >= 0 && poc_min_confidence < 1))
    throw std::invalid_argument("poc_min_confidence: expected a value in [0, 1)");
  if (!(poc_phasor_floor >= 0 && poc_phasor_floor <= 1e6))
    throw std::invalid_argument("poc_phasor_floor: expected a value in [0, 1e6]");
}

DisparityMatcher::DisparityMatcher(const DisparityOptions& options)
    : options_(options), scratch_(std::make_unique<Scratch>()) {
  options_.Validate();
  Scratch& ws = *scratch_;
  const int num = OpenCvNumDisparities(options_), lr = OpenCvDisp12MaxDiff(options_);
  switch (options_.method) {
    case DisparityMethod::kPoc:
      ws.setup = MakePocSetup(options_);
      break;
    case DisparityMethod::kBm:
      ws.bm = cv::StereoBM::create(num, options_.block_size_px > 0 ? options_.block_size_px : 9);
      ws.bm->setPreFilterCap(31);
      ws.bm->setTextureThreshold(10);
      ws.bm->setUniquenessRatio(15);
      ws.bm->setSpeckleWindowSize(100);
      ws.bm->setSpeckleRange(32);
      ws.bm->setDisp12MaxDiff(lr);
      break;
    case DisparityMethod::kSgbm: {
      const int block = options_.block_size_px > 0 ? options_.block_size_px : 3;
      // P1, P2 for one channel (the sample's 8 cn b^2, 32 cn b^2); set again per call for BGR.
      ws.sgbm = cv::StereoSGBM::create(0, num, block, 8 * block * block, 32 * block * block, lr, 63,
                                       10, 100, 32, cv::StereoSGBM::MODE_SGBM);
      break;
    }
  }
}

DisparityMatcher::~DisparityMatcher() = default;
DisparityMatcher::DisparityMatcher(DisparityMatcher&&) noexcept = default;
DisparityMatcher& DisparityMatcher::operator=(DisparityMatcher&&) noexcept = default;

void DisparityMatcher::Compute(const cv::Mat& left, const cv::Mat& right, DisparityMap* out) {
  const DisparityOptions& o = options_;
  Scratch& ws = *scratch_;
  if (left.empty() || right.empty()) return SetInvalid(left, "empty image", out);
  if (left.size() != right.size()) {
    return SetInvalid(left,
                      "images differ in size: left " + std::to_string(left.cols) + " x " +
                          std::to_string(left.rows) + ", right " + std::to_string(right.cols) +
                          " x " + std::to_string(right.rows),
                      out);
  }
  if (left.type() != right.type()) return SetInvalid(left, "images differ in type", out);
  if (left.type() != CV_8UC1 && left.type() != CV_8UC3) {
    return SetInvalid(
        left, "unsupported image type: expected 8-bit grey (CV_8UC1) or BGR (CV_8UC3)", out);
  }
  const bool poc = o.method == DisparityMethod::kPoc;
  const int block =
      o.block_size_px > 0 ? o.block_size_px : (o.method == DisparityMethod::kBm ? 9 : 3);
  const int min_w = poc ? o.poc_window_width_px : std::max(block, 16);
  const int min_h = poc ? o.poc_window_rows : std::max(block, 16);
  if (left.cols < min_w || left.rows < min_h) {
    return SetInvalid(left,
                      "image too small: " + std::to_string(left.cols) + " x " +
                          std::to_string(left.rows) + " px, expected at least " +
                          std::to_string(min_w) + " x " + std::to_string(min_h) + " for " +
                          DisparityMethodName(o.method),
                      out);
  }
  const cv::Mat* lg = &left;
  const cv::Mat* rg = &right;
  if (left.channels() == 3) {
    cv::cvtColor(left, ws.left_grey, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, ws.right_grey, cv::COLOR_BGR2GRAY);
    lg = &ws.left_grey;
    rg = &ws.right_grey;
  }
  cv::Scalar mean, sd_left, sd_right;
  cv::meanStdDev(*lg, mean, sd_left);
  cv::meanStdDev(*rg, mean, sd_right);
  if (sd_left[0] < 0.5 || sd_right[0] < 0.5) {
    return SetInvalid(left,
                      std::string("flat image: the ") + (sd_left[0] < 0.5 ? "left" : "right") +
                          " image has no texture to match",
                      out);
  }
  try {
    switch (o.method) {
      case DisparityMethod::kPoc:
        PocDisparity(*lg, *rg, o, ws.setup, &ws.poc, out);
        break;
      case DisparityMethod::kBm:
        ws.bm->compute(*lg, *rg, ws.fixed);
        FixedToFloat(ws.fixed, out);
        break;
      case DisparityMethod::kSgbm:
        ws.sgbm->setP1(8 * left.channels() * block * block);
        ws.sgbm->setP2(32 * left.channels() * block * block);
        ws.sgbm->compute(left, right, ws.fixed);
        FixedToFloat(ws.fixed, out);
        break;
    }
  } catch (const cv::Exception& e) {
    return SetInvalid(
        left, std::string("OpenCV ") + DisparityMethodName(o.method) + " failed: " + e.err, out);
  }
  // No NaN, ever; +inf is the only non-finite value.
  cv::patchNaNs(out->disparity_px, static_cast<double>(kInf));
  cv::patchNaNs(out->confidence, 0.0);
  if (cv::countNonZero(out->disparity_px < kInf) == 0) {
    return SetInvalid(left, "no pixel could be matched (textureless or unrelated images?)", out);
  }
  {
    // A map with one disparity everywhere, at an end of the search range (all zeros: identical
    // images, or a matcher stuck at 0 or at max_disparity_px), is not a measurement of the scene,
    // however many pixels it fills. (A constant disparity inside the range is a fronto-parallel
    // plane, and stays valid.)
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(out->disparity_px, &lo, nullptr, nullptr, nullptr, out->disparity_px < kInf);
    cv::minMaxLoc(out->disparity_px, nullptr, &hi, nullptr, nullptr, out->disparity_px < kInf);
    const bool at_end = std::abs(lo) < 1e-3 || std::abs(hi - o.max_disparity_px) < 1e-3;
    if (hi - lo < 1e-3 && at_end) {
      char why[160];
      std::snprintf(why, sizeof why,
                    "constant disparity %.3f px, at the end of the search range, over every matched "
                    "pixel (identical images?)",
                    lo);
      return SetInvalid(left, why, out);
    }
  }
  if (poc) {
    // Unrelated windows still give POC peaks of about 0.2 to 0.3 (the largest of the noise over the
    // search range), and a hierarchical search turns them into a smooth, self-consistent map; a
    // real pair has most of its peaks well above that.
    const double median = MedianConfidence(*out);
    if (median < kMinMedianPeak) {
      char why[160];
      std::snprintf(why, sizeof why,
                    "the images do not match: median POC peak %.2f < %.2f (unrelated images, or "
                    "left and right swapped?)",
                    median, kMinMedianPeak);
      return SetInvalid(left, why, out);
    }
  }
}

DisparityMap ComputeDisparity(const cv::Mat& left, const cv::Mat& right,
                              const DisparityOptions& options) {
  DisparityMatcher matcher(options);
  DisparityMap out;
  matcher.Compute(left, right, &out);
  return out;
}

}  // namespace qs
