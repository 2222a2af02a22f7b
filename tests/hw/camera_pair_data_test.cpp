// The camera-pair sources on real data (../shared/data): OpenCV's 640x480 chessboard pairs and a
// stereo calibration made from them by the project's chessboard calibration. After the
// sources' rectification the board's corners of a pair lie on the same rows, as with OpenCV's
// stereoRectify + remap done directly; a calibration for another size is refused naming both.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/hw/hw_sources.h"
#include "core/hw/image_folder_source.h"
#include "core/io/calibration.h"
#include "core/pipeline/devices.h"
#include "core/pipeline/source_registry.h"
#include "core/pipeline/station_runner.h"

namespace qs {
namespace {

std::string Data(const std::string& p) {
  return std::string(QS_DATA_DIR) + "/" + p;
}
std::string Pairs() {
  return Data("stereo/opencv_chessboard_pairs");
}
const std::vector<std::string>& Tags() {
  static const std::vector<std::string> tags{"01", "02", "03", "04", "05", "06", "07",
                                             "08", "09", "11", "12", "13", "14"};
  return tags;
}

// A stereo calibration of the chessboard pairs (computed once), saved twice: with R1 R2 P1 P2
// and without them (the source then rectifies itself).
struct Calibrated {
  StereoCalibration calib;
  std::string with_rect, without_rect;
};
const Calibrated& Calibration() {
  static const Calibrated c = [] {
    std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
    for (const std::string& t : Tags())
      pairs.emplace_back(cv::imread(Pairs() + "/left" + t + ".jpg", cv::IMREAD_GRAYSCALE),
                         cv::imread(Pairs() + "/right" + t + ".jpg", cv::IMREAD_GRAYSCALE));
    Calibrated out;
    out.calib = CalibrateStereoFromChessboards(pairs, cv::Size(9, 6), 0.025).calibration;
    out.with_rect = ::testing::TempDir() + "qs_camera_pair_data_rect.yml";
    out.without_rect = ::testing::TempDir() + "qs_camera_pair_data_norect.yml";
    SaveOpenCvStereoCalibration(out.calib, out.with_rect);
    StereoCalibration bare = out.calib;
    bare.rectification.reset();
    SaveOpenCvStereoCalibration(bare, out.without_rect);
    return out;
  }();
  return c;
}

// Mean and max |y_left - y_right| of the board's corners; false when the board is not found.
bool RowError(const cv::Mat& left, const cv::Mat& right, double* mean, double* max) {
  std::vector<cv::Point2f> cl, cr;
  if (!cv::findChessboardCorners(left, cv::Size(9, 6), cl) ||
      !cv::findChessboardCorners(right, cv::Size(9, 6), cr))
    return false;
  cv::Mat gl, gr;
  cv::cvtColor(left, gl, cv::COLOR_BGR2GRAY);
  cv::cvtColor(right, gr, cv::COLOR_BGR2GRAY);
  const cv::TermCriteria term(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01);
  cv::cornerSubPix(gl, cl, cv::Size(5, 5), cv::Size(-1, -1), term);
  cv::cornerSubPix(gr, cr, cv::Size(5, 5), cv::Size(-1, -1), term);
  if ((cl.back() - cl.front()).dot(cr.back() - cr.front()) < 0) std::reverse(cr.begin(), cr.end());
  *mean = 0;
  *max = 0;
  for (std::size_t i = 0; i < cl.size(); ++i) {
    const double dy = std::abs(cl[i].y - cr[i].y);
    *mean += dy / static_cast<double>(cl.size());
    *max = std::max(*max, dy);
  }
  return true;
}

SourceRegistry Registry() {
  SourceRegistry r;
  RegisterHardwareSources(&r);
  return r;
}

TEST(CameraPairData, ImagesFolderLoopsOverTheChessboardPairs) {
  auto source = Registry().Make(SourceSpec::Parse("images:" + Pairs() + ";rate_hz=4"), Config{});
  auto* folder = dynamic_cast<ImageFolderSource*>(source.get());
  ASSERT_NE(folder, nullptr);
  ASSERT_EQ(folder->pair_count(), 13u);
  EXPECT_EQ(folder->files()[9].first,
            Pairs() + "/left11.jpg");  // leftNN with its rightNN, in order
  EXPECT_EQ(folder->files()[9].second, Pairs() + "/right11.jpg");
  EXPECT_DOUBLE_EQ(source->pacing_period_s(), 0.25);
  const cv::Mat left01 = cv::imread(Pairs() + "/left01.jpg", cv::IMREAD_COLOR);
  std::optional<FramePair> first;
  for (int k = 0; k < 14; ++k) {
    std::optional<FramePair> p = source->Next();
    ASSERT_TRUE(p);
    EXPECT_EQ(p->t_ns, k * 250'000'000LL);
    EXPECT_EQ(p->left.type(), CV_8UC3);  // grey files as BGR
    EXPECT_FALSE(p->attitude.valid);
    EXPECT_EQ(p->left_jpeg_quality, 50);  // every file carries table K.1 itself (jpeg_quality_data_test)
    EXPECT_EQ(p->right_jpeg_quality, 50);
    if (k == 0) {
      first = p;
      EXPECT_EQ(cv::norm(p->left, left01, cv::NORM_INF), 0.0);  // not rectified without calib
    }
    if (k == 13) {
      EXPECT_EQ(cv::norm(p->left, first->left, cv::NORM_INF), 0.0);  // the loop
    }
  }
  const auto st = dynamic_cast<DeviceReporter*>(source.get())->device_status();
  ASSERT_EQ(st.size(), 1u);
  bool said = false;
  for (const auto& [k, v] : st[0].details)
    said = said || (k == "calibration" && v.find("not rectified") != std::string::npos);
  EXPECT_TRUE(said);
}

TEST(CameraPairData, AListOfPairsAsHeightListReadsThem) {
  const std::string dir = ::testing::TempDir() + "qs_camera_pair_list";
  std::filesystem::create_directories(dir);
  {
    std::ofstream out(dir + "/pairs.csv");
    out << "left,right,note\n"
        << Pairs() << "/left03.jpg," << Pairs() << "/right03.jpg,x\n\n"
        << Pairs() << "/left05.jpg," << Pairs() << "/right05.jpg,y\n";
  }
  ImageFolderSource source(dir, {});
  ASSERT_EQ(source.pair_count(), 2u);
  EXPECT_EQ(source.files()[1].second, Pairs() + "/right05.jpg");
  {
    std::ofstream out(dir + "/pairs.csv");
    out << "l,r\na.png,b.png\n";
  }
  try {
    ImageFolderSource bad(dir, {});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pairs.csv:1: expected a header with columns left,right"),
              std::string::npos)
        << e.what();
  }
}

// The rectified pairs: corners on the same rows (well under 1 px), as OpenCV's own
// stereoRectify + initUndistortRectifyMap + remap gives them; the raw pairs are far from it.
TEST(CameraPairData, RectifiedChessboardCornersLieOnTheSameRows) {
  const Calibrated& c = Calibration();
  for (const std::string* file : {&c.with_rect, &c.without_rect}) {
    auto source =
        Registry().Make(SourceSpec::Parse("images:" + Pairs() + ";calib=" + *file), Config{});
    // OpenCV directly, from the calibration's K, D, R, T.
    const StereoCalibration& k = c.calib;
    cv::Mat K1(3, 3, CV_64F), K2(3, 3, CV_64F), R(3, 3, CV_64F), T(3, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        K1.at<double>(i, j) = k.left.K()(i, j);
        K2.at<double>(i, j) = k.right.K()(i, j);
        R.at<double>(i, j) = k.R_CrCl(i, j);
      }
      T.at<double>(i) = k.p_CrCl(i);
    }
    const cv::Mat D1(k.left.distortion.ToOpenCv()), D2(k.right.distortion.ToOpenCv());
    cv::Mat R1, R2, P1, P2, Q, m1l, m2l, m1r, m2r;
    cv::stereoRectify(K1, D1, K2, D2, cv::Size(640, 480), R, T, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 0);
    cv::initUndistortRectifyMap(K1, D1, R1, P1, cv::Size(640, 480), CV_32FC1, m1l, m2l);
    cv::initUndistortRectifyMap(K2, D2, R2, P2, cv::Size(640, 480), CV_32FC1, m1r, m2r);
    double sum_src = 0, sum_cv = 0, sum_raw = 0, worst_src = 0;
    int boards = 0;
    for (std::size_t i = 0; i < Tags().size(); ++i) {
      std::optional<FramePair> p = source->Next();
      ASSERT_TRUE(p);
      const cv::Mat l = cv::imread(Pairs() + "/left" + Tags()[i] + ".jpg", cv::IMREAD_COLOR);
      const cv::Mat r = cv::imread(Pairs() + "/right" + Tags()[i] + ".jpg", cv::IMREAD_COLOR);
      cv::Mat cl, cr;
      cv::remap(l, cl, m1l, m2l, cv::INTER_LINEAR);
      cv::remap(r, cr, m1r, m2r, cv::INTER_LINEAR);
      double ms = 0, xs = 0, mc = 0, xc = 0, mr = 0, xr = 0;
      if (!RowError(p->left, p->right, &ms, &xs) || !RowError(cl, cr, &mc, &xc) ||
          !RowError(l, r, &mr, &xr))
        continue;
      ++boards;
      sum_src += ms;
      sum_cv += mc;
      sum_raw += mr;
      worst_src = std::max(worst_src, xs);
    }
    ASSERT_GE(boards, 8) << *file;
    const double mean_src = sum_src / boards, mean_cv = sum_cv / boards,
                 mean_raw = sum_raw / boards;
    std::printf(
        "%s: %d boards, row error mean %.3f px (max %.3f) after the source, %.3f px OpenCV direct, "
        "%.2f px raw\n",
        file == &c.with_rect ? "calib with R1 P1" : "calib without R1 P1", boards, mean_src,
        worst_src, mean_cv, mean_raw);
    EXPECT_LT(mean_src, 0.3);
    EXPECT_LT(worst_src, 1.0);
    EXPECT_NEAR(mean_src, mean_cv, 0.05);
    EXPECT_GT(mean_raw, 3 * mean_src + 0.5);  // rectification did the work
  }
}

