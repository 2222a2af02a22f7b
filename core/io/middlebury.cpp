#include "core/io/middlebury.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <cctype>
#include <sstream>

#include "core/base/file_read.h"
#include "core/base/number_format.h"
#include "core/base/strict_number.h"
#include "core/io/pfm.h"
#include "core/io/image_file.h"

namespace qs {
namespace {

constexpr float kUnknown = std::numeric_limits<float>::infinity();

bool Exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

cv::Mat ReadView(const std::filesystem::path& p, ImageMode mode) {
  if (!Exists(p)) throw MiddleburyError(p.string() + ": no such file");
  try {
    return ReadImage(p.string(), mode, "Middlebury image");
  } catch (const InputError& e) {
    throw MiddleburyError(e.what());
  }
}

// 8-bit disparity image / scale, 0 = unknown when zero_unknown.
cv::Mat ReadScaledDisparity(const std::filesystem::path& p, double scale, bool zero_unknown) {
  const cv::Mat raw = ReadView(p, ImageMode::kGrey);
  cv::Mat d;
  raw.convertTo(d, CV_32F, 1.0 / scale);
  if (zero_unknown) d.setTo(kUnknown, raw == 0);
  return d;
}

// Non-occluded where x - d falls inside the right image and the right truth there agrees.
cv::Mat CrossCheckMask(const cv::Mat& left_gt, const cv::Mat& right_gt, double tolerance_px) {
  cv::Mat mask(left_gt.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < left_gt.rows; ++y) {
    const float* dl = left_gt.ptr<float>(y);
    const float* dr = right_gt.ptr<float>(y);
    unsigned char* m = mask.ptr<unsigned char>(y);
    for (int x = 0; x < left_gt.cols; ++x) {
      if (!std::isfinite(dl[x])) continue;
      const int xr = static_cast<int>(std::lround(x - dl[x]));
      if (xr < 0 || xr >= left_gt.cols || !std::isfinite(dr[xr])) continue;
      if (std::abs(dr[xr] - dl[x]) <= tolerance_px) m[x] = 255;
    }
  }
  return mask;
}

// ndisp from calib.txt, read and checked whole (ParseMiddleburyCalib).
int ReadNdisp(const std::filesystem::path& p) {
  std::string text;
  try {
    text = ReadInputFile(p.string(), kMaxTextFileBytes, "Middlebury calibration");
  } catch (const MiddleburyError&) {
    throw;
  } catch (const InputError& e) {
    throw MiddleburyError(e.what());
  }
  return ParseMiddleburyCalib(text, p.string()).ndisp;
}

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const std::size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

int RangeFromTruth(const cv::Mat& gt) {
  double max_d = 0;
  for (int y = 0; y < gt.rows; ++y) {
    const float* g = gt.ptr<float>(y);
    for (int x = 0; x < gt.cols; ++x)
      if (std::isfinite(g[x])) max_d = std::max(max_d, static_cast<double>(g[x]));
  }
  return static_cast<int>(std::ceil(max_d)) + 1;
}

void RequireSameSize(const MiddleburyPair& pair, const std::filesystem::path& dir) {
  const cv::Size s = pair.left.size();
  if (pair.right.size() != s || pair.gt_disparity_px.size() != s || pair.nonocc_mask.size() != s) {
    throw MiddleburyError(dir.string() + ": images, truth and mask differ in size");
  }
}

}  // namespace

MiddleburyCalib ParseMiddleburyCalib(const std::string& text, const std::string& source) {
  auto fail = [&](int line, const std::string& key, const std::string& what) {
    std::string s = source;
    if (line > 0) s += ":" + std::to_string(line);
    s += ": ";
    if (!key.empty()) s += key + ": ";
    throw MiddleburyError(s + what);
  };
  if (text.find('\0') != std::string::npos) fail(0, "", "expected text (key=value lines), got binary data");
  static const char* const kKnown[] = {"cam0", "cam1",  "doffs", "baseline", "width", "height",
                                       "ndisp", "isint", "vmin", "vmax", "dyavg", "dymax"};
  std::map<std::string, std::pair<std::string, int>> values;  // key -> (value, line)
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string l = Trim(raw);
    if (l.empty()) continue;
    const std::size_t eq = l.find('=');
    if (eq == std::string::npos) fail(line, "", "expected 'key=value', got '" + l.substr(0, 60) + "'");
    const std::string key = Trim(l.substr(0, eq)), value = Trim(l.substr(eq + 1));
    if (std::find(std::begin(kKnown), std::end(kKnown), key) == std::end(kKnown)) {
      std::string known;
      for (const char* k : kKnown) known += (known.empty() ? "" : ", ") + std::string(k);
      fail(line, key.substr(0, 60), "unknown key (expected one of: " + known + ")");
    }
    const auto [it, inserted] = values.emplace(key, std::make_pair(value, line));
    if (!inserted) {
      fail(line, key, "duplicate key (first at line " + std::to_string(it->second.second) +
                          "): give each key once");
    }
  }
  auto get = [&](const char* key, bool required) -> const std::pair<std::string, int>* {
    const auto it = values.find(key);
    if (it == values.end()) {
      if (required) fail(0, key, "missing: calib.txt needs cam0, cam1, doffs, baseline, width, height and ndisp");
      return nullptr;
    }
    return &it->second;
  };
  auto decimal = [&](const std::pair<std::string, int>& v, const char* key) {
    const std::optional<double> x = ParseStrictDecimal(v.first);
    if (!x) fail(v.second, key, std::string("expected ") + kDecimalGrammar + ", got '" + v.first.substr(0, 60) + "'");
    return *x;
  };
  auto integer = [&](const std::pair<std::string, int>& v, const char* key, std::int64_t lo, std::int64_t hi) {
    const std::optional<std::int64_t> x = ParseStrictInteger(v.first);
    if (!x || *x < lo || *x > hi) {
      fail(v.second, key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                              "], got '" + v.first.substr(0, 60) + "'");
    }
    return static_cast<int>(*x);
  };
  auto matrix = [&](const char* key, std::array<double, 9>* m) {
    const auto& v = *get(key, true);
    std::string body = v.first;
    const bool bracketed = body.size() >= 2 && body.front() == '[' && body.back() == ']';
    if (bracketed) body = body.substr(1, body.size() - 2);
    for (char& c : body) {
      if (c == ';') c = ' ';
    }
    std::istringstream cells(body);
    std::string cell;
    std::size_t n = 0;
    const std::string expected = "[ f 0 cx ; 0 f cy ; 0 0 1 ] in px";
    while (cells >> cell) {
      if (n == 9) fail(v.second, key, "expected " + expected + ", got more than 9 numbers");
      const std::optional<double> x = ParseStrictDecimal(cell);
      if (!x) fail(v.second, key, "expected " + expected + " (decimal numbers), got '" + cell.substr(0, 40) + "'");
      (*m)[n++] = *x;
    }
    const auto& k = *m;
    if (!bracketed || n != 9 || !(k[0] > 0) || !(k[4] > 0) || k[1] != 0 || k[3] != 0 || k[6] != 0 ||
        k[7] != 0 || k[8] != 1) {
      fail(v.second, key, "expected " + expected + " with f > 0, got '" + v.first.substr(0, 80) + "'");
    }
  };
  MiddleburyCalib c;
  matrix("cam0", &c.cam0);
  matrix("cam1", &c.cam1);
  c.doffs_px = decimal(*get("doffs", true), "doffs");
  const auto& b = *get("baseline", true);
  c.baseline_mm = decimal(b, "baseline");
  if (!(c.baseline_mm > 0)) fail(b.second, "baseline", "expected a baseline > 0 mm, got '" + b.first + "'");
  c.width_px = integer(*get("width", true), "width", 1, 65536);
  c.height_px = integer(*get("height", true), "height", 1, 65536);
  c.ndisp = integer(*get("ndisp", true), "ndisp", 1, 10000);
  if (const auto* v = get("isint", false)) c.isint = integer(*v, "isint", 0, 1) == 1;
  if (const auto* v = get("vmin", false)) c.vmin_px = integer(*v, "vmin", 0, 10000);
  if (const auto* v = get("vmax", false)) c.vmax_px = integer(*v, "vmax", 0, 10000);
  if (c.vmin_px > c.vmax_px) fail(get("vmin", true)->second, "vmin", "expected vmin <= vmax (" + std::to_string(c.vmax_px) + ")");
  for (const char* key : {"dyavg", "dymax"}) {
    if (const auto* v = get(key, false)) {
      const double x = decimal(*v, key);
      if (x < 0) fail(v->second, key, "expected a value >= 0 px, got '" + v->first + "'");
      (std::string(key) == "dyavg" ? c.dyavg_px : c.dymax_px) = x;
    }
  }
  // doffs is the principal points' x offset, cx1 - cx0: a file whose numbers disagree is damaged.
  const double offset = c.cam1[2] - c.cam0[2];
  if (std::abs(c.doffs_px - offset) > 0.5) {
    fail(get("doffs", true)->second, "doffs",
         "expected cam1's cx - cam0's cx (" + ShortestDecimal(offset) + " px), got " + ShortestDecimal(c.doffs_px));
  }
  return c;
}

