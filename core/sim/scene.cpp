#include "core/sim/scene.h"

#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <utility>

#include "core/base/number_format.h"
#include "core/config/config.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

constexpr int kNoisePad = 2;  // grid cells of wrap-around on each side of a noise octave

// The side of an octave's upsampled, padded grid (texels).
int UpsampledSide(int n, int cell) {
  const int g = std::max(1, n / cell);
  return (g + 2 * kNoisePad) * (n / g);
}

// Makes `scratch` (one row of floats) hold at least side x side floats.
void ReserveScratch(int side, cv::Mat* scratch) {
  const std::size_t need = static_cast<std::size_t>(side) * static_cast<std::size_t>(side);
  if (scratch->total() < need) scratch->create(1, static_cast<int>(need), CV_32F);
}

// Adds amplitude * (periodic value noise of period n texels with cells of `cell` texels) to sum:
// a random grid, bicubically upsampled with wrap-around so the result tiles seamlessly.
// `scratch` is reused between octaves (large fresh buffers cost page faults).
void AddPeriodicNoise(int n, int cell, float amplitude, cv::RNG& rng, cv::Mat* scratch, cv::Mat* sum) {
  const int g = std::max(1, n / cell);
  cv::Mat grid(g, g, CV_32F);
  rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::Mat padded;
  cv::copyMakeBorder(grid, padded, kNoisePad, kNoisePad, kNoisePad, kNoisePad, cv::BORDER_WRAP);
  const int scale = n / g;
  const int m = UpsampledSide(n, cell);
  ReserveScratch(m, scratch);
  cv::Mat up(m, m, CV_32F, scratch->data);  // continuous, as a fresh m x m matrix would be
  cv::resize(padded, up, up.size(), 0, 0, cv::INTER_CUBIC);
  // A random phase per octave keeps the octaves' lattices from lining up (which shows as a grid).
  const int dx = rng.uniform(0, scale), dy = rng.uniform(0, scale);
  cv::scaleAdd(up(cv::Rect(kNoisePad * scale + dx, kNoisePad * scale + dy, n, n)), amplitude, *sum,
               *sum);
}

