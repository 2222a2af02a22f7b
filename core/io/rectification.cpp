#include "core/io/rectification.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <opencv2/calib3d.hpp>
#include <string>

#include "core/io/calibration_detail.h"

namespace qs {

using calibration_detail::FisheyeMat;
using calibration_detail::FromMat;
using calibration_detail::KMat;
using calibration_detail::Num;
using calibration_detail::PlumbBobMat;
using calibration_detail::Require;
using calibration_detail::ToMat;

StereoRectification ComputeStereoRectification(const StereoCalibration& calib, double alpha) {
  calib.Validate();
  Require(calib.distortion_model == DistortionModel::kPlumbBob, "distortion_model",
          "plumb_bob (a fisheye rig keeps the rectification its file gives)");
  Require(calib.has_image_size(), "left.width_px",
          "a known image size to rectify, got 0x0 (unknown)");
  Require(std::isfinite(alpha) && (alpha == -1.0 || (alpha >= 0.0 && alpha <= 1.0)), "alpha",
          "-1 or a value in [0, 1], got " + Num(alpha));
  const cv::Size size(calib.left.width_px, calib.left.height_px);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(KMat(calib.left), PlumbBobMat(calib.left.distortion), KMat(calib.right),
                    PlumbBobMat(calib.right.distortion), size, ToMat<3, 3>(calib.R_CrCl),
                    ToMat<3, 1>(calib.p_CrCl), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, alpha);
  StereoRectification r;
  r.R1 = FromMat<3, 3>(R1);
  r.R2 = FromMat<3, 3>(R2);
  r.P1 = FromMat<3, 4>(P1);
  r.P2 = FromMat<3, 4>(P2);
  r.Q = FromMat<4, 4>(Q);
  return r;
}

StereoRectifier::StereoRectifier(const StereoCalibration& calib) {
  calib.Validate();
  Require(calib.rectification.has_value(), "rectification",
          "R1 R2 P1 P2 (from the file or ComputeStereoRectification), got none");
  Require(calib.has_image_size(), "left.width_px",
          "a known image size to build the maps, got 0x0 (unknown)");
  size_ = cv::Size(calib.left.width_px, calib.left.height_px);
  const StereoRectification& r = *calib.rectification;
  if (calib.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::initUndistortRectifyMap(KMat(calib.left), FisheyeMat(calib.left_fisheye),
                                         ToMat<3, 3>(r.R1), ToMat<3, 4>(r.P1), size_, CV_16SC2,
                                         left_map1_, left_map2_);
    cv::fisheye::initUndistortRectifyMap(KMat(calib.right), FisheyeMat(calib.right_fisheye),
                                         ToMat<3, 3>(r.R2), ToMat<3, 4>(r.P2), size_, CV_16SC2,
                                         right_map1_, right_map2_);
  } else {
    cv::initUndistortRectifyMap(KMat(calib.left), PlumbBobMat(calib.left.distortion),
                                ToMat<3, 3>(r.R1), ToMat<3, 4>(r.P1), size_, CV_16SC2, left_map1_,
                                left_map2_);
    cv::initUndistortRectifyMap(KMat(calib.right), PlumbBobMat(calib.right.distortion),
                                ToMat<3, 3>(r.R2), ToMat<3, 4>(r.P2), size_, CV_16SC2, right_map1_,
                                right_map2_);
  }
}

RectifiedPair StereoRectifier::Rectify(const cv::Mat& left, const cv::Mat& right,
                                       int interpolation) const {
  for (const cv::Mat* image : {&left, &right}) {
    Require(!image->empty() && image->size() == size_, image == &left ? "left" : "right",
            "an image of the calibration's size " + std::to_string(size_.width) + "x" +
                std::to_string(size_.height) + ", got " + std::to_string(image->cols) + "x" +
                std::to_string(image->rows));
  }
  RectifiedPair out;
  cv::remap(left, out.left, left_map1_, left_map2_, interpolation, cv::BORDER_CONSTANT);
  cv::remap(right, out.right, right_map1_, right_map2_, interpolation, cv::BORDER_CONSTANT);
  return out;
}

StereoRig RectifiedStereoRig(const StereoCalibration& calib) {
  calib.Validate();
  Require(calib.rectification.has_value(), "rectification", "R1 R2 P1 P2, got none");
  Require(calib.has_image_size(), "left.width_px", "a known image size, got 0x0 (unknown)");
  const auto& P1 = calib.rectification->P1;
  const auto& P2 = calib.rectification->P2;
  const Eigen::Matrix3d K1 = P1.leftCols<3>(), K2 = P2.leftCols<3>();
  Require((K1 - K2).cwiseAbs().maxCoeff() <= 1e-6 * std::max(1.0, K1.cwiseAbs().maxCoeff()),
          "rectification.P2",
          "the first three columns of P1 (rectified with CALIB_ZERO_DISPARITY)");
  const double tx_px = P2(0, 3) - P1(0, 3), ty_px = P2(1, 3) - P1(1, 3);
  Require(std::abs(ty_px) <= 1e-6 * std::abs(tx_px), "rectification.P2",
          "a horizontal rig (P2(1,3) = 0), got P2(0,3) = " + Num(P2(0, 3)) +
              ", P2(1,3) = " + Num(P2(1, 3)));
  const double baseline_m = -tx_px / P1(0, 0);
  Require(baseline_m > 0, "rectification.P2",
          "P2(0,3) < 0 (the second camera on the right of the first), got " + Num(P2(0, 3)));
  StereoRig rig;
  rig.camera.width_px = calib.left.width_px;
  rig.camera.height_px = calib.left.height_px;
  rig.camera.fx_px = P1(0, 0);
  rig.camera.fy_px = P1(1, 1);
  rig.camera.cx_px = P1(0, 2);
  rig.camera.cy_px = P1(1, 2);
  rig.camera.distortion = {};
  rig.baseline_m = baseline_m;
  rig.Validate();
  return rig;
}

}  // namespace qs
