#include "core/io/calibration_opencv.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <opencv2/core/persistence.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/base/file_read.h"
#include "core/config/yaml_strict.h"
#include "core/io/calibration_detail.h"

namespace qs {

using calibration_detail::FisheyeMat;
using calibration_detail::FisheyeNote;
using calibration_detail::FromMat;
using calibration_detail::InterpretDistortion;
using calibration_detail::IntrinsicsFrom;
using calibration_detail::KMat;
using calibration_detail::Lens;
using calibration_detail::Num;
using calibration_detail::OneLine;
using calibration_detail::PlumbBobMat;
using calibration_detail::RequireCameraMatrix;
using calibration_detail::ShapeText;
using calibration_detail::SplitField;
using calibration_detail::StartsWith;
using calibration_detail::ToMat;

namespace {

// The message of a cv::Exception without OpenCV's "OpenCV(4.6.0) file:line: error: (-2:...)"
// decoration, on one line: e.err is the reason alone.
std::string CvMessage(const cv::Exception& e) {
  std::string m = OneLine(e.err);
  if (m.size() > 200) m = m.substr(0, 200) + "...";
  return m;
}

std::string Describe(const cv::FileNode& n) {
  if (n.isNone()) return "nothing";
  if (n.isInt()) return "the integer " + std::to_string(static_cast<int>(n));
  if (n.isReal()) return "the number " + Num(n.real());
  if (n.isString()) return "'" + n.string() + "'";
  if (n.isSeq()) return "a sequence of " + std::to_string(n.size());
  if (n.isMap()) return "a mapping";
  return "an unreadable value";
}

std::string ReadCalibrationFile(const std::string& path) {
  try {
    return ReadInputFile(path, kMaxTextFileBytes, "calibration");
  } catch (const InputError& e) {
    throw CalibrationError("", "", e.what());
  }
}

void OpenFileStorage(cv::FileStorage& fs, const std::string& text, const std::string& path) {
  // From memory: the bytes checked above are the bytes parsed (no second open of the path), and
  // the format comes from the content, not from the name.
  const std::size_t start = text.find_first_not_of(" \t\r\n");
  if (start == std::string::npos) {
    throw CalibrationError(path, "",
                           "expected an OpenCV FileStorage file (YAML, XML or JSON), got an empty "
                           "file");
  }
  if (text.find('\0') != std::string::npos) {
    throw CalibrationError(path, "",
                           "expected an OpenCV FileStorage file (YAML, XML or JSON), got binary "
                           "data (a NUL byte)");
  }
  // OpenCV 4.6's YAML parser never returns on some inputs (fuzzing): a line that starts with
  // "----" followed by more lines, and a node tag at the start of a line ("!x y" and more lines).
  // OpenCV writes neither: its document marker is "---" alone and its tags ("!!opencv-matrix")
  // follow a key. So in YAML text, a line that starts with "---" must be "---" alone, and no
  // line may start with a tag; such files are refused here, before the parser sees them.
  if (text[start] != '<' && text[start] != '{') {
    auto refuse = [&](std::size_t at, const std::string& what) {
      const int line = static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n')) + 1;
      throw CalibrationError(path, "",
                             "expected an OpenCV FileStorage file (YAML, XML or JSON), got line " +
                                 std::to_string(line) + " " + what);
    };
    for (std::size_t at = 0; at < text.size();) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      const std::size_t first = text.find_first_not_of(" \t", at);
      if (text.compare(at, 3, "---") == 0) {
        const std::size_t rest = text.find_first_not_of(" \t\r", at + 3);
        if (rest < end && text[rest] != '#') {
          refuse(at, "starting with '---' and more: a document marker is '---' alone");
        }
      } else if (first < end && text[first] == '!') {
        refuse(at, "starting with a tag ('!'): tags such as !!opencv-matrix follow a key");
      }
      at = end + 1;
    }
  }
  // OpenCV's YAML parser also loops for ever on some malformed block structure (fuzzing:
  // "   d: d\n -0 --\nK1"). So YAML text is first checked by the strict YAML reader every
  // other file goes through (core/config/yaml_strict.h, with OpenCV's matrix tags allowed): a
  // file it refuses never reaches OpenCV, and one it accepts is well-formed YAML.
  if (text[start] != '<' && text[start] != '{') {
    std::string yaml = text;
    if (yaml.compare(start, 5, "%YAML") == 0) {
      // OpenCV's "%YAML:1.0" is not a YAML directive: the line is OpenCV's header, drop it.
      const std::size_t eol = yaml.find('\n', start);
      yaml.replace(0, eol == std::string::npos ? yaml.size() : eol, "");
    }
    YamlLimits limits;
    limits.max_bytes = kMaxTextFileBytes;
    limits.allowed_tags = {"tag:yaml.org,2002:opencv-matrix", "tag:yaml.org,2002:opencv-nd-matrix"};
    // Control characters (OpenCV never writes them) are refused before either parser sees them.
    for (std::size_t at = 0; at < yaml.size(); ++at) {
      const auto c = static_cast<unsigned char>(yaml[at]);
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) {
        throw CalibrationError(path, "",
                               "expected an OpenCV FileStorage file (YAML, XML or JSON), got the control "
                               "character " + std::to_string(static_cast<int>(c)) + " in YAML text");
      }
    }
    YAML::Node root;
    try {
      root = LoadStrictYaml(yaml, limits);
    } catch (const YamlStrictError& e) {
      std::string where = e.line() > 0 ? "line " + std::to_string(e.line()) + ": " : "";
      throw CalibrationError(path, e.field(),
                             "expected an OpenCV FileStorage file (YAML, XML or JSON), got " + where +
                                 OneLine(e.message()));
    }
    // OpenCV's files are a mapping of keys; its parser also loops for ever on some text that
    // YAML reads as one multi-line scalar (fuzzing: " a:P\n0 --"). Anything else stops here.
    if (!root.IsMap()) {
      throw CalibrationError(path, "",
                             "expected a mapping of keys (K1, D1, ...), got YAML that is not a mapping");
    }
  }
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    throw CalibrationError(
        path, "",
        "expected an OpenCV FileStorage file (YAML, XML or JSON), got a parse error: " +
            CvMessage(e));
  } catch (const std::exception&) {
    // OpenCV's YAML parser lets std::length_error out of a damaged header (fuzzing).
    throw CalibrationError(path, "",
                           "expected an OpenCV FileStorage file (YAML, XML or JSON), got a file "
                           "its parser fails on");
  }
  if (!fs.isOpened()) {
    throw CalibrationError(path, "",
                           "expected an OpenCV FileStorage file (YAML, XML or JSON), got a file "
                           "cv::FileStorage cannot open");
  }
  const cv::FileNode root = fs.root();
  if (!root.isMap()) {
    throw CalibrationError(path, "",
                           "expected a mapping of keys (K1, D1, ...), got " + Describe(root));
  }
}

