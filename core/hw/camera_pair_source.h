// CameraPairSource: a stereo pair of free-running cameras as a FrameSource (issue 17): two V4L2
// webcams, two recorded videos, or the two halves of a side-by-side video (the Camera
// implementations of camera.h). The kinds "cameras", "videos" and "video" of the source registry
// make it (hw_sources.h).
//
// Two ways of reading:
//   live (webcams; videos with live=1)  one CameraReader thread per camera keeps its newest
//        frame (camera_reader.h). Next() pairs what arrived and blocks until a pair forms, at
//        most timeout_s; then it throws FrameTimeout saying why (a camera lost, or no pair), and
//        the stream goes on: a lost camera is reopened every second and frames resume when it
//        is back. pacing_period_s() is 0 (the cameras pace the loop).
//   in order (files)  Next() reads the two files in time order on the caller's thread, nothing
//        is dropped, and the result is deterministic; pacing_period_s() is the time from the
//        pair returned to the next one (the files' own times). The shorter file ends the stream
//        (Next() returns nullopt).
// Pairing: PairMatcher (pair_matcher.h), nearest timestamps, pairs whose skew exceeds max_skew_ms
// (default half the frame period) rejected and counted. A pair's t_ns is the left exposure,
// t_left_ns/t_right_ns each camera's.
// Rectification: with a calibration (core/io/calibration.h) both images are undistorted and
// rectified (StereoRectifier); a calibration without R1 R2 P1 P2 is rectified here (alpha 0),
// one without an image size is taken for the cameras' size (the status says so). The maps are
// built at construction for the size the cameras report when open (a file), else the size asked
// of them (expected_size), else the calibration's; a calibration for another image size is
// refused there naming both sizes, and a camera that then delivers another size makes Next()
// throw std::runtime_error naming both. The pipeline estimates with the rectified camera:
// stereo_rig() (FrameSource), which the station runner uses; the source checks every snapshot
// it gets back (RigFeedback) and shows a mismatch in its status.
// Without a calibration the images pass as they are, and the status says so.
// MJPG bytes: a camera's undecoded bytes go to FramePair::left_jpeg/right_jpeg only when the
// pair is not rectified (rectified images are other pixels than the bytes); the quality they were
// compressed at goes to FramePair::left_jpeg_quality/right_jpeg_quality either way (read from the
// bytes, core/io/jpeg_quality.h; 0 for a camera that delivered decoded frames).
// Attitude: none (valid = false: the estimators assume level and say so) unless a fixed mount
// attitude is given (roll, pitch, yaw in deg, Z-Y-X; valid = true, zero sigma).
//
// Threads: Next(), device_status() and SetControl() on one thread (the runner's); the readers
// are joined by the destructor.
// Throws: the constructor std::runtime_error when a camera cannot be opened (one line, the
// camera's message: no such device, the USB bus full, ...) and std::invalid_argument for a bad
// calibration or option; Next() as FrameSource says.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/frames/frame_source.h"
#include "core/geometry/rigs.h"
#include "core/hw/camera.h"
#include "core/hw/camera_reader.h"
#include "core/hw/pair_matcher.h"
#include "core/io/calibration.h"
#include "core/io/rectification.h"
#include "core/pipeline/devices.h"

namespace qs {

struct CameraPairOptions {
  std::string name;  // the source's name ("cameras:/dev/video0,/dev/video2")
  bool live = true;  // reader threads (see above); false: read the files in time order
  std::optional<StereoCalibration> calibration;
  std::string calibration_label;  // the file(s), for the status
  double max_skew_ms = 0.0;       // 0: half the nominal frame period
  double timeout_s = 1.0;         // live: Next() waits this long before FrameTimeout
  double retry_s = 1.0;           // live: a lost camera is reopened this often
  std::optional<Eigen::Vector3d> attitude_rpy_deg;  // a fixed mount's roll, pitch, yaw
  double default_fps = 30.0;                        // when the cameras do not say
  cv::Size expected_size;  // what the cameras were asked for (0x0: unknown)
  // The rig the rectified camera and baseline are put in (its mount X_BS): the config's.
  StereoRig mount_rig;
};

class CameraPairSource : public FrameSource, public DeviceReporter, public RigFeedback {
 public:
  CameraPairSource(std::unique_ptr<Camera> left, std::unique_ptr<Camera> right,
                   CameraPairOptions options);
  ~CameraPairSource() override;

  std::string name() const override { return options_.name; }
  RigKind rig() const override { return RigKind::kStereo; }
  double frame_period_s() const override { return 1.0 / fps_; }
  double pacing_period_s() const override;
  std::optional<FramePair> Next() override;

  std::vector<DeviceStatus> device_status() const override;
  // A control of one camera ("left", "right" or its status name): "" when queued for its reader,
  // which applies it between reads; a control the camera refuses shows in its last_error.
  std::string SetControl(const std::string& device, const std::string& control,
                         double value) override;

  // The rectified camera and baseline in mount_rig; nullopt without a calibration.
  const std::optional<StereoRig>& rectified_rig() const { return rectified_rig_; }
  // The rectified rig (mount_rig with the rectified camera and baseline); nullopt uncalibrated.
  std::optional<StereoRig> stereo_rig() const override { return rectified_rig_; }
  const StereoCalibrationUncertainty* stereo_uncertainty() const override {
    return rectified_rig_ && options_.calibration ? &options_.calibration->uncertainty : nullptr;
  }
  // Checks that the pipeline estimated with rectified_rig() (CheckPipelineRig); a mismatch is
  // the pair's last_error in device_status().
  void OnSnapshot(const PipelineSnapshot& snapshot) override;
  const PairMatcher& matcher() const { return matcher_; }
  // steady_clock ns at which the later frame of the last pair left its camera reader (live) or
  // was read (in order): the start of the live-latency benchmark.
  std::int64_t last_handoff_ns() const { return last_handoff_ns_; }

 private:
  struct Side {
    std::unique_ptr<Camera> camera;                           // in order
    std::unique_ptr<CameraReader> reader;                     // live
    std::deque<std::pair<std::int64_t, CameraFrame>> frames;  // waiting in the matcher, by id
    std::int64_t next_id = 0, reads = 0;
    std::optional<std::int64_t> last_t_ns;
    bool ended = false;
    std::string name;
  };
  void Add(Side* side, bool left, CameraFrame frame);
  void Trim();                          // frees the frames the matcher let go
  std::optional<FramePair> Produce();   // in order
  std::optional<FramePair> TakePair();  // from the matcher, rectified
  void PrepareRectifier(cv::Size size);
  std::string WaitReason() const;

  CameraPairOptions options_;
  double fps_ = 30.0;
  PairMatcher matcher_;
  FrameSignal signal_;
  Side left_, right_;
  std::unique_ptr<StereoRectifier> rectifier_;
  std::optional<StereoRig> rectified_rig_;
  std::string calibration_note_, rig_error_;
  bool rectifier_ready_ = false;
  std::optional<FramePair> ahead_;  // in order: the next pair, read ahead for the pacing
  double pacing_s_ = 0.0;
  bool finished_ = false, started_ = false;
  std::int64_t pairs_ = 0, last_handoff_ns_ = 0, next_handoff_ns_ = 0;
  double last_skew_ms_ = 0.0, max_skew_seen_ms_ = 0.0;
  std::deque<std::int64_t> recent_t_ns_;
};

// Roll, pitch, yaw (deg, Z-Y-X) of a fixed mount as the attitude sample of every pair.
AttitudeSample FixedAttitude(const Eigen::Vector3d& rpy_deg);

}  // namespace qs
