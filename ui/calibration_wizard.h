// CalibrationWizard: the ground station's stereo calibration window, over a CalibrationSession
// (ui/calibration_session.h holds the logic and its tests; this file only draws and routes).
//   Board     inner corners and square size (mm).
//   Pairs     the live pair (the runner's latest snapshot, detected at most 5 times a second on a
//             480-px-wide copy, off the UI thread) or a folder of leftNN/rightNN images (each
//             pair detected at full size); the corners found drawn over both images, a coverage
//             map per camera under each.
//   Capture   Space or the button takes the pair shown when the board is in both; "auto"
//             captures a live board held still that moved far enough since the last capture;
//             "Capture all" steps through a folder and takes every pair with the board in both.
//             The captured pairs are listed, each with a remove button.
//   Result    "Calibrate" runs CalibrateStereoFromChessboards on a worker (a busy line while it
//             runs); then the RMS per camera and stereo, the epipolar error, the baseline, the
//             rectified pair side by side with a horizontal line every 32 px, and Save (OpenCV
//             format, as `quadsight-cli calibrate` writes it).
// Errors (a folder that cannot be read, a refused capture, a failed calibration or save) are
// one line in the window. UI thread only; GL textures: construct and destroy with the app's
// context current. No ImGui or GL type in this header.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.h"
#include "ui/calibration_session.h"
#include "ui/gl_util.h"

namespace qs::ui {

class CalibrationWizard {
 public:
  CalibrationWizard() = default;

  void Open();  // on the live pair
  // On a folder of pairs; auto_run: capture every pair with the board in both, then calibrate.
  // A folder that cannot be listed leaves the wizard open with the error line.
  void OpenFolder(const std::string& dir, bool auto_run);
  // Throws std::invalid_argument as BoardSpec::Validate.
  void SetBoard(const BoardSpec& board);
  bool is_open() const { return open_; }
  // An automatic run (OpenFolder with auto_run) has not finished: the app's last frame waits.
  bool working() const { return auto_run_ || auto_calibrate_ || session_.calibrating(); }
  const CalibrationSession& session() const { return session_; }
  // The window had the keyboard focus last frame (Space captures: other panels' keys stand down).
  bool has_focus() const { return open_ && focused_; }

  // Draws the window when open. snapshot: the runner's latest, may be null (no live pair).
  void Draw(const PipelineSnapshot* snapshot);

 private:
  void Update(const PipelineSnapshot* snapshot);
  void SubmitFolderPair();
  void BeginCalibration();  // starts the session's calibration, or shows why it cannot
  void OnDetection(PairView view);
  void Capture(const PairView& view, const char* how);
  void DrawHeader();
  void DrawCaptureTab(bool keys);
  void DrawResultTab();
  void DrawPairImage(const PairView& view, bool left, const Texture& texture, float width, float height);
  void DrawCoverage(const CoverageMap& map, float width);

  CalibrationSession session_;
  AsyncBoardDetector detector_;
  bool open_ = false;
  bool focused_ = false;
  bool folder_mode_ = false;
  std::string folder_field_;
  std::vector<FolderPair> folder_;
  int folder_index_ = 0;
  bool folder_pending_ = false;   // the pair at folder_index_ still needs detecting
  bool auto_run_ = false;         // stepping through the folder, capturing
  bool auto_calibrate_ = false;   // calibrate once the automatic run has captured
  bool auto_capture_ = false;     // live: capture a still board that moved
  std::int64_t last_frame_submitted_ = -1;
  std::chrono::steady_clock::time_point last_submit_{};
  std::optional<PairView> current_, previous_;  // the newest detection and the one before
  std::int64_t uploaded_sequence_ = -1;
  Texture left_texture_, right_texture_, rectified_texture_;
  int board_cols_ = 9, board_rows_ = 6;
  float square_mm_ = 25.0f;
  std::string message_;
  bool message_is_error_ = false;
  std::string save_path_ = "stereo.yml";
  int rectified_index_ = 0;       // the capture shown rectified
  bool rectified_dirty_ = false;
  bool select_result_tab_ = false;
  std::chrono::steady_clock::time_point calibrate_started_{};
};

}  // namespace qs::ui