// Keys of one or two files, looked up in order.
class FileKeys {
 public:
  struct Found {
    cv::FileNode node;   // none when absent
    std::string source;  // the file it came from (all files when absent)
    std::string key;     // the name it was found under (the first name when absent)
  };

  void Add(const cv::FileStorage& fs, const std::string& source) {
    files_.push_back({&fs, source});
  }

  std::string all_sources() const {
    std::string s;
    for (const auto& f : files_) s += (s.empty() ? "" : " + ") + f.source;
    return s;
  }

  Found Get(std::initializer_list<const char*> keys) const {
    for (const auto& f : files_) {
      for (const char* key : keys) {
        cv::FileNode n = (*f.fs)[key];
        if (!n.isNone()) return {n, f.source, key};
      }
    }
    return {cv::FileNode(), all_sources(), *keys.begin()};
  }

  bool Has(std::initializer_list<const char*> keys) const { return !Get(keys).node.isNone(); }

 private:
  struct File {
    const cv::FileStorage* fs;
    std::string source;
  };
  std::vector<File> files_;
};

// A single-channel CV_64F matrix from an !!opencv-matrix (its shape) or a flat sequence (1xN).
struct Numbers {
  cv::Mat m;
  bool from_sequence = false;
};

Numbers ReadNumbers(const FileKeys::Found& f, const std::string& expected) {
  const cv::FileNode& n = f.node;
  Numbers out;
  if (n.isSeq()) {
    out.from_sequence = true;
    out.m = cv::Mat(1, static_cast<int>(n.size()), CV_64F);
    for (int i = 0; i < static_cast<int>(n.size()); ++i) {
      const cv::FileNode e = n[i];
      if (!e.isInt() && !e.isReal()) {
        throw CalibrationError(f.source, f.key,
                               "expected " + expected + ", got a sequence whose element " +
                                   std::to_string(i + 1) + " is " + Describe(e));
      }
      out.m.at<double>(0, i) = e.real();
    }
  } else if (n.isMap()) {
    // cv::FileNode >> cv::Mat trusts rows and cols and allocates first: "rows: <" made it
    // allocate 48 GB (fuzzing). The header is checked here, before OpenCV reads it.
    const cv::FileNode rows = n["rows"], cols = n["cols"], dt = n["dt"], data = n["data"];
    if (!rows.isInt() || !cols.isInt() || !dt.isString() || !data.isSeq()) {
      throw CalibrationError(f.source, f.key,
                             "expected " + expected +
                                 ", got a mapping that is no !!opencv-matrix {rows, cols, dt, data}");
    }
    const int r = static_cast<int>(rows), c = static_cast<int>(cols);
    const std::string type = dt.string();
    if (r < 1 || r > 64 || c < 1 || c > 64) {
      throw CalibrationError(f.source, f.key,
                             "expected " + expected + ", got a matrix of " + ShapeText(r, c));
    }
    if (type.size() != 1 || std::string("ucwsifd").find(type[0]) == std::string::npos) {
      throw CalibrationError(f.source, f.key,
                             "expected " + expected + " of one channel (dt d or f), got dt '" +
                                 OneLine(type.substr(0, 20)) + "'");
    }
    if (static_cast<int>(data.size()) != r * c) {
      throw CalibrationError(f.source, f.key,
                             "expected " + std::to_string(r * c) + " numbers in data (rows x cols), got " +
                                 std::to_string(data.size()));
    }
    for (int i = 0; i < r * c; ++i) {
      if (!data[i].isInt() && !data[i].isReal()) {
        throw CalibrationError(f.source, f.key,
                               "expected " + expected + ", got data whose element " +
                                   std::to_string(i + 1) + " is " + Describe(data[i]));
      }
    }
    cv::Mat m;
    try {
      n >> m;
    } catch (const cv::Exception& e) {
      throw CalibrationError(
          f.source, f.key,
          "expected " + expected + ", got a malformed matrix (" + OneLine(e.err) + ")");
    }
    if (m.empty()) {
      throw CalibrationError(f.source, f.key,
                             "expected " + expected + ", got a mapping that is no !!opencv-matrix");
    }
    if (m.channels() != 1) {
      throw CalibrationError(f.source, f.key,
                             "expected " + expected + ", got a matrix of " +
                                 std::to_string(m.channels()) + " channels");
    }
    m.convertTo(out.m, CV_64F);
  } else {
    throw CalibrationError(f.source, f.key, "expected " + expected + ", got " + Describe(n));
  }
  for (int r = 0; r < out.m.rows; ++r) {
    for (int c = 0; c < out.m.cols; ++c) {
      const double v = out.m.at<double>(r, c);
      if (!std::isfinite(v)) {
        throw CalibrationError(f.source, f.key,
                               "expected finite numbers, got " + Num(v) + " at row " +
                                   std::to_string(r + 1) + ", column " + std::to_string(c + 1));
      }
    }
  }
  return out;
}