// Sum of octaves from `finest` to `coarsest` cells, amplitude ~ cell^exponent, normalised to
// unit standard deviation.
cv::Mat FractalNoise(int n, int finest, int coarsest, double exponent, cv::RNG& rng, cv::Mat* scratch) {
  cv::Mat sum = cv::Mat::zeros(n, n, CV_32F);
  // The coarsest octave needs the largest scratch (3 n on a side for cells of n / 2): allocated
  // once here, so the finer octaves reuse its first pages instead of each growing it into fresh
  // memory. Measured, 2048 texels, one core, CPU s: carpet (the default) 0.91 -> 0.61, wood
  // 0.55 -> 0.44, tiles 0.25 -> 0.29 (whose octaves grow little; 4000 more page faults there).
  ReserveScratch(UpsampledSide(n, coarsest), scratch);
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

// --- The texture cache (scene.h). ---
//
// File: kMagic, the key's length (u32) and text, level 0's texels row by row without the padding
// (size_px x size_px x 4 bytes), then the CRC-32 of everything before it (u32). Integers in the
// machine's byte order: a file from another byte order fails the key check and is regenerated.
// Only level 0 is stored: reading it and rebuilding the pyramid (Generate's own code, so the
// same bytes) took 13 ms, reading and checking every level 17 ms (2048 texels, one core, file in
// the page cache; measured, not derived). A writer that crashes leaves its temporary
// (NAME.qstex.XXXXXX) behind, which nothing reads.

// Bump when anything that decides a generated texel changes: the patterns, Colourise, the noise,
// the seeding of the RNG, the pyramid, or the layout of the file (which the loader cannot tell
// from a texture of the same key otherwise).
constexpr int kFloorGeneratorVersion = 1;
constexpr char kMagic[8] = {'Q', 'S', 'F', 'L', 'O', 'O', 'R', '\n'};

// The config's name of each pattern (scene.floor), also the cache's.
constexpr std::pair<FloorPattern, const char*> kPatternNames[] = {{FloorPattern::kCarpet, "carpet"},
                                                                  {FloorPattern::kWood, "wood"},
                                                                  {FloorPattern::kTiles, "tiles"}};

const char* PatternName(FloorPattern pattern) {
  for (const auto& [p, name] : kPatternNames) {
    if (p == pattern) return name;
  }
  return "?";
}

// Everything the texels depend on. OpenCV's version and the CPU features it dispatches on are in
// it because cv::resize and cv::RNG are free to change results between versions and SIMD paths,
// and a cache folder can be shared by machines (a home on NFS).
std::string CacheKey(FloorPattern pattern, std::uint64_t seed, int size_px, double texel_m) {
  return "quadsight floor texture; generator " + std::to_string(kFloorGeneratorVersion) +
         "; pattern " + PatternName(pattern) + "; seed " + std::to_string(seed) + "; size_px " +
         std::to_string(size_px) + "; texel_m " + ShortestDecimal(texel_m) + "; opencv " +
         CV_VERSION + ";" + cv::getCPUFeaturesLine() +
         (cv::useOptimized() ? "" : " (optimizations off)");
}

// The folder of the cache, or nothing when it is turned off or no folder can be named.
std::optional<std::filesystem::path> CacheDir() {
  if (const char* dir = std::getenv("QS_CACHE_DIR")) {
    if (*dir == '\0' || std::strcmp(dir, "off") == 0) return std::nullopt;
    return std::filesystem::path(dir);
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "quadsight";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".cache" / "quadsight";
  return std::nullopt;
}

// One file per key: the readable part of the key in the name, and the CRC of the whole key so
// that keys differing only in the OpenCV or CPU part do not take turns overwriting one file.
std::filesystem::path CachePath(const std::filesystem::path& dir, FloorPattern pattern,
                                std::uint64_t seed, int size_px, const std::string& key) {
  char crc[16];
  std::snprintf(
      crc, sizeof crc, "%08lx",
      crc32(0L, reinterpret_cast<const Bytef*>(key.data()), static_cast<uInt>(key.size())));
  return dir / ("floor-" + std::string(PatternName(pattern)) + "-seed" + std::to_string(seed) +
                "-" + std::to_string(size_px) + "px-" + crc + ".qstex");
}

// Reads a file through a running CRC-32; every failure reads as false.
class CheckedReader {
 public:
  explicit CheckedReader(const std::filesystem::path& path) : in_(path, std::ios::binary) {}
  bool Read(void* out, std::size_t n) {
    if (!in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n))) return false;
    crc_ = crc32(crc_, static_cast<const Bytef*>(out), static_cast<uInt>(n));
    return true;
  }
  template <typename T>
  bool ReadValue(T* v) {
    return Read(v, sizeof *v);
  }
  // The stored CRC matches what was read, and nothing follows it.
  bool CheckTrailer() {
    std::uint32_t stored = 0;
    const uLong computed = crc_;
    return ReadValue(&stored) && stored == computed &&
           in_.peek() == std::ifstream::traits_type::eof();
  }

 private:
  std::ifstream in_;
  uLong crc_ = crc32(0L, Z_NULL, 0);
};

// Writes a file under a temporary name through a running CRC-32, and renames it into place only
// when it is complete: a crashed or failed writer leaves no file under the real name. No fsync:
// a file that a power cut leaves empty or torn fails its CRC and is regenerated.
class AtomicWriter {
 public:
  explicit AtomicWriter(const std::filesystem::path& path)
      : path_(path),
        tmp_(path.string() + ".XXXXXX"),
        fd_(::mkstemp(tmp_.data())),
        created_(fd_ >= 0) {}
  ~AtomicWriter() {
    if (fd_ >= 0) ::close(fd_);
    if (created_ && !committed_) ::unlink(tmp_.c_str());
  }
  AtomicWriter(const AtomicWriter&) = delete;
  AtomicWriter& operator=(const AtomicWriter&) = delete;

