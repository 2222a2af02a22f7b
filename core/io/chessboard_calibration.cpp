#include "core/io/chessboard_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <initializer_list>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/io/calibration_detail.h"
#include "core/io/rectification.h"

namespace qs {

using calibration_detail::FromMat;
using calibration_detail::IntrinsicsFrom;
using calibration_detail::KMat;
using calibration_detail::Num;
using calibration_detail::PlumbBobMat;
using calibration_detail::Require;
using calibration_detail::ToMat;

namespace {

cv::Mat ToGrey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

bool FindCorners(const cv::Mat& grey, cv::Size board, std::vector<cv::Point2f>* corners) {
  if (!cv::findChessboardCorners(grey, board, *corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return false;
  }
  // Half-window a quarter of the smallest corner spacing: the window then never reaches a
  // neighbouring corner, which would pull the refined position towards it.
  double spacing = std::numeric_limits<double>::infinity();
  for (int y = 0; y < board.height; ++y) {
    for (int x = 0; x < board.width; ++x) {
      const cv::Point2f& p = (*corners)[static_cast<std::size_t>(y * board.width + x)];
      if (x + 1 < board.width)
        spacing = std::min(spacing,
                           static_cast<double>(cv::norm(
                               p - (*corners)[static_cast<std::size_t>(y * board.width + x + 1)])));
      if (y + 1 < board.height)
        spacing = std::min(
            spacing, static_cast<double>(cv::norm(
                         p - (*corners)[static_cast<std::size_t>((y + 1) * board.width + x)])));
    }
  }
  const int half = std::max(2, static_cast<int>(std::ceil(0.25 * spacing)));
  cv::cornerSubPix(grey, *corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
  return true;
}

}  // namespace

StereoCalibrationResult CalibrateStereoFromChessboards(
    const std::vector<std::pair<cv::Mat, cv::Mat>>& pairs, cv::Size inner_corners,
    double square_m) {
  Require(!pairs.empty(), "pairs", "at least one image pair");
  // cv::findChessboardCorners asserts on a pattern of 2 or fewer corners a side.
  Require(inner_corners.width >= kMinBoardCorners && inner_corners.height >= kMinBoardCorners &&
              inner_corners.width <= 1000 && inner_corners.height <= 1000,
          "inner_corners",
          "from 3x3 to 1000x1000 inner corners (OpenCV finds no smaller board), got " + std::to_string(inner_corners.width) + "x" +
              std::to_string(inner_corners.height));
  Require(std::isfinite(square_m) && square_m > 0, "square_m",
          "a square size > 0 m, got " + Num(square_m));
  const cv::Size size = pairs.front().first.size();
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    for (const cv::Mat* image : {&pairs[i].first, &pairs[i].second}) {
      const std::string field =
          "pairs[" + std::to_string(i) + "]." + (image == &pairs[i].first ? "left" : "right");
      Require(!image->empty() && image->depth() == CV_8U &&
                  (image->channels() == 1 || image->channels() == 3 || image->channels() == 4),
              field, "an 8-bit grey or BGR image");
      Require(image->size() == size, field,
              "the size of the first image, " + std::to_string(size.width) + "x" +
                  std::to_string(size.height) + ", got " + std::to_string(image->cols) + "x" +
                  std::to_string(image->rows));
    }
  }

  std::vector<cv::Point3f> board;
  for (int y = 0; y < inner_corners.height; ++y)
    for (int x = 0; x < inner_corners.width; ++x)
      board.emplace_back(static_cast<float>(x * square_m), static_cast<float>(y * square_m), 0.0f);

  StereoCalibrationResult result;
  result.pair_used.assign(pairs.size(), false);
  result.duplicate_of.assign(pairs.size(), -1);
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> left_points, right_points;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    std::vector<cv::Point2f> l, r;
    if (!FindCorners(ToGrey(pairs[i].first), inner_corners, &l)) continue;
    if (!FindCorners(ToGrey(pairs[i].second), inner_corners, &r)) continue;
    // The board's corner order is ambiguous up to a half turn; both views of one pair must agree.
    if ((l.back() - l.front()).dot(r.back() - r.front()) < 0) std::reverse(r.begin(), r.end());
    // A view whose corners (left and right) all lie within kDuplicateViewPx of an earlier view's
    // adds no information but its weight: counted once.
    int same_as = -1;
    for (std::size_t j = 0; j < i && same_as < 0; ++j) {
      if (!result.pair_used[j]) continue;
      const std::size_t k = static_cast<std::size_t>(
          std::count(result.pair_used.begin(), result.pair_used.begin() + static_cast<long>(j), true));
      double worst = 0.0;
      for (std::size_t c = 0; c < l.size(); ++c) {
        worst = std::max(worst, static_cast<double>(cv::norm(l[c] - left_points[k][c])));
        worst = std::max(worst, static_cast<double>(cv::norm(r[c] - right_points[k][c])));
      }
      if (worst <= kDuplicateViewPx) same_as = static_cast<int>(j);
    }
    if (same_as >= 0) {
      result.duplicate_of[i] = same_as;
      ++result.duplicates;
      continue;
    }
    object_points.push_back(board);
    left_points.push_back(std::move(l));
    right_points.push_back(std::move(r));
    result.pair_used[i] = true;
  }
  result.pairs_used = static_cast<int>(object_points.size());
  Require(result.pairs_used >= kMinDistinctViews, "pairs",
          "at least " + std::to_string(kMinDistinctViews) +
              " distinct pairs in which both images show the whole " +
              std::to_string(inner_corners.width) + "x" + std::to_string(inner_corners.height) +
              " board, got " + std::to_string(result.pairs_used) + " of " +
              std::to_string(pairs.size()) +
              (result.duplicates > 0
                   ? " (" + std::to_string(result.duplicates) +
                         " more repeat an earlier view: move the board between views)"
                   : std::string()));