template <int R, int C>
Eigen::Matrix<double, R, C> ReadMatrix(const FileKeys::Found& f) {
  const std::string expected = "a " + ShapeText(R, C) + " matrix";
  if (f.node.isNone())
    throw CalibrationError(f.source, f.key, "expected " + expected + ", got nothing");
  const Numbers n = ReadNumbers(f, expected);
  cv::Mat m = n.m;
  const bool vector_shape =
      (R == 1 || C == 1) && static_cast<int>(m.total()) == R * C && (m.rows == 1 || m.cols == 1);
  if (n.from_sequence && static_cast<int>(m.total()) == R * C) {
    m = m.reshape(1, R);
  } else if (vector_shape) {
    m = m.reshape(1, R);
  } else if (m.rows != R || m.cols != C) {
    throw CalibrationError(
        f.source, f.key,
        "expected " + expected + ", got " +
            (n.from_sequence ? "a sequence of " + std::to_string(m.total()) + " numbers"
                             : ShapeText(m.rows, m.cols)));
  }
  return FromMat<R, C>(m);
}

std::vector<double> ReadVector(const FileKeys::Found& f, const std::string& expected) {
  if (f.node.isNone())
    throw CalibrationError(f.source, f.key, "expected " + expected + ", got nothing");
  const Numbers n = ReadNumbers(f, expected);
  if (n.m.rows != 1 && n.m.cols != 1) {
    throw CalibrationError(f.source, f.key,
                           "expected " + expected + ", got " + ShapeText(n.m.rows, n.m.cols));
  }
  std::vector<double> v;
  for (int r = 0; r < n.m.rows; ++r)
    for (int c = 0; c < n.m.cols; ++c) v.push_back(n.m.at<double>(r, c));
  return v;
}

