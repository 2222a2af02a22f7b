#include "ui/calibration_session.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/io/calibration_opencv.h"
#include "core/io/pair_files.h"
#include "core/io/rectification.h"
#include "core/io/image_file.h"

namespace qs::ui {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string SizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

double MeanDistance(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b, bool reversed) {
  double sum = 0.0;
  const std::size_t n = a.size();
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2f d = a[i] - b[reversed ? n - 1 - i : i];
    sum += std::hypot(static_cast<double>(d.x), static_cast<double>(d.y));
  }
  return sum / static_cast<double>(n);
}

}  // namespace

void BoardSpec::Validate() const {
  if (inner_corners.width < 2 || inner_corners.height < 2 || inner_corners.width > 100 || inner_corners.height > 100)
    throw std::invalid_argument("board: expected 2 to 100 inner corners each way (e.g. 9x6), got " +
                                SizeText(inner_corners));
  if (!(std::isfinite(square_m) && square_m > 0.0 && square_m <= 1.0))
    throw std::invalid_argument("square size: expected the side of a square in (0, 1000] mm, got " +
                                std::to_string(square_m * 1000.0) + " mm");
}

cv::Size ParseBoardCorners(const std::string& text) {
  const std::string t = Lower(text);
  const auto x = t.find('x');
  auto count = [](const std::string& s) {
    if (s.empty() || s.size() > 3) return -1;
    for (char c : s)
      if (c < '0' || c > '9') return -1;
    return std::stoi(s);
  };
  const int cols = x == std::string::npos ? -1 : count(t.substr(0, x));
  const int rows = x == std::string::npos ? -1 : count(t.substr(x + 1));
  const cv::Size size(cols, rows);
  if (cols < 0 || rows < 0)
    throw std::invalid_argument("board: expected inner corners per row x per column such as 9x6, got '" + text + "'");
  BoardSpec{size, 0.025}.Validate();
  return size;
}

BoardView DetectBoardPreview(const cv::Mat& image, cv::Size inner, int max_width_px) {
  BoardView view;
  if (image.empty() || inner.width < 2 || inner.height < 2) return view;
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = image;
  }
  const double scale = max_width_px > 0 && grey.cols > max_width_px ? static_cast<double>(max_width_px) / grey.cols : 1.0;
  cv::Mat small = grey;
  if (scale < 1.0) cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(small, inner, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK))
    return view;
  // Pixel centres: x_full + 0.5 = (x_small + 0.5) / scale.
  const float s = static_cast<float>(scale);
  for (cv::Point2f& p : corners) p = cv::Point2f((p.x + 0.5f) / s - 0.5f, (p.y + 0.5f) / s - 0.5f);
  view.found = true;
  view.corners_px = std::move(corners);
  return view;
}

AsyncBoardDetector::~AsyncBoardDetector() { Wait(); }

void AsyncBoardDetector::Start(Job job) {
  running_ = std::async(std::launch::async, [job = std::move(job)] {
    PairView v;
    v.left = job.left;
    v.right = job.right;
    v.label = job.label;
    v.sequence = job.sequence;
    try {
      v.board_left = DetectBoardPreview(job.left, job.inner, job.max_width_px);
      v.board_right = DetectBoardPreview(job.right, job.inner, job.max_width_px);
    } catch (const cv::Exception&) {
      v.board_left = v.board_right = BoardView{};  // an image OpenCV cannot search: no board
    }
    return v;
  });
}

std::int64_t AsyncBoardDetector::Submit(cv::Mat left, cv::Mat right, std::string label, cv::Size inner,
                                        int max_width_px) {
  Job job{std::move(left), std::move(right), std::move(label), inner, max_width_px, next_sequence_++};
  const std::int64_t sequence = job.sequence;
  if (running_.valid()) {
    pending_ = std::move(job);
  } else {
    Start(std::move(job));
  }
  return sequence;
}

