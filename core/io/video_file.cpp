#include "core/io/video_file.h"

#include <cstdlib>
#include <mutex>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/videoio/registry.hpp>

#include "core/base/file_read.h"

namespace qs {

void QuietVideoLogs() {
  static std::once_flag once;
  std::call_once(once, [] {
    // OpenCV 4.6 reads this when it first registers FFmpeg (cap_ffmpeg_impl.hpp, initLogger_):
    // with it set, FFmpeg logs only at or below the level, and -8 (AV_LOG_QUIET) is below all.
    ::setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0);
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  });
}

std::string OpenVideoFile(const std::string& path, const std::string& what, cv::VideoCapture* capture) {
  QuietVideoLogs();
  const std::string name = (what.empty() ? std::string("video") : what) + " " + path;
  try {
    CheckInputFile(path, kMaxVideoFileBytes, what.empty() ? "video" : what);
  } catch (const InputError& e) {
    return e.what();
  }
  if (!cv::videoio_registry::hasBackend(cv::CAP_FFMPEG))
    return name + ": this build's OpenCV has no FFmpeg backend to decode videos";
  bool opened = false;
  try {
    opened = capture->open(path, cv::CAP_FFMPEG) && capture->isOpened();
  } catch (const cv::Exception&) {
    opened = false;
  }
  if (!opened) {
    capture->release();
    return name + ": expected a video FFmpeg can decode";
  }
  return "";
}

}  // namespace qs
