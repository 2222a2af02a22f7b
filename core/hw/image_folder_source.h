// ImageFolderSource: still image pairs played in a loop as a live stereo source (issue 17,
// "images:DIR"): an operator photographs their own landmark and floor and tunes the HSV
// thresholds on them in the GUI. The pairs are:
//   - the rows of a list: DIR itself when it is a .csv file, else DIR/pairs.csv, else the one
//     .csv file in DIR; columns left,right as `quadsight-cli height --list` reads them (paths
//     relative to the list's folder; other columns ignored);
//   - otherwise every leftNN.EXT with a rightNN.EXT beside it (as in OpenCV's stereo sample
//     folder), in name order.
// Every image is read (grey ones converted to BGR) and, with a calibration, rectified once at
// construction (camera_calibration.h). A JPEG file's quality (read from its bytes,
// core/io/jpeg_quality.h) goes with its pairs (FramePair::left_jpeg_quality; 0 for other formats). Next() returns the pairs in a loop, rate_hz of them per
// second of the source's clock (t_ns = k / rate_hz, both cameras' times equal); never ends.
// Attitude: as CameraPairSource (none unless a fixed one is given).
//
// Threads: one thread at a time. Throws std::invalid_argument at construction, one line naming
// the folder, list row or file: no pairs, an unreadable image, images of different sizes, a
// calibration for another size.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/frames/frame_source.h"
#include "core/geometry/rigs.h"
#include "core/io/calibration.h"
#include "core/pipeline/devices.h"

namespace qs {

struct ImageFolderOptions {
  double rate_hz = 2.0;  // (0, 100]
  std::optional<StereoCalibration> calibration;
  std::string calibration_label;
  std::optional<Eigen::Vector3d> attitude_rpy_deg;
  StereoRig mount_rig;  // the rig the rectified camera and baseline are put in (the config's)
};

// The pairs of a folder or list as described above, as paths. Throws as the class does.
std::vector<std::pair<std::string, std::string>> FindImagePairs(const std::string& dir_or_list);

class ImageFolderSource : public FrameSource, public DeviceReporter, public RigFeedback {
 public:
  ImageFolderSource(const std::string& dir_or_list, ImageFolderOptions options);

  std::string name() const override { return "images:" + path_; }
  RigKind rig() const override { return RigKind::kStereo; }
  double frame_period_s() const override { return 1.0 / options_.rate_hz; }
  std::optional<FramePair> Next() override;
  std::vector<DeviceStatus> device_status() const override;

  std::size_t pair_count() const { return images_.size(); }
  const std::vector<std::pair<std::string, std::string>>& files() const { return files_; }
  const std::optional<StereoRig>& rectified_rig() const { return rectified_rig_; }
  std::optional<StereoRig> stereo_rig() const override { return rectified_rig_; }
  const StereoCalibrationUncertainty* stereo_uncertainty() const override {
    return rectified_rig_ && options_.calibration ? &options_.calibration->uncertainty : nullptr;
  }
  void OnSnapshot(const PipelineSnapshot& snapshot) override;  // as CameraPairSource

 private:
  std::string path_;
  ImageFolderOptions options_;
  std::vector<std::pair<std::string, std::string>> files_;
  std::vector<std::pair<cv::Mat, cv::Mat>> images_;  // rectified when calibrated
  std::vector<std::pair<int, int>> jpeg_quality_;    // each file's (0: not a JPEG)
  std::optional<StereoRig> rectified_rig_;
  std::string calibration_note_, rig_error_;
  std::int64_t served_ = 0;
};

}  // namespace qs
