#include "core/sim/renderer.h"

#include <Eigen/Geometry>
#include <array>
#include <cstring>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/config/config.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace qs {
namespace {

constexpr float kBackground = 0.05f;  // albedo seen by rays above the horizon

// Gaussian noise for the three channels of a pixel from one 12-bit random index: 4096 triples
// whose channels are the 4096 equal-probability quantiles of N(0, 1) (tails cut at 3.5 sigma,
// variance rescaled to 1) in three different fixed shuffles, so each channel is Gaussian and
// the channels are uncorrelated. The fourth lane is zero.
constexpr std::size_t kGaussTableSize = 4096;
using GaussTriples = std::array<std::array<float, 4>, kGaussTableSize>;
const GaussTriples& GaussTable() {
  static const GaussTriples table = [] {
    std::array<float, kGaussTableSize> q{};
    for (std::size_t i = 0; i < q.size(); ++i) {
      const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(q.size());
      // Inverse of the normal CDF by bisection (robust in the tails).
      double lo = -8.0, hi = 8.0;
      for (int k = 0; k < 80; ++k) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      q[i] = static_cast<float>(0.5 * (lo + hi));
    }
    double var = 0.0;
    for (float x : q) var += static_cast<double>(x) * x;
    const float scale = static_cast<float>(1.0 / std::sqrt(var / static_cast<double>(q.size())));
    GaussTriples t{};
    std::array<std::size_t, kGaussTableSize> perm{};
    std::uint64_t lcg = 0x2545F4914F6CDD1Dull;
    for (int c = 0; c < 3; ++c) {
      for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
      if (c > 0) {  // Fisher-Yates with a fixed LCG: the same table on every platform
        for (std::size_t i = perm.size() - 1; i > 0; --i) {
          lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
          std::swap(perm[i], perm[(lcg >> 33) % (i + 1)]);
        }
      }
      for (std::size_t i = 0; i < perm.size(); ++i) t[i][static_cast<std::size_t>(c)] = q[perm[i]] * scale;
    }
    return t;
  }();
  return table;
}

inline std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Bilinear blend of 2x2 texels of 4 bytes: top points at the upper-left texel (its right
// neighbour follows it in memory), bottom at the one below. Result scaled to [0, 1].
inline cv::Vec4f Bilinear(const uchar* top, const uchar* bottom, float a, float b) {
  const float w00 = (1 - a) * (1 - b) * (1.0f / 255), w01 = a * (1 - b) * (1.0f / 255);
  const float w10 = (1 - a) * b * (1.0f / 255), w11 = a * b * (1.0f / 255);
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  const __m128i t16 = _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(top)), zero);
  const __m128i b16 = _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(bottom)), zero);
  const __m128 p00 = _mm_cvtepi32_ps(_mm_unpacklo_epi16(t16, zero));
  const __m128 p01 = _mm_cvtepi32_ps(_mm_unpackhi_epi16(t16, zero));
  const __m128 p10 = _mm_cvtepi32_ps(_mm_unpacklo_epi16(b16, zero));
  const __m128 p11 = _mm_cvtepi32_ps(_mm_unpackhi_epi16(b16, zero));
  const __m128 r = _mm_add_ps(_mm_add_ps(_mm_mul_ps(p00, _mm_set1_ps(w00)), _mm_mul_ps(p01, _mm_set1_ps(w01))),
                              _mm_add_ps(_mm_mul_ps(p10, _mm_set1_ps(w10)), _mm_mul_ps(p11, _mm_set1_ps(w11))));
  cv::Vec4f out;
  _mm_storeu_ps(out.val, r);
  return out;
#else
  cv::Vec4f out;
  for (int c = 0; c < 4; ++c) out[c] = w00 * top[c] + w01 * top[4 + c] + w10 * bottom[c] + w11 * bottom[4 + c];
  return out;
#endif
}

// round(log2(footprint)) for footprints > 1 texel, else 0: the float exponent of
// footprint * sqrt(2).
inline int MipLevel(float footprint_texels) {
  if (!(footprint_texels > 1.0f)) return 0;
  const float f = std::min(footprint_texels, 1e30f) * 1.41421356f;
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  return static_cast<int>((bits >> 23) & 0xFFu) - 127;
}

struct TextureLevel {
  const uchar* data;
  std::size_t step;
  int mask;     // size - 1 (a power of two)
  float scale;  // texels per metre at this level
};

