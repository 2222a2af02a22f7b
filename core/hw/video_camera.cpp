#include "core/hw/video_camera.h"
#include "core/io/video_file.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace qs {
namespace {

std::string Trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

}  // namespace

std::vector<std::int64_t> LoadFrameTimes(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot read the times file");
  std::vector<std::int64_t> times;
  std::string line;
  int row = 0;
  while (std::getline(in, line)) {
    ++row;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(row) + ": ";
    const bool seconds = t.find_first_of(".eE") != std::string::npos;
    char* end = nullptr;
    std::int64_t ns = 0;
    if (seconds) {
      const double s = std::strtod(t.c_str(), &end);
      if (end != t.c_str() + t.size() || !std::isfinite(s) || std::abs(s) > 9e9)
        throw std::invalid_argument(
            where + "expected a time in seconds (with a '.') or nanoseconds (an integer), got '" +
            t + "'");
      ns = static_cast<std::int64_t>(std::llround(s * 1e9));
    } else {
      errno = 0;
      const long long v = std::strtoll(t.c_str(), &end, 10);
      if (end != t.c_str() + t.size() || errno == ERANGE)
        throw std::invalid_argument(
            where + "expected a time in seconds (with a '.') or nanoseconds (an integer), got '" +
            t + "'");
      ns = static_cast<std::int64_t>(v);
    }
    if (!times.empty() && ns <= times.back())
      throw std::invalid_argument(where + "expected a time after the previous line's, got '" + t +
                                  "'");
    times.push_back(ns);
  }
  if (times.empty())
    throw std::invalid_argument(path + ": expected one time per frame, got no times");
  return times;
}

VideoCamera::VideoCamera(std::string path, std::vector<std::int64_t> times, VideoHalf half,
                         std::optional<PacedClock> paced)
    : path_(std::move(path)), times_(std::move(times)), half_(half), paced_(paced) {}

VideoCamera::~VideoCamera() {
  Close();
}

std::string VideoCamera::name() const {
  switch (half_) {
    case VideoHalf::kLeft:
      return path_ + " (left half)";
    case VideoHalf::kRight:
      return path_ + " (right half)";
    case VideoHalf::kWhole:
      break;
  }
  return path_;
}

std::string VideoCamera::Open() {
  Close();
  const std::string open_error = OpenVideoFile(path_, "video", &capture_);
  if (!open_error.empty()) return open_error;
  const int w = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
  const int h = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
  if (half_ != VideoHalf::kWhole && w % 2 != 0)
    return path_ + ": a side-by-side video needs an even width, got " + std::to_string(w);
  size_ = cv::Size(half_ == VideoHalf::kWhole ? w : w / 2, h);
  fps_ = capture_.get(cv::CAP_PROP_FPS);
  if (!std::isfinite(fps_) || fps_ <= 0 || fps_ > 10000) fps_ = 0;
  const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
  if (!times_.empty() && std::isfinite(count) && count > 0 &&
      static_cast<double>(times_.size()) < count)
    return path_ + ": the times file has " + std::to_string(times_.size()) + " times, the video " +
           std::to_string(static_cast<long long>(count)) + " frames";
  index_ = 0;
  last_t_ns_ = -1;
  return "";
}

void VideoCamera::Close() {
  if (capture_.isOpened()) capture_.release();
}

void VideoCamera::Cancel() {
  std::lock_guard<std::mutex> lock(cancel_mutex_);
  cancelled_ = true;
  cancel_cv_.notify_all();
}

CameraRead VideoCamera::Read(CameraFrame* frame, std::string* error) {
  if (!capture_.isOpened()) {
    *error = path_ + ": not open";
    return CameraRead::kFailed;
  }
  // grab (demux) first, decode after the wait: a paced file then delivers a frame after its
  // time, as a webcam does after the exposure, and waits for the next one without working.
  if (!capture_.grab()) return CameraRead::kEnd;
  std::int64_t t_ns = 0;
  if (!times_.empty()) {
    if (index_ >= static_cast<std::int64_t>(times_.size())) {
      *error = path_ + ": the times file has " + std::to_string(times_.size()) +
               " times, the video more frames";
      return CameraRead::kFailed;
    }
    t_ns = times_[static_cast<std::size_t>(index_)];
  } else {
    const double ms = capture_.get(cv::CAP_PROP_POS_MSEC);
    t_ns = std::isfinite(ms) ? static_cast<std::int64_t>(std::llround(ms * 1e6)) : -1;
    if (t_ns <= last_t_ns_) {  // no usable presentation time: the nominal rate
      const double rate = fps_ > 0 ? fps_ : 30.0;
      t_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(index_) * 1e9 / rate));
      if (t_ns <= last_t_ns_) t_ns = last_t_ns_ + 1;
    }
  }
  ++index_;
  last_t_ns_ = t_ns;
  if (paced_) {
    const std::int64_t due_ns = paced_->epoch_ns + (t_ns - paced_->t_ref_ns);
    std::unique_lock<std::mutex> lock(cancel_mutex_);
    const auto due = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due_ns));
    if (cancel_cv_.wait_until(lock, due, [&] { return cancelled_; })) return CameraRead::kEnd;
    t_ns = due_ns;
  }
  cv::Mat image;
  if (!capture_.retrieve(image) || image.empty()) return CameraRead::kEnd;
  if (half_ == VideoHalf::kLeft) image = image.colRange(0, image.cols / 2).clone();
  if (half_ == VideoHalf::kRight)
    image = image.colRange(image.cols / 2, image.cols / 2 * 2).clone();
  if (image.type() != CV_8UC3) {
    *error = path_ + ": expected 8-bit colour frames";
    return CameraRead::kFailed;
  }
  frame->image = image;
  frame->t_ns = t_ns;
  // No bytes: FFmpeg decodes the file's codec, and its quality is not known (FramePair's
  // jpeg_quality stays 0), even for an MJPG file, whose raw packets OpenCV 4.6 would give only
  // from a second capture in raw mode.
  frame->jpeg.reset();
  return CameraRead::kFrame;
}

std::vector<std::pair<std::string, std::string>> VideoCamera::details() const {
  char fps[32];
  std::snprintf(fps, sizeof fps, "%g", fps_);
  return {{"size", std::to_string(size_.width) + "x" + std::to_string(size_.height)},
          {"fps", fps},
          {"times", times_.empty() ? "from the file" : "from the times file"},
          {"paced", paced_ ? "live (real time)" : "as fast as the consumer"}};
}

}  // namespace qs
