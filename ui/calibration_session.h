// CalibrationSession: the calibration wizard's logic without a window (ui/calibration_wizard.h
// draws it). From chessboard pairs, live from the station's snapshots or from a folder of
// leftNN/rightNN images, to a stereo calibration file:
//
//   DetectBoardPreview   the board in one image: cv::findChessboardCorners with
//                        CALIB_CB_FAST_CHECK on a copy downscaled to at most max_width_px, the
//                        corners scaled back to the full image (not refined: display, coverage
//                        and capture decisions only; the calibration finds them again at full
//                        resolution and refines them, core/io/chessboard_calibration.h);
//   AsyncBoardDetector   runs it on a worker thread, newest pair first, so the frame loop stays
//                        smooth;
//   CoverageMap          a grid over one camera's image counting the captured corners per cell;
//   ShouldAutoCapture    a board found in both images, held still, and moved far enough from the
//                        last capture;
//   CalibrationSession   the captured pairs, their coverage, the calibration run
//                        (CalibrateStereoFromChessboards) on a worker thread, the rectified view
//                        and Save (the OpenCV file `quadsight-cli calibrate` writes).
//
// Units: image coordinates in pixels of the full image (OpenCV's corner convention: the centre
// of the top-left pixel is (0, 0)); board squares in metres; motions as fractions of the image
// diagonal. Threads: each class is used from one thread (the UI thread); the work it hands to a
// worker runs on copies, and the destructors wait for it. Errors: bad input from outside (a
// folder, a board size, a path) throws std::invalid_argument or comes back as a one-line string,
// as each function says; nothing here crashes on an empty image or too few pairs.
#pragma once

#include <cstdint>
#include <future>
#include <optional>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "core/io/chessboard_calibration.h"

namespace qs::ui {

struct BoardSpec {
  cv::Size inner_corners{9, 6};  // inner corners per row x per column
  double square_m = 0.025;       // side of one square (m); the baseline comes out in this unit
  // Throws std::invalid_argument naming the field: corners from 2 to 100 each way, square_m
  // finite and in (0, 1] m (a larger one is most likely in mm).
  void Validate() const;
};

// "9x6" (or "9X6"): inner corners per row x per column. Throws std::invalid_argument("board: ...")
// for anything else or a count outside 2..100.
cv::Size ParseBoardCorners(const std::string& text);

struct BoardView {
  bool found = false;
  std::vector<cv::Point2f> corners_px;  // full-image pixels, row by row, when found
};

// An empty image or a board smaller than 2x2 gives found = false. max_width_px <= 0: full size.
BoardView DetectBoardPreview(const cv::Mat& image, cv::Size inner_corners, int max_width_px = 480);

// The detection of one pair, with the images it ran on (shared, never written after).
struct PairView {
  cv::Mat left, right;
  BoardView board_left, board_right;
  std::string label;  // "frame 812", "left03.jpg / right03.jpg"
  std::int64_t sequence = 0;  // AsyncBoardDetector's submission number
  bool found_both() const { return board_left.found && board_right.found; }
  cv::Size size() const { return left.size(); }
};

class AsyncBoardDetector {
 public:
  AsyncBoardDetector() = default;
  ~AsyncBoardDetector();  // waits for the detection in progress
  AsyncBoardDetector(const AsyncBoardDetector&) = delete;
  AsyncBoardDetector& operator=(const AsyncBoardDetector&) = delete;

  // Starts detecting at once when idle, else keeps the pair as the next one (replacing one that
  // waited). Returns the pair's sequence number.
  std::int64_t Submit(cv::Mat left, cv::Mat right, std::string label, cv::Size inner_corners,
                      int max_width_px = 480);
  // The finished detection, once; starts the waiting pair. nullopt while none finished.
  std::optional<PairView> Poll();
  bool busy() const { return running_.valid() || pending_.has_value(); }
  // Blocks until the detection in progress (if any) has finished; Poll then returns it.
  void Wait() const;

 private:
  struct Job {
    cv::Mat left, right;
    std::string label;
    cv::Size inner;
    int max_width_px = 480;
    std::int64_t sequence = 0;
  };
  void Start(Job job);
  std::future<PairView> running_;
  std::optional<Job> pending_;
  std::int64_t next_sequence_ = 1;
};

class CoverageMap {
 public:
  explicit CoverageMap(int cols = 8, int rows = 6);
  void Clear();
  // Counts each corner in the cell it falls in; corners outside the image are ignored.
  void Add(const std::vector<cv::Point2f>& corners_px, cv::Size image_size);
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  int count(int col, int row) const { return counts_[static_cast<std::size_t>(row * cols_ + col)]; }
  int filled_cells() const;
  double filled_fraction() const { return static_cast<double>(filled_cells()) / (cols_ * rows_); }

