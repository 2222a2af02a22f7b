#include "core/hw/camera_v4l2.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/image_file.h"

namespace qs {
namespace {

std::string Number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

std::string FourccText(double code) {
  const int c = static_cast<int>(code);
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char ch = static_cast<char>((c >> (8 * i)) & 0xff);
    s += (ch >= 32 && ch < 127) ? ch : '?';
  }
  return s;
}

std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

bool AllDigits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

}  // namespace

std::string DescribeCameraFailure(const std::string& device, int errno_value,
                                  const std::string& opencv_text) {
  if (errno_value == ENOSPC || opencv_text.find("No space left on device") != std::string::npos) {
    return device +
           ": the USB bus is full (VIDIOC_STREAMON: No space left on device): the cameras on this "
           "bus need more "
           "bandwidth than it has. Use fourcc=MJPG, a lower size or fps, or plug the camera into "
           "another USB port "
           "on another root hub";
  }
  std::string why;
  if (errno_value == ENOENT) {
    why = "no such device";
  } else if (errno_value == EACCES || errno_value == EPERM) {
    why = "permission denied (add the user to the 'video' group)";
  } else if (errno_value == EBUSY) {
    why = "the device is busy (another program has it open)";
  } else if (errno_value == ENODEV || errno_value == ENXIO) {
    why = "the device is gone (unplugged)";
  } else if (errno_value != 0) {
    why = std::strerror(errno_value);
  }
  std::string line = device + ": ";
  if (!opencv_text.empty()) {
    line += opencv_text;
    if (!why.empty()) line += " (" + why + ")";
  } else {
    line += why.empty() ? "cannot open the camera" : why;
  }
  return line;
}

V4l2Camera::V4l2Camera(std::string device, V4l2Settings settings)
    : device_(AllDigits(device) ? "/dev/video" + device : std::move(device)),
      settings_(std::move(settings)) {
  static std::once_flag once;
  // OpenCV reads this once, at the first select() of any V4L2 capture (see the header).
  std::call_once(once, [] { setenv("OPENCV_VIDEOIO_V4L_SELECT_TIMEOUT", "1", 0); });
}

V4l2Camera::~V4l2Camera() {
  Close();
}

std::string V4l2Camera::Open() {
  Close();
  first_ = true;
  refused_.clear();
  std::error_code ec;
  if (!std::filesystem::exists(device_, ec)) return DescribeCameraFailure(device_, ENOENT, "");
  errno = 0;
  bool opened = false;
  std::string text;
  try {
    opened = capture_.open(device_, cv::CAP_V4L2);
  } catch (const cv::Exception& e) {
    text = e.what();
  }
  const int err = errno;
  if (!opened || !capture_.isOpened()) {
    capture_.release();
    return DescribeCameraFailure(device_, err,
                                 text.empty() ? "cannot open as a V4L2 capture device" : text);
  }
  auto set = [&](int prop, double value, const std::string& what) {
    if (!capture_.set(prop, value)) refused_ += (refused_.empty() ? "" : ", ") + what;
  };
  const std::string& f = settings_.fourcc;
  if (f.size() == 4)
    set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]), "fourcc=" + f);
  if (settings_.width_px > 0)
    set(cv::CAP_PROP_FRAME_WIDTH, settings_.width_px,
        "width=" + std::to_string(settings_.width_px));
  if (settings_.height_px > 0)
    set(cv::CAP_PROP_FRAME_HEIGHT, settings_.height_px,
        "height=" + std::to_string(settings_.height_px));
  if (settings_.fps > 0) set(cv::CAP_PROP_FPS, settings_.fps, "fps=" + Number(settings_.fps));
  set(cv::CAP_PROP_BUFFERSIZE, 1, "buffersize=1");
  if (settings_.auto_exposure) {
    // V4L2_CID_EXPOSURE_AUTO: 1 manual, 3 aperture priority (automatic).
    set(cv::CAP_PROP_AUTO_EXPOSURE, *settings_.auto_exposure ? 3 : 1,
        std::string("auto_exposure=") + (*settings_.auto_exposure ? "1" : "0"));
  }
  if (settings_.exposure) {
    if (!settings_.auto_exposure) set(cv::CAP_PROP_AUTO_EXPOSURE, 1, "auto_exposure=0");
    set(cv::CAP_PROP_EXPOSURE, *settings_.exposure, "exposure=" + Number(*settings_.exposure));
  }
  if (settings_.gain) set(cv::CAP_PROP_GAIN, *settings_.gain, "gain=" + Number(*settings_.gain));
  raw_ = false;
  fourcc_actual_ = FourccText(capture_.get(cv::CAP_PROP_FOURCC));
  if (settings_.raw_mjpg && fourcc_actual_ == "MJPG")
    raw_ = capture_.set(cv::CAP_PROP_CONVERT_RGB, 0);
  fps_ = capture_.get(cv::CAP_PROP_FPS);
  if (!std::isfinite(fps_) || fps_ < 0) fps_ = 0;
  size_ = cv::Size();  // known after the first frame
  return "";
}

