// How well a rig's calibration is known: the standard deviations (1 sigma) of the errors a
// calibration leaves, which are fixed over a flight (they do not average away with more frames).
// They come from the calibration itself (`calibrate` bootstraps its views and writes them with
// the calibration, core/io) or from a documented realistic default (core/sim/realism.h).
//
// Frames and units: the stereo rotation is the right camera's residual rotation relative to the
// left after rectification, about the rectified rig axes x_S (along the baseline), y_S (down in
// the images) and z_S (the optical axes), in rad; the principal point in px; focal length and
// baseline as fractions (0.0026 = 0.26 %). All zero: unknown or perfect (no systematic term).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace qs {

struct StereoCalibrationUncertainty {
  double focal_rel = 0.0;      // of fx (= fy) of the rectified pair
  double baseline_rel = 0.0;   // of the baseline
  double principal_px = 0.0;   // of cx and cy (each)
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();  // relative rotation about x_S, y_S, z_S

  bool known() const {
    return focal_rel > 0.0 || baseline_rel > 0.0 || principal_px > 0.0 || rotation_rad.cwiseAbs().maxCoeff() > 0.0;
  }
  // Throws std::invalid_argument("<prefix>focal_rel: expected ...") for a negative, non-finite or
  // absurd (focal or baseline over 50 %, rotation over 0.2 rad, principal point over 1000 px) field.
  void Validate(const std::string& prefix = "") const {
    auto check = [&](const char* name, double v, double max) {
      if (!std::isfinite(v) || v < 0.0 || v > max) {
        throw std::invalid_argument(prefix + name + ": expected a standard deviation in [0, " + std::to_string(max) +
                                    "], got " + std::to_string(v));
      }
    };
    check("focal_rel", focal_rel, 0.5);
    check("baseline_rel", baseline_rel, 0.5);
    check("principal_px", principal_px, 1000.0);
    check("rotation_rad.x", rotation_rad.x(), 0.2);
    check("rotation_rad.y", rotation_rad.y(), 0.2);
    check("rotation_rad.z", rotation_rad.z(), 0.2);
  }
};

// The heads: the encoder offsets left after the vergence calibration, per joint (rad), in the
// order head 1 pan, head 1 tilt, head 2 pan, head 2 tilt.
struct HeadsCalibrationUncertainty {
  std::array<double, 4> encoder_offset_rad{0.0, 0.0, 0.0, 0.0};

  bool known() const {
    for (double v : encoder_offset_rad) {
      if (v > 0.0) return true;
    }
    return false;
  }
  void Validate(const std::string& prefix = "") const {
    for (double v : encoder_offset_rad) {
      if (!std::isfinite(v) || v < 0.0 || v > 0.2) {
        throw std::invalid_argument(prefix + "encoder_offset_rad: expected standard deviations in [0, 0.2] rad, got " +
                                    std::to_string(v));
      }
    }
  }
};

}  // namespace qs