 private:
  int cols_, rows_;
  std::vector<int> counts_;
};

// Mean distance of corresponding corners of two views of one board in one camera, as a fraction
// of the image diagonal; findChessboardCorners may number a board from either end, so the
// smaller of the two orderings. Infinity when either view has no board or they differ in count.
double BoardMotion(const BoardView& a, const BoardView& b, cv::Size image_size);

struct CaptureRules {
  // The board moved at least this far (fraction of the diagonal, in either camera) since the last
  // capture: a new view, not the same one twice.
  double min_motion = 0.08;
  // ... and at most this far since the previous detection: held still (no motion blur, and the
  // two unsynchronised cameras saw the same pose). Negative: not checked.
  double max_motion_while_still = 0.01;
};

// previous: the detection before `now` (nullptr: none); last_capture: nullptr before the first.
bool ShouldAutoCapture(const PairView& now, const PairView* previous, const PairView* last_capture,
                       const CaptureRules& rules = {});

// leftKEY / rightKEY images (.png, .jpg, .jpeg, case-insensitive) of a folder, paired by KEY,
// sorted by KEY. Throws std::invalid_argument naming the folder: not a folder, unreadable, no pair.
struct FolderPair {
  std::string key, left_path, right_path;
};
std::vector<FolderPair> ListPairFolder(const std::string& dir);
// Reads one pair (BGR). Throws std::invalid_argument naming the file that cannot be read and
// when the two images differ in size.
PairView LoadFolderPair(const FolderPair& pair);

class CalibrationSession {
 public:
  CalibrationSession() = default;
  ~CalibrationSession();  // waits for a calibration in progress
  CalibrationSession(const CalibrationSession&) = delete;
  CalibrationSession& operator=(const CalibrationSession&) = delete;

  const BoardSpec& board() const { return board_; }
  // Validates (throws as BoardSpec::Validate). A new corner count drops the captures: their
  // corners were found for the old board.
  void SetBoard(const BoardSpec& board);

  // Adds the pair; "" when added, else why not ("the board was not found in the right image",
  // "640x480 pairs were captured, this one is 320x240").
  std::string Capture(const PairView& view);
  void Remove(std::size_t index);  // out of range: nothing
  void ClearCaptures();
  const std::vector<PairView>& captures() const { return captures_; }
  const PairView* last_capture() const { return captures_.empty() ? nullptr : &captures_.back(); }
  const CoverageMap& coverage_left() const { return coverage_left_; }
  const CoverageMap& coverage_right() const { return coverage_right_; }

  // Starts CalibrateStereoFromChessboards on the captures on a worker thread. "" when started,
  // else why not (fewer than 3 captures, a calibration already running).
  std::string StartCalibration();
  bool calibrating() const { return running_.valid(); }
  // Takes a finished run's outcome; true when one arrived (result() or error() is new).
  bool Poll();
  void WaitForCalibration() const;  // blocks until the run in progress has finished
  const std::optional<StereoCalibrationResult>& result() const { return result_; }
  const std::vector<std::string>& result_labels() const { return result_labels_; }  // per input pair
  const std::string& error() const { return error_; }  // the last run's failure, "" none

  // The pair rectified with the result, side by side (BGR, 2 w x h), with a horizontal line every
  // line_spacing_px across both (none when <= 0): a point and its match lie on one row. Throws
  // std::invalid_argument without a result, or for images not of the calibration's size.
  cv::Mat RectifiedSideBySide(const cv::Mat& left, const cv::Mat& right, int line_spacing_px = 32) const;
  // Writes the result (SaveOpenCvStereoCalibration). Throws std::invalid_argument without a
  // result, CalibrationError when the file cannot be written.
  void Save(const std::string& path) const;

 private:
  struct Outcome {
    std::optional<StereoCalibrationResult> result;
    std::string error;
  };
  void RebuildCoverage();
  BoardSpec board_;
  std::vector<PairView> captures_;
  CoverageMap coverage_left_, coverage_right_;
  std::future<Outcome> running_;
  std::vector<std::string> running_labels_;
  std::optional<StereoCalibrationResult> result_;
  std::vector<std::string> result_labels_;
  std::string error_;
};

}  // namespace qs::ui
