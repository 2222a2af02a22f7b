// Middlebury stereo pairs with ground truth, and the bad-pixel metric of their evaluations.
//
// LoadMiddleburyPair(dir) reads one scene folder of ../shared/data/stereo (MANIFEST.md) and tells
// the two layouts apart by their file names:
//   middlebury_v2 (Scharstein & Szeliski 2002/2003, Scharstein & Pal 2007):
//     Tsukuba: imL/imR.png, truedisp.pgm (value / 16, 0 unknown), nonocc.png (non-zero: evaluated)
//     Venus: imL/imR.png, disp2.pgm (value / 8), right view disp6.pgm
//     Cones, Teddy: imL/imR.png, disp2.png (value / 4, 0 unknown), right view disp6.png
//     Aloe_thirdsize, Art_thirdsize: view1/view5.png, disp1.png (value / 3, 0 unknown), disp5.png
//   middlebury2014_Q (MiddEval3 training, quarter size): im0/im1.png, disp0GT.pfm (+inf unknown),
//     mask0nocc.png (255 non-occluded, 128 occluded, 0 no truth), calib.txt (ndisp).
// Where a scene has no occlusion mask (Venus, Cones, Teddy, Aloe, Art) the mask is made the way
// Middlebury made theirs: a left pixel is non-occluded when its match x - d lies inside the right
// image and the right view's ground truth there agrees within 1 px (the two truths cross-check).
// Pixels of unknown truth are never evaluated. mask_source says which rule made the mask.
//
// Units: disparities in pixels of the images as stored, sign convention x_right = x_left - d.
// max_disparity_px: calib.txt's ndisp for 2014 scenes; for v2 scenes (no calibration) the
// smallest integer not below the largest true disparity, plus 1.
// Errors: a missing or unreadable file, or a folder of neither layout, throws MiddleburyError (a
// std::runtime_error) naming the file. BadPercent throws std::invalid_argument for a disparity map
// that is not CV_32FC1 of the pair's size.
#pragma once

#include "core/base/input_error.h"

#include <array>
#include <opencv2/core/mat.hpp>
#include <stdexcept>
#include <string>

namespace qs {

class MiddleburyError : public InputError {
 public:
  using InputError::InputError;
};

struct MiddleburyPair {
  std::string name;          // the folder's name, e.g. "Tsukuba"
  cv::Mat left, right;       // CV_8UC3 BGR, rectified
  cv::Mat gt_disparity_px;   // CV_32FC1, the left image's true disparity, +inf where unknown
  cv::Mat nonocc_mask;       // CV_8UC1, 255 = evaluated (non-occluded, truth known), 0 = not
  int max_disparity_px = 0;  // disparity search range [0, max_disparity_px]
  std::string mask_source;   // "mask0nocc.png", "nonocc.png", "cross-check of disp2.png ...", ...
};

MiddleburyPair LoadMiddleburyPair(const std::string& dir);

// A MiddEval3 calib.txt: "key=value" lines (spaces around either allowed, blank lines skipped).
// Required: cam0, cam1 ("[f 0 cx; 0 f cy; 0 0 1]", px), doffs (px), baseline (mm), width,
// height (px), ndisp; optional: isint, vmin, vmax, dyavg, dymax. Unknown or repeated keys,
// numbers outside the one decimal grammar (base/strict_number.h), f, baseline, sizes or ndisp not
// > 0, and a doffs that disagrees with cx1 - cx0 by more than 0.5 px throw MiddleburyError
// "<source>:<line>: <key>: expected ...". The fuzz target's entry point.
struct MiddleburyCalib {
  std::array<double, 9> cam0{}, cam1{};  // row-major 3x3, px
  double doffs_px = 0.0;
  double baseline_mm = 0.0;
  int width_px = 0, height_px = 0;
  int ndisp = 0;
  bool isint = false;
  int vmin_px = 0, vmax_px = 0;
  double dyavg_px = 0.0, dymax_px = 0.0;
};
MiddleburyCalib ParseMiddleburyCalib(const std::string& text, const std::string& source);

// Percentage (0..100) of the pair's evaluated pixels whose estimate is missing (+inf, or not
// finite) or differs from the truth by more than threshold_px.
double BadPercent(const cv::Mat& disparity_px, const MiddleburyPair& pair, double threshold_px);

}  // namespace qs