int ReadSizeValue(const FileKeys::Found& f) {
  if (!f.node.isInt() || static_cast<int>(f.node) < 1 || static_cast<int>(f.node) > 65536) {
    throw CalibrationError(
        f.source, f.key,
        "expected an image size in pixels, an integer in [1, 65536], got " + Describe(f.node));
  }
  return static_cast<int>(f.node);
}

// Image size from image_width/image_height, width/height or image_size; 0 x 0 when absent.
cv::Size ReadImageSize(const FileKeys& keys) {
  for (const auto& names : {std::pair<const char*, const char*>{"image_width", "image_height"},
                            std::pair<const char*, const char*>{"width", "height"}}) {
    const auto w = keys.Get({names.first}), h = keys.Get({names.second});
    if (w.node.isNone() && h.node.isNone()) continue;
    if (w.node.isNone()) {
      throw CalibrationError(
          w.source, w.key,
          std::string("expected the image width (") + names.second + " is given), got nothing");
    }
    if (h.node.isNone()) {
      throw CalibrationError(
          h.source, h.key,
          std::string("expected the image height (") + names.first + " is given), got nothing");
    }
    return {ReadSizeValue(w), ReadSizeValue(h)};
  }
  const auto s = keys.Get({"image_size"});
  if (s.node.isNone()) return {0, 0};
  const bool ok = s.node.isSeq() && s.node.size() == 2 && s.node[0].isInt() && s.node[1].isInt() &&
                  static_cast<int>(s.node[0]) >= 1 && static_cast<int>(s.node[1]) >= 1 &&
                  static_cast<int>(s.node[0]) <= 65536 && static_cast<int>(s.node[1]) <= 65536;
  if (!ok) {
    throw CalibrationError(
        s.source, s.key,
        "expected [width, height] in pixels, integers in [1, 65536], got " + Describe(s.node));
  }
  return {static_cast<int>(s.node[0]), static_cast<int>(s.node[1])};
}

