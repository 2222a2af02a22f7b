// `quadsight-cli calibrate --pairs DIR --board 9x6 --square 0.025 --out F.yml`: stereo
// calibration from chessboard pairs (leftNN / rightNN images matched by the rest of their name),
// written in OpenCV's FileStorage format, with a short report on stdout. The calibration's
// uncertainty (a bootstrap over the views, chessboard_calibration.h) is written with it under
// `uncertainty`; `height --calib` and the live sources put it into every estimate's sigma.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "app/cli/command.h"
#include "app/number_options.h"
#include "core/io/pair_files.h"
#include "core/io/calibration_opencv.h"
#include "core/io/chessboard_calibration.h"
#include "core/io/image_file.h"

namespace qs::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateOptions {
  std::string pairs_dir;
  std::string board;  // required: a wrong board or square size gives a wrong rig, not an error
  double square_m = 0.0;
  std::string out_path;
  bool force = false;  // write a calibration above the quality thresholds anyway
  int bootstrap_rounds = 50;  // 0: no uncertainty written
  std::uint64_t seed = 1;
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli calibrate: " << message << "\n";
  return 2;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// "9x6" -> inner corners per row x per column.
bool ParseBoard(const std::string& text, cv::Size* board) {
  const auto x = Lower(text).find('x');
  if (x == std::string::npos) return false;
  try {
    std::size_t used_w = 0, used_h = 0;
    const std::string w = text.substr(0, x), h = text.substr(x + 1);
    const int cols = std::stoi(w, &used_w), rows = std::stoi(h, &used_h);
    if (used_w != w.size() || used_h != h.size() || cols < kMinBoardCorners ||
        rows < kMinBoardCorners || cols > 1000 || rows > 1000 || !std::isdigit(static_cast<unsigned char>(w[0])) ||
        !std::isdigit(static_cast<unsigned char>(h[0])))
      return false;
    *board = cv::Size(cols, rows);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

NumberRange SquareRange() {
  NumberRange r = NumberRange::Between(0.0, 1.0, "m");
  r.min_inclusive = false;
  return r;
}

int RunCalibrate(const CalibrateOptions& o) {
  cv::Size board;
  if (!ParseBoard(o.board, &board)) {
    return Fail(
        "--board: expected inner corners per row x per column, e.g. 9x6 (each from 3 to 1000), got '" +
        o.board + "'");
  }
  const double square_m = o.square_m;
  std::error_code ec;
  if (!fs::is_directory(o.pairs_dir, ec)) {
    return Fail("--pairs: expected a folder of leftNN/rightNN images, got '" + o.pairs_dir + "' (" +
                (fs::exists(o.pairs_dir, ec) ? "not a folder" : "no such folder") + ")");
  }
  // The output folder must exist and be writable before the work starts.
  const fs::path out_dir = fs::absolute(fs::path(o.out_path), ec).parent_path();
  if (o.out_path.empty() || fs::is_directory(o.out_path, ec) || !fs::is_directory(out_dir, ec) ||
      access(out_dir.c_str(), W_OK) != 0) {
    return Fail("--out: cannot write '" + o.out_path + "' (" +
                (fs::is_directory(o.out_path, ec) ? "it is a folder"
                 : !fs::is_directory(out_dir, ec) ? "no such folder " + out_dir.string()
                                                  : "folder not writable") +
                ")");
  }

  std::vector<NamedImagePair> names;
  try {
    names = FindLeftRightPairs(o.pairs_dir);
  } catch (const fs::filesystem_error& e) {
    return Fail("--pairs: cannot list '" + o.pairs_dir + "': " + e.code().message());
  }
  if (names.empty()) {
    return Fail("--pairs: expected left*/right* .png or .jpg images with matching suffixes in '" +
                o.pairs_dir + "', got none");
  }
  std::vector<std::pair<cv::Mat, cv::Mat>> images;
  for (const auto& p : names) {
    try {
      cv::Mat left = ReadImage(p.left, ImageMode::kGrey, "left image");  // left first: its error first
      images.emplace_back(std::move(left), ReadImage(p.right, ImageMode::kGrey, "right image"));
    } catch (const InputError& e) {
      return Fail(e.what());
    }
  }

  StereoCalibrationResult r;
  try {
    r = CalibrateStereoFromChessboards(images, board, square_m);
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }
  std::string duplicates;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (r.duplicate_of[i] >= 0) {
      duplicates += (duplicates.empty() ? "" : " ") + names[i].key + " (= " +
                    names[static_cast<std::size_t>(r.duplicate_of[i])].key + ")";
    }
  }
  std::optional<CalibrationBootstrap> bootstrap;
  if (o.bootstrap_rounds > 0) {
    try {
      CalibrationBootstrapOptions bo;
      bo.rounds = o.bootstrap_rounds;
      bo.seed = o.seed;
      bootstrap = BootstrapStereoCalibration(r, bo);
      r.calibration.uncertainty = bootstrap->uncertainty;
    } catch (const std::invalid_argument& e) {
      return Fail(std::string("--bootstrap: ") + e.what());
    }
  }
  const std::string problem = CalibrationQualityProblem(r);
  if (!problem.empty() && !o.force) {
    return Fail("calibration refused, " + o.out_path + " not written: " + problem +
                " (--force writes it anyway)");
  }
  if (!problem.empty()) std::cerr << "quadsight-cli calibrate: warning: " << problem << " (written: --force)\n";
  try {
    SaveOpenCvStereoCalibration(r.calibration, o.out_path);
  } catch (const CalibrationError& e) {
    return Fail(std::string("--out: ") + e.what());
  }

  std::string skipped;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!r.pair_used[i] && r.duplicate_of[i] < 0) skipped += (skipped.empty() ? "" : " ") + names[i].key;
  }
  char line[160];
  std::cout << "pairs used: " << r.pairs_used << " of " << names.size()
            << (skipped.empty() ? "" : " (board not found in both images of: " + skipped + ")")
            << (duplicates.empty() ? "" : " (repeated views, counted once: " + duplicates + ")")
            << "\n";
  std::snprintf(line, sizeof line,
                "rms reprojection error: %.3f px (left alone %.3f, right alone %.3f)\n",
                r.rms_reprojection_error_px, r.left_rms_px, r.right_rms_px);
  std::cout << line;
  std::snprintf(line, sizeof line, "rectified epipolar error: mean %.3f px, max %.3f px\n",
                r.epipolar_error_mean_px, r.epipolar_error_max_px);
  std::cout << line;
  std::snprintf(line, sizeof line, "baseline: %.5f m\n", r.calibration.baseline_m());
  std::cout << line;
  if (bootstrap) {
    const StereoCalibrationUncertainty& u = bootstrap->uncertainty;
    std::snprintf(line, sizeof line,
                  "uncertainty (bootstrap, %d rounds, seed %llu, %.2f s): focal %.3f %%, baseline %.3f %%, "
                  "principal point %.2f px,\n",
                  bootstrap->rounds, static_cast<unsigned long long>(o.seed), bootstrap->seconds, 100 * u.focal_rel,
                  100 * u.baseline_rel, u.principal_px);
    std::cout << line;
    std::snprintf(line, sizeof line,
                  "  rotation about x %.4f deg, y %.4f deg, z %.4f deg; disparity offset at infinity %.3f px\n",
                  u.rotation_rad.x() * 180 / M_PI, u.rotation_rad.y() * 180 / M_PI, u.rotation_rad.z() * 180 / M_PI,
                  bootstrap->disparity_offset_px);
    std::cout << line;
  }
  std::cout << "wrote " << o.out_path << "\n";
  return 0;
}

}  // namespace

void RegisterCalibrateCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand("calibrate",
                                     "Stereo calibration from chessboard pairs (leftNN/rightNN "
                                     "images), written in OpenCV's format (K1 D1 K2 D2 R T R1 R2 P1 P2 Q, "
                                     "image size, rms) with its bootstrap uncertainty (key uncertainty)");
  cmd->add_option("--pairs", o->pairs_dir,
                  "folder of left*/right* .png or .jpg images, paired by the rest of the name")
      ->required();
  cmd->add_option("--board", o->board, "inner corners per row x per column, e.g. 9x6")->required();
  app::AddNumber(cmd, "--square", &o->square_m, SquareRange(), "side of a chessboard square, e.g. 0.025")->required();
  cmd->add_option("--out", o->out_path, "calibration file to write (.yml, .xml or .json)")
      ->required();
  cmd->add_option("--bootstrap", o->bootstrap_rounds,
                  "bootstrap rounds for the calibration's uncertainty (views resampled with replacement, each "
                  "round one cv::stereoCalibrate; 0: none). Written under `uncertainty`: standard deviations of "
                  "the focal length and the baseline (fractions), each camera's principal point (px), "
                  "the right camera's rotation about the rectified x, y, z (rad)")
      ->check(CLI::Range(0, 100000))
      ->default_val(50);
  cmd->add_option("--seed", o->seed, "seed of the bootstrap's draws (the same seed, the same uncertainty)")
      ->default_val(1);
  cmd->add_flag("--force", o->force,
                "write the calibration even when its rms reprojection error exceeds 1 px or its "
                "rectified epipolar error 2 px (refused otherwise, exit 2)");
  cmd->callback([&action, o] { action = [o] { return RunCalibrate(*o); }; });
}

}  // namespace qs::cli