// Bilinear albedo of n <= 16 floor points (x, y) in metres from one level; wrap_m is a whole
// number of periods added so that the texel indices are positive. x and y must be readable up
// to the next multiple of 4 past n. NaN points (no floor) give some in-range texel; the caller
// repaints them.
void SampleBlock(const TextureLevel& lv, float wrap_m, const float* x, const float* y, std::size_t n,
                 cv::Vec4f* out) {
#if defined(__SSE2__)
  // Four points at a time: texel index, byte offset (exact in float below 2^24) and the four
  // bilinear weights as 14-bit fixed point, paired (w00, w01) and (w10, w11) for pmaddwd.
  alignas(16) std::int32_t offset[16], w_top[16], w_bottom[16];
  const __m128 scale = _mm_set1_ps(lv.scale), wrap = _mm_set1_ps(wrap_m), half = _mm_set1_ps(0.5f);
  const __m128i mask = _mm_set1_epi32(lv.mask);
  const __m128 step = _mm_set1_ps(static_cast<float>(lv.step)), one = _mm_set1_ps(1.0f);
  const __m128 fixed = _mm_set1_ps(16384.0f);
  for (std::size_t u = 0; u < n; u += 4) {
    // NaN or out-of-range coordinates convert to INT_MIN, which the mask turns into texel 0.
    const __m128 s = _mm_sub_ps(_mm_mul_ps(_mm_add_ps(_mm_loadu_ps(x + u), wrap), scale), half);
    const __m128 t = _mm_sub_ps(_mm_mul_ps(_mm_add_ps(_mm_loadu_ps(y + u), wrap), scale), half);
    const __m128i is = _mm_cvttps_epi32(s), it = _mm_cvttps_epi32(t);  // s, t > 0: truncation is floor
    const __m128 a = _mm_sub_ps(s, _mm_cvtepi32_ps(is)), b = _mm_sub_ps(t, _mm_cvtepi32_ps(it));
    const __m128 row = _mm_cvtepi32_ps(_mm_and_si128(it, mask));
    const __m128 col = _mm_cvtepi32_ps(_mm_slli_epi32(_mm_and_si128(is, mask), 2));
    _mm_store_si128(reinterpret_cast<__m128i*>(offset + u), _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(row, step), col)));
    const __m128 na = _mm_sub_ps(one, a), nb = _mm_sub_ps(one, b);
    const __m128i w00 = _mm_cvtps_epi32(_mm_mul_ps(_mm_mul_ps(na, nb), fixed));
    const __m128i w01 = _mm_cvtps_epi32(_mm_mul_ps(_mm_mul_ps(a, nb), fixed));
    const __m128i w10 = _mm_cvtps_epi32(_mm_mul_ps(_mm_mul_ps(na, b), fixed));
    const __m128i w11 = _mm_cvtps_epi32(_mm_mul_ps(_mm_mul_ps(a, b), fixed));
    _mm_store_si128(reinterpret_cast<__m128i*>(w_top + u), _mm_or_si128(w00, _mm_slli_epi32(w01, 16)));
    _mm_store_si128(reinterpret_cast<__m128i*>(w_bottom + u), _mm_or_si128(w10, _mm_slli_epi32(w11, 16)));
  }
  const __m128i zero = _mm_setzero_si128();
  const __m128 to_unit = _mm_set1_ps(1.0f / (255.0f * 16384.0f));
  auto blend = [&](std::size_t u, __m128i wt, __m128i wb) {
    const uchar* top = lv.data + offset[u];
    const uchar* bottom = top + lv.step;
    std::int32_t t0, t1, b0, b1;
    std::memcpy(&t0, top, 4);
    std::memcpy(&t1, top + 4, 4);
    std::memcpy(&b0, bottom, 4);
    std::memcpy(&b1, bottom + 4, 4);
    // Channel pairs (left, right) as 16-bit lanes: b0 b1 g0 g1 r0 r1 x0 x1.
    const __m128i tp = _mm_unpacklo_epi8(_mm_unpacklo_epi8(_mm_cvtsi32_si128(t0), _mm_cvtsi32_si128(t1)), zero);
    const __m128i bp = _mm_unpacklo_epi8(_mm_unpacklo_epi8(_mm_cvtsi32_si128(b0), _mm_cvtsi32_si128(b1)), zero);
    const __m128i sum = _mm_add_epi32(_mm_madd_epi16(tp, wt), _mm_madd_epi16(bp, wb));
    _mm_storeu_ps(out[u].val, _mm_mul_ps(_mm_cvtepi32_ps(sum), to_unit));
  };
  for (std::size_t u = 0; u < n; u += 4) {
    const __m128i wt = _mm_load_si128(reinterpret_cast<const __m128i*>(w_top + u));
    const __m128i wb = _mm_load_si128(reinterpret_cast<const __m128i*>(w_bottom + u));
    blend(u, _mm_shuffle_epi32(wt, 0x00), _mm_shuffle_epi32(wb, 0x00));
    if (u + 1 < n) blend(u + 1, _mm_shuffle_epi32(wt, 0x55), _mm_shuffle_epi32(wb, 0x55));
    if (u + 2 < n) blend(u + 2, _mm_shuffle_epi32(wt, 0xAA), _mm_shuffle_epi32(wb, 0xAA));
    if (u + 3 < n) blend(u + 3, _mm_shuffle_epi32(wt, 0xFF), _mm_shuffle_epi32(wb, 0xFF));
  }
#else
  for (std::size_t u = 0; u < n; ++u) {
    const float s = (x[u] + wrap_m) * lv.scale - 0.5f, t = (y[u] + wrap_m) * lv.scale - 0.5f;
    const int is = std::isfinite(s) ? static_cast<int>(s) : 0, it = std::isfinite(t) ? static_cast<int>(t) : 0;
    const uchar* top = lv.data + static_cast<std::size_t>(it & lv.mask) * lv.step + 4 * (is & lv.mask);
    out[u] = Bilinear(top, top + lv.step, s - static_cast<float>(is), t - static_cast<float>(it));
  }
#endif
}

struct PatchRaster {
  const FloorPatch* patch = nullptr;
  bool is_landmark = false;
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // pixel box [x0, x1) x [y0, y1)
};

inline bool Inside(const FloorPatch& p, double x, double y) {
  const double dx = x - p.center_W.x(), dy = y - p.center_W.y();
  if (p.shape == Shape::kDisk) return dx * dx + dy * dy <= p.radius_m * p.radius_m;
  return std::abs(dx) <= p.radius_m && std::abs(dy) <= p.radius_m;
}