  cv::Mat K1, D1, K2, D2, R, T, E, F;
  std::vector<cv::Mat> rvecs, tvecs;
  result.left_rms_px = cv::calibrateCamera(object_points, left_points, size, K1, D1, rvecs, tvecs);
  result.right_rms_px =
      cv::calibrateCamera(object_points, right_points, size, K2, D2, rvecs, tvecs);
  result.rms_reprojection_error_px = cv::stereoCalibrate(
      object_points, left_points, right_points, K1, D1, K2, D2, size, R, T, E, F,
      cv::CALIB_FIX_INTRINSIC,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-6));

  StereoCalibration& c = result.calibration;
  c.left = IntrinsicsFrom(FromMat<3, 3>(K1), size.width, size.height);
  c.right = IntrinsicsFrom(FromMat<3, 3>(K2), size.width, size.height);
  auto distortion = [](const cv::Mat& D) {
    cv::Mat d;
    D.convertTo(d, CV_64F);
    return Distortion{d.at<double>(0), d.at<double>(1), d.at<double>(2), d.at<double>(3),
                      d.at<double>(4)};
  };
  c.left.distortion = distortion(D1);
  c.right.distortion = distortion(D2);
  c.distortion_model = DistortionModel::kPlumbBob;
  c.R_CrCl = FromMat<3, 3>(R);
  c.p_CrCl = FromMat<3, 1>(T);
  c.rms_reprojection_error_px = result.rms_reprojection_error_px;
  try {
    c.rectification = ComputeStereoRectification(c, 0.0);
  } catch (const std::invalid_argument& e) {
    // A rig the sanity gate refuses after a poor fit is most likely no rig at all (left and
    // right images of different moments): say so first, with the number.
    if (result.rms_reprojection_error_px > kMaxCalibrationRmsPx) {
      throw std::invalid_argument(
          "pairs: expected left and right images of one moment each, got a stereo rms "
          "reprojection error of " +
          Num(std::round(result.rms_reprojection_error_px * 1000) / 1000) + " px (at most " +
          Num(kMaxCalibrationRmsPx) + " px expected) and " + e.what());
    }
    throw;
  }