// The calibration's uncertainty under `uncertainty` (all six fields, standard deviations);
// absent: unknown (all zero).
StereoCalibrationUncertainty ReadUncertainty(const FileKeys& keys) {
  StereoCalibrationUncertainty u;
  const auto f = keys.Get({"uncertainty"});
  if (f.node.isNone()) return u;
  if (!f.node.isMap()) {
    throw CalibrationError(f.source, f.key,
                           "expected a mapping of standard deviations (focal_rel, baseline_rel, principal_px, "
                           "rotation_x_rad, rotation_y_rad, rotation_z_rad), got " + Describe(f.node));
  }
  const std::pair<const char*, double*> fields[] = {
      {"focal_rel", &u.focal_rel},           {"baseline_rel", &u.baseline_rel},
      {"principal_px", &u.principal_px},     {"rotation_x_rad", &u.rotation_rad.x()},
      {"rotation_y_rad", &u.rotation_rad.y()}, {"rotation_z_rad", &u.rotation_rad.z()}};
  for (const auto& [name, value] : fields) {
    const cv::FileNode n = f.node[name];
    const std::string key = std::string("uncertainty.") + name;
    if (!(n.isReal() || n.isInt()) || !std::isfinite(n.real()) || n.real() < 0) {
      throw CalibrationError(f.source, key, "expected a standard deviation, a finite number >= 0, got " + Describe(n));
    }
    *value = n.real();
  }
  try {
    u.Validate();
  } catch (const std::invalid_argument& e) {
    const auto [member, rest] = SplitField(e.what());
    const std::string name = member == "rotation_rad.x"   ? "rotation_x_rad"
                             : member == "rotation_rad.y" ? "rotation_y_rad"
                             : member == "rotation_rad.z" ? "rotation_z_rad"
                                                          : member;
    throw CalibrationError(f.source, "uncertainty." + name, rest);
  }
  return u;
}

// Member field of Validate() -> the file key it came from.
std::string OpenCvKeyOf(const std::string& member) {
  if (StartsWith(member, "left.distortion") || StartsWith(member, "left_fisheye")) return "D1";
  if (StartsWith(member, "right.distortion") || StartsWith(member, "right_fisheye")) return "D2";
  if (StartsWith(member, "left.width_px") || StartsWith(member, "right.width_px"))
    return "image_width";
  if (StartsWith(member, "left.height_px") || StartsWith(member, "right.height_px"))
    return "image_height";
  if (StartsWith(member, "left.")) return "K1";
  if (StartsWith(member, "right.")) return "K2";
  if (member == "R_CrCl") return "R";
  if (member == "p_CrCl") return "T";
  if (StartsWith(member, "rectification.")) return member.substr(std::strlen("rectification."));
  return member;
}