// How many of the ss samples (i + 0.5) / ss along the segment L -> R are inside the patch. For a
// disk, the samples inside form one interval, where a quadratic in the sample position is <= 0:
// counted in closed form instead of ss tests (the renderer's edge pixels are its costliest).
inline int SamplesInside(const FloorPatch& p, double lx, double ly, double rx, double ry, int ss) {
  if (p.shape == Shape::kDisk) {
    const double ex = lx - p.center_W.x(), ey = ly - p.center_W.y(), dx = rx - lx, dy = ry - ly;
    const double a = dx * dx + dy * dy;
    if (a > 0.0) {
      const double b = ex * dx + ey * dy, c = ex * ex + ey * ey - p.radius_m * p.radius_m;
      const double disc = b * b - a * c;  // |e + t d|^2 <= r^2 for t in [(-b - sqrt) / a, (-b + sqrt) / a]
      if (disc < 0.0) return 0;
      const double root = std::sqrt(disc);
      const double t0 = (-b - root) / a, t1 = (-b + root) / a;
      const double i0 = std::max(0.0, std::ceil(t0 * ss - 0.5)), i1 = std::min(ss - 1.0, std::floor(t1 * ss - 0.5));
      return i1 >= i0 ? static_cast<int>(i1 - i0) + 1 : 0;
    }
  }
  int inside = 0;
  for (int i = 0; i < ss; ++i) {
    const double fa = (i + 0.5) / ss;
    inside += Inside(p, lx + fa * (rx - lx), ly + fa * (ry - ly));
  }
  return inside;
}

// Signed distance to the patch edge (negative inside); for squares the Chebyshev form, which
// never overstates the distance to the edge.
inline double SignedDistance(const FloorPatch& p, double x, double y) {
  const double dx = x - p.center_W.x(), dy = y - p.center_W.y();
  if (p.shape == Shape::kDisk) return std::sqrt(dx * dx + dy * dy) - p.radius_m;
  return std::max(std::abs(dx), std::abs(dy)) - p.radius_m;
}

// Conservative pixel box of a patch: its outline projected, padded; the whole image when part of
// the outline cannot be projected (behind the camera or beyond the lens model's valid radius).
bool PatchBox(const FloorPatch& p, const PinholeCamera& cam, const RigidTransform& X_CW, PatchRaster* out) {
  const int w = cam.intrinsics().width_px, h = cam.intrinsics().height_px;
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  constexpr int kSamples = 64;
  for (int i = 0; i < kSamples; ++i) {
    const double a = 2.0 * 3.14159265358979323846 * i / kSamples;
    Eigen::Vector3d q_W;
    if (p.shape == Shape::kDisk) {
      q_W = {p.center_W.x() + p.radius_m * std::cos(a), p.center_W.y() + p.radius_m * std::sin(a), 0.0};
    } else {
      // Walk the square's perimeter.
      const double s = 8.0 * i / kSamples;  // 0..8 half-sides
      const int side = static_cast<int>(s / 2.0);
      const double f = s - 2.0 * side - 1.0;  // -1..1 along the side
      const double r = p.radius_m;
      const double xs[] = {f * r, r, -f * r, -r}, ys[] = {-r, f * r, r, -f * r};
      q_W = {p.center_W.x() + xs[side], p.center_W.y() + ys[side], 0.0};
    }
    const auto px = cam.Project(X_CW * q_W);
    if (!px) {
      u0 = v0 = -1e9;
      u1 = v1 = 1e9;
      break;
    }
    u0 = std::min(u0, px->x());
    u1 = std::max(u1, px->x());
    v0 = std::min(v0, px->y());
    v1 = std::max(v1, px->y());
  }
  constexpr double kPad = 3.0;
  out->x0 = static_cast<int>(std::max(0.0, std::floor(u0 - kPad)));
  out->y0 = static_cast<int>(std::max(0.0, std::floor(v0 - kPad)));
  out->x1 = static_cast<int>(std::min(static_cast<double>(w), std::ceil(u1 + kPad) + 1));
  out->y1 = static_cast<int>(std::min(static_cast<double>(h), std::ceil(v1 + kPad) + 1));
  return out->x0 < out->x1 && out->y0 < out->y1;
}

// Line kernel of the image motion during the exposure, normalised to sum 1.
cv::Mat MotionKernel(const Eigen::Vector2d& blur_px) {
  const double len = blur_px.norm();
  const int half = static_cast<int>(std::ceil(0.5 * len)) + 1;
  cv::Mat k = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32F);
  const int steps = std::max(2, static_cast<int>(std::ceil(len * 4)));
  for (int i = 0; i <= steps; ++i) {
    const double f = static_cast<double>(i) / steps - 0.5;
    const double x = half + f * blur_px.x(), y = half + f * blur_px.y();
    // Bilinear splat of each point on the segment.
    const int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(y));
    const float ax = static_cast<float>(x - xi), ay = static_cast<float>(y - yi);
    k.at<float>(yi, xi) += (1 - ax) * (1 - ay);
    k.at<float>(yi, xi + 1) += ax * (1 - ay);
    k.at<float>(yi + 1, xi) += (1 - ax) * ay;
    k.at<float>(yi + 1, xi + 1) += ax * ay;
  }
  return k / cv::sum(k)[0];
}

}  // namespace

SensorModel SensorModel::FromConfig(const SensorConfig& c) {
  SensorModel s;
  s.exposure = c.exposure;
  s.read_noise_dn = c.read_noise_dn;
  s.shot_noise_dn = c.shot_noise_dn;
  s.vignetting = c.vignetting;
  s.jpeg_quality = c.jpeg_quality;
  s.motion_blur = c.motion_blur;
  s.exposure_time_s = c.exposure_time_s;
  s.supersampling = c.supersampling;
  s.Validate();
  return s;
}