std::optional<PairView> AsyncBoardDetector::Poll() {
  if (!running_.valid() || running_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return std::nullopt;
  PairView v = running_.get();  // the job throws nothing (it catches OpenCV's errors)
  if (pending_) {
    Start(std::move(*pending_));
    pending_.reset();
  }
  return v;
}

void AsyncBoardDetector::Wait() const {
  if (running_.valid()) running_.wait();
}

CoverageMap::CoverageMap(int cols, int rows)
    : cols_(std::max(cols, 1)), rows_(std::max(rows, 1)), counts_(static_cast<std::size_t>(cols_ * rows_), 0) {}

void CoverageMap::Clear() { std::fill(counts_.begin(), counts_.end(), 0); }

void CoverageMap::Add(const std::vector<cv::Point2f>& corners, cv::Size image_size) {
  if (image_size.width <= 0 || image_size.height <= 0) return;
  for (const cv::Point2f& p : corners) {
    // Pixel x covers [x - 0.5, x + 0.5): the image spans [-0.5, width - 0.5).
    const double u = (p.x + 0.5) / image_size.width, v = (p.y + 0.5) / image_size.height;
    if (!(u >= 0.0 && u < 1.0 && v >= 0.0 && v < 1.0)) continue;
    const int c = std::min(static_cast<int>(u * cols_), cols_ - 1), r = std::min(static_cast<int>(v * rows_), rows_ - 1);
    ++counts_[static_cast<std::size_t>(r * cols_ + c)];
  }
}

int CoverageMap::filled_cells() const {
  return static_cast<int>(std::count_if(counts_.begin(), counts_.end(), [](int n) { return n > 0; }));
}

double BoardMotion(const BoardView& a, const BoardView& b, cv::Size image_size) {
  if (!a.found || !b.found || a.corners_px.empty() || a.corners_px.size() != b.corners_px.size())
    return std::numeric_limits<double>::infinity();
  const double diagonal = std::hypot(static_cast<double>(image_size.width), static_cast<double>(image_size.height));
  if (!(diagonal > 0.0)) return std::numeric_limits<double>::infinity();
  const double d = std::min(MeanDistance(a.corners_px, b.corners_px, false), MeanDistance(a.corners_px, b.corners_px, true));
  return d / diagonal;
}

bool ShouldAutoCapture(const PairView& now, const PairView* previous, const PairView* last_capture,
                       const CaptureRules& rules) {
  if (!now.found_both()) return false;
  if (rules.max_motion_while_still >= 0.0) {
    if (!previous || previous->size() != now.size()) return false;
    const double moving = std::max(BoardMotion(now.board_left, previous->board_left, now.size()),
                                   BoardMotion(now.board_right, previous->board_right, now.size()));
    if (!(moving <= rules.max_motion_while_still)) return false;
  }
  if (!last_capture || last_capture->size() != now.size()) return true;
  const double moved = std::max(BoardMotion(now.board_left, last_capture->board_left, now.size()),
                                BoardMotion(now.board_right, last_capture->board_right, now.size()));
  return moved >= rules.min_motion;
}

std::vector<FolderPair> ListPairFolder(const std::string& dir) {
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec))
    throw std::invalid_argument("folder '" + dir + "': " + (fs::exists(dir, ec) ? "not a folder" : "no such folder"));
  std::vector<FolderPair> pairs;
  try {
    for (const NamedImagePair& p : FindLeftRightPairs(dir)) pairs.push_back(FolderPair{p.key, p.left, p.right});
  } catch (const fs::filesystem_error& e) {
    throw std::invalid_argument("folder '" + dir + "': cannot list it: " + e.code().message());
  }
  if (pairs.empty())
    throw std::invalid_argument("folder '" + dir + "': expected leftNN/rightNN .png or .jpg images with matching names, found none");
  return pairs;
}

PairView LoadFolderPair(const FolderPair& pair) {
  PairView v;
  try {
    v.left = ReadImage(pair.left_path, ImageMode::kColour, "left image");
    v.right = ReadImage(pair.right_path, ImageMode::kColour, "right image");
  } catch (const InputError& e) {
    throw std::invalid_argument(e.what());
  }
  if (v.left.size() != v.right.size())
    throw std::invalid_argument(pair.right_path + ": expected the size of " + pair.left_path + " (" + SizeText(v.left.size()) +
                                "), got " + SizeText(v.right.size()));
  v.label = fs::path(pair.left_path).filename().string() + " / " + fs::path(pair.right_path).filename().string();
  return v;
}

CalibrationSession::~CalibrationSession() { WaitForCalibration(); }

