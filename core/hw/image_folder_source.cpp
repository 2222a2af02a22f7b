#include "core/hw/image_folder_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "core/hw/camera_calibration.h"
#include "core/io/pair_files.h"
#include "core/hw/camera_pair_source.h"
#include "core/io/image_file.h"

namespace fs = std::filesystem;

namespace qs {
namespace {


std::vector<std::pair<std::string, std::string>> FromList(const fs::path& list) {
  std::ifstream in(list);
  if (!in) throw std::invalid_argument(list.string() + ": cannot read the list");
  std::string line;
  if (!std::getline(in, line))
    throw std::invalid_argument(list.string() + ": empty list (expected a header: left,right)");
  const std::vector<std::string> header = SplitCsvLine(line);
  int cl = -1, cr = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "left") cl = static_cast<int>(i);
    if (header[i] == "right") cr = static_cast<int>(i);
  }
  if (cl < 0 || cr < 0)
    throw std::invalid_argument(
        list.string() + ":1: expected a header with columns left,right (got '" + line + "')");
  std::vector<std::pair<std::string, std::string>> out;
  const fs::path base = list.parent_path();
  auto resolve = [&](const std::string& p) {
    const fs::path path(p);
    return (path.is_absolute() || base.empty() ? path : base / path).string();
  };
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.find_first_not_of(" \r\t") == std::string::npos) continue;
    const std::vector<std::string> f = SplitCsvLine(line);
    const auto need = static_cast<std::size_t>(std::max(cl, cr));
    if (f.size() <= need || f[static_cast<std::size_t>(cl)].empty() ||
        f[static_cast<std::size_t>(cr)].empty())
      throw std::invalid_argument(list.string() + ":" + std::to_string(row) +
                                  ": expected a left and a right path");
    out.emplace_back(resolve(f[static_cast<std::size_t>(cl)]),
                     resolve(f[static_cast<std::size_t>(cr)]));
  }
  if (out.empty()) throw std::invalid_argument(list.string() + ": no pairs in the list");
  return out;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> FindImagePairs(const std::string& dir_or_list) {
  std::error_code ec;
  const fs::path path(dir_or_list);
  if (fs::is_regular_file(path, ec)) {
    if (path.extension() != ".csv")
      throw std::invalid_argument("images:" + dir_or_list +
                                  ": expected a folder or a .csv list of pairs");
    return FromList(path);
  }
  if (!fs::is_directory(path, ec))
    throw std::invalid_argument("images:" + dir_or_list + ": no such folder");
  std::vector<fs::path> csvs;
  for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
    if (!e.is_regular_file(ec)) continue;
    if (e.path().extension() == ".csv") csvs.push_back(e.path());
  }
  std::sort(csvs.begin(), csvs.end());
  if (fs::is_regular_file(path / "pairs.csv", ec)) return FromList(path / "pairs.csv");
  if (csvs.size() == 1) return FromList(csvs.front());
  if (csvs.size() > 1)
    throw std::invalid_argument("images:" + dir_or_list +
                                ": several .csv files and no pairs.csv: name the list itself");
  std::vector<std::pair<std::string, std::string>> out;
  for (const NamedImagePair& p :
       FindLeftRightPairs(path.string(), {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm"}))
    out.emplace_back(p.left, p.right);
  if (out.empty())
    throw std::invalid_argument(
        "images:" + dir_or_list +
        ": no pairs (expected a list pairs.csv with columns left,right, or leftNN/rightNN images)");
  return out;
}

ImageFolderSource::ImageFolderSource(const std::string& dir_or_list, ImageFolderOptions options)
    : path_(dir_or_list), options_(std::move(options)) {
  if (!(options_.rate_hz > 0 && options_.rate_hz <= 100))
    throw std::invalid_argument("images:" + path_ + ": rate_hz: expected (0, 100]");
  files_ = FindImagePairs(dir_or_list);
  cv::Size size;
  for (const auto& [l, r] : files_) {
    std::pair<cv::Mat, cv::Mat> pair;
    std::pair<int, int> quality;
    for (const std::string* p : {&l, &r}) {
      cv::Mat m;
      try {
        ImageFile file = ReadImageFile(*p, ImageMode::kColour, p == &l ? "left image" : "right image");
        m = file.image;
        (p == &l ? quality.first : quality.second) = file.jpeg_quality;
      } catch (const InputError& e) {
        throw std::invalid_argument("images:" + path_ + ": " + e.what());
      }
      if (size.width == 0) size = m.size();
      if (m.size() != size)
        throw std::invalid_argument("images:" + path_ + ": " + *p + " is " +
                                    std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                    ", the first image " + std::to_string(size.width) + "x" +
                                    std::to_string(size.height) + " (expected one size)");
      (p == &l ? pair.first : pair.second) = m;
    }
    images_.push_back(std::move(pair));
    jpeg_quality_.push_back(quality);
  }
  if (options_.calibration) {
    PreparedRectification prep =
        PrepareRectification(*options_.calibration, size, name(), options_.calibration_label);
    for (auto& [l, r] : images_) {
      RectifiedPair rect = prep.rectifier->Rectify(l, r);
      l = rect.left;
      r = rect.right;
    }
    StereoRig rig = options_.mount_rig;
    rig.camera = prep.rig.camera;
    rig.baseline_m = prep.rig.baseline_m;
    rectified_rig_ = rig;
    calibration_note_ = prep.note;
  } else {
    calibration_note_ = "none: the images pass as they are (not rectified)";
  }
}

std::optional<FramePair> ImageFolderSource::Next() {
  const std::size_t k =
      static_cast<std::size_t>(served_ % static_cast<std::int64_t>(images_.size()));
  FramePair pair;
  pair.rig = RigKind::kStereo;
  pair.t_ns = static_cast<std::int64_t>(
      std::llround(static_cast<double>(served_) * 1e9 / options_.rate_hz));
  pair.t_left_ns = pair.t_right_ns = pair.t_ns;
  pair.left = images_[k].first;  // shared pixels; nobody writes into a pair's images
  pair.right = images_[k].second;
  pair.left_jpeg_quality = jpeg_quality_[k].first;  // rectified or not: the files' compression
  pair.right_jpeg_quality = jpeg_quality_[k].second;
  if (options_.attitude_rpy_deg) {
    pair.attitude = FixedAttitude(*options_.attitude_rpy_deg);
    pair.attitude.t_ns = pair.t_ns;
  }
  ++served_;
  return pair;
}

void ImageFolderSource::OnSnapshot(const PipelineSnapshot& snapshot) {
  if (rectified_rig_)
    rig_error_ = CheckPipelineRig(*rectified_rig_, snapshot.fx_px, snapshot.baseline_m);
}

std::vector<DeviceStatus> ImageFolderSource::device_status() const {
  DeviceStatus s;
  s.last_error = rig_error_;
  s.name = "pair " + path_;
  s.kind = "pair";
  s.connected = true;
  s.frames = served_;
  s.frames_per_s = options_.rate_hz;
  const std::size_t k =
      images_.empty()
          ? 0
          : static_cast<std::size_t>((served_ + static_cast<std::int64_t>(images_.size()) - 1) %
                                     static_cast<std::int64_t>(images_.size()));
  s.details.emplace_back("pairs", std::to_string(images_.size()) + " (in a loop)");
  if (served_ > 0) s.details.emplace_back("showing", files_[k].first + " | " + files_[k].second);
  s.details.emplace_back("size", std::to_string(images_.front().first.cols) + "x" +
                                     std::to_string(images_.front().first.rows));
  s.details.emplace_back("calibration", calibration_note_);
  s.details.emplace_back(
      "attitude", options_.attitude_rpy_deg ? "fixed" : "none (the estimators assume level)");
  return {s};
}

}  // namespace qs
