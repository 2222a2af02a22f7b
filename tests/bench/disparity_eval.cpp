// Dense disparity evaluation: our hierarchical POC against OpenCV's StereoBM and StereoSGBM on the
// Middlebury pairs of ../shared/data/stereo (middlebury_v2 and middlebury2014_Q), in the same run
// and on one thread (cv::setNumThreads(1)).
//
// Table 1, per pair and method: bad-2.0 (% of evaluated non-occluded pixels whose estimate is
// missing or off by more than 2 px; middlebury.h says how each scene's mask is made), the share of
// evaluated pixels with an estimate, and the time per pair: wall time, best of 5 calls of one
// DisparityMatcher (its scratch memory reused, as in a video loop).
// Table 2: 640 x 480 (the left 640 x 480 of Adirondack, search range 64 px), poc against bm and
// sgbm on the same input: the reused matcher (best of 20) and one-shot ComputeDisparity calls
// that allocate everything anew (best of 10).
// Every method runs with its defaults (DisparityOptions: poc as documented there, bm block 9,
// sgbm block 3, both with OpenCV's stereo_match sample settings) and the left-right check on, over
// the search range of each pair (max_disparity_px of the loader).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <string>
#include <vector>

#include "core/io/middlebury.h"
#include "core/vision/disparity.h"

namespace {

using Clock = std::chrono::steady_clock;

// Best wall time of `runs` calls, ms (the best is the least disturbed by the machine): one
// DisparityMatcher reused, or (one_shot) a ComputeDisparity call each time.
double BestMs(const cv::Mat& left, const cv::Mat& right, const qs::DisparityOptions& o, int runs,
              bool one_shot, qs::DisparityMap* out) {
  qs::DisparityMatcher matcher(o);
  double best = 1e30;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    if (one_shot) {
      *out = qs::ComputeDisparity(left, right, o);
    } else {
      matcher.Compute(left, right, out);
    }
    best = std::min(best, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return best;
}

double CoveragePercent(const cv::Mat& d, const qs::MiddleburyPair& pair) {
  long long n = 0, have = 0;
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 0; x < d.cols; ++x) {
      if (!pair.nonocc_mask.at<unsigned char>(y, x)) continue;
      ++n;
      have += d.at<float>(y, x) < std::numeric_limits<float>::infinity();
    }
  }
  return n ? 100.0 * static_cast<double>(have) / static_cast<double>(n) : 0.0;
}

}  // namespace

int main() {
  cv::setNumThreads(1);
  const std::string root = std::string(QS_DATA_DIR) + "/stereo/";
  const std::vector<std::string> scenes = {
      "middlebury_v2/Tsukuba",       "middlebury_v2/Venus",          "middlebury_v2/Cones",
      "middlebury_v2/Teddy",         "middlebury_v2/Aloe_thirdsize", "middlebury_v2/Art_thirdsize",
      "middlebury2014_Q/Adirondack", "middlebury2014_Q/ArtL",        "middlebury2014_Q/Teddy"};
  const qs::DisparityMethod methods[] = {qs::DisparityMethod::kPoc, qs::DisparityMethod::kBm,
                                         qs::DisparityMethod::kSgbm};

  std::printf(
      "Dense disparity, one thread; bad-2.0 = %% of evaluated non-occluded pixels missing or off "
      "by > 2 px\n\n");
  std::printf("%-28s %-9s %5s %-6s %9s %10s %9s\n", "pair", "size", "range", "method", "bad-2.0",
              "coverage", "ms/pair");
  double sum_bad[3] = {0, 0, 0}, sum_ms[3] = {0, 0, 0};
  int count = 0, poc_beats[3] = {0, 0, 0};
  for (const std::string& scene : scenes) {
    qs::MiddleburyPair pair;
    try {
      pair = qs::LoadMiddleburyPair(root + scene);
    } catch (const std::exception& e) {
      std::printf("%-28s skipped: %s\n", scene.c_str(), e.what());
      continue;
    }
    ++count;
    double bad_of[3] = {0, 0, 0};
    for (int m = 0; m < 3; ++m) {
      qs::DisparityOptions o;
      o.method = methods[m];
      o.max_disparity_px = pair.max_disparity_px;
      qs::DisparityMap map;
      const double ms = BestMs(pair.left, pair.right, o, 5, false, &map);
      const double bad = map.valid ? qs::BadPercent(map.disparity_px, pair, 2.0) : 100.0;
      const double cover = map.valid ? CoveragePercent(map.disparity_px, pair) : 0.0;
      sum_bad[m] += bad;
      sum_ms[m] += ms;
      bad_of[m] = bad;
      char size[32];
      std::snprintf(size, sizeof size, "%dx%d", pair.left.cols, pair.left.rows);
      std::printf("%-28s %-9s %5d %-6s %8.2f%% %9.1f%% %9.2f%s\n", scene.c_str(), size,
                  pair.max_disparity_px, qs::DisparityMethodName(methods[m]), bad, cover, ms,
                  map.valid ? "" : "  (invalid)");
    }
    for (int m = 1; m < 3; ++m) poc_beats[m] += bad_of[0] < bad_of[m];
  }
  if (count > 0) {
    std::printf("\n%-28s %-9s %5s %-6s %9s %10s %9s\n", "mean over pairs", "", "", "", "bad-2.0",
                "", "ms/pair");
    for (int m = 0; m < 3; ++m) {
      std::printf("%-28s %-9s %5s %-6s %8.2f%% %10s %9.2f\n", "", "", "",
                  qs::DisparityMethodName(methods[m]), sum_bad[m] / count, "", sum_ms[m] / count);
    }
    std::printf(
        "poc has the lower bad-2.0 on %d of %d pairs against bm, on %d of %d against sgbm\n",
        poc_beats[1], count, poc_beats[2], count);
  }

  // 640 x 480 timing on real texture: the left 640 x 480 of Adirondack (718 x 496), range 64.
  try {
    const qs::MiddleburyPair pair = qs::LoadMiddleburyPair(root + "middlebury2014_Q/Adirondack");
    const cv::Rect crop(0, 0, 640, 480);
    const cv::Mat left = pair.left(crop).clone(), right = pair.right(crop).clone();
    std::printf(
        "\n640 x 480 (Adirondack's left 640 x 480, BGR input, range 64 px), one thread, wall "
        "time\n");
    std::printf("%-6s %16s %8s %9s %18s\n", "method", "reused ms/frame", "fps", "vs poc",
                "one-shot ms/frame");
    double poc_ms = 0;
    for (int m = 0; m < 3; ++m) {
      qs::DisparityOptions o;
      o.method = methods[m];
      o.max_disparity_px = 64;
      qs::DisparityMap map, once;
      const double ms = BestMs(left, right, o, 20, false, &map);
      const double ms_once = BestMs(left, right, o, 10, true, &once);
      if (m == 0) poc_ms = ms;
      std::printf("%-6s %16.2f %8.1f %8.2fx %18.2f%s\n", qs::DisparityMethodName(methods[m]), ms,
                  1000.0 / ms, ms / poc_ms, ms_once, map.valid ? "" : "  (invalid)");
    }
    std::printf("(vs poc: the method's time over poc's; > 1 means poc is faster)\n");
  } catch (const std::exception& e) {
    std::printf("640 x 480 timing skipped: %s\n", e.what());
  }
  return 0;
}
