#include "core/io/calibration.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <sstream>

#include "core/geometry/rotation.h"
#include "core/base/number_format.h"

namespace qs {
namespace {

constexpr double kRotationTol = 1e-5;  // 6-decimal files (ROS) are orthonormal to about 3e-6
constexpr double kMaxBaselineM = 10.0;

void Require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument(field + ": expected " + expected);
}

std::string Num(double x) { return ShortestDecimal(x); }

std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string ShapeText(int rows, int cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}
std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

// --- Eigen <-> OpenCV ------------------------------------------------------------------------

template <int R, int C>
cv::Mat ToMat(const Eigen::Matrix<double, R, C>& m) {
  cv::Mat out(R, C, CV_64F);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

template <int R, int C>
Eigen::Matrix<double, R, C> FromMat(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  Eigen::Matrix<double, R, C> out;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) out(r, c) = d.at<double>(r, c);
  return out;
}

cv::Mat KMat(const CameraIntrinsics& k) {
  return cv::Mat(k.ToOpenCvK()).clone();
}

cv::Mat PlumbBobMat(const Distortion& d) {
  cv::Mat out(1, 5, CV_64F);
  const cv::Vec<double, 5> v = d.ToOpenCv();
  for (int i = 0; i < 5; ++i) out.at<double>(0, i) = v[i];
  return out;
}

cv::Mat FisheyeMat(const FisheyeDistortion& d) {
  cv::Mat out(1, 4, CV_64F);
  const cv::Vec4d v = d.ToOpenCv();
  for (int i = 0; i < 4; ++i) out.at<double>(0, i) = v[i];
  return out;
}

// --- Lens model from coefficients ------------------------------------------------------------

struct Lens {
  DistortionModel model = DistortionModel::kPlumbBob;
  Distortion plumb_bob;
  FisheyeDistortion fisheye;
  bool inferred_fisheye = false;  // four coefficients read as fisheye without the file saying so
};

// declared: the file's distortion_model ("" when it names none).
Lens InterpretDistortion(const std::vector<double>& d, const std::string& declared,
                         const std::string& source, const std::string& field) {
  const int n = static_cast<int>(d.size());
  Lens lens;
  if (declared == "equidistant" || declared == "fisheye") {
    if (n != 4) {
      throw CalibrationError(
          source, field,
          "expected 4 coefficients k1 k2 k3 k4 for the declared fisheye model '" + declared +
              "', got " + std::to_string(n));
    }
    lens.model = DistortionModel::kEquidistant;
    lens.fisheye = {d[0], d[1], d[2], d[3]};
    return lens;
  }
  if (!declared.empty() && declared != "plumb_bob" && declared != "rational_polynomial") {
    throw CalibrationError(
        source, "distortion_model",
        "expected plumb_bob, rational_polynomial, equidistant or fisheye, got '" + declared + "'");
  }
  if (declared == "rational_polynomial" && n != 5 && n != 8 && n != 12 && n != 14) {
    throw CalibrationError(
        source, field,
        "expected 8 coefficients k1 k2 p1 p2 k3 k4 k5 k6 for rational_polynomial, got " +
            std::to_string(n));
  }
  if (n == 4) {
    lens.model = DistortionModel::kEquidistant;
    lens.fisheye = {d[0], d[1], d[2], d[3]};
    lens.inferred_fisheye = true;
    return lens;
  }
  if (n == 0) return lens;
  if (n == 5 || n == 8 || n == 12 || n == 14) {
    for (int i = 5; i < n; ++i) {
      if (d[static_cast<std::size_t>(i)] != 0.0) {
        throw CalibrationError(
            source, field,
            "expected k1 k2 p1 p2 k3 (further coefficients zero: the camera model "
            "has no rational, thin-prism or tilt terms), got coefficient " +
                std::to_string(i + 1) + " = " + Num(d[static_cast<std::size_t>(i)]));
      }
    }
    lens.plumb_bob = {d[0], d[1], d[2], d[3], d[4]};
    return lens;
  }
  throw CalibrationError(source, field,
                         "expected 5 coefficients k1 k2 p1 p2 k3 (plumb_bob) or 4 k1 k2 k3 k4 "
                         "(fisheye), got " +
                             std::to_string(n));
}

std::string FisheyeNote(const std::string& what, const std::string& declared) {
  if (declared.empty()) {
    return what +
           ": 4 distortion coefficients and no distortion_model: read as fisheye "
           "(equidistant) k1 k2 k3 k4, the model that writes four (cv::stereoCalibrate writes 5)";
  }
  return what + ": 4 distortion coefficients under distortion_model " + declared +
         ", which has 5 (k1 k2 t1 t2 k3): read as fisheye (equidistant) k1 k2 k3 k4, the model "
         "that "
         "writes four";
}

void RequireCameraMatrix(const Eigen::Matrix3d& K, const std::string& source,
                         const std::string& field) {
  const double scale = std::max(1.0, std::abs(K(0, 0)));
  const bool ok = std::abs(K(0, 1)) <= 1e-9 * scale && K(1, 0) == 0.0 && K(2, 0) == 0.0 &&
                  K(2, 1) == 0.0 && std::abs(K(2, 2) - 1.0) <= 1e-12;
  if (!ok) {
    std::ostringstream got;
    got << "[" << Num(K(0, 0)) << " " << Num(K(0, 1)) << " " << Num(K(0, 2)) << "; " << Num(K(1, 0))
        << " " << Num(K(1, 1)) << " " << Num(K(1, 2)) << "; " << Num(K(2, 0)) << " " << Num(K(2, 1))
        << " " << Num(K(2, 2)) << "]";
    throw CalibrationError(
        source, field,
        "expected a camera matrix [fx 0 cx; 0 fy cy; 0 0 1] (no skew), got " + got.str());
  }
}

CameraIntrinsics IntrinsicsFrom(const Eigen::Matrix3d& K, int width_px, int height_px) {
  CameraIntrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = K(0, 0);
  k.fy_px = K(1, 1);
  k.cx_px = K(0, 2);
  k.cy_px = K(1, 2);
  k.distortion = {};
  return k;
}

// Splits "field: rest" of an invalid_argument message.
std::pair<std::string, std::string> SplitField(const std::string& what) {
  const auto colon = what.find(": ");
  if (colon == std::string::npos) return {"", what};
  return {what.substr(0, colon), what.substr(colon + 2)};
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

// --- OpenCV FileStorage reading --------------------------------------------------------------

std::string Describe(const cv::FileNode& n) {
  if (n.isNone()) return "nothing";
  if (n.isInt()) return "the integer " + std::to_string(static_cast<int>(n));
  if (n.isReal()) return "the number " + Num(n.real());
  if (n.isString()) return "'" + n.string() + "'";
  if (n.isSeq()) return "a sequence of " + std::to_string(n.size());
  if (n.isMap()) return "a mapping";
  return "an unreadable value";
}

void OpenFileStorage(cv::FileStorage& fs, const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe)
      throw CalibrationError(path, "", std::string("cannot open file: ") + std::strerror(errno));
  }
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw CalibrationError(
        path, "",
        "expected an OpenCV FileStorage file (YAML, XML or JSON), got a parse error: " +
            OneLine(e.err));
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

// --- ROS camera_info -------------------------------------------------------------------------

std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a sequence of " + std::to_string(n.size());
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Null:
      return "nothing";
    default:
      return "nothing";
  }
}

