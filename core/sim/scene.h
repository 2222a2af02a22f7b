// The simulated world the cameras look at: a textured floor (the plane z_W = 0), the red
// landmark disk at the origin, optional distractors and the lighting.
//
// Units and frames: metres in W (z up, origin at the landmark centre on the floor, DESIGN.md).
// Colours are linear BGR albedo in [0, 1] (landmark colours come from the 8-bit config values
// divided by 255). The floor texture is periodic with period size_px * texel_m (2.048 m by
// default), 1 mm texels, with a box-filtered mip pyramid for filtered lookups at any height.
// Everything is deterministic for a given seed.
//
// Scene::FromConfig throws ConfigError-style std::invalid_argument naming the field for values
// the config loader cannot catch on its own.
//
// Texture cache: generating the default 2048 x 2048 floor (carpet) takes 0.6 s of CPU, most of a
// short `fly`'s start-up, so FloorTexture::GenerateCached (which Scene::FromConfig uses) keeps
// level 0 of each generated texture (the mips are rebuilt from it) in a file, 16 MB for the
// default size, keyed by everything its texels depend on: pattern, seed, size_px, texel_m, the
// generator's version, and the OpenCV version and CPU features its resize and RNG run with.
// Folder: $QS_CACHE_DIR, else $XDG_CACHE_HOME/quadsight, else $HOME/.cache/quadsight, created if
// missing; QS_CACHE_DIR set to "" or "off" turns the cache off. Nothing evicts old files. A
// missing, truncated, corrupt (CRC-32) or mismatching file is regenerated and rewritten, through
// a temporary file and a rename, so neither concurrent processes nor a crashed writer leave a
// half-written file under a cache name; a folder that cannot be written only costs the
// generation. The cache never throws and never changes a texel: a loaded texture is byte for
// byte the generated one.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace qs {

struct Config;

enum class FloorPattern { kCarpet, kWood, kTiles };
FloorPattern FloorPatternFromName(const std::string& name);  // "carpet" | "wood" | "tiles"

// A periodic floor texture with its mip pyramid (level 0 full size, each level half the last).
class FloorTexture {
 public:
  // size_px must be a power of two >= 64; texel_m > 0.
  static FloorTexture Generate(FloorPattern pattern, std::uint64_t seed, int size_px = 2048,
                               double texel_m = 0.001);
  // Generate, through the disk cache described at the top of this file. Throws only what
  // Generate throws (bad arguments); cache failures fall back to generating.
  static FloorTexture GenerateCached(FloorPattern pattern, std::uint64_t seed, int size_px = 2048,
                                     double texel_m = 0.001);
  // A featureless floor of one albedo (BGR in [0, 1]), for radiometric tests.
  static FloorTexture Uniform(const cv::Vec3f& albedo_bgr, int size_px = 64, double texel_m = 0.001);

  int size_px() const { return levels_.empty() ? 0 : levels_[0].cols; }
  double texel_m() const { return texel_m_; }
  double period_m() const { return size_px() * texel_m_; }
  int levels() const { return static_cast<int>(levels_.size()); }
  // CV_8UC4: B, G, R and an unused fourth byte (4-byte texels make the renderer's fetches single
  // loads). Each level is a view into storage with one more row and column that repeat the first
  // ones, so the texel right of the last column and the row below the last row can be read
  // without wrapping the index (bilinear fetches load two neighbouring texels at once).
  const cv::Mat& level(int i) const { return levels_[static_cast<std::size_t>(i)]; }

  // Bilinear lookup at (x, y) on the floor (m) from mip level `level`, albedo in [0, 1].
  cv::Vec3f Sample(double x_m, double y_m, int level) const;

 private:
  void AddLevel(const cv::Mat& texels);  // stores a padded copy
  // The n x n view of fresh padded storage for one more level; the caller fills it, then calls
  // WrapLastLevel to copy its first row and column into the padding.
  cv::Mat& AppendLevel(int n);
  void WrapLastLevel();
  void AddPyramid();  // the levels below the last one, down to 4 x 4
  std::vector<cv::Mat> levels_;
  double texel_m_ = 0.001;
};

enum class Shape { kDisk, kSquare };

// A flat coloured patch on the floor: a disk of the given radius, or an axis-aligned square
// whose half side is radius_m.
struct FloorPatch {
  Shape shape = Shape::kDisk;
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  // m
  double radius_m = 0.10;
  cv::Vec3f albedo_bgr{40 / 255.f, 30 / 255.f, 200 / 255.f};
};

struct Lighting {
  cv::Vec3f illumination_bgr{1.f, 1.f, 1.f};  // irradiance per channel (carries the colour cast)
  cv::Vec3f haze_bgr{0.f, 0.f, 0.f};          // additive veiling light in albedo units (lowers contrast)
  Eigen::Vector2d gradient_per_m{0.0, 0.0};    // relative change of irradiance per metre along x_W, y_W

  static Lighting Indoor();   // room light: slightly warm, a gentle gradient from a window side
  static Lighting Outdoor();  // daylight: brighter, bluish cast, haze that lowers contrast
  static Lighting FromName(const std::string& name);  // "indoor" | "outdoor"
};

struct Scene {
  FloorTexture floor;
  FloorPatch landmark;
  std::vector<FloorPatch> distractors;  // drawn under the landmark where they overlap
  Lighting lighting;

  // The scene of a configuration: floor pattern, landmark, distractors, lighting and seed.
  static Scene FromConfig(const Config& config);
  // The default distractor set: an orange and a pink disk near the landmark (hues just outside
  // the default red window) and a larger red square 1.5 m away (a red object that is not the
  // landmark).
  static std::vector<FloorPatch> DefaultDistractors();

  void Validate() const;  // throws std::invalid_argument naming the bad field
};

}  // namespace qs