SensorModel SensorModel::Ideal() {
  SensorModel s;
  s.read_noise_dn = 0.0;
  s.shot_noise_dn = 0.0;
  s.vignetting = 0.0;
  return s;
}

void SensorModel::Validate() const {
  auto require = [](bool ok, const char* field, const char* expected) {
    if (!ok) throw std::invalid_argument(std::string("sensor.") + field + ": expected " + expected);
  };
  require(std::isfinite(exposure) && exposure > 0, "exposure", "a gain > 0");
  require(std::isfinite(read_noise_dn) && read_noise_dn >= 0, "read_noise_dn", "a sigma >= 0 DN");
  require(std::isfinite(shot_noise_dn) && shot_noise_dn >= 0, "shot_noise_dn", "a variance gain >= 0");
  require(std::isfinite(vignetting) && vignetting >= 0 && vignetting < 1, "vignetting", "a value in [0, 1)");
  require(jpeg_quality >= 0 && jpeg_quality <= 100, "jpeg_quality", "an integer in [0, 100]");
  require(std::isfinite(exposure_time_s) && exposure_time_s >= 0, "exposure_time_s", "a time >= 0 s");
  require(supersampling >= 4 && supersampling <= 16, "supersampling", "an integer in [4, 16]");
  require(std::isfinite(row_time_s) && row_time_s >= 0 && row_time_s <= 1e-3, "row_time_s", "a row time in [0, 1 ms]");
  require(std::isfinite(defocus_sigma_px) && defocus_sigma_px >= 0 && defocus_sigma_px <= 20, "defocus_sigma_px",
          "a PSF sigma in [0, 20] px");
  for (int c = 0; c < 3; ++c) {
    require(std::isfinite(channel_gain_bgr[c]) && channel_gain_bgr[c] > 0 && channel_gain_bgr[c] < 10,
            "channel_gain_bgr", "gains in (0, 10)");
  }
}

CameraRenderer::CameraRenderer(const CameraIntrinsics& intrinsics) : camera_(intrinsics) {
  const int w = intrinsics.width_px, h = intrinsics.height_px;
  ray_xy_.create(h, w, CV_32FC2);
  for (int v = 0; v < h; ++v) {
    cv::Vec2f* row = ray_xy_.ptr<cv::Vec2f>(v);
    for (int u = 0; u < w; ++u) {
      const auto x = camera_.Undistort(camera_.PixelToNormalized({u, v}));
      row[u] = x ? cv::Vec2f(static_cast<float>(x->x()), static_cast<float>(x->y()))
                 : cv::Vec2f(std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN());
    }
  }
}