TEST(CameraPairData, TheRectifiedRigForThePipelineIsTheCalibrations) {
  const Calibrated& c = Calibration();
  Config config;
  const std::optional<StereoRig> rig =
      StereoRigForSource(SourceSpec::Parse("images:" + Pairs() + ";calib=" + c.with_rect), config);
  ASSERT_TRUE(rig);
  const StereoRig expected = RectifiedStereoRig(c.calib);
  EXPECT_DOUBLE_EQ(rig->camera.fx_px, expected.camera.fx_px);
  EXPECT_DOUBLE_EQ(rig->camera.cx_px, expected.camera.cx_px);
  EXPECT_DOUBLE_EQ(rig->baseline_m, expected.baseline_m);
  EXPECT_NEAR(rig->baseline_m, c.calib.baseline_m(), 1e-9);
  EXPECT_FALSE(StereoRigForSource(SourceSpec::Parse("images:" + Pairs()), config));
  EXPECT_FALSE(StereoRigForSource(SourceSpec::Parse("sim"), config));
  auto source =
      Registry().Make(SourceSpec::Parse("images:" + Pairs() + ";calib=" + c.with_rect), config);
  const auto* folder = dynamic_cast<ImageFolderSource*>(source.get());
  ASSERT_TRUE(folder && folder->rectified_rig());
  EXPECT_DOUBLE_EQ(folder->rectified_rig()->camera.fx_px, expected.camera.fx_px);
  const std::optional<FramePair> p = source->Next();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->left_jpeg_quality, 50);  // rectified pixels, still the files' compression
  EXPECT_EQ(p->right_jpeg_quality, 50);
}

