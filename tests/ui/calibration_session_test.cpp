// The calibration wizard's logic (ui/calibration_session.h) on OpenCV's own stereo calibration
// set (13 pairs, 640x480, 9x6 inner corners): the folder loader, the downscaled preview detection
// against OpenCV's full-resolution refined corners, the capture rules, the coverage map, the
// calibration run on its worker, the rectified view (checked by finding the board again in it)
// and the saved file read back.
#include "ui/calibration_session.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/io/calibration_opencv.h"

namespace qs::ui {
namespace {

namespace fs = std::filesystem;

const std::string kPairs = std::string(QS_DATA_DIR) + "/stereo/opencv_chessboard_pairs";
const cv::Size kBoard(9, 6);

std::string ErrorOf(const std::string& dir) {
  try {
    ListPairFolder(dir);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// The 13 pairs, loaded and detected once for the whole suite, at full size as the wizard detects
// a folder's pairs (a live pair is detected on a 480-px-wide copy).
const std::vector<PairView>& Views() {
  static const std::vector<PairView> views = [] {
    std::vector<PairView> v;
    for (const FolderPair& p : ListPairFolder(kPairs)) {
      PairView view = LoadFolderPair(p);
      view.board_left = DetectBoardPreview(view.left, kBoard, 0);
      view.board_right = DetectBoardPreview(view.right, kBoard, 0);
      v.push_back(view);
    }
    return v;
  }();
  return views;
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("qs_calib_session_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

TEST(CalibrationSession, FolderListsThePairsByName) {
  const std::vector<FolderPair> pairs = ListPairFolder(kPairs);
  ASSERT_EQ(pairs.size(), 13u);  // 01..14 without 10
  EXPECT_EQ(pairs.front().key, "01");
  EXPECT_EQ(pairs.back().key, "14");
  for (const FolderPair& p : pairs) {
    EXPECT_EQ(fs::path(p.left_path).filename().string(), "left" + p.key + ".jpg");
    EXPECT_EQ(fs::path(p.right_path).filename().string(), "right" + p.key + ".jpg");
  }
  const PairView v = LoadFolderPair(pairs[2]);
  EXPECT_EQ(v.size(), cv::Size(640, 480));
  EXPECT_EQ(v.left.type(), CV_8UC3);
  EXPECT_EQ(v.label, "left03.jpg / right03.jpg");
}

TEST(CalibrationSession, BadFoldersAreOneLineNamingThem) {
  EXPECT_NE(ErrorOf("/nonexistent/pairs").find("folder '/nonexistent/pairs': no such folder"), std::string::npos);
  EXPECT_NE(ErrorOf(kPairs + "/left01.jpg").find("not a folder"), std::string::npos);
  TempDir dir;
  fs::copy_file(kPairs + "/left01.jpg", dir.path() / "left01.jpg");
  EXPECT_NE(ErrorOf(dir.path().string()).find("found none"), std::string::npos);  // no right01
  // A file that is no image, and a pair of two sizes.
  { std::ofstream(dir.path() / "right01.jpg") << "not a jpeg"; }
  const std::vector<FolderPair> pairs = ListPairFolder(dir.path().string());
  ASSERT_EQ(pairs.size(), 1u);
  try {
    LoadFolderPair(pairs[0]);
    ADD_FAILURE() << "an unreadable image was loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("right image " + pairs[0].right_path + ": not an image"), std::string::npos) << e.what();
  }
  cv::Mat small;
  cv::resize(cv::imread(kPairs + "/right01.jpg"), small, cv::Size(320, 240));
  cv::imwrite((dir.path() / "right01.png").string(), small);
  fs::remove(dir.path() / "right01.jpg");
  try {
    LoadFolderPair(ListPairFolder(dir.path().string()).at(0));
    ADD_FAILURE() << "a pair of two sizes was loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("(640x480), got 320x240"), std::string::npos) << e.what();
  }
}

TEST(CalibrationSession, PreviewCornersAgreeWithFullResolutionRefinedCorners) {
  // The preview runs on a 480-px-wide copy with the fast check; OpenCV at full size with
  // sub-pixel refinement is the reference. The preview is for display and capture decisions:
  // within 1.5 px is plenty.
  int found = 0;
  double worst_px = 0.0;
  for (const PairView& full : Views()) {
    PairView v = full;
    v.board_left = DetectBoardPreview(v.left, kBoard, 480);
    v.board_right = DetectBoardPreview(v.right, kBoard, 480);
    for (const auto& [image, board] : {std::make_pair(&v.left, &v.board_left), std::make_pair(&v.right, &v.board_right)}) {
      cv::Mat grey;
      cv::cvtColor(*image, grey, cv::COLOR_BGR2GRAY);
      std::vector<cv::Point2f> reference;
      const bool ok = cv::findChessboardCorners(grey, kBoard, reference, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      if (!board->found) continue;
      ASSERT_TRUE(ok) << v.label << ": the preview found a board OpenCV does not";
      cv::cornerSubPix(grey, reference, cv::Size(5, 5), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
      ASSERT_EQ(board->corners_px.size(), reference.size());
      ++found;
      // findChessboardCorners may number the board from either end.
      BoardView ref{true, reference};
      const double diagonal = std::hypot(640.0, 480.0);
      const double mean_px = BoardMotion(*board, ref, v.size()) * diagonal;
      double max_px = 0.0;
      const bool same_order = cv::norm(board->corners_px.front() - reference.front()) <
                              cv::norm(board->corners_px.front() - reference.back());
      for (std::size_t i = 0; i < reference.size(); ++i) {
        const cv::Point2f d = board->corners_px[i] - reference[same_order ? i : reference.size() - 1 - i];
        max_px = std::max(max_px, std::hypot(static_cast<double>(d.x), static_cast<double>(d.y)));
      }
      EXPECT_LT(mean_px, 0.8) << v.label;
      worst_px = std::max(worst_px, max_px);
    }
  }
  EXPECT_GE(found, 24) << "the preview should find the board in nearly all 26 images";  // 24 measured
  int found_full = 0;
  for (const PairView& v : Views()) found_full += v.found_both() ? 1 : 0;
  EXPECT_EQ(found_full, 13) << "at full size (a folder's pairs) the fast check finds every board";
  EXPECT_LT(worst_px, 1.5);
}

TEST(CalibrationSession, PreviewOfNothingIsNotFound) {
  EXPECT_FALSE(DetectBoardPreview(cv::Mat(), kBoard).found);
  EXPECT_FALSE(DetectBoardPreview(cv::Mat(480, 640, CV_8UC3, cv::Scalar(128, 128, 128)), kBoard).found);
  EXPECT_FALSE(DetectBoardPreview(Views()[0].left, cv::Size(1, 6)).found);
  // A board of another size than the one printed.
  EXPECT_FALSE(DetectBoardPreview(Views()[0].left, cv::Size(7, 5)).found);
}

TEST(CalibrationSession, BoardSizeTextIsColumnsByRows) {
  EXPECT_EQ(ParseBoardCorners("9x6"), cv::Size(9, 6));
  EXPECT_EQ(ParseBoardCorners("12X8"), cv::Size(12, 8));
  for (const char* bad : {"", "9", "9x", "x6", "9x6x", "-9x6", "9 x 6", "1x6", "101x6", "9x6.5"}) {
    try {
      ParseBoardCorners(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("board: expected", 0), 0u) << e.what();
    }
  }
}

TEST(CalibrationSession, CoverageCountsEveryCornerInItsCell) {
  CoverageMap map(8, 6);
  EXPECT_EQ(map.filled_cells(), 0);
  map.Add({{-0.5f, -0.5f}, {0.0f, 0.0f}, {639.4f, 479.4f}, {700.0f, 10.0f}, {-1.0f, 3.0f}}, cv::Size(640, 480));
  EXPECT_EQ(map.count(0, 0), 2);
  EXPECT_EQ(map.count(7, 5), 1);
  EXPECT_EQ(map.filled_cells(), 2);  // the two outside are ignored
  map.Add({{80.0f, 79.0f}}, cv::Size(640, 480));  // 80.5 / 80 px cells: column 1, row 0
  EXPECT_EQ(map.count(1, 0), 1);
  map.Clear();
  EXPECT_EQ(map.filled_cells(), 0);
}

TEST(CalibrationSession, BoardMotionIsZeroForTheSameBoardNumberedFromTheOtherEnd) {
  const PairView& v = Views()[0];
  ASSERT_TRUE(v.board_left.found);
  BoardView reversed = v.board_left;
  std::reverse(reversed.corners_px.begin(), reversed.corners_px.end());
  EXPECT_EQ(BoardMotion(v.board_left, reversed, v.size()), 0.0);
  BoardView shifted = v.board_left;
  for (cv::Point2f& p : shifted.corners_px) p.x += 40.0f;
  EXPECT_NEAR(BoardMotion(v.board_left, shifted, v.size()), 40.0 / 800.0, 1e-6);  // diagonal 800 px
  EXPECT_TRUE(std::isinf(BoardMotion(v.board_left, BoardView{}, v.size())));
}

TEST(CalibrationSession, AutoCaptureTakesAStillBoardOnceAndAMovedOneAgain) {
  const std::vector<PairView>& views = Views();
  const PairView& a = views[0];
  ASSERT_TRUE(a.found_both());
  // The next view whose board moved by more than the rule's threshold.
  const PairView* b = nullptr;
  for (const PairView& v : views) {
    if (v.found_both() && BoardMotion(v.board_left, a.board_left, a.size()) > 0.15) {
      b = &v;
      break;
    }
  }
  ASSERT_NE(b, nullptr);
  const CaptureRules rules;
  EXPECT_FALSE(ShouldAutoCapture(a, nullptr, nullptr, rules)) << "no previous detection: cannot know it is still";
  EXPECT_TRUE(ShouldAutoCapture(a, &a, nullptr, rules)) << "still, nothing captured yet";
  EXPECT_FALSE(ShouldAutoCapture(a, &a, &a, rules)) << "the same view as the last capture";
  EXPECT_TRUE(ShouldAutoCapture(*b, b, &a, rules)) << "held still and moved since the last capture";
  EXPECT_FALSE(ShouldAutoCapture(*b, &a, nullptr, rules)) << "moving: it jumped since the previous detection";
  CaptureRules no_still = rules;
  no_still.max_motion_while_still = -1;
  EXPECT_TRUE(ShouldAutoCapture(*b, &a, &a, no_still));
  PairView half = a;
  half.board_right = BoardView{};
  EXPECT_FALSE(ShouldAutoCapture(half, &half, nullptr, rules)) << "not in both images";
}

TEST(CalibrationSession, DetectorRunsTheNewestWaitingPairAndDropsTheOlder) {
  const std::vector<PairView>& views = Views();
  AsyncBoardDetector detector;
  EXPECT_FALSE(detector.busy());
  EXPECT_FALSE(detector.Poll().has_value());
  const std::int64_t s1 = detector.Submit(views[0].left, views[0].right, "one", kBoard, 0);
  const std::int64_t s2 = detector.Submit(views[1].left, views[1].right, "two", kBoard, 0);  // waits
  const std::int64_t s3 = detector.Submit(views[2].left, views[2].right, "three", kBoard, 0);  // replaces two
  EXPECT_TRUE(detector.busy());
  EXPECT_LT(s1, s2);
  EXPECT_LT(s2, s3);
  detector.Wait();
  std::optional<PairView> r = detector.Poll();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->sequence, s1);
  EXPECT_EQ(r->label, "one");
  EXPECT_EQ(r->board_left.corners_px, views[0].board_left.corners_px);  // as the synchronous call
  detector.Wait();
  r = detector.Poll();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->sequence, s3);
  EXPECT_EQ(r->board_right.corners_px, views[2].board_right.corners_px);
  EXPECT_FALSE(detector.busy());
  EXPECT_FALSE(detector.Poll().has_value());
}

TEST(CalibrationSession, CaptureRefusesWhatCannotCalibrateAndRemoveUpdatesCoverage) {
  CalibrationSession session;
  PairView half = Views()[0];
  half.board_right = BoardView{};
  EXPECT_EQ(session.Capture(half), "the board was not found in the right image");
  EXPECT_EQ(session.Capture(PairView{}), "no pair to capture");
  EXPECT_EQ(session.Capture(Views()[0]), "");
  EXPECT_EQ(session.Capture(Views()[1]), "");
  PairView small = Views()[2];
  cv::resize(small.left, small.left, cv::Size(320, 240));
  cv::resize(small.right, small.right, cv::Size(320, 240));
  EXPECT_EQ(session.Capture(small), "640x480 pairs were captured, this one is 320x240");
  EXPECT_EQ(session.StartCalibration(), "capture at least 3 pairs first (2 captured)");
  EXPECT_FALSE(session.calibrating());
  const int both = session.coverage_left().filled_cells();
  session.Remove(0);
  EXPECT_LT(session.coverage_left().filled_cells(), both + 1);
  session.Remove(0);
  session.Remove(5);  // out of range: nothing
  EXPECT_EQ(session.coverage_left().filled_cells(), 0);
  EXPECT_EQ(session.coverage_right().filled_cells(), 0);
  // A new board drops the captures (their corners are of the old board); bad boards are refused.
  EXPECT_EQ(session.Capture(Views()[0]), "");
  session.SetBoard({cv::Size(9, 6), 0.03});
  EXPECT_EQ(session.captures().size(), 1u);
  session.SetBoard({cv::Size(7, 5), 0.03});
  EXPECT_TRUE(session.captures().empty());
  EXPECT_THROW(session.SetBoard({cv::Size(1, 5), 0.03}), std::invalid_argument);
  EXPECT_THROW(session.SetBoard({cv::Size(9, 6), 25.0}), std::invalid_argument);  // mm given as m
  EXPECT_EQ(session.board().inner_corners, cv::Size(7, 5));
  EXPECT_EQ(session.Capture(Views()[0]), "the corners were found for another board size; detect again");
  EXPECT_THROW(session.Save("/tmp/never.yml"), std::invalid_argument);
}

TEST(CalibrationSession, CalibratesTheThirteenPairsBelowOnePixel) {
  CalibrationSession session;
  session.SetBoard({kBoard, 0.025});
  int captured = 0;
  for (const PairView& v : Views()) captured += session.Capture(v).empty() ? 1 : 0;
  EXPECT_EQ(captured, 13);
  EXPECT_GT(session.coverage_left().filled_cells(), 0);
  EXPECT_GT(session.coverage_right().filled_cells(), 0);
  // The board was moved over most of the view in this set.
  EXPECT_GT(session.coverage_left().filled_fraction(), 0.5);
  EXPECT_GT(session.coverage_right().filled_fraction(), 0.5);

  ASSERT_EQ(session.StartCalibration(), "");
  EXPECT_EQ(session.StartCalibration(), "a calibration is already running");
  session.WaitForCalibration();
  ASSERT_TRUE(session.Poll());
  EXPECT_FALSE(session.calibrating());
  ASSERT_EQ(session.error(), "");
  ASSERT_TRUE(session.result().has_value());
  const StereoCalibrationResult& r = *session.result();
  EXPECT_EQ(r.pairs_used, captured);
  EXPECT_EQ(session.result_labels().size(), static_cast<std::size_t>(captured));
  EXPECT_LT(r.rms_reprojection_error_px, 1.0);
  EXPECT_LT(r.left_rms_px, 1.0);
  EXPECT_LT(r.right_rms_px, 1.0);
  EXPECT_LT(r.epipolar_error_mean_px, 0.5);
  // The sample rig: two cameras a few centimetres apart, side by side (|T| mostly along x).
  EXPECT_GT(r.calibration.baseline_m(), 0.03);
  EXPECT_LT(r.calibration.baseline_m(), 0.3);
  EXPECT_GT(std::abs(r.calibration.p_CrCl.x()), 0.9 * r.calibration.baseline_m());

  // The rectified view: the board found again in each half lies on the same rows.
  const PairView& v = Views()[3];
  const cv::Mat side = session.RectifiedSideBySide(v.left, v.right, 0);
  ASSERT_EQ(side.size(), cv::Size(1280, 480));
  std::vector<cv::Point2f> cl, cr;
  cv::Mat grey;
  cv::cvtColor(side, grey, cv::COLOR_BGR2GRAY);
  ASSERT_TRUE(cv::findChessboardCorners(grey(cv::Rect(0, 0, 640, 480)), kBoard, cl));
  ASSERT_TRUE(cv::findChessboardCorners(grey(cv::Rect(640, 0, 640, 480)), kBoard, cr));
  const bool same_order = cv::norm(cl.front() - cr.front()) < cv::norm(cl.front() - cr.back());
  double worst_dy = 0.0;
  for (std::size_t i = 0; i < cl.size(); ++i)
    worst_dy = std::max(worst_dy, std::abs(static_cast<double>(cl[i].y - cr[same_order ? i : cr.size() - 1 - i].y)));
  EXPECT_LT(worst_dy, 1.5);  // unrefined corners; the refined epipolar error is the result's
  // Before rectification the rows differ by more: the check can fail.
  double raw_dy = 0.0;
  for (std::size_t i = 0; i < v.board_left.corners_px.size(); ++i)
    raw_dy = std::max(raw_dy, std::abs(static_cast<double>(v.board_left.corners_px[i].y - v.board_right.corners_px[i].y)));
  EXPECT_GT(raw_dy, 2.0 * worst_dy);
  // Lines every 32 px: row 16 is green across both halves.
  const cv::Mat lined = session.RectifiedSideBySide(v.left, v.right, 32);
  EXPECT_EQ(lined.at<cv::Vec3b>(16, 5)[1], 220);
  EXPECT_EQ(lined.at<cv::Vec3b>(16, 1275)[1], 220);
  EXPECT_THROW(session.RectifiedSideBySide(cv::Mat(240, 320, CV_8UC3), cv::Mat(240, 320, CV_8UC3)), std::invalid_argument);

  // Saved as `quadsight-cli calibrate` writes it, read back with the project's loader.
  TempDir dir;
  const std::string path = (dir.path() / "stereo.yml").string();
  session.Save(path);
  const StereoCalibration back = LoadOpenCvStereoCalibration(path);
  EXPECT_EQ(back.left.fx_px, r.calibration.left.fx_px);
  EXPECT_EQ(back.right.cy_px, r.calibration.right.cy_px);
  EXPECT_EQ(back.p_CrCl, r.calibration.p_CrCl);
  EXPECT_EQ(back.left.width_px, 640);
  ASSERT_TRUE(back.rectification.has_value());
  EXPECT_THROW(session.Save((dir.path() / "no/such/dir/x.yml").string()), CalibrationError);
}

}  // namespace
}  // namespace qs::ui
