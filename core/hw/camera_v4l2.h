// V4l2Camera: a USB webcam through OpenCV's V4L2 backend (cv::VideoCapture with cv::CAP_V4L2), as
// one Camera of a live pair (camera.h).
//
// Settings: size, frame rate and FOURCC (MJPG by default: two raw YUYV streams often exceed one
// USB 2 bus), exposure and gain where the camera offers them (what it refused is listed in
// details() under "refused"), CAP_PROP_BUFFERSIZE 1 (fewer stale frames where the driver honours
// it). With raw_mjpg the camera's MJPG bytes are kept (CAP_PROP_CONVERT_RGB false) and decoded
// here with cv::imdecode; a backend that decodes anyway is used as it is, and details() says so.
//
// Timestamps: CAP_PROP_POS_MSEC after a frame is the V4L2 buffer timestamp, CLOCK_MONOTONIC (for
// uvcvideo the start of the exposure), i.e. steady_clock. A value that is not within 2 s before
// the host's clock now (a driver with another clock) is replaced by the host's time of the read,
// and details() says "timestamps: host clock at read".
//
// Timeouts: OpenCV 4.6's V4L2 backend ignores CAP_PROP_OPEN_TIMEOUT_MSEC/READ_TIMEOUT_MSEC (they
// are FFmpeg's); it waits in select() for OPENCV_VIDEOIO_V4L_SELECT_TIMEOUT seconds, default 10.
// The first V4l2Camera sets that variable to 1 unless the user set it, before OpenCV first reads
// it, so an unplugged camera fails a read within about a second.
// Threads and errors: camera.h.
#pragma once

#include <optional>
#include <string>

#include <opencv2/videoio.hpp>

#include "core/hw/camera.h"

namespace qs {

struct V4l2Settings {
  int width_px = 640, height_px = 480;  // 0: the camera's default
  double fps = 30.0;                    // 0: the camera's default
  std::string fourcc = "MJPG";          // four characters: MJPG, YUYV, ...
  std::optional<double> exposure;       // CAP_PROP_EXPOSURE (driver units); sets manual exposure
  std::optional<double> gain;           // CAP_PROP_GAIN (driver units)
  std::optional<bool> auto_exposure;    // true: the camera's automatic exposure
  bool raw_mjpg = true;                 // keep the MJPG bytes (FramePair::left_jpeg) when MJPG
};

class V4l2Camera : public Camera {
 public:
  // device: an index ("0", opened as /dev/video0) or a path ("/dev/video0").
  V4l2Camera(std::string device, V4l2Settings settings);
  ~V4l2Camera() override;

  std::string name() const override { return device_; }
  std::string Open() override;
  void Close() override;
  CameraRead Read(CameraFrame* frame, std::string* error) override;
  double fps() const override { return fps_; }
  cv::Size size() const override { return size_; }
  std::vector<std::pair<std::string, std::string>> details() const override;
  std::string SetControl(const std::string& control, double value) override;

 private:
  std::string device_;
  V4l2Settings settings_;
  cv::VideoCapture capture_;
  double fps_ = 0.0;
  cv::Size size_;
  std::string fourcc_actual_;
  std::string refused_;
  bool raw_ = false, host_clock_ = false, first_ = true;
  long long corrupt_frames_ = 0;  // MJPG frames dropped because they did not decode strictly
};

}  // namespace qs
