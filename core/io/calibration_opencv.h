// Stereo calibrations in OpenCV's FileStorage formats (YAML, XML or JSON, whatever
// cv::FileStorage reads): two loaders and a writer. Frames, units, the 0 x 0 "unknown" image size
// and how a lens model is decided from the coefficients: calibration.h.
//
// Keys: K1 D1 K2 D2 R T (M1 and M2 are accepted for K1 and K2, as OpenCV's stereo_calib sample
// writes them), optional R1 R2 P1 P2 Q (all five or none), optional image size (image_width and
// image_height, width and height, or image_size [w, h]), optional distortion_model, optional
// rms_reprojection_error_px (or rms), optional uncertainty (a mapping: focal_rel, baseline_rel,
// principal_px, rotation_x_rad, rotation_y_rad, rotation_z_rad, all six, standard deviations as
// in StereoCalibrationUncertainty; absent: unknown). Matrices as !!opencv-matrix or plain
// sequences. OpenCV's own readers (the stereo_calib sample) ignore the extra keys.
//
// Throws CalibrationError naming the file and the key; the writer also std::invalid_argument for
// an invalid calibration.
#pragma once

#include <string>

#include "core/io/calibration.h"

namespace qs {

// A file with intrinsics only (OpenCV's intrinsics.yml: M1 D1 M2 D2) is rejected: without R and T
// it is no stereo calibration. The sample writes R and T to a second file, extrinsics.yml; load
// the two together with the two-path overload.
StereoCalibration LoadOpenCvStereoCalibration(const std::string& path);
// The same from the file's bytes (parsed from memory, cv::FileStorage::MEMORY: the format comes
// from the content); path names it in errors. Every cv::Exception becomes a CalibrationError.
StereoCalibration ParseOpenCvStereoCalibration(const std::string& text, const std::string& path);
// Each key is looked up in intrinsics_path first, then in extrinsics_path.
StereoCalibration LoadOpenCvStereoCalibration(const std::string& intrinsics_path,
                                              const std::string& extrinsics_path);

// Writes the keys listed at the top (K1 D1 K2 D2 R T, the rectification and RMS when present,
// image_width and image_height when known, distortion_model always, uncertainty when known) in the format the extension
// names (.xml, .json, otherwise YAML), through a temporary file. Doubles keep all 17 digits, so
// loading gives back exactly the same numbers. Throws std::invalid_argument when calib is invalid
// and CalibrationError when the file cannot be written.
void SaveOpenCvStereoCalibration(const StereoCalibration& calib, const std::string& path);

}  // namespace qs