  const StereoRectification& rect = *c.rectification;
  const cv::Mat R1 = ToMat<3, 3>(rect.R1), R2 = ToMat<3, 3>(rect.R2);
  const cv::Mat P1 = ToMat<3, 4>(rect.P1), P2 = ToMat<3, 4>(rect.P2);
  const cv::Mat k1 = KMat(c.left), k2 = KMat(c.right);
  const cv::Mat d1 = PlumbBobMat(c.left.distortion), d2 = PlumbBobMat(c.right.distortion);
  double sum = 0.0, worst = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < left_points.size(); ++i) {
    std::vector<cv::Point2f> ul, ur;
    cv::undistortPoints(left_points[i], ul, k1, d1, R1, P1);
    cv::undistortPoints(right_points[i], ur, k2, d2, R2, P2);
    for (std::size_t j = 0; j < ul.size(); ++j) {
      const double e = std::abs(static_cast<double>(ul[j].y) - static_cast<double>(ur[j].y));
      sum += e;
      worst = std::max(worst, e);
      ++count;
    }
  }
  result.epipolar_error_mean_px = sum / static_cast<double>(count);
  result.epipolar_error_max_px = worst;
  c.Validate();
  result.board_points = board;
  result.left_corners = std::move(left_points);
  result.right_corners = std::move(right_points);
  result.image_size = size;
  return result;
}