TEST(CameraPairData, ACalibrationForAnotherSizeIsRefusedNamingBoth) {
  const Calibrated& c = Calibration();
  const std::string dir = ::testing::TempDir() + "qs_camera_pair_small";
  std::filesystem::create_directories(dir);
  cv::Mat small;
  cv::resize(cv::imread(Pairs() + "/left01.jpg"), small, cv::Size(320, 240));
  cv::imwrite(dir + "/left01.png", small);
  cv::imwrite(dir + "/right01.png", small);
  try {
    Registry().Make(SourceSpec::Parse("images:" + dir + ";calib=" + c.with_rect), Config{});
    ADD_FAILURE() << "a 640x480 calibration accepted for 320x240 images";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("640x480"), std::string::npos) << m;
    EXPECT_NE(m.find("320x240"), std::string::npos) << m;
  }
  // And for two videos of that size.
  const std::string l = dir + "/l.avi", r = dir + "/r.avi";
  for (const std::string& path : {l, r}) {
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, small.size());
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 3; ++i) w.write(small);
  }
  try {
    Registry().Make(SourceSpec::Parse("videos:" + l + "," + r + ";calib=" + c.with_rect), Config{});
    ADD_FAILURE() << "a 640x480 calibration accepted for 320x240 videos";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("640x480"), std::string::npos) << m;
    EXPECT_NE(m.find("320x240"), std::string::npos) << m;
  }
}

