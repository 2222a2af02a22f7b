#include "core/sim/scene.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/config/config.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Adds amplitude * (periodic value noise of period n texels with cells of `cell` texels) to sum:
// a random grid, bicubically upsampled with wrap-around so the result tiles seamlessly.
// `scratch` is reused between octaves (large fresh buffers cost page faults).
void AddPeriodicNoise(int n, int cell, float amplitude, cv::RNG& rng, cv::Mat* scratch, cv::Mat* sum) {
  const int g = std::max(1, n / cell);
  cv::Mat grid(g, g, CV_32F);
  rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
  constexpr int kPad = 2;
  cv::Mat padded;
  cv::copyMakeBorder(grid, padded, kPad, kPad, kPad, kPad, cv::BORDER_WRAP);
  const int scale = n / g;
  const int m = (g + 2 * kPad) * scale;
  if (scratch->rows < m || scratch->cols < m) scratch->create(m, m, CV_32F);
  cv::Mat up = (*scratch)(cv::Rect(0, 0, m, m));
  cv::resize(padded, up, up.size(), 0, 0, cv::INTER_CUBIC);
  // A random phase per octave keeps the octaves' lattices from lining up (which shows as a grid).
  const int dx = rng.uniform(0, scale), dy = rng.uniform(0, scale);
  cv::scaleAdd(up(cv::Rect(kPad * scale + dx, kPad * scale + dy, n, n)), amplitude, *sum, *sum);
}

// Sum of octaves from `finest` to `coarsest` cells, amplitude ~ cell^exponent, normalised to
// unit standard deviation.
cv::Mat FractalNoise(int n, int finest, int coarsest, double exponent, cv::RNG& rng, cv::Mat* scratch) {
  cv::Mat sum = cv::Mat::zeros(n, n, CV_32F);
  for (int cell = finest; cell <= coarsest; cell *= 2) {
    AddPeriodicNoise(n, cell, static_cast<float>(std::pow(static_cast<double>(cell), exponent)), rng, scratch, &sum);
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(sum, mean, stddev);
  sum.convertTo(sum, CV_32F, 1.0 / std::max(1e-9, stddev[0]), -mean[0] / std::max(1e-9, stddev[0]));
  return sum;
}

// albedo = base * (1 + luminance) per channel, clamped to [0, 1],
// as 8-bit BGRA (the fourth byte unused).
cv::Mat Colourise(const cv::Mat& luminance, const cv::Vec3f& base) {
  cv::Mat out(luminance.size(), CV_8UC4);
  for (int y = 0; y < luminance.rows; ++y) {
    const float* l = luminance.ptr<float>(y);
    cv::Vec4b* o = out.ptr<cv::Vec4b>(y);
    for (int x = 0; x < luminance.cols; ++x) {
      const float f = (1.0f + l[x]) * 255.0f;
      o[x] = cv::Vec4b(cv::saturate_cast<uchar>(f * base[0]), cv::saturate_cast<uchar>(f * base[1]),
                       cv::saturate_cast<uchar>(f * base[2]), 255);
    }
  }
  return out;
}

cv::Mat Carpet(int n, cv::RNG& rng, cv::Mat* scratch) {
  // Fine tufts over a slow mottle: most energy at 2-16 mm, the rest from 6 cm to 1 m.
  cv::Mat lum = FractalNoise(n, 2, 16, 0.0, rng, scratch);
  const cv::Mat mottle = FractalNoise(n, 64, std::min(1024, n / 2), 0.8, rng, scratch);
  cv::addWeighted(lum, 0.22, mottle, 0.10, 0.0, lum);
  return Colourise(lum, {0.42f, 0.40f, 0.36f});  // grey-blue
}

cv::Mat Wood(int n, cv::RNG& rng, cv::Mat* scratch) {
  // Planks 128 texels wide along x, grain stretched along the plank, dark seams between planks.
  // Variation is a common factor on all channels, so the hue stays at about 15 (OpenCV scale):
  // close to, but outside, the red window.
  const int plank = std::max(8, n / 16);
  const cv::Mat warp = FractalNoise(n, 64, 512, 0.5, rng, scratch);
  const cv::Mat fine = FractalNoise(n, 2, 8, 0.0, rng, scratch);
  std::vector<float> plank_shade(static_cast<std::size_t>(n / plank + 1));
  for (auto& s : plank_shade) s = static_cast<float>(rng.uniform(-0.12, 0.12));
  cv::Mat lum(n, n, CV_32F);
  for (int y = 0; y < n; ++y) {
    const int j = y / plank;
    const int yl = y % plank;
    float* row = lum.ptr<float>(y);
    const float* w = warp.ptr<float>(y);
    const float* f = fine.ptr<float>(y);
    for (int x = 0; x < n; ++x) {
      const double grain = std::sin(2.0 * kPi * (yl / 9.0 + 0.8 * w[x]));
      float v = plank_shade[static_cast<std::size_t>(j)] + 0.10f * static_cast<float>(grain) + 0.04f * f[x];
      if (yl < 2) v = -0.55f;  // seam
      row[x] = v;
    }
  }
  return Colourise(lum, {0.25f, 0.42f, 0.58f});
}

cv::Mat Tiles(int n, cv::RNG& rng, cv::Mat* scratch) {
  // Tiles 256 texels (25.6 cm) square with 4-texel grout, each tile a slightly different shade.
  const int tile = std::max(16, n / 8);
  const int tiles = n / tile;
  const cv::Mat fine = FractalNoise(n, 2, 32, 0.2, rng, scratch);
  std::vector<float> shade(static_cast<std::size_t>(tiles * tiles));
  for (auto& s : shade) s = static_cast<float>(rng.uniform(-0.06, 0.06));
  cv::Mat lum(n, n, CV_32F);
  for (int y = 0; y < n; ++y) {
    float* row = lum.ptr<float>(y);
    const float* f = fine.ptr<float>(y);
    for (int x = 0; x < n; ++x) {
      const bool grout = (x % tile) < 4 || (y % tile) < 4;
      row[x] = grout ? -0.45f + 0.05f * f[x]
                     : shade[static_cast<std::size_t>((y / tile) * tiles + x / tile)] + 0.05f * f[x];
    }
  }
  return Colourise(lum, {0.72f, 0.76f, 0.78f});  // cream
}

}  // namespace