CalibrationBootstrap BootstrapStereoCalibration(const StereoCalibrationResult& result,
                                                const CalibrationBootstrapOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Require(!result.board_points.empty() && result.left_corners.size() == result.right_corners.size() &&
              static_cast<int>(result.left_corners.size()) >= kMinDistinctViews && result.calibration.rectification,
          "result", "a chessboard calibration with its views (CalibrateStereoFromChessboards)");
  Require(options.rounds >= 2 && options.rounds <= 100000, "rounds",
          "from 2 to 100000 bootstrap rounds, got " + std::to_string(options.rounds));
  const StereoCalibration& c = result.calibration;
  const std::size_t n = result.left_corners.size();
  const cv::Mat K1 = KMat(c.left), K2 = KMat(c.right);
  const cv::Mat D1 = PlumbBobMat(c.left.distortion), D2 = PlumbBobMat(c.right.distortion);
  const Eigen::Matrix3d R0 = c.R_CrCl, R2 = c.rectification->R2;
  std::mt19937_64 rng(options.seed);
  // Samples per round: focal, baseline, 4 principal-point coordinates, 3 rotation components.
  std::vector<Eigen::Matrix<double, 9, 1>> samples;
  std::vector<double> disparity_offsets;
  CalibrationBootstrap out;
  for (int round = 0; round < options.rounds; ++round) {
    std::vector<std::size_t> pick(n);
    for (int attempt = 0; attempt < 100; ++attempt) {
      for (std::size_t& k : pick) k = static_cast<std::size_t>(rng() % n);
      std::vector<std::size_t> distinct = pick;
      std::sort(distinct.begin(), distinct.end());
      if (std::unique(distinct.begin(), distinct.end()) - distinct.begin() >= kMinDistinctViews) break;
    }
    std::vector<std::vector<cv::Point3f>> object(n, result.board_points);
    std::vector<std::vector<cv::Point2f>> l(n), r(n);
    for (std::size_t i = 0; i < n; ++i) {
      l[i] = result.left_corners[pick[i]];
      r[i] = result.right_corners[pick[i]];
    }
    cv::Mat k1 = K1.clone(), k2 = K2.clone(), d1 = D1.clone(), d2 = D2.clone(), R, T, E, F;
    cv::Mat R1b, R2b, P1b, P2b, Qb;
    try {
      cv::stereoCalibrate(object, l, r, k1, d1, k2, d2, result.image_size, R, T, E, F, cv::CALIB_USE_INTRINSIC_GUESS,
                          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-6));
      cv::stereoRectify(k1, d1, k2, d2, result.image_size, R, T, R1b, R2b, P1b, P2b, Qb, cv::CALIB_ZERO_DISPARITY, 0.0);
    } catch (const cv::Exception&) {
      ++out.failed_rounds;
      continue;
    }
    const Eigen::Matrix3d Rb = FromMat<3, 3>(R);
    const Eigen::Vector3d Tb = FromMat<3, 1>(T);
    const Eigen::Matrix3d K1b = FromMat<3, 3>(k1), K2b = FromMat<3, 3>(k2);
    cv::Mat rv;
    cv::Rodrigues(ToMat<3, 3>(Eigen::Matrix3d(Rb * R0.transpose())), rv);
    const Eigen::Vector3d rot_S = R2 * FromMat<3, 1>(rv);
    // The disparity the sample's cameras see at infinity on the nominal rectified axis: the
    // direction z of the rectified frame, through the nominal lens of each camera, read back
    // through the sample's lens and extrinsics.
    auto x_of = [&](const cv::Mat& K, const cv::Mat& D, const Eigen::Matrix3d& R_rect_C, const cv::Mat& Kb,
                    const cv::Mat& Db, const Eigen::Matrix3d& R_rect_Cb) {
      const Eigen::Vector3d z_C = R_rect_C.transpose() * Eigen::Vector3d::UnitZ();
      std::vector<cv::Point3d> p{cv::Point3d(z_C.x(), z_C.y(), z_C.z())};
      std::vector<cv::Point2d> raw, und;
      cv::projectPoints(p, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, raw);
      cv::undistortPoints(raw, und, Kb, Db);
      const Eigen::Vector3d ray = R_rect_Cb * Eigen::Vector3d(und[0].x, und[0].y, 1.0);
      return ray.x() / ray.z();
    };
    const Eigen::Matrix3d R1n = c.rectification->R1;
    const double offset_px =
        c.rectification->P1(0, 0) * (x_of(K1, D1, R1n, k1, d1, R1n) - x_of(K2, D2, R2, k2, d2, R1n * Rb.transpose()));
    disparity_offsets.push_back(offset_px);
    Eigen::Matrix<double, 9, 1> v;
    // The focal length: the cameras' own (the four of K1, K2 averaged), which maps the rectified
    // pixels to rays; P1(0,0) is not it: alpha 0 scales P1 with the distortion to crop the frame.
    v << 0.25 * (K1b(0, 0) + K1b(1, 1) + K2b(0, 0) + K2b(1, 1)), Tb.norm(), K1b(0, 2), K1b(1, 2), K2b(0, 2), K2b(1, 2), rot_S;
    if (!v.allFinite() || !std::isfinite(offset_px)) {
      ++out.failed_rounds;
      disparity_offsets.pop_back();
      continue;
    }
    samples.push_back(v);
  }
  out.rounds = static_cast<int>(samples.size());
  Require(out.rounds >= 2, "rounds",
          "at least 2 bootstrap rounds that calibrate, got " + std::to_string(out.rounds) + " of " +
              std::to_string(options.rounds));
  Eigen::Matrix<double, 9, 1> mean = Eigen::Matrix<double, 9, 1>::Zero(), var = mean;
  for (const auto& v : samples) mean += v;
  mean /= static_cast<double>(samples.size());
  for (const auto& v : samples) var += (v - mean).cwiseAbs2();
  var /= static_cast<double>(samples.size() - 1);
  const Eigen::Matrix<double, 9, 1> sd = var.cwiseSqrt();
  StereoCalibrationUncertainty& u = out.uncertainty;
  u.focal_rel = sd[0] / mean[0];
  u.baseline_rel = sd[1] / mean[1];
  u.principal_px = std::sqrt(var.segment<4>(2).sum() / 4.0);
  u.rotation_rad = sd.segment<3>(6);
  double m = 0, m2 = 0;
  for (double d : disparity_offsets) m += d / static_cast<double>(disparity_offsets.size());
  for (double d : disparity_offsets) m2 += (d - m) * (d - m) / static_cast<double>(disparity_offsets.size() - 1);
  out.disparity_offset_px = std::sqrt(m2);
  // About y_S the residual rotation after rectification is the disparity offset at infinity over
  // f: the raw extrinsic rotation about y (sd[7]) trades against the cameras' cx in the fit, and
  // the rectified pair is left only with what the two leave together (0.16 px on OpenCV's 13
  // pairs, where f sd[7] would say 0.83 px).
  u.rotation_rad.y() = out.disparity_offset_px / mean[0];
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

std::string CalibrationQualityProblem(const StereoCalibrationResult& r) {
  if (!(r.rms_reprojection_error_px <= kMaxCalibrationRmsPx)) {
    return "rms reprojection error " + Num(std::round(r.rms_reprojection_error_px * 1000) / 1000) +
           " px, expected at most " + Num(kMaxCalibrationRmsPx) +
           " px: the board size or square, or the pairing of left and right images, is wrong";
  }
  if (!(r.epipolar_error_max_px <= kMaxEpipolarErrorPx)) {
    return "rectified epipolar error up to " +
           Num(std::round(r.epipolar_error_max_px * 1000) / 1000) + " px, expected at most " +
           Num(kMaxEpipolarErrorPx) +
           " px: the left and right images of a pair were not taken at the same time, or the "
           "rig moved";
  }
  return "";
}

}  // namespace qs