void CalibrationSession::SetBoard(const BoardSpec& board) {
  board.Validate();
  if (board.inner_corners != board_.inner_corners) ClearCaptures();
  board_ = board;
}

std::string CalibrationSession::Capture(const PairView& view) {
  if (view.left.empty() || view.right.empty()) return "no pair to capture";
  if (!view.board_left.found && !view.board_right.found) return "the board was not found in either image";
  if (!view.board_left.found) return "the board was not found in the left image";
  if (!view.board_right.found) return "the board was not found in the right image";
  const std::size_t corners = static_cast<std::size_t>(board_.inner_corners.area());
  if (view.board_left.corners_px.size() != corners || view.board_right.corners_px.size() != corners)
    return "the corners were found for another board size; detect again";
  if (!captures_.empty() && captures_.front().size() != view.size())
    return SizeText(captures_.front().size()) + " pairs were captured, this one is " + SizeText(view.size());
  captures_.push_back(view);
  coverage_left_.Add(view.board_left.corners_px, view.size());
  coverage_right_.Add(view.board_right.corners_px, view.size());
  return "";
}

void CalibrationSession::Remove(std::size_t index) {
  if (index >= captures_.size()) return;
  captures_.erase(captures_.begin() + static_cast<std::ptrdiff_t>(index));
  RebuildCoverage();
}

void CalibrationSession::ClearCaptures() {
  captures_.clear();
  RebuildCoverage();
}

void CalibrationSession::RebuildCoverage() {
  coverage_left_.Clear();
  coverage_right_.Clear();
  for (const PairView& v : captures_) {
    coverage_left_.Add(v.board_left.corners_px, v.size());
    coverage_right_.Add(v.board_right.corners_px, v.size());
  }
}

std::string CalibrationSession::StartCalibration() {
  if (calibrating()) return "a calibration is already running";
  if (captures_.size() < 3)
    return "capture at least 3 pairs first (" + std::to_string(captures_.size()) + " captured)";
  std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
  running_labels_.clear();
  for (const PairView& v : captures_) {
    pairs.emplace_back(v.left, v.right);  // shared, never written: the captures keep them alive too
    running_labels_.push_back(v.label);
  }
  const BoardSpec board = board_;
  running_ = std::async(std::launch::async, [pairs = std::move(pairs), board] {
    Outcome o;
    try {
      o.result = CalibrateStereoFromChessboards(pairs, board.inner_corners, board.square_m);
    } catch (const std::exception& e) {
      o.error = e.what();
    }
    return o;
  });
  return "";
}

bool CalibrationSession::Poll() {
  if (!running_.valid() || running_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
  Outcome o = running_.get();
  error_ = o.error;
  if (o.result) {
    result_ = std::move(o.result);
    result_labels_ = running_labels_;
  }
  return true;
}

void CalibrationSession::WaitForCalibration() const {
  if (running_.valid()) running_.wait();
}

cv::Mat CalibrationSession::RectifiedSideBySide(const cv::Mat& left, const cv::Mat& right, int line_spacing_px) const {
  if (!result_) throw std::invalid_argument("no calibration yet: calibrate first");
  const StereoRectifier rectifier(result_->calibration);
  const RectifiedPair r = rectifier.Rectify(left, right);
  auto bgr = [](const cv::Mat& m) {
    if (m.channels() == 3) return m;
    cv::Mat out;
    cv::cvtColor(m, out, m.channels() == 4 ? cv::COLOR_BGRA2BGR : cv::COLOR_GRAY2BGR);
    return out;
  };
  cv::Mat side;
  cv::hconcat(bgr(r.left), bgr(r.right), side);
  if (line_spacing_px <= 0) return side;
  const int spacing = std::max(line_spacing_px, 4);
  for (int y = spacing / 2; y < side.rows; y += spacing)
    cv::line(side, cv::Point(0, y), cv::Point(side.cols - 1, y), cv::Scalar(60, 220, 60), 1, cv::LINE_8);
  return side;
}

void CalibrationSession::Save(const std::string& path) const {
  if (!result_) throw std::invalid_argument("no calibration to save: calibrate first");
  if (path.empty()) throw std::invalid_argument("save: expected a file name (.yml, .xml or .json)");
  SaveOpenCvStereoCalibration(result_->calibration, path);
}

}  // namespace qs::ui
