#include "core/sim/renderer.h"

#include <array>
#include <cstring>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/io/config.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace qs {
namespace {

constexpr float kBackground = 0.05f;  // albedo seen by rays above the horizon

// 1024 equal-probability Gaussian quantiles: a table lookup with 10 random bits draws a normal
// deviate (tails cut at 3.3 sigma; the table's variance is 0.994, corrected below).
constexpr std::size_t kGaussTableSize = 1024;
const std::array<float, kGaussTableSize>& GaussTable() {
  static const std::array<float, kGaussTableSize> table = [] {
    std::array<float, kGaussTableSize> t{};
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(t.size());
      // Inverse of the normal CDF by bisection (robust in the tails).
      double lo = -8.0, hi = 8.0;
      for (int k = 0; k < 80; ++k) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      const double x = 0.5 * (lo + hi);
      t[i] = static_cast<float>(x);
    }
    double var = 0.0;
    for (float x : t) var += static_cast<double>(x) * x;
    const float scale = static_cast<float>(1.0 / std::sqrt(var / static_cast<double>(t.size())));
    for (float& x : t) x *= scale;  // unit variance exactly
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
                            const CameraMotion* motion) const {
  sensor.Validate();
  const Eigen::Vector3d& p = X_WC.translation();
  if (!(p.z() > 0.0)) {
    throw std::invalid_argument("camera pose: the camera must be above the floor (z_W > 0), got z_W = " +
                                std::to_string(p.z()) + " m");
  }
  const CameraIntrinsics& k = camera_.intrinsics();
  const int w = k.width_px, h = k.height_px;
  const Eigen::Matrix3d& R = X_WC.rotation();
  const RigidTransform X_CW = X_WC.inverse();

  // Patches in drawing order: distractors, then the landmark on top.
  std::vector<PatchRaster> patches;
  for (const FloorPatch& d : scene.distractors) {
    PatchRaster r;
    r.patch = &d;
    if (PatchBox(d, camera_, X_CW, &r)) patches.push_back(r);
  }
  {
    PatchRaster r;
    r.patch = &scene.landmark;
    r.is_landmark = true;
    if (PatchBox(scene.landmark, camera_, X_CW, &r)) patches.push_back(r);
  }

  const FloorTexture& tex = scene.floor;
  const Lighting& light = scene.lighting;
  const double f_px = std::sqrt(k.fx_px * k.fy_px);
  const int ss = sensor.supersampling;

  // Per-frame constants of the hot loop, in float.
  const float r00 = static_cast<float>(R(0, 0)), r01 = static_cast<float>(R(0, 1)), r02 = static_cast<float>(R(0, 2));
  const float r10 = static_cast<float>(R(1, 0)), r11 = static_cast<float>(R(1, 1)), r12 = static_cast<float>(R(1, 2));
  const float r20 = static_cast<float>(R(2, 0)), r21 = static_cast<float>(R(2, 1)), r22 = static_cast<float>(R(2, 2));
  const float px = static_cast<float>(p.x()), py = static_cast<float>(p.y()), pz = static_cast<float>(p.z());
  const float footprint_scale = static_cast<float>(1.0 / (f_px * tex.texel_m()));
  struct Level {
    const uchar* data;
    std::size_t step;
    int mask;
    float scale;  // texels per metre at this level
  };
  std::vector<Level> levels;
  for (int i = 0; i < tex.levels(); ++i) {
    const cv::Mat& m = tex.level(i);
    levels.push_back({m.data, m.step[0], m.cols - 1, static_cast<float>(1.0 / (tex.texel_m() * (1 << i)))});
  }
  // Floor coordinates are offset by a whole number of periods so that texel indices stay
  // positive (integer truncation is then floor).
  const float wrap_m = static_cast<float>(tex.period_m() * std::ceil(1000.0 / tex.period_m()));

  const float gain = static_cast<float>(255.0 * sensor.exposure);
  const double r_corner2 = std::max({k.cx_px * k.cx_px + k.cy_px * k.cy_px,
                                     (w - k.cx_px) * (w - k.cx_px) + (h - k.cy_px) * (h - k.cy_px),
                                     (w - k.cx_px) * (w - k.cx_px) + k.cy_px * k.cy_px,
                                     k.cx_px * k.cx_px + (h - k.cy_px) * (h - k.cy_px)});
  const float vig = static_cast<float>(sensor.vignetting / r_corner2);
  std::vector<float> du2(static_cast<std::size_t>(w));
  for (int u = 0; u < w; ++u) du2[static_cast<std::size_t>(u)] = static_cast<float>((u - k.cx_px) * (u - k.cx_px));
  const float ib = light.illumination_bgr[0], ig = light.illumination_bgr[1], ir = light.illumination_bgr[2];
  const float hb = light.haze_bgr[0], hg = light.haze_bgr[1], hr = light.haze_bgr[2];
  const float gx = static_cast<float>(light.gradient_per_m.x()), gy = static_cast<float>(light.gradient_per_m.y());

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
  std::vector<float> X(W), Y(W), T(W), RZ(W);
  std::vector<cv::Vec4f> albedo(W), radiance(W);
  std::vector<float> cov_row(W);
  const bool blur = sensor.motion_blur && motion && sensor.exposure_time_s > 0;
  cv::Mat blur_buffer;
  if (blur) blur_buffer.create(h, w, CV_32FC4);
  if (landmark_coverage) landmark_coverage->create(h, w, CV_32F);
  image->create(h, w, CV_8UC3);

  // Sensor noise: one 64-bit draw gives the six 10-bit Gaussian table indices of two pixels.
  const std::array<float, kGaussTableSize>& gauss = GaussTable();
  const float read2 = static_cast<float>(sensor.read_noise_dn * sensor.read_noise_dn);
  const float shot = static_cast<float>(sensor.shot_noise_dn);
  const bool noisy = read2 > 0 || shot > 0;
  std::array<float, 257> sigma{};
  for (int i = 0; i <= 256; ++i) sigma[static_cast<std::size_t>(i)] = std::sqrt(read2 + shot * static_cast<float>(i));
  auto noise = [&](float x, std::uint64_t bits) {
    return x + sigma[static_cast<std::size_t>(std::clamp(static_cast<int>(x), 0, 256))] * gauss[bits & 1023u];
  };
  auto finish_row = [&](int v, const cv::Vec4f* in) {
    cv::Vec3b* o = image->ptr<cv::Vec3b>(v);
    std::uint64_t state = seed ^ (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(v + 1));
    std::uint64_t r = 0;
    for (int u = 0; u < w; ++u) {
      float s0 = in[u][0], s1 = in[u][1], s2 = in[u][2];
      if (noisy) {
        if ((u & 1) == 0) r = SplitMix64(state);
        s0 = noise(s0, r);
        s1 = noise(s1, r >> 10);
        s2 = noise(s2, r >> 20);
        r >>= 30;
      }
      o[u] = cv::Vec3b(cv::saturate_cast<uchar>(s0), cv::saturate_cast<uchar>(s1), cv::saturate_cast<uchar>(s2));
    }
  };

  for (int v = 0; v < h; ++v) {
    const cv::Vec2f* rxy = ray_xy_.ptr<cv::Vec2f>(v);
    // 1. Floor point of every pixel (float; vectorisable).
    for (std::size_t u = 0; u < W; ++u) {
      const float xn = rxy[u][0], yn = rxy[u][1];
      const float rz = r20 * xn + r21 * yn + r22;
      const float t = -pz / rz;
      X[u] = px + t * (r00 * xn + r01 * yn + r02);
      Y[u] = py + t * (r10 * xn + r11 * yn + r12);
      T[u] = t;
      RZ[u] = rz;  // NaN for pixels without a ray; >= 0 above the horizon
    }
    // 2. Floor albedo, bilinear from the mip level of the pixel footprint (chosen per 16 pixels).
    const Level* lv = &levels[0];
    for (std::size_t u = 0; u < W; ++u) {
      if (!(RZ[u] < -1e-6f)) {
        albedo[u] = cv::Vec4f(kBackground, kBackground, kBackground, 0.0f);
        continue;
      }
      if ((u & 15) == 0 || u == 0 || !(RZ[u - 1] < -1e-6f)) {
        const float xn = rxy[u][0], yn = rxy[u][1];
        const float footprint = T[u] * (xn * xn + yn * yn + 1.0f) / -RZ[u] * footprint_scale;
        int level = footprint <= 1.0f ? 0 : static_cast<int>(std::lround(std::log2(footprint)));
        lv = &levels[static_cast<std::size_t>(std::min(level, static_cast<int>(levels.size()) - 1))];
      }
      const float s = (X[u] + wrap_m) * lv->scale - 0.5f, t = (Y[u] + wrap_m) * lv->scale - 0.5f;
      const int is = static_cast<int>(s), it = static_cast<int>(t);
      const float a = s - static_cast<float>(is), b = t - static_cast<float>(it);
      const uchar* top = lv->data + static_cast<std::size_t>(it & lv->mask) * lv->step + 4 * (is & lv->mask);
      albedo[u] = Bilinear(top, top + lv->step, a, b);
    }
    // 3. Patches: exact coverage by supersampling where the footprint straddles an edge.
    if (landmark_coverage) std::fill(cov_row.begin(), cov_row.end(), 0.0f);
    for (const PatchRaster& pr : patches) {
      if (v < pr.y0 || v >= pr.y1) continue;
      const FloorPatch& patch = *pr.patch;
      for (int u = pr.x0; u < pr.x1; ++u) {
        const auto su = static_cast<std::size_t>(u);
        if (!(RZ[su] < -1e-6f)) continue;
        // Pixel footprint on the floor: distance / (f cos(incidence)), times the lens's local
        // scale; pixels whose square may straddle the edge are supersampled.
        const double xn0 = rxy[u][0], yn0 = rxy[u][1];
        const int un = u + 1 < w ? u + 1 : u - 1;
        const double lens = f_px * std::hypot(rxy[un][0] - xn0, rxy[un][1] - yn0);
        const double margin_m =
            1.2 * T[su] * (xn0 * xn0 + yn0 * yn0 + 1.0) / (f_px * std::abs(RZ[su])) * std::max(1.0, lens);
        const double sd = SignedDistance(patch, X[su], Y[su]);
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
            for (int i = 0; i < ss; ++i) {
              const double fa = (i + 0.5) / ss;
              inside += Inside(patch, lx + fa * (rx - lx), ly + fa * (ry - ly));
            }
          }
          if (inside == 0) continue;
          c = static_cast<float>(inside) / static_cast<float>(ss * ss);
        }
        const cv::Vec3f& pa = patch.albedo_bgr;
        albedo[su] = albedo[su] * (1.0f - c) + cv::Vec4f(pa[0], pa[1], pa[2], 0.0f) * c;
        if (pr.is_landmark && landmark_coverage) cov_row[su] = c;
      }
    }
    if (landmark_coverage) std::copy(cov_row.begin(), cov_row.end(), landmark_coverage->ptr<float>(v));
    // 4. Irradiance (with its gradient over the floor), haze, exposure and vignetting.
    const float dv2 = static_cast<float>((v - k.cy_px) * (v - k.cy_px));
    cv::Vec4f* rad = blur ? blur_buffer.ptr<cv::Vec4f>(v) : radiance.data();
    const cv::Vec4f illum(ib, ig, ir, 0.0f), haze(hb, hg, hr, 0.0f);
    for (std::size_t u = 0; u < W; ++u) {
      const float g = gain * (1.0f - vig * (du2[u] + dv2));
      const float e = RZ[u] < -1e-6f ? std::max(0.0f, 1.0f + gx * X[u] + gy * Y[u]) : 1.0f;
      const cv::Vec4f& a = albedo[u];
      rad[u] = cv::Vec4f(g * (a[0] * illum[0] * e + haze[0]), g * (a[1] * illum[1] * e + haze[1]),
                         g * (a[2] * illum[2] * e + haze[2]), 0.0f);
    }
    if (!blur) finish_row(v, rad);
  }

  if (blur) {
    // Image motion of the principal point's floor point during the exposure.
    double Xc, Yc;
    if (floor_point(0.0, 0.0, &Xc, &Yc)) {
      const Eigen::Vector3d p_CQ = X_CW * Eigen::Vector3d(Xc, Yc, 0.0);
      const Eigen::Vector3d dp_C = -motion->w_WC_C.cross(p_CQ) - X_CW.rotation() * motion->v_WC_W;
      const double z = p_CQ.z();
      const Eigen::Vector2d du(k.fx_px * (dp_C.x() * z - p_CQ.x() * dp_C.z()) / (z * z),
                               k.fy_px * (dp_C.y() * z - p_CQ.y() * dp_C.z()) / (z * z));
      const Eigen::Vector2d smear = du * sensor.exposure_time_s;
      if (smear.norm() > 0.25) {
        cv::filter2D(blur_buffer, blur_buffer, -1, MotionKernel(smear), cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
      }
    }
    for (int v = 0; v < h; ++v) finish_row(v, blur_buffer.ptr<cv::Vec4f>(v));
  }

  if (sensor.jpeg_quality > 0) {
    std::vector<uchar> buffer;
    cv::imencode(".jpg", *image, buffer, {cv::IMWRITE_JPEG_QUALITY, sensor.jpeg_quality});
    *image = cv::imdecode(buffer, cv::IMREAD_COLOR);
  }
}

}  // namespace qs
