// OpenVideoFile: the one way a user-supplied video file is opened (issue 19), by every command
// and source that reads one (track, the videos:/video: sources, their size guess).
//
// Checks the path first (CheckInputFile: a regular file of at most kMaxVideoFileBytes; a
// directory, FIFO or /dev/zero is refused without blocking), then opens it with OpenCV's FFmpeg
// backend only (cv::CAP_FFMPEG): never GStreamer, whose fallback printed 7-12 lines for a file
// that is not a video. FFmpeg's own log is silenced before the first open (QuietVideoLogs:
// OPENCV_FFMPEG_LOGLEVEL=-8, AV_LOG_QUIET, unless the user set it, which OpenCV reads when it
// first initialises FFmpeg) and OpenCV's log is set to silent, so nothing reaches the terminal.
//
// Returns "" on success, else one line "<what> <path>: <reason>", e.g.
// "video notes.txt: expected a video FFmpeg can decode". Safe to call from any thread.
#pragma once

#include <cstddef>
#include <opencv2/videoio.hpp>
#include <string>

namespace qs {

// 64 GiB: far beyond a recording of two webcams; bounds only a mistaken device path.
constexpr std::size_t kMaxVideoFileBytes = std::size_t{64} << 30;

std::string OpenVideoFile(const std::string& path, const std::string& what, cv::VideoCapture* capture);

// Silences FFmpeg's and OpenCV's logging (idempotent; the mains call it first thing too).
void QuietVideoLogs();

}  // namespace qs
