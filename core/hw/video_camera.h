// VideoCamera: a recorded video file as one Camera of a pair (camera.h): for the tests and for
// users who recorded their two cameras with another tool. Any file cv::VideoCapture reads (an
// MJPG .avi needs no FFmpeg: OpenCV's own reader). A side-by-side recording is two VideoCameras
// on the same file, one for each half (VideoHalf).
//
// Frame times (t_ns), in the file's own clock:
//   - from a times file when one is given: one line per frame, in order; a number with a '.' or
//     an exponent is seconds ("12.0333"), an integer is nanoseconds ("12033300000"); blank lines
//     and lines starting with '#' are skipped; strictly increasing. The two files of a pair must
//     use one clock (e.g. both the capture host's monotonic clock);
//   - otherwise from CAP_PROP_POS_MSEC of each frame (the container's presentation time), or
//     frame index / nominal frame rate where the reader gives none that increases.
// Paced (PacedClock): Read sleeps until epoch_ns + (t - t_ref_ns) of steady_clock and returns
// that steady time as t_ns, so the file plays as a live camera at its own rate (the live-path
// benchmark and a rehearsal of the live source); Cancel() wakes it. It decodes the frame after
// the wait, as a webcam delivers a frame after its exposure, and so waits for the next idle.
//
// Errors: LoadFrameTimes throws std::invalid_argument "FILE:LINE: expected ..., got ...";
// Open returns why the file cannot be read; a times file shorter than the video is an error at
// Open (or at the frame that has no line, when the frame count is unknown).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/videoio.hpp>

#include "core/hw/camera.h"

namespace qs {

std::vector<std::int64_t> LoadFrameTimes(const std::string& path);

enum class VideoHalf { kWhole, kLeft, kRight };

struct PacedClock {
  std::int64_t epoch_ns = 0;  // steady_clock ns at which the frame at t_ref_ns is due
  std::int64_t t_ref_ns = 0;  // a time of the file's clock
};

class VideoCamera : public Camera {
 public:
  // times: empty for the file's own times. label: the name shown ("left.avi", "sbs.avi (left
  // half)").
  VideoCamera(std::string path, std::vector<std::int64_t> times, VideoHalf half = VideoHalf::kWhole,
              std::optional<PacedClock> paced = std::nullopt);
  ~VideoCamera() override;

  std::string name() const override;
  std::string Open() override;
  void Close() override;
  CameraRead Read(CameraFrame* frame, std::string* error) override;
  double fps() const override { return fps_; }
  cv::Size size() const override { return size_; }
  std::vector<std::pair<std::string, std::string>> details() const override;
  void Cancel() override;

  // The first frame's time in the file's clock (times file, else 0), for a PacedClock's t_ref.
  std::int64_t first_time_ns() const { return times_.empty() ? 0 : times_.front(); }

 private:
  std::string path_;
  std::vector<std::int64_t> times_;
  VideoHalf half_;
  std::optional<PacedClock> paced_;
  cv::VideoCapture capture_;
  double fps_ = 0.0;
  cv::Size size_;
  std::int64_t index_ = 0, last_t_ns_ = -1;
  std::mutex cancel_mutex_;
  std::condition_variable cancel_cv_;
  bool cancelled_ = false;
};

}  // namespace qs
