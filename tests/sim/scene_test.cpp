#include "core/sim/scene.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/config/config.h"
#include "core/vision/hsv_thresholds.h"

namespace qs {
namespace {

// Fraction of the pixels of a BGR(A) image inside the HSV window (OpenCV's conversion).
double FractionInside(const cv::Mat& image, const HsvThresholds& t) {
  cv::Mat bgr, hsv;
  if (image.channels() == 4) {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else {
    bgr = image;
  }
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  int inside = 0;
  for (int y = 0; y < hsv.rows; ++y)
    for (int x = 0; x < hsv.cols; ++x) {
      const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
      inside += t.Contains(p[0], p[1], p[2]);
    }
  return static_cast<double>(inside) / static_cast<double>(hsv.total());
}

// Every test that reaches the floor texture cache points QS_CACHE_DIR (and, where the fallbacks
// are tested, XDG_CACHE_HOME and HOME) at a folder it owns, and restores them after.

namespace fs = std::filesystem;

// Sets an environment variable (or unsets it, for nullptr) for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      setenv(name_.c_str(), old_->c_str(), 1);
    } else {
      unsetenv(name_.c_str());
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
  std::optional<std::string> old_;
};

// A fresh folder under the system's temporary folder, removed with its contents.
class TempDir {
 public:
  TempDir() {
    std::string name = (fs::temp_directory_path() / "qs_scene_test_XXXXXX").string();
    if (!mkdtemp(name.data())) throw std::runtime_error("mkdtemp failed");
    path_ = name;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Every file in `dir` (none when it does not exist), sorted.
std::vector<fs::path> FilesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// The file's inode: a regenerated texture is written to a new file and renamed over the old one.
ino_t Inode(const fs::path& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? st.st_ino : 0;
}

// Equal byte for byte on every level, the wrap row and column (which the renderer reads) included.
void ExpectIdentical(const FloorTexture& a, const FloorTexture& b) {
  ASSERT_EQ(a.levels(), b.levels());
  EXPECT_EQ(a.texel_m(), b.texel_m());
  for (int i = 0; i < a.levels(); ++i) {
    cv::Mat pa = a.level(i), pb = b.level(i);
    pa.adjustROI(0, 1, 0, 1);
    pb.adjustROI(0, 1, 0, 1);
    ASSERT_EQ(pa.rows, a.level(i).rows + 1) << "level " << i;
    ASSERT_EQ(pa.size(), pb.size()) << "level " << i;
    ASSERT_EQ(pa.type(), pb.type()) << "level " << i;
    EXPECT_EQ(cv::norm(pa, pb, cv::NORM_INF), 0.0) << "level " << i;
  }
}

TEST(FloorTexture, DeterministicPeriodicAndMipmapped) {
  for (FloorPattern pattern : {FloorPattern::kCarpet, FloorPattern::kWood, FloorPattern::kTiles}) {
    const FloorTexture a = FloorTexture::Generate(pattern, 5, 256);
    const FloorTexture b = FloorTexture::Generate(pattern, 5, 256);
    const FloorTexture c = FloorTexture::Generate(pattern, 6, 256);
    EXPECT_EQ(cv::norm(a.level(0), b.level(0), cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(a.level(0), c.level(0), cv::NORM_L1), 0.0);
    EXPECT_EQ(a.levels(), 7);  // 256 .. 4
    EXPECT_EQ(a.level(3).cols, 32);
    // Periodic: a lookup one period away is the same.
    for (double x : {0.0123, -0.2, 0.7}) {
      const cv::Vec3f s0 = a.Sample(x, 0.31, 0), s1 = a.Sample(x + a.period_m(), 0.31 - a.period_m(), 0);
      EXPECT_LT(cv::norm(s0 - s1), 1e-5);
    }
    // The mip levels keep the mean albedo.
    const cv::Scalar m0 = cv::mean(a.level(0)), m4 = cv::mean(a.level(4));
    EXPECT_NEAR(m0[1], m4[1], 1.0);
    // Texture has structure (stereo matching needs it) but no texel is landmark red.
    cv::Scalar mean, stddev;
    cv::meanStdDev(a.level(0), mean, stddev);
    EXPECT_GT(stddev[1], 5.0);
    EXPECT_EQ(FractionInside(a.level(0), HsvThresholds{}), 0.0);
  }
}

TEST(Scene, DistractorsAreNearRedButOnlyTheSquareIsInTheRedWindow) {
  const std::vector<FloorPatch> d = Scene::DefaultDistractors();
  ASSERT_EQ(d.size(), 3u);
  const HsvThresholds red;
  auto in_red = [&](const FloorPatch& p) {
    cv::Mat px(1, 1, CV_8UC3, cv::Scalar(p.albedo_bgr[0] * 255, p.albedo_bgr[1] * 255, p.albedo_bgr[2] * 255));
    return FractionInside(px, red) > 0;
  };
  EXPECT_FALSE(in_red(d[0]));  // orange
  EXPECT_FALSE(in_red(d[1]));  // pink
  EXPECT_TRUE(in_red(d[2]));   // the red square
  EXPECT_TRUE(in_red(Scene{}.landmark));
  for (const FloorPatch& p : d) EXPECT_GT(p.center_W.norm(), 0.3);  // away from the landmark
}

TEST(Scene, FromConfigAndValidation) {
  const TempDir tmp;
  const ScopedEnv env("QS_CACHE_DIR", tmp.path().c_str());
  Config c;
  c.scene.floor = "tiles";
  c.scene.distractors = true;
  c.landmark.radius_m = 0.2;
  c.landmark.position_m = {0.5, -0.25};
  c.simulation.lighting = "outdoor";
  const Scene s = Scene::FromConfig(c);
  EXPECT_EQ(s.distractors.size(), 3u);
  EXPECT_DOUBLE_EQ(s.landmark.radius_m, 0.2);
  EXPECT_DOUBLE_EQ(s.landmark.center_W.x(), 0.5);
  EXPECT_GT(s.lighting.haze_bgr[0], 0.0f);
  Scene bad = s;
  bad.landmark.radius_m = 0.0;
  try {
    bad.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("landmark.radius_m"), std::string::npos) << e.what();
  }
  bad = s;
  bad.distractors[1].center_W.x() = std::nan("");
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  EXPECT_THROW(FloorPatternFromName("marble"), std::invalid_argument);
  EXPECT_THROW(Lighting::FromName("night"), std::invalid_argument);
  EXPECT_THROW(FloorTexture::Generate(FloorPattern::kWood, 1, 100), std::invalid_argument);
}

TEST(FloorTextureCache, CachedIsTheGeneratedTextureByteForByte) {
  const TempDir tmp;
  const ScopedEnv env("QS_CACHE_DIR", tmp.path().c_str());
  for (FloorPattern pattern : {FloorPattern::kCarpet, FloorPattern::kWood, FloorPattern::kTiles}) {
    const FloorTexture generated = FloorTexture::Generate(pattern, 7, 256);
    const std::vector<fs::path> before = FilesIn(tmp.path());
    const FloorTexture cold = FloorTexture::GenerateCached(pattern, 7, 256);
    const std::vector<fs::path> after = FilesIn(tmp.path());
    ASSERT_EQ(after.size(), before.size() + 1);  // one new file, no temporary left behind
    fs::path file;
    for (const fs::path& f : after) {
      if (std::find(before.begin(), before.end(), f) == before.end()) file = f;
    }
    const ino_t written = Inode(file);
    const FloorTexture warm = FloorTexture::GenerateCached(pattern, 7, 256);
    EXPECT_EQ(Inode(file), written);  // read, not rewritten
    ExpectIdentical(cold, generated);
    ExpectIdentical(warm, generated);
  }
}

TEST(FloorTextureCache, DamagedFileIsRegeneratedAndRepaired) {
  const TempDir tmp;
  const ScopedEnv env("QS_CACHE_DIR", tmp.path().c_str());
  const FloorTexture generated = FloorTexture::Generate(FloorPattern::kTiles, 3, 128);
  FloorTexture::GenerateCached(FloorPattern::kTiles, 3, 128);
  const std::vector<fs::path> files = FilesIn(tmp.path());
  ASSERT_EQ(files.size(), 1u);
  const fs::path file = files[0];
  const std::string good = ReadBytes(file);
  ASSERT_GT(good.size(), 128u * 128u * 4u);
  auto flipped = [&](std::size_t at) {
    std::string b = good;
    b[at] = static_cast<char>(b[at] ^ 0x01);
    return b;
  };
  const std::vector<std::pair<std::string, std::string>> damages = {
      {"a texel flipped", flipped(good.size() / 2)},
      {"the CRC flipped", flipped(good.size() - 1)},
      {"the magic flipped", flipped(0)},
      {"the key flipped", flipped(20)},
      {"truncated to half", good.substr(0, good.size() / 2)},
      {"truncated by one byte", good.substr(0, good.size() - 1)},
      {"empty", ""},
      {"a byte appended", good + "x"},
      {"not a texture", "hello"},
  };
  for (const auto& [what, bytes] : damages) {
    WriteBytes(file, bytes);
    const FloorTexture t = FloorTexture::GenerateCached(FloorPattern::kTiles, 3, 128);
    ExpectIdentical(t, generated);
    EXPECT_EQ(ReadBytes(file), good) << what << ": not repaired";
    EXPECT_EQ(FilesIn(tmp.path()).size(), 1u) << what;
  }
  // A folder where the file should be: generated, and nothing breaks.
  fs::remove(file);
  fs::create_directory(file);
  ExpectIdentical(FloorTexture::GenerateCached(FloorPattern::kTiles, 3, 128), generated);
}

TEST(FloorTextureCache, DifferentKeysDoNotCollide) {
  const TempDir tmp;
  const ScopedEnv env("QS_CACHE_DIR", tmp.path().c_str());
  struct Key {
    FloorPattern pattern;
    std::uint64_t seed;
    int size_px;
    double texel_m;
  };
  const std::vector<Key> keys = {
      {FloorPattern::kCarpet, 5, 256, 0.001}, {FloorPattern::kCarpet, 6, 256, 0.001},
      {FloorPattern::kWood, 5, 256, 0.001},   {FloorPattern::kCarpet, 5, 128, 0.001},
      {FloorPattern::kCarpet, 5, 256, 0.002}, {FloorPattern::kCarpet, 1ull << 40, 256, 0.001}};
  for (const Key& k : keys) FloorTexture::GenerateCached(k.pattern, k.seed, k.size_px, k.texel_m);
  EXPECT_EQ(FilesIn(tmp.path()).size(), keys.size());
  for (const Key& k : keys) {
    ExpectIdentical(FloorTexture::GenerateCached(k.pattern, k.seed, k.size_px, k.texel_m),
                    FloorTexture::Generate(k.pattern, k.seed, k.size_px, k.texel_m));
  }
  // A file of another key under this key's name (renamed by hand, or a clash of the names'
  // hashes) is recognised by the key stored inside it: seeds 5 and 6 have keys of one length.
  auto new_file = [&](FloorPattern pattern, std::uint64_t seed) {
    const std::vector<fs::path> before = FilesIn(tmp.path());
    FloorTexture::GenerateCached(pattern, seed, 256);
    for (const fs::path& f : FilesIn(tmp.path())) {
      if (std::find(before.begin(), before.end(), f) == before.end()) return f;
    }
    return fs::path();
  };
  const fs::path tiles5 = new_file(FloorPattern::kTiles, 5),
                 tiles6 = new_file(FloorPattern::kTiles, 6);
  ASSERT_FALSE(tiles5.empty());
  ASSERT_FALSE(tiles6.empty());
  const FloorTexture expected = FloorTexture::Generate(FloorPattern::kTiles, 5, 256);
  std::vector<fs::path> others = FilesIn(tmp.path());
  others.erase(std::find(others.begin(), others.end(), tiles5));
  for (const fs::path& other : others) {
    fs::copy_file(other, tiles5, fs::copy_options::overwrite_existing);
    ExpectIdentical(FloorTexture::GenerateCached(FloorPattern::kTiles, 5, 256), expected);
  }
}

TEST(FloorTextureCache, UnwritableOrOffFolderOnlyCostsTheGeneration) {
  const TempDir tmp;
  const FloorTexture generated = FloorTexture::Generate(FloorPattern::kWood, 2, 128);
  WriteBytes(tmp.path() / "a_file", "x");
  {
    // Under a regular file no folder can be made, even by root (whom permissions do not stop).
    const ScopedEnv env("QS_CACHE_DIR", (tmp.path() / "a_file" / "cache").c_str());
    ExpectIdentical(FloorTexture::GenerateCached(FloorPattern::kWood, 2, 128), generated);
    ExpectIdentical(FloorTexture::GenerateCached(FloorPattern::kWood, 2, 128), generated);
  }
  {
    const ScopedEnv env("QS_CACHE_DIR", (tmp.path() / "a_file").c_str());  // a file, not a folder
    ExpectIdentical(FloorTexture::GenerateCached(FloorPattern::kWood, 2, 128), generated);
  }
  const ScopedEnv xdg("XDG_CACHE_HOME", (tmp.path() / "xdg").c_str());
  const ScopedEnv home("HOME", (tmp.path() / "home").c_str());
  for (const char* off : {"", "off"}) {
    const ScopedEnv env("QS_CACHE_DIR", off);
    ExpectIdentical(FloorTexture::GenerateCached(FloorPattern::kWood, 2, 128), generated);
  }
  EXPECT_EQ(FilesIn(tmp.path()).size(), 1u);  // a_file only: turned off means no file anywhere
  EXPECT_THROW(FloorTexture::GenerateCached(FloorPattern::kWood, 2, 100), std::invalid_argument);
}

TEST(FloorTextureCache, FolderFallsBackToXdgCacheHomeThenHome) {
  const TempDir tmp;
  const ScopedEnv unset("QS_CACHE_DIR", nullptr);
  const ScopedEnv home("HOME", (tmp.path() / "home").c_str());
  {
    const ScopedEnv xdg("XDG_CACHE_HOME", (tmp.path() / "xdg").c_str());
    FloorTexture::GenerateCached(FloorPattern::kCarpet, 1, 64);
    EXPECT_EQ(FilesIn(tmp.path() / "xdg" / "quadsight").size(), 1u);
  }
  for (const char* xdg_value : {static_cast<const char*>(nullptr), ""}) {
    const ScopedEnv xdg("XDG_CACHE_HOME", xdg_value);
    FloorTexture::GenerateCached(FloorPattern::kCarpet, 2, 64);
  }
  EXPECT_EQ(FilesIn(tmp.path() / "home" / ".cache" / "quadsight").size(), 1u);
}

TEST(FloorTextureCache, ConcurrentWritersLeaveOneWholeFile) {
  const TempDir tmp;
  const ScopedEnv env("QS_CACHE_DIR", tmp.path().c_str());
  const FloorTexture generated = FloorTexture::Generate(FloorPattern::kCarpet, 9, 128);
  std::vector<FloorTexture> got(4);
  std::vector<std::thread> threads;
  for (FloorTexture& t : got) {
    threads.emplace_back([&t] { t = FloorTexture::GenerateCached(FloorPattern::kCarpet, 9, 128); });
  }
  for (std::thread& th : threads) th.join();
  for (const FloorTexture& t : got) ExpectIdentical(t, generated);
  ASSERT_EQ(FilesIn(tmp.path()).size(), 1u);  // every temporary renamed or removed
  ExpectIdentical(FloorTexture::GenerateCached(FloorPattern::kCarpet, 9, 128), generated);
}

TEST(Scene, FromConfigReadsTheFloorThroughTheCache) {
  const TempDir tmp;
  const ScopedEnv env("QS_CACHE_DIR", tmp.path().c_str());
  Config c;
  c.scene.floor = "wood";
  const Scene cold = Scene::FromConfig(c);
  const std::vector<fs::path> files = FilesIn(tmp.path());
  ASSERT_EQ(files.size(), 1u);
  const ino_t written = Inode(files[0]);
  const Scene warm = Scene::FromConfig(c);
  EXPECT_EQ(Inode(files[0]), written);
  ExpectIdentical(warm.floor, cold.floor);  // the default 2048 texels: loaded == generated
  EXPECT_EQ(warm.floor.size_px(), 2048);
}

}  // namespace
}  // namespace qs
