#include "core/io/calibration.h"

#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/geometry/rotation.h"
#include "core/io/calibration_detail.h"

namespace qs {

using calibration_detail::kRotationTol;
using calibration_detail::Num;
using calibration_detail::OneLine;
using calibration_detail::Require;

namespace {

constexpr double kMaxBaselineM = 10.0;
// Sanity bounds every calibration passes, whichever reader made it (calibration.h, Validate).
constexpr double kMaxFocalPx = 1e5;          // a 65536 px wide image at a 37 deg field of view
constexpr double kMaxAspect = 4.0;           // fx / fy (and fy / fx): pixels are not that unsquare
constexpr double kMaxDistortionCoeff = 100;  // |k1 k2 p1 p2 k3|, |fisheye k1..k4|
constexpr double kMinHorizontal = 0.9;       // |T.x| / |T|: the baseline within ~26 deg of x_Cr

std::string VectorText(const Eigen::Vector3d& v) {
  return "(" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + ")";
}

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

CalibrationError::CalibrationError(std::string source, std::string field, std::string message)
    : InputError([&] {
        std::string s;
        if (!source.empty()) s += source + ": ";
        if (!field.empty()) s += field + ": ";
        return OneLine(s + message);
      }()),
      source_(std::move(source)),
      field_(std::move(field)),
      message_(std::move(message)) {}

const char* DistortionModelName(DistortionModel model) {
  return model == DistortionModel::kEquidistant ? "equidistant" : "plumb_bob";
}

Eigen::Matrix4d DisparityToDepthMatrix(const Eigen::Matrix<double, 3, 4>& P1,
                                       const Eigen::Matrix<double, 3, 4>& P2) {
  // cv::stereoRectify: t is the rectified right camera's translation, P2(idx, 3) = f t[idx].
  const Eigen::Matrix3d K = P1.leftCols<3>();
  const Eigen::Vector3d t = K.inverse() * (P2.col(3) - P1.col(3));
  const int idx = std::abs(t.x()) >= std::abs(t.y()) ? 0 : 1;
  const double cx1 = P1(0, 2), cy1 = P1(1, 2), cx2 = P2(0, 2), cy2 = P2(1, 2);
  Eigen::Matrix4d Q;
  Q << 1, 0, 0, -cx1,     //
      0, 1, 0, -cy1,      //
      0, 0, 0, P1(0, 0),  //
      0, 0, -1.0 / t(idx), (idx == 0 ? cx1 - cx2 : cy1 - cy2) / t(idx);
  return Q;
}

RigidTransform StereoCalibration::X_CrCl() const {
  return RigidTransform(FitToRotation(R_CrCl), p_CrCl);
}

void StereoCalibration::Validate() const {
  const bool left_sized = left.width_px > 0 || left.height_px > 0;
  const bool right_sized = right.width_px > 0 || right.height_px > 0;
  if (left_sized || right_sized) {
    Require(left.width_px == right.width_px && left.height_px == right.height_px, "right.width_px",
            "the image size of the left camera, " + SizeText(left.width_px, left.height_px) +
                ", got " + SizeText(right.width_px, right.height_px));
    left.Validate("left.");
    right.Validate("right.");
  } else {
    for (const auto* cam : {&left, &right}) {
      const std::string p = cam == &left ? "left." : "right.";
      Require(std::isfinite(cam->fx_px) && cam->fx_px > 0, p + "fx_px",
              "a finite focal length > 0 px");
      Require(std::isfinite(cam->fy_px) && cam->fy_px > 0, p + "fy_px",
              "a finite focal length > 0 px");
      Require(std::isfinite(cam->cx_px), p + "cx_px", "a finite principal point");
      Require(std::isfinite(cam->cy_px), p + "cy_px", "a finite principal point");
      const Distortion& d = cam->distortion;
      Require(std::isfinite(d.k1) && std::isfinite(d.k2) && std::isfinite(d.p1) &&
                  std::isfinite(d.p2) && std::isfinite(d.k3),
              p + "distortion", "finite coefficients k1 k2 p1 p2 k3");
    }
  }
  for (const auto* cam : {&left, &right}) {
    const std::string p = cam == &left ? "left." : "right.";
    Require(cam->fx_px <= kMaxFocalPx, p + "fx_px",
            "a focal length of at most 1e5 px, got " + Num(cam->fx_px));
    Require(cam->fy_px <= kMaxFocalPx, p + "fy_px",
            "a focal length of at most 1e5 px, got " + Num(cam->fy_px));
    Require(cam->fx_px <= kMaxAspect * cam->fy_px && cam->fy_px <= kMaxAspect * cam->fx_px,
            p + "fy_px",
            "fx / fy between 1/4 and 4, got fx " + Num(cam->fx_px) + ", fy " + Num(cam->fy_px));
    const Distortion& d = cam->distortion;
    for (double k : {d.k1, d.k2, d.p1, d.p2, d.k3}) {
      Require(std::abs(k) <= kMaxDistortionCoeff, p + "distortion",
              "coefficients k1 k2 p1 p2 k3 of magnitude at most 100, got " + Num(k));
    }
  }
  if (distortion_model == DistortionModel::kEquidistant) {
    Require(left.distortion.IsZero(), "left.distortion",
            "zero plumb-bob coefficients for a fisheye (equidistant) rig: its k1..k4 are in "
            "left_fisheye");
    Require(right.distortion.IsZero(), "right.distortion",
            "zero plumb-bob coefficients for a fisheye (equidistant) rig: its k1..k4 are in "
            "right_fisheye");
  }
  for (const auto* f : {&left_fisheye, &right_fisheye}) {
    Require(std::isfinite(f->k1) && std::isfinite(f->k2) && std::isfinite(f->k3) &&
                std::isfinite(f->k4),
            f == &left_fisheye ? "left_fisheye" : "right_fisheye",
            "finite coefficients k1 k2 k3 k4");
    for (double k : {f->k1, f->k2, f->k3, f->k4}) {
      Require(std::abs(k) <= kMaxDistortionCoeff,
              f == &left_fisheye ? "left_fisheye" : "right_fisheye",
              "coefficients k1 k2 k3 k4 of magnitude at most 100, got " + Num(k));
    }
  }
  Require(R_CrCl.allFinite() && IsRotation(R_CrCl, kRotationTol), "R_CrCl",
          "a rotation matrix (orthonormal, det +1, to 1e-5)");
  Require(p_CrCl.allFinite() && p_CrCl.norm() > 0 && p_CrCl.norm() <= kMaxBaselineM, "p_CrCl",
          "a translation with |T| in (0, 10] m (a larger one is most likely in millimetres), got "
          "|T| = " +
              Num(p_CrCl.norm()));
  // The rig's geometry: quadsight's stereo estimators take the cameras side by side, the right
  // one on the right (x_Cl): then Cl sits at -b along x_Cr and T = p_CrCl points along -x.
  Require(std::abs(p_CrCl.x()) >= kMinHorizontal * p_CrCl.norm(), "p_CrCl",
          "a horizontal rig (T along x, within 26 deg), got T = " + VectorText(p_CrCl) +
              " m, a vertical or front-to-back rig: mount the cameras side by side and "
              "recalibrate");
  Require(p_CrCl.x() < 0, "p_CrCl",
          "the right camera on the right of the left one (T.x < 0), got T = " +
              VectorText(p_CrCl) +
              " m: left and right are swapped; swap the leftNN/rightNN images (or the two "
              "cameras) and recalibrate");
  if (rectification) {
    const StereoRectification& r = *rectification;
    Require(r.R1.allFinite() && IsRotation(r.R1, kRotationTol), "rectification.R1",
            "a rotation matrix (orthonormal, det +1, to 1e-5)");
    Require(r.R2.allFinite() && IsRotation(r.R2, kRotationTol), "rectification.R2",
            "a rotation matrix (orthonormal, det +1, to 1e-5)");
    for (const auto* P : {&r.P1, &r.P2}) {
      const std::string name = P == &r.P1 ? "rectification.P1" : "rectification.P2";
      Require(P->allFinite() && (*P)(0, 0) > 0 && (*P)(1, 1) > 0 && (*P)(2, 2) > 0, name,
              "a finite projection matrix with focal lengths > 0");
    }
    Require(r.Q.allFinite(), "rectification.Q", "finite numbers");
    const Eigen::Vector3d t = r.P1.leftCols<3>().inverse() * (r.P2.col(3) - r.P1.col(3));
    Require(
        std::abs(t.norm() - baseline_m()) <= 1e-3 * baseline_m(), "rectification.P2",
        "the baseline of T (" + Num(baseline_m()) + " m) to 0.1 %, got " + Num(t.norm()) + " m");
  }
  if (rms_reprojection_error_px) {
    Require(std::isfinite(*rms_reprojection_error_px) && *rms_reprojection_error_px >= 0,
            "rms_reprojection_error_px", "a finite RMS error >= 0 px");
  }
  uncertainty.Validate("uncertainty.");
}

}  // namespace qs