MiddleburyPair LoadMiddleburyPair(const std::string& dir_name) {
  const std::filesystem::path dir(dir_name);
  MiddleburyPair pair;
  pair.name = dir.filename().string();
  if (pair.name.empty()) pair.name = dir.parent_path().filename().string();

  if (Exists(dir / "im0.png") && Exists(dir / "disp0GT.pfm")) {  // MiddEval3
    pair.left = ReadView(dir / "im0.png", ImageMode::kColour);
    pair.right = ReadView(dir / "im1.png", ImageMode::kColour);
    try {
      pair.gt_disparity_px = ReadPfm((dir / "disp0GT.pfm").string());
    } catch (const PfmError& e) {
      throw MiddleburyError(e.what());
    }
    const cv::Mat mask = ReadView(dir / "mask0nocc.png", ImageMode::kGrey);
    pair.nonocc_mask = mask == 255;
    pair.mask_source = "mask0nocc.png";
    pair.max_disparity_px = ReadNdisp(dir / "calib.txt");
  } else if (Exists(dir / "imL.png")) {  // v2, quarter-size scenes
    pair.left = ReadView(dir / "imL.png", ImageMode::kColour);
    pair.right = ReadView(dir / "imR.png", ImageMode::kColour);
    if (Exists(dir / "truedisp.pgm")) {  // Tsukuba
      pair.gt_disparity_px = ReadScaledDisparity(dir / "truedisp.pgm", 16.0, true);
      pair.nonocc_mask = ReadView(dir / "nonocc.png", ImageMode::kGrey) > 0;
      pair.mask_source = "nonocc.png";
    } else if (Exists(dir / "disp2.pgm")) {  // Venus: no unknown pixels
      pair.gt_disparity_px = ReadScaledDisparity(dir / "disp2.pgm", 8.0, false);
      pair.nonocc_mask = CrossCheckMask(pair.gt_disparity_px,
                                        ReadScaledDisparity(dir / "disp6.pgm", 8.0, false), 1.0);
      pair.mask_source = "cross-check of disp2.pgm and disp6.pgm";
    } else if (Exists(dir / "disp2.png")) {  // Cones, Teddy
      pair.gt_disparity_px = ReadScaledDisparity(dir / "disp2.png", 4.0, true);
      pair.nonocc_mask = CrossCheckMask(pair.gt_disparity_px,
                                        ReadScaledDisparity(dir / "disp6.png", 4.0, true), 1.0);
      pair.mask_source = "cross-check of disp2.png and disp6.png";
    } else {
      throw MiddleburyError((dir / "disp2.png").string() +
                            ": no such file (nor truedisp.pgm or disp2.pgm)");
    }
    pair.max_disparity_px = RangeFromTruth(pair.gt_disparity_px);
  } else if (Exists(dir / "view1.png")) {  // v2 2005/2006 scenes, third size
    pair.left = ReadView(dir / "view1.png", ImageMode::kColour);
    pair.right = ReadView(dir / "view5.png", ImageMode::kColour);
    pair.gt_disparity_px = ReadScaledDisparity(dir / "disp1.png", 3.0, true);
    if (Exists(dir / "disp5.png")) {
      pair.nonocc_mask = CrossCheckMask(pair.gt_disparity_px,
                                        ReadScaledDisparity(dir / "disp5.png", 3.0, true), 1.0);
      pair.mask_source = "cross-check of disp1.png and disp5.png";
    } else {
      pair.nonocc_mask = cv::Mat(pair.gt_disparity_px.size(), CV_8UC1, cv::Scalar(255));
      pair.mask_source = "all pixels of known truth (no disp5.png)";
    }
    pair.max_disparity_px = RangeFromTruth(pair.gt_disparity_px);
  } else {
    throw MiddleburyError(
        dir.string() +
        ": neither a Middlebury v2 (imL.png, view1.png) nor a 2014 (im0.png, disp0GT.pfm) scene");
  }
  RequireSameSize(pair, dir);
  // Never evaluate where the truth is unknown.
  const cv::Mat known =
      (pair.gt_disparity_px == pair.gt_disparity_px) & (pair.gt_disparity_px < kUnknown);
  pair.nonocc_mask &= known;
  return pair;
}

double BadPercent(const cv::Mat& disparity_px, const MiddleburyPair& pair, double threshold_px) {
  if (disparity_px.type() != CV_32FC1 || disparity_px.size() != pair.gt_disparity_px.size()) {
    throw std::invalid_argument("BadPercent: expected a CV_32FC1 disparity map of the pair's size");
  }
  long long evaluated = 0, bad = 0;
  for (int y = 0; y < disparity_px.rows; ++y) {
    const float* d = disparity_px.ptr<float>(y);
    const float* g = pair.gt_disparity_px.ptr<float>(y);
    const unsigned char* m = pair.nonocc_mask.ptr<unsigned char>(y);
    for (int x = 0; x < disparity_px.cols; ++x) {
      if (m[x] == 0) continue;
      ++evaluated;
      if (!std::isfinite(d[x]) || std::abs(d[x] - g[x]) > threshold_px) ++bad;
    }
  }
  return evaluated > 0 ? 100.0 * static_cast<double>(bad) / static_cast<double>(evaluated) : 0.0;
}

}  // namespace qs