FloorPattern FloorPatternFromName(const std::string& name) {
  if (name == "carpet") return FloorPattern::kCarpet;
  if (name == "wood") return FloorPattern::kWood;
  if (name == "tiles") return FloorPattern::kTiles;
  throw std::invalid_argument("scene.floor: expected one of 'carpet', 'wood', 'tiles', got '" + name + "'");
}

FloorTexture FloorTexture::Generate(FloorPattern pattern, std::uint64_t seed, int size_px, double texel_m) {
  if (size_px < 64 || (size_px & (size_px - 1)) != 0) {
    throw std::invalid_argument("FloorTexture: size_px must be a power of two >= 64");
  }
  if (!(texel_m > 0) || !std::isfinite(texel_m)) throw std::invalid_argument("FloorTexture: texel_m must be > 0");
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ull + 0x1234567ull);
  FloorTexture t;
  t.texel_m_ = texel_m;
  cv::Mat scratch;
  switch (pattern) {
    case FloorPattern::kCarpet: t.AddLevel(Carpet(size_px, rng, &scratch)); break;
    case FloorPattern::kWood: t.AddLevel(Wood(size_px, rng, &scratch)); break;
    case FloorPattern::kTiles: t.AddLevel(Tiles(size_px, rng, &scratch)); break;
  }
  // Box-filtered pyramid: INTER_AREA at exactly one half averages 2x2 blocks, which keeps the
  // texture periodic (no border handling is involved for even sizes).
  while (t.levels_.back().cols > 4) {
    cv::Mat half;
    cv::resize(t.levels_.back(), half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    t.AddLevel(half);
  }
  return t;
}

FloorTexture FloorTexture::Uniform(const cv::Vec3f& albedo_bgr, int size_px, double texel_m) {
  if (size_px < 4 || (size_px & (size_px - 1)) != 0) {
    throw std::invalid_argument("FloorTexture: size_px must be a power of two >= 4");
  }
  FloorTexture t;
  t.texel_m_ = texel_m;
  const cv::Scalar bgr(albedo_bgr[0] * 255.0, albedo_bgr[1] * 255.0, albedo_bgr[2] * 255.0);
  for (int n = size_px; n >= 4; n /= 2) t.AddLevel(cv::Mat(n, n, CV_8UC4, bgr));
  return t;
}

void FloorTexture::AddLevel(const cv::Mat& texels) {
  cv::Mat padded;
  cv::copyMakeBorder(texels, padded, 0, 1, 0, 1, cv::BORDER_WRAP);
  levels_.push_back(padded(cv::Rect(0, 0, texels.cols, texels.rows)));
}