YAML::Node LoadYamlFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw CalibrationError(path, "", std::string("cannot open file: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw CalibrationError(path, "", "cannot read file");
  try {
    return YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    throw CalibrationError(path, "",
                           "expected ROS camera_info YAML, got invalid YAML at line " +
                               std::to_string(e.mark.line + 1) + ", column " +
                               std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

int RosSize(const YAML::Node& root, const std::string& source, const char* key) {
  const YAML::Node n = root[key];
  if (n && n.IsScalar()) {
    try {
      const long long v = n.as<long long>();
      if (v >= 1 && v <= 65536) return static_cast<int>(v);
    } catch (const YAML::Exception&) {
    }
  }
  throw CalibrationError(source, key,
                         "expected an image size in pixels, an integer in [1, 65536], got " +
                             (n ? Describe(n) : std::string("nothing")));
}

// {rows, cols, data} with rows and cols as given (cols < 0: any).
Eigen::MatrixXd RosMatrix(const YAML::Node& root, const std::string& source, const char* key,
                          int rows, int cols) {
  const std::string expected = cols < 0 ? "{rows: 1, cols: N, data: [N numbers]}"
                                        : "{rows: " + std::to_string(rows) +
                                              ", cols: " + std::to_string(cols) + ", data: [" +
                                              std::to_string(rows * cols) + " numbers]}";
  const YAML::Node n = root[key];
  if (!n || !n.IsMap()) {
    throw CalibrationError(
        source, key,
        "expected " + expected + ", got " + (n ? Describe(n) : std::string("nothing")));
  }
  auto dim = [&](const char* name) {
    const YAML::Node d = n[name];
    if (d && d.IsScalar()) {
      try {
        return d.as<int>();
      } catch (const YAML::Exception&) {
      }
    }
    throw CalibrationError(
        source, std::string(key) + "." + name,
        "expected an integer, got " + (d ? Describe(d) : std::string("nothing")));
  };
  const int r = dim("rows"), c = dim("cols");
  if (r != rows || (cols >= 0 && c != cols) || c < 0) {
    throw CalibrationError(source, key, "expected " + expected + ", got " + ShapeText(r, c));
  }
  const YAML::Node data = n["data"];
  if (!data || !data.IsSequence() || static_cast<int>(data.size()) != r * c) {
    throw CalibrationError(source, std::string(key) + ".data",
                           "expected " + std::to_string(r * c) + " numbers (rows x cols), got " +
                               (data ? Describe(data) : std::string("nothing")));
  }
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < r * c; ++i) {
    const YAML::Node e = data[static_cast<std::size_t>(i)];
    double v = 0;
    bool ok = e.IsScalar();
    if (ok) {
      try {
        v = e.as<double>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok || !std::isfinite(v)) {
      throw CalibrationError(
          source, std::string(key) + ".data",
          "expected finite numbers, got " + Describe(e) + " at element " + std::to_string(i + 1));
    }
    m(i / c, i % c) = v;
  }
  return m;
}

void RequireRosRotation(const Eigen::Matrix3d& R, const std::string& source, const char* key) {
  if (!IsRotation(R, kRotationTol)) {
    throw CalibrationError(source, key,
                           "expected a rotation matrix (orthonormal, det +1, to 1e-5)");
  }
}

}  // namespace

// --- Types -----------------------------------------------------------------------------------

CalibrationError::CalibrationError(std::string source, std::string field, std::string message)
    : std::runtime_error([&] {
        std::string s;
        if (!source.empty()) s += source + ": ";
        if (!field.empty()) s += field + ": ";
        return OneLine(s + message);
      }()),
      source_(std::move(source)),
      field_(std::move(field)),
      message_(std::move(message)) {}

const char* DistortionModelName(DistortionModel model) {
  return model == DistortionModel::kEquidistant ? "equidistant" : "plumb_bob";
}

Eigen::Matrix4d DisparityToDepthMatrix(const Eigen::Matrix<double, 3, 4>& P1,
                                       const Eigen::Matrix<double, 3, 4>& P2) {
  // cv::stereoRectify: t is the rectified right camera's translation, P2(idx, 3) = f t[idx].
  const Eigen::Matrix3d K = P1.leftCols<3>();
  const Eigen::Vector3d t = K.inverse() * (P2.col(3) - P1.col(3));
  const int idx = std::abs(t.x()) >= std::abs(t.y()) ? 0 : 1;
  const double cx1 = P1(0, 2), cy1 = P1(1, 2), cx2 = P2(0, 2), cy2 = P2(1, 2);
  Eigen::Matrix4d Q;
  Q << 1, 0, 0, -cx1,     //
      0, 1, 0, -cy1,      //
      0, 0, 0, P1(0, 0),  //
      0, 0, -1.0 / t(idx), (idx == 0 ? cx1 - cx2 : cy1 - cy2) / t(idx);
  return Q;
}

RigidTransform StereoCalibration::X_CrCl() const {
  return RigidTransform(FitToRotation(R_CrCl), p_CrCl);
}

void StereoCalibration::Validate() const {
  const bool left_sized = left.width_px > 0 || left.height_px > 0;
  const bool right_sized = right.width_px > 0 || right.height_px > 0;
  if (left_sized || right_sized) {
    Require(left.width_px == right.width_px && left.height_px == right.height_px, "right.width_px",
            "the image size of the left camera, " + SizeText(left.width_px, left.height_px) +
                ", got " + SizeText(right.width_px, right.height_px));
    left.Validate("left.");
    right.Validate("right.");
  } else {
    for (const auto* cam : {&left, &right}) {
      const std::string p = cam == &left ? "left." : "right.";
      Require(std::isfinite(cam->fx_px) && cam->fx_px > 0, p + "fx_px",
              "a finite focal length > 0 px");
      Require(std::isfinite(cam->fy_px) && cam->fy_px > 0, p + "fy_px",
              "a finite focal length > 0 px");
      Require(std::isfinite(cam->cx_px), p + "cx_px", "a finite principal point");
      Require(std::isfinite(cam->cy_px), p + "cy_px", "a finite principal point");
      const Distortion& d = cam->distortion;
      Require(std::isfinite(d.k1) && std::isfinite(d.k2) && std::isfinite(d.p1) &&
                  std::isfinite(d.p2) && std::isfinite(d.k3),
              p + "distortion", "finite coefficients k1 k2 p1 p2 k3");
    }
  }
  if (distortion_model == DistortionModel::kEquidistant) {
    Require(left.distortion.IsZero(), "left.distortion",
            "zero plumb-bob coefficients for a fisheye (equidistant) rig: its k1..k4 are in "
            "left_fisheye");
    Require(right.distortion.IsZero(), "right.distortion",
            "zero plumb-bob coefficients for a fisheye (equidistant) rig: its k1..k4 are in "
            "right_fisheye");
  }
  for (const auto* f : {&left_fisheye, &right_fisheye}) {
    Require(std::isfinite(f->k1) && std::isfinite(f->k2) && std::isfinite(f->k3) &&
                std::isfinite(f->k4),
            f == &left_fisheye ? "left_fisheye" : "right_fisheye",
            "finite coefficients k1 k2 k3 k4");
  }
  Require(R_CrCl.allFinite() && IsRotation(R_CrCl, kRotationTol), "R_CrCl",
          "a rotation matrix (orthonormal, det +1, to 1e-5)");
  Require(p_CrCl.allFinite() && p_CrCl.norm() > 0 && p_CrCl.norm() <= kMaxBaselineM, "p_CrCl",
          "a translation with |T| in (0, 10] m (a larger one is most likely in millimetres), got "
          "|T| = " +
              Num(p_CrCl.norm()));
  if (rectification) {
    const StereoRectification& r = *rectification;
    Require(r.R1.allFinite() && IsRotation(r.R1, kRotationTol), "rectification.R1",
            "a rotation matrix (orthonormal, det +1, to 1e-5)");
    Require(r.R2.allFinite() && IsRotation(r.R2, kRotationTol), "rectification.R2",
            "a rotation matrix (orthonormal, det +1, to 1e-5)");
    for (const auto* P : {&r.P1, &r.P2}) {
      const std::string name = P == &r.P1 ? "rectification.P1" : "rectification.P2";
      Require(P->allFinite() && (*P)(0, 0) > 0 && (*P)(1, 1) > 0 && (*P)(2, 2) > 0, name,
              "a finite projection matrix with focal lengths > 0");
    }
    Require(r.Q.allFinite(), "rectification.Q", "finite numbers");
    const Eigen::Vector3d t = r.P1.leftCols<3>().inverse() * (r.P2.col(3) - r.P1.col(3));
    Require(
        std::abs(t.norm() - baseline_m()) <= 1e-3 * baseline_m(), "rectification.P2",
        "the baseline of T (" + Num(baseline_m()) + " m) to 0.1 %, got " + Num(t.norm()) + " m");
  }
  if (rms_reprojection_error_px) {
    Require(std::isfinite(*rms_reprojection_error_px) && *rms_reprojection_error_px >= 0,
            "rms_reprojection_error_px", "a finite RMS error >= 0 px");
  }
}

// --- OpenCV files ----------------------------------------------------------------------------

StereoCalibration LoadOpenCvStereoCalibration(const std::string& path) {
  cv::FileStorage fs;
  OpenFileStorage(fs, path);
  FileKeys keys;
  keys.Add(fs, path);
  return ParseOpenCv(keys);
}

StereoCalibration LoadOpenCvStereoCalibration(const std::string& intrinsics_path,
                                              const std::string& extrinsics_path) {
  cv::FileStorage a, b;
  OpenFileStorage(a, intrinsics_path);
  OpenFileStorage(b, extrinsics_path);
  FileKeys keys;
  keys.Add(a, intrinsics_path);
  keys.Add(b, extrinsics_path);
  return ParseOpenCv(keys);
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

// --- ROS files -------------------------------------------------------------------------------

RosCameraInfo LoadRosCameraInfo(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  if (!root.IsMap()) {
    throw CalibrationError(
        path, "",
        "expected a ROS camera_info mapping (image_width, camera_matrix, ...), got " +
            Describe(root));
  }
  RosCameraInfo info;
  if (const YAML::Node name = root["camera_name"]; name && name.IsScalar())
    info.camera_name = name.Scalar();
  const int width = RosSize(root, path, "image_width");
  const int height = RosSize(root, path, "image_height");
  const Eigen::Matrix3d K = RosMatrix(root, path, "camera_matrix", 3, 3);
  RequireCameraMatrix(K, path, "camera_matrix");
  info.intrinsics = IntrinsicsFrom(K, width, height);

  std::string declared;
  if (const YAML::Node m = root["distortion_model"]; m) {
    if (!m.IsScalar() || m.Scalar().empty()) {
      throw CalibrationError(path, "distortion_model",
                             "expected plumb_bob, rational_polynomial, equidistant or "
                             "fisheye, got " +
                                 Describe(m));
    }
    declared = m.Scalar();
  }
  const Eigen::MatrixXd D = RosMatrix(root, path, "distortion_coefficients", 1, -1);
  const std::vector<double> d(D.data(), D.data() + D.size());
  const Lens lens = InterpretDistortion(d, declared, path, "distortion_coefficients");
  info.distortion_model = lens.model;
  info.intrinsics.distortion = lens.plumb_bob;
  info.fisheye = lens.fisheye;
  if (lens.inferred_fisheye)
    info.distortion_model_note = FisheyeNote(path + ": distortion_coefficients", declared);

  info.rectification = RosMatrix(root, path, "rectification_matrix", 3, 3);
  RequireRosRotation(info.rectification, path, "rectification_matrix");
  info.projection = RosMatrix(root, path, "projection_matrix", 3, 4);
  if (!(info.projection(0, 0) > 0 && info.projection(1, 1) > 0 && info.projection(2, 2) > 0)) {
    throw CalibrationError(path, "projection_matrix",
                           "expected a projection matrix with focal lengths > 0");
  }
  try {
    info.intrinsics.Validate();
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(path, "camera_matrix", e.what());
  }
  return info;
}

StereoCalibration LoadRosStereoCalibration(const std::string& left_path,
                                           const std::string& right_path) {
  const RosCameraInfo l = LoadRosCameraInfo(left_path);
  const RosCameraInfo r = LoadRosCameraInfo(right_path);
  if (l.intrinsics.width_px != r.intrinsics.width_px ||
      l.intrinsics.height_px != r.intrinsics.height_px) {
    throw CalibrationError(
        right_path, "image_width",
        "expected the image size of " + left_path + " (" + std::to_string(l.intrinsics.width_px) +
            "x" + std::to_string(l.intrinsics.height_px) + "), got " +
            std::to_string(r.intrinsics.width_px) + "x" + std::to_string(r.intrinsics.height_px));
  }
  if (l.distortion_model != r.distortion_model) {
    throw CalibrationError(right_path, "distortion_coefficients",
                           std::string("expected the lens model of ") + left_path + " (" +
                               DistortionModelName(l.distortion_model) + "), got " +
                               DistortionModelName(r.distortion_model));
  }
  const Eigen::Matrix3d KN1 = l.projection.leftCols<3>(), KN2 = r.projection.leftCols<3>();
  if ((KN1 - KN2).cwiseAbs().maxCoeff() > 1e-6 * std::max(1.0, KN1.cwiseAbs().maxCoeff())) {
    throw CalibrationError(
        right_path, "projection_matrix",
        "expected the rectified camera of " + left_path +
            " (the same first three columns of projection_matrix), got different ones");
  }
  const Eigen::Vector3d t1 = KN1.inverse() * l.projection.col(3);
  const Eigen::Vector3d t2 = KN1.inverse() * r.projection.col(3);

  StereoCalibration c;
  c.left = l.intrinsics;
  c.right = r.intrinsics;
  c.distortion_model = l.distortion_model;
  c.left_fisheye = l.fisheye;
  c.right_fisheye = r.fisheye;
  for (const std::string* note : {&l.distortion_model_note, &r.distortion_model_note}) {
    if (!note->empty())
      c.distortion_model_note += (c.distortion_model_note.empty() ? "" : "; ") + *note;
  }
  // Fitted first: ROS writes 6 decimals, and R2^T of the rounded matrix would change |T| by ~1e-7.
  Eigen::Matrix3d R1, R2;
  try {
    R1 = FitToRotation(l.rectification);
    R2 = FitToRotation(r.rectification);
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(left_path + " and " + right_path, "rectification_matrix", e.what());
  }
  c.R_CrCl = R2.transpose() * R1;
  c.p_CrCl = R2.transpose() * (t2 - t1);
  StereoRectification rect;
  rect.R1 = l.rectification;
  rect.R2 = r.rectification;
  rect.P1 = l.projection;
  rect.P2 = r.projection;
  if ((t2 - t1).head<2>().norm() == 0.0) {
    throw CalibrationError(
        right_path, "projection_matrix",
        "expected a baseline term in P[0][3] or P[1][3] (a right camera), got none");
  }
  rect.Q = DisparityToDepthMatrix(rect.P1, rect.P2);
  c.rectification = rect;
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    const auto [member, rest] = SplitField(e.what());
    const bool right_side = StartsWith(member, "right") || member == "rectification.R2" ||
                            member == "rectification.P2" || member == "p_CrCl";
    throw CalibrationError(right_side ? right_path : left_path, member, rest);
  }
  return c;
}

// --- Chessboard calibration ------------------------------------------------------------------

namespace {

cv::Mat ToGrey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

bool FindCorners(const cv::Mat& grey, cv::Size board, std::vector<cv::Point2f>* corners) {
  if (!cv::findChessboardCorners(grey, board, *corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return false;
  }
  // Half-window a quarter of the smallest corner spacing: the window then never reaches a
  // neighbouring corner, which would pull the refined position towards it.
  double spacing = std::numeric_limits<double>::infinity();
  for (int y = 0; y < board.height; ++y) {
    for (int x = 0; x < board.width; ++x) {
      const cv::Point2f& p = (*corners)[static_cast<std::size_t>(y * board.width + x)];
      if (x + 1 < board.width)
        spacing = std::min(spacing,
                           static_cast<double>(cv::norm(
                               p - (*corners)[static_cast<std::size_t>(y * board.width + x + 1)])));
      if (y + 1 < board.height)
        spacing = std::min(
            spacing, static_cast<double>(cv::norm(
                         p - (*corners)[static_cast<std::size_t>((y + 1) * board.width + x)])));
    }
  }
  const int half = std::max(2, static_cast<int>(std::ceil(0.25 * spacing)));
  cv::cornerSubPix(grey, *corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
  return true;
}

}  // namespace

StereoCalibrationResult CalibrateStereoFromChessboards(
    const std::vector<std::pair<cv::Mat, cv::Mat>>& pairs, cv::Size inner_corners,
    double square_m) {
  Require(!pairs.empty(), "pairs", "at least one image pair");
  Require(inner_corners.width >= 2 && inner_corners.height >= 2, "inner_corners",
          "at least 2x2 inner corners, got " + std::to_string(inner_corners.width) + "x" +
              std::to_string(inner_corners.height));
  Require(std::isfinite(square_m) && square_m > 0, "square_m",
          "a square size > 0 m, got " + Num(square_m));
  const cv::Size size = pairs.front().first.size();
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    for (const cv::Mat* image : {&pairs[i].first, &pairs[i].second}) {
      const std::string field =
          "pairs[" + std::to_string(i) + "]." + (image == &pairs[i].first ? "left" : "right");
      Require(!image->empty() && image->depth() == CV_8U &&
                  (image->channels() == 1 || image->channels() == 3 || image->channels() == 4),
              field, "an 8-bit grey or BGR image");
      Require(image->size() == size, field,
              "the size of the first image, " + std::to_string(size.width) + "x" +
                  std::to_string(size.height) + ", got " + std::to_string(image->cols) + "x" +
                  std::to_string(image->rows));
    }
  }

  std::vector<cv::Point3f> board;
  for (int y = 0; y < inner_corners.height; ++y)
    for (int x = 0; x < inner_corners.width; ++x)
      board.emplace_back(static_cast<float>(x * square_m), static_cast<float>(y * square_m), 0.0f);

  StereoCalibrationResult result;
  result.pair_used.assign(pairs.size(), false);
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> left_points, right_points;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    std::vector<cv::Point2f> l, r;
    if (!FindCorners(ToGrey(pairs[i].first), inner_corners, &l)) continue;
    if (!FindCorners(ToGrey(pairs[i].second), inner_corners, &r)) continue;
    // The board's corner order is ambiguous up to a half turn; both views of one pair must agree.
    if ((l.back() - l.front()).dot(r.back() - r.front()) < 0) std::reverse(r.begin(), r.end());
    object_points.push_back(board);
    left_points.push_back(std::move(l));
    right_points.push_back(std::move(r));
    result.pair_used[i] = true;
  }
  result.pairs_used = static_cast<int>(object_points.size());
  Require(result.pairs_used >= 3, "pairs",
          "at least 3 pairs in which both images show the whole " +
              std::to_string(inner_corners.width) + "x" + std::to_string(inner_corners.height) +
              " board, got " + std::to_string(result.pairs_used) + " of " +
              std::to_string(pairs.size()));

  cv::Mat K1, D1, K2, D2, R, T, E, F;
  std::vector<cv::Mat> rvecs, tvecs;
  result.left_rms_px = cv::calibrateCamera(object_points, left_points, size, K1, D1, rvecs, tvecs);
  result.right_rms_px =
      cv::calibrateCamera(object_points, right_points, size, K2, D2, rvecs, tvecs);
  result.rms_reprojection_error_px = cv::stereoCalibrate(
      object_points, left_points, right_points, K1, D1, K2, D2, size, R, T, E, F,
      cv::CALIB_FIX_INTRINSIC,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-6));

  StereoCalibration& c = result.calibration;
  c.left = IntrinsicsFrom(FromMat<3, 3>(K1), size.width, size.height);
  c.right = IntrinsicsFrom(FromMat<3, 3>(K2), size.width, size.height);
  auto distortion = [](const cv::Mat& D) {
    cv::Mat d;
    D.convertTo(d, CV_64F);
    return Distortion{d.at<double>(0), d.at<double>(1), d.at<double>(2), d.at<double>(3),
                      d.at<double>(4)};
  };
  c.left.distortion = distortion(D1);
  c.right.distortion = distortion(D2);
  c.distortion_model = DistortionModel::kPlumbBob;
  c.R_CrCl = FromMat<3, 3>(R);
  c.p_CrCl = FromMat<3, 1>(T);
  c.rms_reprojection_error_px = result.rms_reprojection_error_px;
  c.rectification = ComputeStereoRectification(c, 0.0);

  const StereoRectification& rect = *c.rectification;
  const cv::Mat R1 = ToMat<3, 3>(rect.R1), R2 = ToMat<3, 3>(rect.R2);
  const cv::Mat P1 = ToMat<3, 4>(rect.P1), P2 = ToMat<3, 4>(rect.P2);
  const cv::Mat k1 = KMat(c.left), k2 = KMat(c.right);
  const cv::Mat d1 = PlumbBobMat(c.left.distortion), d2 = PlumbBobMat(c.right.distortion);
  double sum = 0.0, worst = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < left_points.size(); ++i) {
    std::vector<cv::Point2f> ul, ur;
    cv::undistortPoints(left_points[i], ul, k1, d1, R1, P1);
    cv::undistortPoints(right_points[i], ur, k2, d2, R2, P2);
    for (std::size_t j = 0; j < ul.size(); ++j) {
      const double e = std::abs(static_cast<double>(ul[j].y) - static_cast<double>(ur[j].y));
      sum += e;
      worst = std::max(worst, e);
      ++count;
    }
  }
  result.epipolar_error_mean_px = sum / static_cast<double>(count);
  result.epipolar_error_max_px = worst;
  c.Validate();
  return result;
}

// --- Rectification ---------------------------------------------------------------------------

StereoRectification ComputeStereoRectification(const StereoCalibration& calib, double alpha) {
  calib.Validate();
  Require(calib.distortion_model == DistortionModel::kPlumbBob, "distortion_model",
          "plumb_bob (a fisheye rig keeps the rectification its file gives)");
  Require(calib.has_image_size(), "left.width_px",
          "a known image size to rectify, got 0x0 (unknown)");
  Require(std::isfinite(alpha) && (alpha == -1.0 || (alpha >= 0.0 && alpha <= 1.0)), "alpha",
          "-1 or a value in [0, 1], got " + Num(alpha));
  const cv::Size size(calib.left.width_px, calib.left.height_px);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(KMat(calib.left), PlumbBobMat(calib.left.distortion), KMat(calib.right),
                    PlumbBobMat(calib.right.distortion), size, ToMat<3, 3>(calib.R_CrCl),
                    ToMat<3, 1>(calib.p_CrCl), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, alpha);
  StereoRectification r;
  r.R1 = FromMat<3, 3>(R1);
  r.R2 = FromMat<3, 3>(R2);
  r.P1 = FromMat<3, 4>(P1);
  r.P2 = FromMat<3, 4>(P2);
  r.Q = FromMat<4, 4>(Q);
  return r;
}

StereoRectifier::StereoRectifier(const StereoCalibration& calib) {
  calib.Validate();
  Require(calib.rectification.has_value(), "rectification",
          "R1 R2 P1 P2 (from the file or ComputeStereoRectification), got none");
  Require(calib.has_image_size(), "left.width_px",
          "a known image size to build the maps, got 0x0 (unknown)");
  size_ = cv::Size(calib.left.width_px, calib.left.height_px);
  const StereoRectification& r = *calib.rectification;
  if (calib.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::initUndistortRectifyMap(KMat(calib.left), FisheyeMat(calib.left_fisheye),
                                         ToMat<3, 3>(r.R1), ToMat<3, 4>(r.P1), size_, CV_16SC2,
                                         left_map1_, left_map2_);
    cv::fisheye::initUndistortRectifyMap(KMat(calib.right), FisheyeMat(calib.right_fisheye),
                                         ToMat<3, 3>(r.R2), ToMat<3, 4>(r.P2), size_, CV_16SC2,
                                         right_map1_, right_map2_);
  } else {
    cv::initUndistortRectifyMap(KMat(calib.left), PlumbBobMat(calib.left.distortion),
                                ToMat<3, 3>(r.R1), ToMat<3, 4>(r.P1), size_, CV_16SC2, left_map1_,
                                left_map2_);
    cv::initUndistortRectifyMap(KMat(calib.right), PlumbBobMat(calib.right.distortion),
                                ToMat<3, 3>(r.R2), ToMat<3, 4>(r.P2), size_, CV_16SC2, right_map1_,
                                right_map2_);
  }
}

RectifiedPair StereoRectifier::Rectify(const cv::Mat& left, const cv::Mat& right,
                                       int interpolation) const {
  for (const cv::Mat* image : {&left, &right}) {
    Require(!image->empty() && image->size() == size_, image == &left ? "left" : "right",
            "an image of the calibration's size " + std::to_string(size_.width) + "x" +
                std::to_string(size_.height) + ", got " + std::to_string(image->cols) + "x" +
                std::to_string(image->rows));
  }
  RectifiedPair out;
  cv::remap(left, out.left, left_map1_, left_map2_, interpolation, cv::BORDER_CONSTANT);
  cv::remap(right, out.right, right_map1_, right_map2_, interpolation, cv::BORDER_CONSTANT);
  return out;
}

StereoRig RectifiedStereoRig(const StereoCalibration& calib) {
  calib.Validate();
  Require(calib.rectification.has_value(), "rectification", "R1 R2 P1 P2, got none");
  Require(calib.has_image_size(), "left.width_px", "a known image size, got 0x0 (unknown)");
  const auto& P1 = calib.rectification->P1;
  const auto& P2 = calib.rectification->P2;
  const Eigen::Matrix3d K1 = P1.leftCols<3>(), K2 = P2.leftCols<3>();
  Require((K1 - K2).cwiseAbs().maxCoeff() <= 1e-6 * std::max(1.0, K1.cwiseAbs().maxCoeff()),
          "rectification.P2",
          "the first three columns of P1 (rectified with CALIB_ZERO_DISPARITY)");
  const double tx_px = P2(0, 3) - P1(0, 3), ty_px = P2(1, 3) - P1(1, 3);
  Require(std::abs(ty_px) <= 1e-6 * std::abs(tx_px), "rectification.P2",
          "a horizontal rig (P2(1,3) = 0), got P2(0,3) = " + Num(P2(0, 3)) +
              ", P2(1,3) = " + Num(P2(1, 3)));
  const double baseline_m = -tx_px / P1(0, 0);
  Require(baseline_m > 0, "rectification.P2",
          "P2(0,3) < 0 (the second camera on the right of the first), got " + Num(P2(0, 3)));
  StereoRig rig;
  rig.camera.width_px = calib.left.width_px;
  rig.camera.height_px = calib.left.height_px;
  rig.camera.fx_px = P1(0, 0);
  rig.camera.fy_px = P1(1, 1);
  rig.camera.cx_px = P1(0, 2);
  rig.camera.cy_px = P1(1, 2);
  rig.camera.distortion = {};
  rig.baseline_m = baseline_m;
  rig.Validate();
  return rig;
}

}  // namespace qs