void CameraRenderer::Render(const Scene& scene, const RigidTransform& X_WC, const SensorModel& sensor,
                            std::uint64_t seed, cv::Mat* image, cv::Mat* landmark_coverage,
                            const CameraMotion* motion, const cv::Rect& region) const {
  sensor.Validate();
  if (!(X_WC.translation().z() > 0.0)) {
    throw std::invalid_argument("camera pose: the camera must be above the floor (z_W > 0), got z_W = " +
                                std::to_string(X_WC.translation().z()) + " m");
  }
  const CameraIntrinsics& k = camera_.intrinsics();
  const int w = k.width_px, h = k.height_px;
  Eigen::Matrix3d R = X_WC.rotation();  // of the row being rendered (rolling shutter)
  Eigen::Vector3d p = X_WC.translation();
  const RigidTransform X_CW = X_WC.inverse();

  // Rolling shutter: row v is seen from the pose at v * row_time_s after row 0's.
  const bool rolling = sensor.row_time_s > 0 && motion != nullptr;
  auto pose_of_row = [&](int v) {
    if (!rolling) return X_WC;
    const double dt = v * sensor.row_time_s;
    const Eigen::Vector3d wt = motion->w_WC_C * dt;
    const double angle = wt.norm();
    const Eigen::Matrix3d dR =
        angle > 0 ? Eigen::AngleAxisd(angle, wt / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    return RigidTransform(X_WC.rotation() * dR, X_WC.translation() + motion->v_WC_W * dt);
  };
  const RigidTransform X_WC_last = pose_of_row(h - 1);
  if (rolling && !(X_WC_last.translation().z() > 0.0)) {
    throw std::invalid_argument("camera pose: the camera must stay above the floor during the readout");
  }

  // Patches in drawing order: distractors, then the landmark on top. With a rolling shutter the
  // box holds the patch as seen from the first and the last row's poses.
  std::vector<PatchRaster> patches;
  auto add_patch = [&](const FloorPatch& d, bool is_landmark) {
    PatchRaster r;
    r.patch = &d;
    r.is_landmark = is_landmark;
    bool any = PatchBox(d, camera_, X_CW, &r);
    if (rolling) {
      PatchRaster r2 = r;
      if (PatchBox(d, camera_, X_WC_last.inverse(), &r2)) {
        if (!any) r = r2;
        r.x0 = std::min(r.x0, r2.x0);
        r.y0 = std::min(r.y0, r2.y0);
        r.x1 = std::max(r.x1, r2.x1);
        r.y1 = std::max(r.y1, r2.y1);
        any = true;
      }
    }
    if (any) patches.push_back(r);
  };
  for (const FloorPatch& d : scene.distractors) add_patch(d, false);
  add_patch(scene.landmark, true);

  const FloorTexture& tex = scene.floor;
  const Lighting& light = scene.lighting;
  const double f_px = std::sqrt(k.fx_px * k.fy_px);
  const int ss = sensor.supersampling;

  // Per-frame constants of the hot loop, in float (per row with a rolling shutter: set_row_pose).
  float r00 = static_cast<float>(R(0, 0)), r01 = static_cast<float>(R(0, 1)), r02 = static_cast<float>(R(0, 2));
  float r10 = static_cast<float>(R(1, 0)), r11 = static_cast<float>(R(1, 1)), r12 = static_cast<float>(R(1, 2));
  float r20 = static_cast<float>(R(2, 0)), r21 = static_cast<float>(R(2, 1)), r22 = static_cast<float>(R(2, 2));
  // The float floor coordinates X, Y of the hot loop are relative to an origin (ox, oy): a whole
  // number of texture periods near the camera, so they stay small (float keeps 1/100 texel) and
  // the texture lookup needs no reduction.
  const double ox = tex.period_m() * std::floor(p.x() / tex.period_m());
  const double oy = tex.period_m() * std::floor(p.y() / tex.period_m());
  float px = static_cast<float>(p.x() - ox), py = static_cast<float>(p.y() - oy), pz = static_cast<float>(p.z());
  auto set_row_pose = [&](int v) {
    const RigidTransform X = pose_of_row(v);
    R = X.rotation();
    p = X.translation();
    r00 = static_cast<float>(R(0, 0)), r01 = static_cast<float>(R(0, 1)), r02 = static_cast<float>(R(0, 2));
    r10 = static_cast<float>(R(1, 0)), r11 = static_cast<float>(R(1, 1)), r12 = static_cast<float>(R(1, 2));
    r20 = static_cast<float>(R(2, 0)), r21 = static_cast<float>(R(2, 1)), r22 = static_cast<float>(R(2, 2));
    px = static_cast<float>(p.x() - ox), py = static_cast<float>(p.y() - oy), pz = static_cast<float>(p.z());
  };
  const float footprint_scale = static_cast<float>(1.0 / (f_px * tex.texel_m()));
  std::vector<TextureLevel> levels;
  for (int i = 0; i < tex.levels(); ++i) {
    const cv::Mat& m = tex.level(i);
    levels.push_back({m.data, m.step[0], m.cols - 1, static_cast<float>(1.0 / (tex.texel_m() * (1 << i)))});
  }
  // Texel indices are kept positive (integer truncation is then floor) by adding whole periods;
  // floor points over 50 m from the camera (at the horizon) may be a texel off.
  const float wrap_m = static_cast<float>(tex.period_m() * std::ceil(50.0 / tex.period_m()));

  const float gain = static_cast<float>(255.0 * sensor.exposure);
  const double r_corner2 = std::max({k.cx_px * k.cx_px + k.cy_px * k.cy_px,
                                     (w - k.cx_px) * (w - k.cx_px) + (h - k.cy_px) * (h - k.cy_px),
                                     (w - k.cx_px) * (w - k.cx_px) + k.cy_px * k.cy_px,
                                     k.cx_px * k.cx_px + (h - k.cy_px) * (h - k.cy_px)});
  const float vig = static_cast<float>(sensor.vignetting / r_corner2);
  std::vector<float> du2(static_cast<std::size_t>(w));
  for (int u = 0; u < w; ++u) du2[static_cast<std::size_t>(u)] = static_cast<float>((u - k.cx_px) * (u - k.cx_px));
  const cv::Vec3d& wb = sensor.channel_gain_bgr;
  const float ib = static_cast<float>(light.illumination_bgr[0] * wb[0]);
  const float ig = static_cast<float>(light.illumination_bgr[1] * wb[1]);
  const float ir = static_cast<float>(light.illumination_bgr[2] * wb[2]);
  const float hb = static_cast<float>(light.haze_bgr[0] * wb[0]), hg = static_cast<float>(light.haze_bgr[1] * wb[1]);
  const float hr = static_cast<float>(light.haze_bgr[2] * wb[2]);
  const float gx = static_cast<float>(light.gradient_per_m.x()), gy = static_cast<float>(light.gradient_per_m.y());
  const float g0 = static_cast<float>(1.0 + light.gradient_per_m.x() * ox + light.gradient_per_m.y() * oy);

  // Exact floor point of the ray through normalized (xn, yn), in double; false above the horizon.
  auto floor_point = [&](double xn, double yn, double* X, double* Y) {
    const double rx = R(0, 0) * xn + R(0, 1) * yn + R(0, 2);
    const double ry = R(1, 0) * xn + R(1, 1) * yn + R(1, 2);
    const double rz = R(2, 0) * xn + R(2, 1) * yn + R(2, 2);
    if (!(rz < -1e-9)) return false;
    const double t = -p.z() / rz;
    *X = p.x() + t * rx;
    *Y = p.y() + t * ry;
    return true;
  };
  // Normalized coordinates at a sub-pixel position, interpolated in the per-pixel ray table.
  auto ray_at = [&](double u, double v, double* xn, double* yn) {
    const int u0 = std::clamp(static_cast<int>(std::floor(u)), 0, w - 2);
    const int v0 = std::clamp(static_cast<int>(std::floor(v)), 0, h - 2);
    const double a = u - u0, b = v - v0;
    const cv::Vec2f& q00 = ray_xy_.at<cv::Vec2f>(v0, u0);
    const cv::Vec2f& q01 = ray_xy_.at<cv::Vec2f>(v0, u0 + 1);
    const cv::Vec2f& q10 = ray_xy_.at<cv::Vec2f>(v0 + 1, u0);
    const cv::Vec2f& q11 = ray_xy_.at<cv::Vec2f>(v0 + 1, u0 + 1);
    *xn = (1 - b) * ((1 - a) * q00[0] + a * q01[0]) + b * ((1 - a) * q10[0] + a * q11[0]);
    *yn = (1 - b) * ((1 - a) * q00[1] + a * q01[1]) + b * ((1 - a) * q10[1] + a * q11[1]);
  };

  const std::size_t W = static_cast<std::size_t>(w);
  std::vector<float> X(W + 4), Y(W + 4), T(W), RZ(W);  // X, Y padded for 4-wide loads
  std::vector<cv::Vec4f> albedo(W);
  std::vector<float> gain_row(W), light_row(W);
  std::vector<float> cov_row(W);
  const bool motion_blur = sensor.motion_blur && motion && sensor.exposure_time_s > 0;
  const bool defocus = sensor.defocus_sigma_px > 0;
  const bool blur = motion_blur || defocus;  // the radiance goes through a float buffer and a filter
  cv::Mat blur_buffer;  // the radiance of the rows and columns rendered (work_cols, below)
  if (landmark_coverage) landmark_coverage->create(h, w, CV_32F);
  image->create(h, w, CV_8UC3);

  // The region to render: rows v0..v1, columns U0..U1. Its edges are moved out to multiples of
  // 16 px, so that the 16-px texture blocks start where a whole frame's do, and the row's noise
  // stream is started at U0 (below): the region's pixels are then the same bytes as the whole
  // frame's. Blur and compression mix pixels across the frame, so with either the whole frame is
  // rendered.
  const cv::Rect frame_rect(0, 0, w, h);
  cv::Rect reg = region.empty() ? frame_rect : (region & frame_rect);
  if (reg.empty()) reg = frame_rect;
  // The smear of motion blur: the image motion of the principal point's floor point during the
  // exposure (of the reference pose, row 0's).
  Eigen::Vector2d smear = Eigen::Vector2d::Zero();
  if (motion_blur) {
    double Xc, Yc;
    if (floor_point(0.0, 0.0, &Xc, &Yc)) {
      const Eigen::Vector3d p_CQ = X_CW * Eigen::Vector3d(Xc, Yc, 0.0);
      const Eigen::Vector3d dp_C = -motion->w_WC_C.cross(p_CQ) - X_CW.rotation() * motion->v_WC_W;
      const double z = p_CQ.z();
      const Eigen::Vector2d du(k.fx_px * (dp_C.x() * z - p_CQ.x() * dp_C.z()) / (z * z),
                               k.fy_px * (dp_C.y() * z - p_CQ.y() * dp_C.z()) / (z * z));
      smear = du * sensor.exposure_time_s;
    }
  }
  const bool smeared = motion_blur && smear.norm() > 0.25;
  // Filters and compression mix neighbouring pixels: a region is then rendered with a margin
  // (the filters' support, and for MJPG 16 px more on the 16-px MCU grid, whose decoded pixels
  // depend on the neighbouring blocks' chroma only), filtered and compressed there, and only
  // the region is kept: its bytes are those of a whole frame (to float rounding in the filters).
  int margin = 0;
  if (smeared) margin += static_cast<int>(std::ceil(0.5 * smear.norm())) + 3;
  if (defocus) margin += static_cast<int>(std::ceil(4.0 * sensor.defocus_sigma_px)) + 2;
  if (sensor.jpeg_quality > 0) margin += 16;
  cv::Rect work = reg;
  if (margin > 0 && reg != frame_rect) {
    const int x0 = std::max(0, (reg.x - margin) / 16 * 16), y0 = std::max(0, (reg.y - margin) / 16 * 16);
    const int x1 = std::min(w, (reg.x + reg.width + margin + 15) / 16 * 16);
    const int y1 = std::min(h, (reg.y + reg.height + margin + 15) / 16 * 16);
    work = cv::Rect(x0, y0, x1 - x0, y1 - y0);
  }
  const bool partial = reg != frame_rect;
  const int v0 = work.y, v1 = work.y + work.height;
  const std::size_t U0 = static_cast<std::size_t>(work.x / 16 * 16);
  const std::size_t U1 = std::min(W, static_cast<std::size_t>((work.x + work.width + 15) / 16 * 16));
  // What is kept: the region, its columns out to multiples of 16 px.
  const int keep_x0 = reg.x / 16 * 16, keep_x1 = std::min(w, (reg.x + reg.width + 15) / 16 * 16);
  const cv::Rect keep(keep_x0, reg.y, keep_x1 - keep_x0, reg.height);
  if (partial) {
    image->setTo(cv::Scalar::all(0));
    if (landmark_coverage) landmark_coverage->setTo(cv::Scalar::all(0));
  }
  const cv::Rect work_cols(static_cast<int>(U0), v0, static_cast<int>(U1 - U0), v1 - v0);
  if (blur) blur_buffer.create(work_cols.height, work_cols.width, CV_32FC4);

  // Sensor noise: one 64-bit draw gives the 12-bit Gaussian table indices of five pixels.
  const GaussTriples& gauss = GaussTable();
  const float read2 = static_cast<float>(sensor.read_noise_dn * sensor.read_noise_dn);
  const float shot = static_cast<float>(sensor.shot_noise_dn);
  const bool noisy = read2 > 0 || shot > 0;
  // Signal of a row, DN = in * in_scale * lit[u] + offset * dark[u] (for the scene: albedo *
  // illumination * gain and gradient + haze * gain), plus the noise, written as 8-bit BGR.
  const cv::Vec4f illum(ib, ig, ir, 0.0f), haze(hb, hg, hr, 0.0f);
  auto finish_row = [&](int v, const cv::Vec4f* in, const cv::Vec4f& in_scale, const float* lit,
                        const cv::Vec4f& offset, const float* dark) {
    uchar* out = image->ptr(v);  // BGR, written three bytes a pixel
    std::uint64_t state = seed ^ (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(v + 1));
    // One draw serves five pixels: skip the draws of the pixels left of U0, and the bits of the
    // pixels left of it that share its draw.
    state += 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(U0 / 5);
    std::uint64_t r = 0;
    if (noisy && U0 % 5 != 0) r = SplitMix64(state) >> (12 * (U0 % 5));
    for (std::size_t u = U0; u < U1; ++u) {
#if defined(__SSE2__)
      __m128 x = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(_mm_loadu_ps(in[u].val), _mm_loadu_ps(in_scale.val)), _mm_set1_ps(lit[u])),
                            _mm_mul_ps(_mm_loadu_ps(offset.val), _mm_set1_ps(dark[u])));
      if (noisy) {
        if (u % 5 == 0) r = SplitMix64(state);
        const __m128 g = _mm_loadu_ps(gauss[r & 4095u].data());
        r >>= 12;
        const __m128 var = _mm_add_ps(_mm_set1_ps(read2), _mm_mul_ps(_mm_set1_ps(shot), _mm_max_ps(x, _mm_setzero_ps())));
        x = _mm_add_ps(x, _mm_mul_ps(_mm_sqrt_ps(var), g));
      }
      const __m128i i32 = _mm_cvtps_epi32(x);  // round to nearest
      const __m128i i16 = _mm_packs_epi32(i32, i32);
      const std::int32_t bytes = _mm_cvtsi128_si32(_mm_packus_epi16(i16, i16));  // saturating
      std::memcpy(out + 3 * u, &bytes, 3);
#else
      float s0 = in[u][0] * in_scale[0] * lit[u] + offset[0] * dark[u];
      float s1 = in[u][1] * in_scale[1] * lit[u] + offset[1] * dark[u];
      float s2 = in[u][2] * in_scale[2] * lit[u] + offset[2] * dark[u];
      if (noisy) {
        if (u % 5 == 0) r = SplitMix64(state);
        const std::array<float, 4>& g = gauss[r & 4095u];
        r >>= 12;
        s0 += std::sqrt(read2 + shot * std::max(0.0f, s0)) * g[0];
        s1 += std::sqrt(read2 + shot * std::max(0.0f, s1)) * g[1];
        s2 += std::sqrt(read2 + shot * std::max(0.0f, s2)) * g[2];
      }
      out[3 * u] = cv::saturate_cast<uchar>(s0);
      out[3 * u + 1] = cv::saturate_cast<uchar>(s1);
      out[3 * u + 2] = cv::saturate_cast<uchar>(s2);
#endif
    }
  };

  for (int v = v0; v < v1; ++v) {
    if (rolling) set_row_pose(v);
    const cv::Vec2f* rxy = ray_xy_.ptr<cv::Vec2f>(v);
    // 1. Floor point of every pixel (float; vectorisable).
    for (std::size_t u = U0; u < U1; ++u) {
      const float xn = rxy[u][0], yn = rxy[u][1];
      const float rz = r20 * xn + r21 * yn + r22;
      const float t = -pz / rz;
      X[u] = px + t * (r00 * xn + r01 * yn + r02);
      Y[u] = py + t * (r10 * xn + r11 * yn + r12);
      T[u] = t;
      RZ[u] = rz;  // NaN for pixels without a ray; >= 0 above the horizon
    }
    // 2. Floor albedo, bilinear from the mip level of the pixel footprint, chosen per block of
    // 16 pixels. Coordinates and weights are computed four pixels at a time; pixels without a
    // floor point are computed too (on clamped indices) and then painted as background.
    bool any_miss = false;
    for (std::size_t b = U0; b < U1; b += 16) {
      std::size_t u = b;
      const std::size_t e = std::min(U1, b + 16);
      while (u < e && !(RZ[u] < -1e-6f)) ++u;
      int level = 0;
      if (u < e) {
        const float xn = rxy[u][0], yn = rxy[u][1];
        const float footprint = T[u] * (xn * xn + yn * yn + 1.0f) / -RZ[u] * footprint_scale;
        level = std::min(MipLevel(footprint), static_cast<int>(levels.size()) - 1);
      }
      SampleBlock(levels[static_cast<std::size_t>(level)], wrap_m, &X[b], &Y[b], e - b, &albedo[b]);
      if (u != b) any_miss = true;
    }
    if (any_miss) {
      for (std::size_t q = U0; q < U1; ++q) {
        if (!(RZ[q] < -1e-6f)) {
          albedo[q] = cv::Vec4f(kBackground, kBackground, kBackground, 0.0f);
          X[q] = static_cast<float>(-ox);  // no irradiance gradient on the background
          Y[q] = static_cast<float>(-oy);
        }
      }
    }
    // 3. Patches: exact coverage by supersampling where the footprint straddles an edge.
    if (landmark_coverage) std::fill(cov_row.begin(), cov_row.end(), 0.0f);
    for (const PatchRaster& pr : patches) {
      if (v < pr.y0 || v >= pr.y1) continue;
      const FloorPatch& patch = *pr.patch;
      const int pu1 = std::min(pr.x1, static_cast<int>(U1));
      for (int u = std::max(pr.x0, static_cast<int>(U0)); u < pu1; ++u) {
        const auto su = static_cast<std::size_t>(u);
        if (!(RZ[su] < -1e-6f)) continue;
        // Pixel footprint on the floor: distance / (f cos(incidence)), times the lens's local
        // scale; pixels whose square may straddle the edge are supersampled.
        const double xn0 = rxy[u][0], yn0 = rxy[u][1];
        const int un = u + 1 < w ? u + 1 : u - 1;
        const double dxn = rxy[un][0] - xn0, dyn = rxy[un][1] - yn0;
        const double lens = f_px * std::sqrt(dxn * dxn + dyn * dyn);
        const double margin_m =
            1.2 * T[su] * (xn0 * xn0 + yn0 * yn0 + 1.0) / (f_px * std::abs(RZ[su])) * std::max(1.0, lens);
        const double sd = SignedDistance(patch, X[su] + ox, Y[su] + oy);
        float c;
        if (sd > margin_m) {
          continue;
        } else if (sd < -margin_m) {
          c = 1.0f;
        } else {
          // Floor points of the pixel's four corners (exact), then bilinear across the ss x ss
          // sub-samples: within one pixel the mapping is affine to far below 1e-3 px.
          double cx[4], cy[4];
          bool ok = true;
          for (int q = 0; q < 4 && ok; ++q) {
            double xn, yn;
            ray_at(u - 0.5 + (q & 1), v - 0.5 + (q >> 1), &xn, &yn);
            ok = floor_point(xn, yn, &cx[q], &cy[q]);
          }
          if (!ok) continue;
          int inside = 0;
          for (int j = 0; j < ss; ++j) {
            const double fb = (j + 0.5) / ss;
            const double lx = cx[0] + fb * (cx[2] - cx[0]), ly = cy[0] + fb * (cy[2] - cy[0]);
            const double rx = cx[1] + fb * (cx[3] - cx[1]), ry = cy[1] + fb * (cy[3] - cy[1]);
            inside += SamplesInside(patch, lx, ly, rx, ry, ss);
          }
          if (inside == 0) continue;
          c = static_cast<float>(inside) / static_cast<float>(ss * ss);
        }
        const cv::Vec3f& pa = patch.albedo_bgr;
        albedo[su] = albedo[su] * (1.0f - c) + cv::Vec4f(pa[0], pa[1], pa[2], 0.0f) * c;
        if (pr.is_landmark && landmark_coverage) cov_row[su] = c;
      }
    }
    if (landmark_coverage) {
      std::copy(cov_row.begin() + static_cast<std::ptrdiff_t>(U0), cov_row.begin() + static_cast<std::ptrdiff_t>(U1),
                landmark_coverage->ptr<float>(v) + U0);
    }
    // 4. Irradiance (with its gradient over the floor), haze, exposure and vignetting.
    const float dv2 = static_cast<float>((v - k.cy_px) * (v - k.cy_px));
    for (std::size_t u = U0; u < U1; ++u) {
      gain_row[u] = gain * (1.0f - vig * (du2[u] + dv2));
      light_row[u] = gain_row[u] * std::max(0.0f, g0 + gx * X[u] + gy * Y[u]);
    }
    if (!blur) {
      finish_row(v, albedo.data(), illum, light_row.data(), haze, gain_row.data());
    } else {
      cv::Vec4f* rad = blur_buffer.ptr<cv::Vec4f>(v - v0);
      for (std::size_t u = U0; u < U1; ++u) {
        rad[u - U0] = albedo[u].mul(illum) * light_row[u] + haze * gain_row[u];
      }
    }
  }

  if (blur) {
    cv::Mat& sub = blur_buffer;  // the filters see only what was rendered
    if (smeared) cv::filter2D(sub, sub, -1, MotionKernel(smear), cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    if (defocus) {
      cv::GaussianBlur(sub, sub, cv::Size(), sensor.defocus_sigma_px, sensor.defocus_sigma_px, cv::BORDER_REPLICATE);
    }
    const std::vector<float> ones(W, 1.0f), zeros(W, 0.0f);
    std::vector<cv::Vec4f> row(W);
    for (int v = v0; v < v1; ++v) {
      std::copy(blur_buffer.ptr<cv::Vec4f>(v - v0), blur_buffer.ptr<cv::Vec4f>(v - v0) + (U1 - U0),
                row.begin() + static_cast<std::ptrdiff_t>(U0));
      finish_row(v, row.data(), cv::Vec4f(1, 1, 1, 0), ones.data(), cv::Vec4f(0, 0, 0, 0), zeros.data());
    }
  }

  if (sensor.jpeg_quality > 0) {
    std::vector<uchar> buffer;
    if (!partial) {
      cv::imencode(".jpg", *image, buffer, {cv::IMWRITE_JPEG_QUALITY, sensor.jpeg_quality});
      *image = cv::imdecode(buffer, cv::IMREAD_COLOR);
    } else {
      cv::imencode(".jpg", (*image)(work_cols), buffer, {cv::IMWRITE_JPEG_QUALITY, sensor.jpeg_quality});
      cv::imdecode(buffer, cv::IMREAD_COLOR).copyTo((*image)(work_cols));
    }
  }
  if (partial && work_cols != keep) {  // the margin goes: the rest of the image stays zero
    const cv::Mat kept = (*image)(keep).clone();
    (*image)(work_cols).setTo(cv::Scalar::all(0));
    kept.copyTo((*image)(keep));
    if (landmark_coverage) {
      const cv::Mat kc = (*landmark_coverage)(keep).clone();
      (*landmark_coverage)(work_cols).setTo(cv::Scalar::all(0));
      kc.copyTo((*landmark_coverage)(keep));
    }
  }
}

}  // namespace qs