cv::Vec3f FloorTexture::Sample(double x_m, double y_m, int lvl) const {
  lvl = std::clamp(lvl, 0, levels() - 1);
  const cv::Mat& img = levels_[static_cast<std::size_t>(lvl)];
  const int n = img.cols, mask = n - 1;
  const double scale = 1.0 / (texel_m_ * static_cast<double>(1 << lvl));
  // Texel centres at integer + 0.5 in texel units.
  const double s = x_m * scale - 0.5, t = y_m * scale - 0.5;
  const double fs = std::floor(s), ft = std::floor(t);
  const int i0 = static_cast<int>(static_cast<long long>(fs) & mask);
  const int j0 = static_cast<int>(static_cast<long long>(ft) & mask);
  const int i1 = (i0 + 1) & mask, j1 = (j0 + 1) & mask;
  const float a = static_cast<float>(s - fs), b = static_cast<float>(t - ft);
  const cv::Vec4b& p00 = img.at<cv::Vec4b>(j0, i0);
  const cv::Vec4b& p01 = img.at<cv::Vec4b>(j0, i1);
  const cv::Vec4b& p10 = img.at<cv::Vec4b>(j1, i0);
  const cv::Vec4b& p11 = img.at<cv::Vec4b>(j1, i1);
  cv::Vec3f out;
  for (int c = 0; c < 3; ++c) {
    out[c] = ((1 - b) * ((1 - a) * p00[c] + a * p01[c]) + b * ((1 - a) * p10[c] + a * p11[c])) / 255.0f;
  }
  return out;
}

Lighting Lighting::Indoor() {
  Lighting l;
  l.illumination_bgr = {0.86f, 0.90f, 0.95f};  // warm room light
  l.haze_bgr = {0.f, 0.f, 0.f};
  l.gradient_per_m = {0.06, 0.02};  // brighter towards a window on the +x side
  return l;
}

Lighting Lighting::Outdoor() {
  Lighting l;
  l.illumination_bgr = {1.14f, 1.07f, 1.0f};  // daylight through windows: brighter, bluish cast
  l.haze_bgr = {0.11f, 0.10f, 0.09f};         // veiling glare: lower contrast, paler colours
  l.gradient_per_m = {0.0, 0.0};
  return l;
}

Lighting Lighting::FromName(const std::string& name) {
  if (name == "indoor") return Indoor();
  if (name == "outdoor") return Outdoor();
  throw std::invalid_argument("simulation.lighting: expected 'indoor' or 'outdoor', got '" + name + "'");
}

std::vector<FloorPatch> Scene::DefaultDistractors() {
  std::vector<FloorPatch> d(3);
  d[0] = {Shape::kDisk, {0.55, 0.30}, 0.08, {20 / 255.f, 140 / 255.f, 235 / 255.f}};   // orange, H about 17
  d[1] = {Shape::kDisk, {-0.45, 0.55}, 0.08, {180 / 255.f, 105 / 255.f, 235 / 255.f}}; // pink, H about 163
  d[2] = {Shape::kSquare, {1.2, -0.9}, 0.15, {35 / 255.f, 30 / 255.f, 190 / 255.f}};   // a red box lid
  return d;
}

Scene Scene::FromConfig(const Config& config) {
  Scene s;
  s.floor = FloorTexture::Generate(FloorPatternFromName(config.scene.floor),
                                   static_cast<std::uint64_t>(config.simulation.seed));
  s.landmark.shape = Shape::kDisk;
  s.landmark.center_W = {config.landmark.position_m[0], config.landmark.position_m[1]};
  s.landmark.radius_m = config.landmark.radius_m;
  s.landmark.albedo_bgr = {config.landmark.color_bgr[0] / 255.f, config.landmark.color_bgr[1] / 255.f,
                           config.landmark.color_bgr[2] / 255.f};
  if (config.scene.distractors) s.distractors = DefaultDistractors();
  s.lighting = Lighting::FromName(config.simulation.lighting);
  s.Validate();
  return s;
}

void Scene::Validate() const {
  auto patch = [](const FloorPatch& p, const std::string& name) {
    if (!(p.radius_m > 0) || !std::isfinite(p.radius_m)) {
      throw std::invalid_argument(name + ".radius_m: expected a radius > 0 m");
    }
    if (!p.center_W.allFinite()) throw std::invalid_argument(name + ".position_m: expected finite coordinates");
    for (int c = 0; c < 3; ++c) {
      if (!(p.albedo_bgr[c] >= 0 && p.albedo_bgr[c] <= 1)) {
        throw std::invalid_argument(name + ".color_bgr: expected values in [0, 255]");
      }
    }
  };
  patch(landmark, "landmark");
  for (std::size_t i = 0; i < distractors.size(); ++i) patch(distractors[i], "distractors[" + std::to_string(i) + "]");
  if (floor.levels() == 0) throw std::invalid_argument("scene.floor: texture not generated");
}

}  // namespace qs