  bool Write(const void* data, std::size_t n) {
    if (fd_ < 0) return false;
    crc_ = crc32(crc_, static_cast<const Bytef*>(data), static_cast<uInt>(n));
    for (const char* p = static_cast<const char*>(data); n > 0;) {
      const ssize_t w = ::write(fd_, p, n);
      if (w <= 0) return ok_ = false;
      p += w;
      n -= static_cast<std::size_t>(w);
    }
    return ok_;
  }
  template <typename T>
  bool WriteValue(const T& v) {
    return Write(&v, sizeof v);
  }
  // Appends the CRC, closes and renames; false (and no file) on any failure before.
  bool Commit() {
    const auto crc = static_cast<std::uint32_t>(crc_);
    if (!WriteValue(crc) || !ok_) return false;
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) return false;
    committed_ = std::rename(tmp_.c_str(), path_.c_str()) == 0;
    return committed_;
  }

 private:
  std::filesystem::path path_;
  std::string tmp_;  // mkstemp's template, then the temporary file's name
  int fd_;
  bool created_, ok_ = true, committed_ = false;
  uLong crc_ = crc32(0L, Z_NULL, 0);
};

}  // namespace

FloorPattern FloorPatternFromName(const std::string& name) {
  for (const auto& [pattern, pattern_name] : kPatternNames) {
    if (name == pattern_name) return pattern;
  }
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
  t.AddPyramid();
  return t;
}

void FloorTexture::AddPyramid() {
  // Box-filtered: INTER_AREA at exactly one half averages 2x2 blocks, which keeps the texture
  // periodic (no border handling is involved for even sizes).
  while (levels_.back().cols > 4) {
    cv::Mat half;
    cv::resize(levels_.back(), half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    AddLevel(half);
  }
}

FloorTexture FloorTexture::GenerateCached(FloorPattern pattern, std::uint64_t seed, int size_px,
                                          double texel_m) {
  const std::optional<std::filesystem::path> dir = CacheDir();
  if (!dir) return Generate(pattern, seed, size_px, texel_m);
  const std::string key = CacheKey(pattern, seed, size_px, texel_m);
  const std::filesystem::path path = CachePath(*dir, pattern, seed, size_px, key);
  const auto row_bytes = static_cast<std::size_t>(size_px) * 4;

  // Load: the key, and with it every size, must match exactly before a texel is read.
  if (size_px >= 64 && (size_px & (size_px - 1)) == 0) {
    CheckedReader in(path);
    char magic[sizeof kMagic];
    std::uint32_t key_size = 0;
    std::string stored_key(key.size(), '\0');
    if (in.Read(magic, sizeof magic) && std::memcmp(magic, kMagic, sizeof magic) == 0 &&
        in.ReadValue(&key_size) && key_size == key.size() && in.Read(stored_key.data(), key_size) &&
        stored_key == key) {
      FloorTexture t;
      t.texel_m_ = texel_m;
      cv::Mat& level0 = t.AppendLevel(size_px);
      bool ok = true;
      for (int y = 0; ok && y < size_px; ++y) ok = in.Read(level0.ptr(y), row_bytes);
      if (ok && in.CheckTrailer()) {
        t.WrapLastLevel();
        t.AddPyramid();
        return t;
      }
    }
  }

  FloorTexture t = Generate(pattern, seed, size_px, texel_m);  // throws on bad arguments
  std::error_code ec;
  std::filesystem::create_directories(*dir, ec);
  if (ec) return t;
  AtomicWriter out(path);
  bool ok = out.Write(kMagic, sizeof kMagic) &&
            out.WriteValue(static_cast<std::uint32_t>(key.size())) &&
            out.Write(key.data(), key.size());
  for (int y = 0; ok && y < size_px; ++y) ok = out.Write(t.level(0).ptr(y), row_bytes);
  if (ok) out.Commit();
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
  CV_Assert(texels.type() == CV_8UC4 && texels.rows == texels.cols);
  texels.copyTo(AppendLevel(texels.cols));
  WrapLastLevel();
}

cv::Mat& FloorTexture::AppendLevel(int n) {
  const cv::Mat storage(n + 1, n + 1, CV_8UC4);
  levels_.push_back(storage(cv::Rect(0, 0, n, n)));
  return levels_.back();
}

void FloorTexture::WrapLastLevel() {
  cv::Mat padded = levels_.back();
  const int n = padded.cols;
  padded.adjustROI(0, 1, 0, 1);  // the whole storage, (n + 1) x (n + 1)
  for (int y = 0; y < n; ++y) padded.at<cv::Vec4b>(y, n) = padded.at<cv::Vec4b>(y, 0);
  padded.row(0).copyTo(padded.row(n));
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
  s.floor = FloorTexture::GenerateCached(FloorPatternFromName(config.scene.floor),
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