// The station runner on a calibrated folder: the source brings its rectified rig
// (FrameSource::stereo_rig, in the config's mount), the runner builds the pipeline with it, the
// snapshots carry the rectified focal length and baseline, and the pair's status is published. A
// pipeline forced onto another rig (PipelineOptions::stereo_rig) is reported, loudly.
TEST(CameraPairData, TheRunnerEstimatesWithTheSourcesRectifiedRigAndShowsTheStatus) {
  const Calibrated& c = Calibration();
  const SourceRegistry registry = Registry();
  const SourceSpec spec = SourceSpec::Parse("images:" + Pairs() + ";calib=" + c.with_rect);
  Config config;
  config.stereo.mount.offset_m = {0.05, 0.0, -0.02};
  PipelineOptions options;
  options.dense_disparity = false;
  StationRunner runner(registry, config, spec, options, /*threaded=*/false);
  for (int i = 0; i < 3; ++i) runner.Pump();
  const RunnerStatus st = runner.status();
  ASSERT_TRUE(st.running) << st.error;
  EXPECT_EQ(st.frames, 3);
  ASSERT_EQ(st.devices.size(), 1u);
  bool calibrated = false;
  for (const auto& [k, v] : st.devices[0].details)
    calibrated = calibrated || (k == "calibration" && v.find(c.with_rect) != std::string::npos);
  EXPECT_TRUE(calibrated);
  EXPECT_EQ(st.devices[0].last_error, "");
  const auto snap = runner.Latest();
  ASSERT_TRUE(snap);
  const StereoRig expected = RectifiedStereoRig(c.calib);
  EXPECT_DOUBLE_EQ(snap->fx_px, expected.camera.fx_px);
  EXPECT_DOUBLE_EQ(snap->baseline_m, expected.baseline_m);
  EXPECT_FALSE(snap->attitude.valid);  // no attitude: level assumed

  // The source's rig is the helper's, in the config's mount.
  auto source = registry.Make(spec, config);
  const std::optional<StereoRig> rig = source->stereo_rig();
  const std::optional<StereoRig> helper = StereoRigForSource(spec, config);
  ASSERT_TRUE(rig && helper);
  EXPECT_DOUBLE_EQ(rig->camera.cy_px, helper->camera.cy_px);
  EXPECT_TRUE(rig->X_BS.translation().isApprox(config.MakeStereoRig().X_BS.translation()));
  EXPECT_TRUE(rig->X_BS.translation().isApprox(Eigen::Vector3d(0.05, 0.0, -0.02)));

  // Another rig forced on the pipeline: a loud status, not a silently wrong height.
  PipelineOptions forced = options;
  forced.stereo_rig = config.MakeStereoRig();
  StationRunner wrong(registry, config, spec, forced, /*threaded=*/false);
  wrong.Pump();
  const RunnerStatus bad = wrong.status();
  ASSERT_EQ(bad.devices.size(), 1u);
  EXPECT_NE(bad.devices[0].last_error.find("not the calibration's rectified fx"), std::string::npos)
      << bad.devices[0].last_error;
}

// Two videos of the chessboard pairs through the calibrated "videos" source: rectified too.
TEST(CameraPairData, TwoVideosOfTheChessboardPairsAreRectified) {
  const Calibrated& c = Calibration();
  const std::string dir = ::testing::TempDir() + "qs_camera_pair_board_videos";
  std::filesystem::create_directories(dir);
  const std::string l = dir + "/l.avi", r = dir + "/r.avi";
  for (const std::string& side : {std::string("left"), std::string("right")}) {
    cv::VideoWriter w(side == "left" ? l : r, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                      cv::Size(640, 480));
    ASSERT_TRUE(w.isOpened());
    for (const std::string& t : Tags())
      w.write(cv::imread(Pairs() + "/" + side + t + ".jpg", cv::IMREAD_COLOR));
  }
  auto source = Registry().Make(
      SourceSpec::Parse("videos:" + l + "," + r + ";calib=" + c.with_rect), Config{});
  int boards = 0, pairs = 0;
  double sum = 0;
  while (std::optional<FramePair> p = source->Next()) {
    ++pairs;
    EXPECT_FALSE(p->left_jpeg);  // rectified pixels are not the file's bytes
    double mean = 0, max = 0;
    if (!RowError(p->left, p->right, &mean, &max)) continue;
    ++boards;
    sum += mean;
  }
  EXPECT_EQ(pairs, 13);
  ASSERT_GE(boards, 8);
  EXPECT_LT(sum / boards, 0.5);  // MJPG-compressed, still well under a pixel
}

}  // namespace
}  // namespace qs
