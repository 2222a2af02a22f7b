#include "core/io/middlebury.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <cctype>
#include <sstream>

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

// ndisp from calib.txt: "key= value" lines with stray spaces and line breaks.
int ReadNdisp(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) throw MiddleburyError(p.string() + ": cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  // Find "ndisp" as a whole key, then "=" and digits, skipping whitespace (no std::regex: GCC 12
  // warns inside it under the sanitizer build).
  std::size_t pos = 0;
  while ((pos = text.find("ndisp", pos)) != std::string::npos) {
    const bool starts_key = pos == 0 || !(std::isalnum(static_cast<unsigned char>(text[pos - 1])) || text[pos - 1] == '_');
    std::size_t i = pos + 5;
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (starts_key && i < text.size() && text[i] == '=') {
      ++i;
      while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
      std::size_t j = i;
      while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
      if (j > i) {
        const std::string digits = text.substr(i, j - i);
        const int n = digits.size() > 6 ? -1 : std::stoi(digits);
        if (n <= 0 || n > 10000) throw MiddleburyError(p.string() + ": ndisp: expected a positive integer, got " + digits);
        return n;
      }
    }
    pos += 5;
  }
  throw MiddleburyError(p.string() + ": ndisp: expected 'ndisp= N'");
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