StereoCalibration ParseOpenCv(const FileKeys& keys) {
  // Intrinsics first: an intrinsics-only file then fails on R with a message that says so.
  const auto k1 = keys.Get({"K1", "M1"}), k2 = keys.Get({"K2", "M2"});
  const Eigen::Matrix3d K1 = ReadMatrix<3, 3>(k1);
  const Eigen::Matrix3d K2 = ReadMatrix<3, 3>(k2);
  RequireCameraMatrix(K1, k1.source, k1.key);
  RequireCameraMatrix(K2, k2.source, k2.key);
  const auto d1 = keys.Get({"D1"}), d2 = keys.Get({"D2"});
  const std::vector<double> D1 = ReadVector(d1, "distortion coefficients (a 1xN or Nx1 matrix)");
  const std::vector<double> D2 = ReadVector(d2, "distortion coefficients (a 1xN or Nx1 matrix)");

  const auto r = keys.Get({"R"}), t = keys.Get({"T"});
  if (r.node.isNone() || t.node.isNone()) {
    const auto& missing = r.node.isNone() ? r : t;
    throw CalibrationError(
        missing.source, missing.key,
        std::string("expected ") + (r.node.isNone() ? "a 3x3 matrix" : "a 3x1 vector") +
            " (the rig's extrinsics), got nothing: the file holds intrinsics only. "
            "OpenCV's stereo_calib writes R and T to extrinsics.yml; load both files");
  }

  std::string declared;
  const auto model = keys.Get({"distortion_model"});
  if (!model.node.isNone()) {
    if (!model.node.isString()) {
      throw CalibrationError(model.source, model.key,
                             "expected plumb_bob or equidistant, got " + Describe(model.node));
    }
    declared = model.node.string();
  }
  const Lens left = InterpretDistortion(D1, declared, d1.source, d1.key);
  const Lens right = InterpretDistortion(D2, declared, d2.source, d2.key);
  if (left.model != right.model) {
    throw CalibrationError(d2.source, d2.key,
                           std::string("expected the lens model of D1 (") +
                               DistortionModelName(left.model) + ", " + std::to_string(D1.size()) +
                               " coefficients), got " + std::to_string(D2.size()) +
                               " coefficients");
  }

  const cv::Size size = ReadImageSize(keys);
  StereoCalibration c;
  c.left = IntrinsicsFrom(K1, size.width, size.height);
  c.right = IntrinsicsFrom(K2, size.width, size.height);
  c.distortion_model = left.model;
  c.left.distortion = left.plumb_bob;
  c.right.distortion = right.plumb_bob;
  c.left_fisheye = left.fisheye;
  c.right_fisheye = right.fisheye;
  if (left.inferred_fisheye)
    c.distortion_model_note = FisheyeNote(d1.source + ": D1 and D2", declared);
  c.R_CrCl = ReadMatrix<3, 3>(r);
  c.p_CrCl = ReadMatrix<3, 1>(t);

  const char* rect_keys[] = {"R1", "R2", "P1", "P2", "Q"};
  int present = 0;
  for (const char* k : rect_keys) present += keys.Has({k}) ? 1 : 0;
  if (present > 0) {
    for (const char* k : rect_keys) {
      if (!keys.Has({k})) {
        const auto f = keys.Get({k});
        throw CalibrationError(f.source, k,
                               "expected R1 R2 P1 P2 Q all present or all absent, got " +
                                   std::to_string(present) + " of the five");
      }
    }
    StereoRectification rect;
    rect.R1 = ReadMatrix<3, 3>(keys.Get({"R1"}));
    rect.R2 = ReadMatrix<3, 3>(keys.Get({"R2"}));
    rect.P1 = ReadMatrix<3, 4>(keys.Get({"P1"}));
    rect.P2 = ReadMatrix<3, 4>(keys.Get({"P2"}));
    rect.Q = ReadMatrix<4, 4>(keys.Get({"Q"}));
    c.rectification = rect;
  }

  const auto rms = keys.Get({"rms_reprojection_error_px", "rms"});
  if (!rms.node.isNone()) {
    if (!(rms.node.isReal() || rms.node.isInt()) || !std::isfinite(rms.node.real()) ||
        rms.node.real() < 0) {
      throw CalibrationError(rms.source, rms.key,
                             "expected a finite RMS error >= 0 px, got " + Describe(rms.node));
    }
    c.rms_reprojection_error_px = rms.node.real();
  }

  c.uncertainty = ReadUncertainty(keys);

  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    const auto [member, rest] = SplitField(e.what());
    const std::string key = OpenCvKeyOf(member);
    const auto f = keys.Get({key.c_str()});
    throw CalibrationError(f.node.isNone() ? keys.all_sources() : f.source, key,
                           rest + (member.empty() || member == key ? "" : " (" + member + ")"));
  }
  return c;
}

// ParseOpenCv with every cv::Exception of a FileNode access turned into a CalibrationError.
StereoCalibration ParseGuarded(const FileKeys& keys) {
  try {
    return ParseOpenCv(keys);
  } catch (const CalibrationError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw CalibrationError(keys.all_sources(), "",
                           "expected an OpenCV FileStorage calibration, got a value OpenCV cannot "
                           "read: " +
                               CvMessage(e));
  } catch (const std::exception&) {
    throw CalibrationError(keys.all_sources(), "",
                           "expected an OpenCV FileStorage calibration, got a value OpenCV cannot "
                           "read");
  }
}

}  // namespace

StereoCalibration LoadOpenCvStereoCalibration(const std::string& path) {
  return ParseOpenCvStereoCalibration(ReadCalibrationFile(path), path);
}

