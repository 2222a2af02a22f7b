// Dense disparity on real Middlebury pairs (../shared/data/stereo, MANIFEST.md): the loaders give
// the documented sizes, scales and masks; POC stays under a bad-2.0 bound on two pairs and beats
// OpenCV's StereoBM on them. tests/bench/disparity_eval prints the full table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/io/middlebury.h"
#include "core/io/pfm.h"
#include "core/vision/disparity.h"

namespace qs {
namespace {

std::string Scene(const std::string& name) {
  return std::string(QS_DATA_DIR) + "/stereo/" + name;
}

// Largest finite value and the share of pixels with a known truth.
void TruthStats(const MiddleburyPair& p, double* max_d, double* known_fraction) {
  double m = 0;
  long long known = 0;
  for (int y = 0; y < p.gt_disparity_px.rows; ++y) {
    for (int x = 0; x < p.gt_disparity_px.cols; ++x) {
      const float g = p.gt_disparity_px.at<float>(y, x);
      if (!std::isfinite(g)) continue;
      ++known;
      m = std::max(m, static_cast<double>(g));
    }
  }
  *max_d = m;
  *known_fraction = static_cast<double>(known) / static_cast<double>(p.gt_disparity_px.total());
}

TEST(MiddleburyData, LoadersGiveTheDocumentedSizesScalesAndMasks) {
  struct Expected {
    const char* scene;
    int w, h, max_disparity;
    double max_truth;  // largest true disparity, px
    const char* mask;  // start of mask_source
  };
  // Truth ranges: Tsukuba 224 / 16, Venus 158 / 8, Cones 220 / 4, Aloe 211 / 3 (the 8-bit maxima);
  // Adirondack's largest true disparity is 63.04, under calib.txt's vmax 65 (ndisp 73).
  const Expected cases[] = {
      {"middlebury_v2/Tsukuba", 384, 288, 15, 14.0, "nonocc.png"},
      {"middlebury_v2/Venus", 434, 383, 21, 19.75, "cross-check"},
      {"middlebury_v2/Cones", 450, 375, 56, 55.0, "cross-check"},
      {"middlebury_v2/Aloe_thirdsize", 427, 370, 72, 211.0 / 3, "cross-check"},
      {"middlebury2014_Q/Adirondack", 718, 496, 73, 63.04, "mask0nocc.png"}};
  for (const Expected& e : cases) {
    const MiddleburyPair p = LoadMiddleburyPair(Scene(e.scene));
    EXPECT_EQ(p.left.size(), cv::Size(e.w, e.h)) << e.scene;
    EXPECT_EQ(p.right.size(), cv::Size(e.w, e.h)) << e.scene;
    EXPECT_EQ(p.left.type(), CV_8UC3);
    EXPECT_EQ(p.gt_disparity_px.type(), CV_32FC1);
    EXPECT_EQ(p.nonocc_mask.type(), CV_8UC1);
    EXPECT_EQ(p.max_disparity_px, e.max_disparity) << e.scene;
    EXPECT_EQ(p.mask_source.rfind(e.mask, 0), 0u) << e.scene << ": " << p.mask_source;
    double max_d = 0, known = 0;
    TruthStats(p, &max_d, &known);
    EXPECT_NEAR(max_d, e.max_truth, e.max_truth * 0.02) << e.scene;
    EXPECT_GT(known, 0.75) << e.scene;  // Tsukuba leaves an 18 px border unknown
    // The mask evaluates known, non-occluded pixels only: most of the image, not all of it.
    const double evaluated =
        cv::countNonZero(p.nonocc_mask) / static_cast<double>(p.nonocc_mask.total());
    EXPECT_GT(evaluated, 0.6) << e.scene;
    EXPECT_LT(evaluated, 0.99) << e.scene;
    EXPECT_EQ(cv::countNonZero(p.nonocc_mask &
                               (p.gt_disparity_px == std::numeric_limits<float>::infinity())),
              0);
  }
  EXPECT_THROW(LoadMiddleburyPair(Scene("no_such_scene")), MiddleburyError);
}

TEST(MiddleburyData, PfmTruthIsStoredBottomToTop) {
  // Adirondack's top rows are far wall (small disparity), its bottom rows the near floor.
  const cv::Mat gt = ReadPfm(Scene("middlebury2014_Q/Adirondack/disp0GT.pfm"));
  ASSERT_EQ(gt.size(), cv::Size(718, 496));
  auto row_median = [&gt](int y) {
    std::vector<float> v;
    for (int x = 0; x < gt.cols; ++x)
      if (std::isfinite(gt.at<float>(y, x))) v.push_back(gt.at<float>(y, x));
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0f : v[v.size() / 2];
  };
  EXPECT_LT(row_median(10), row_median(485));
}

// bad-2.0 bounds from our measurement (this commit, x86-64 GCC, Release) plus a margin of about
// 1.5 points for compilers and OpenCV versions:
//   middlebury_v2/Teddy         poc 10.52 %  (bm 27.33 %, sgbm 16.13 %)  -> bound 12.0 %
//   middlebury2014_Q/Adirondack poc 17.68 %  (bm 33.45 %, sgbm 16.91 %)  -> bound 19.5 %
TEST(DisparityData, PocBad2OnTwoMiddleburyPairsIsBoundedAndBeatsStereoBm) {
  struct Case {
    const char* scene;
    double poc_bound;
  };
  for (const Case& c :
       {Case{"middlebury_v2/Teddy", 12.0}, Case{"middlebury2014_Q/Adirondack", 19.5}}) {
    const MiddleburyPair p = LoadMiddleburyPair(Scene(c.scene));
    DisparityOptions o;
    o.max_disparity_px = p.max_disparity_px;
    const DisparityMap poc = ComputeDisparity(p.left, p.right, o);
    o.method = DisparityMethod::kBm;
    const DisparityMap bm = ComputeDisparity(p.left, p.right, o);
    ASSERT_TRUE(poc.valid) << poc.reason;
    ASSERT_TRUE(bm.valid) << bm.reason;
    const double bad_poc = BadPercent(poc.disparity_px, p, 2.0),
                 bad_bm = BadPercent(bm.disparity_px, p, 2.0);
    EXPECT_LT(bad_poc, c.poc_bound) << c.scene;
    EXPECT_LT(bad_poc, bad_bm) << c.scene;
    std::printf("%s: bad-2.0 poc %.2f %%, bm %.2f %%\n", c.scene, bad_poc, bad_bm);
  }
}

}  // namespace
}  // namespace qs