void V4l2Camera::Close() {
  if (capture_.isOpened()) capture_.release();
}

CameraRead V4l2Camera::Read(CameraFrame* frame, std::string* error) {
  if (!capture_.isOpened()) {
    *error = device_ + ": not open";
    return CameraRead::kFailed;
  }
  // A corrupt MJPG frame (a USB glitch) is dropped and counted, and the next one read; only a
  // run of them, or a failed read, is a failure of the camera.
  constexpr int kMaxCorruptInRow = 30;
  cv::Mat raw;
  std::int64_t now_ns = 0;
  for (int corrupt_in_row = 0;;) {
    errno = 0;
    std::string text;
    bool ok = false;
    try {
      ok = capture_.grab() && capture_.retrieve(raw);
    } catch (const cv::Exception& e) {
      text = e.what();
    }
    const int err = errno;
    now_ns = SteadyNs();
    if (!ok || raw.empty()) {
      *error = first_
                   ? DescribeCameraFailure(
                         device_, err, text.empty() ? "no first frame (stream did not start)" : text)
                   : DescribeCameraFailure(
                         device_, err, text.empty() ? "read failed or timed out (unplugged?)" : text);
      return CameraRead::kFailed;
    }
    frame->jpeg.reset();
    if (!(raw_ && raw.type() == CV_8UC1 && (raw.rows == 1 || raw.cols == 1))) break;
    const std::uint8_t* p = raw.ptr<std::uint8_t>();
    auto bytes = std::make_shared<std::vector<std::uint8_t>>(p, p + raw.total());
    // Strict: a frame libjpeg warns about (cut short, corrupt data) is not measured.
    const std::string bad =
        DecodeStrictJpeg(bytes->data(), bytes->size(), ImageMode::kColour, 0, 0, &frame->image);
    if (bad.empty()) {
      frame->jpeg = std::move(bytes);
      break;
    }
    ++corrupt_frames_;
    if (++corrupt_in_row >= kMaxCorruptInRow) {
      *error = device_ + ": " + std::to_string(corrupt_in_row) + " corrupt MJPG frames in a row (" + bad + ")";
      return CameraRead::kFailed;
    }
  }
  if (!frame->jpeg) {
    raw_ = false;  // the backend decoded it after all
    if (raw.type() == CV_8UC3) {
      frame->image = raw;
    } else if (raw.type() == CV_8UC1) {
      cv::cvtColor(raw, frame->image, cv::COLOR_GRAY2BGR);
    } else {
      *error = device_ + ": unexpected frame type " + std::to_string(raw.type());
      return CameraRead::kFailed;
    }
  }
  const double ms = capture_.get(cv::CAP_PROP_POS_MSEC);
  const double t = ms * 1e6;
  if (std::isfinite(t) && t > 0 && t <= static_cast<double>(now_ns) + 1e6 &&
      t >= static_cast<double>(now_ns) - 2e9) {
    frame->t_ns = static_cast<std::int64_t>(t);
  } else {
    host_clock_ = true;
    frame->t_ns = now_ns;
  }
  size_ = frame->image.size();
  first_ = false;
  return CameraRead::kFrame;
}

std::vector<std::pair<std::string, std::string>> V4l2Camera::details() const {
  std::vector<std::pair<std::string, std::string>> d;
  d.emplace_back("size", size_.width > 0
                             ? std::to_string(size_.width) + "x" + std::to_string(size_.height)
                             : "(before the first frame)");
  d.emplace_back("fourcc", fourcc_actual_ + (raw_ ? " (bytes kept)" : ""));
  d.emplace_back("fps", Number(fps_));
  d.emplace_back("timestamps", host_clock_ ? "host clock at read (the driver's were not monotonic)"
                                           : "V4L2 buffer (monotonic)");
  if (!refused_.empty()) d.emplace_back("refused", refused_);
  if (corrupt_frames_ > 0) d.emplace_back("corrupt MJPG frames dropped", std::to_string(corrupt_frames_));
  return d;
}

std::string V4l2Camera::SetControl(const std::string& control, double value) {
  if (!capture_.isOpened()) return device_ + ": not open";
  int prop = -1;
  double v = value;
  if (control == "exposure") {
    capture_.set(cv::CAP_PROP_AUTO_EXPOSURE, 1);
    prop = cv::CAP_PROP_EXPOSURE;
  } else if (control == "gain") {
    prop = cv::CAP_PROP_GAIN;
  } else if (control == "auto_exposure") {
    prop = cv::CAP_PROP_AUTO_EXPOSURE;
    v = value != 0 ? 3 : 1;
  } else {
    return "unknown control '" + control + "' (known: exposure, gain, auto_exposure)";
  }
  if (!capture_.set(prop, v))
    return device_ + ": the camera refused " + control + "=" + Number(value);
  return "";
}

}  // namespace qs