StereoCalibration ParseOpenCvStereoCalibration(const std::string& text, const std::string& path) {
  cv::FileStorage fs;
  OpenFileStorage(fs, text, path);
  FileKeys keys;
  keys.Add(fs, path);
  return ParseGuarded(keys);
}

StereoCalibration LoadOpenCvStereoCalibration(const std::string& intrinsics_path,
                                              const std::string& extrinsics_path) {
  cv::FileStorage a, b;
  OpenFileStorage(a, ReadCalibrationFile(intrinsics_path), intrinsics_path);
  OpenFileStorage(b, ReadCalibrationFile(extrinsics_path), extrinsics_path);
  FileKeys keys;
  keys.Add(a, intrinsics_path);
  keys.Add(b, extrinsics_path);
  return ParseGuarded(keys);
}

void SaveOpenCvStereoCalibration(const StereoCalibration& c, const std::string& path) {
  c.Validate();
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return std::tolower(ch); });
  const int format = ext == ".xml"    ? cv::FileStorage::FORMAT_XML
                     : ext == ".json" ? cv::FileStorage::FORMAT_JSON
                                      : cv::FileStorage::FORMAT_YAML;
  const char* memory_name = ext == ".xml" ? ".xml" : ext == ".json" ? ".json" : ".yml";
  std::string text;
  try {
    cv::FileStorage fs(memory_name, cv::FileStorage::WRITE | cv::FileStorage::MEMORY | format);
    if (format != cv::FileStorage::FORMAT_JSON) {
      fs.writeComment(
          "quadsight stereo calibration. p_R = R p_L + T, T in metres; K, P in pixels.");
    }
    if (c.has_image_size()) {
      fs << "image_width" << c.left.width_px << "image_height" << c.left.height_px;
    }
    fs << "distortion_model" << DistortionModelName(c.distortion_model);
    const bool fisheye = c.distortion_model == DistortionModel::kEquidistant;
    fs << "K1" << KMat(c.left) << "D1"
       << (fisheye ? FisheyeMat(c.left_fisheye) : PlumbBobMat(c.left.distortion));
    fs << "K2" << KMat(c.right) << "D2"
       << (fisheye ? FisheyeMat(c.right_fisheye) : PlumbBobMat(c.right.distortion));
    fs << "R" << ToMat<3, 3>(c.R_CrCl) << "T" << ToMat<3, 1>(c.p_CrCl);
    if (c.rectification) {
      const StereoRectification& r = *c.rectification;
      fs << "R1" << ToMat<3, 3>(r.R1) << "R2" << ToMat<3, 3>(r.R2) << "P1" << ToMat<3, 4>(r.P1)
         << "P2" << ToMat<3, 4>(r.P2) << "Q" << ToMat<4, 4>(r.Q);
    }
    if (c.rms_reprojection_error_px)
      fs << "rms_reprojection_error_px" << *c.rms_reprojection_error_px;
    if (c.uncertainty.known()) {
      const StereoCalibrationUncertainty& u = c.uncertainty;
      if (format != cv::FileStorage::FORMAT_JSON) {
        fs.writeComment(
            "uncertainty: standard deviations of the rectified focal length and the baseline "
            "(fractions), each camera's principal point (px) and the right camera's rotation about "
            "the rectified rig's x, y, z (rad)");
      }
      fs << "uncertainty" << "{" << "focal_rel" << u.focal_rel << "baseline_rel" << u.baseline_rel << "principal_px"
         << u.principal_px << "rotation_x_rad" << u.rotation_rad.x() << "rotation_y_rad" << u.rotation_rad.y()
         << "rotation_z_rad" << u.rotation_rad.z() << "}";
    }
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw CalibrationError(path, "", "cannot format the calibration: " + OneLine(e.err));
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw CalibrationError(path, "", std::string("cannot write file: ") + std::strerror(errno));
    out << text;
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw CalibrationError(path, "", "cannot write file");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw CalibrationError(path, "", "cannot write file: " + why);
  }
}

}  // namespace qs
