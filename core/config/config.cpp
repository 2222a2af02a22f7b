#include "core/config/config.h"

#include "core/base/file_read.h"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "core/geometry/rotation.h"
#include "core/base/number_format.h"
#include "core/base/strict_number.h"
#include "core/config/yaml_strict.h"

namespace qs {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

std::string FormatNumber(double x) {
  if (std::isfinite(x) && x == std::floor(x) && std::abs(x) < 1e15) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", x);
    return buf;
  }
  return ShortestDecimal(x);
}

// A scalar as an error message shows it: on one line (a control character as \n or \xNN), at
// most 40 characters. A multi-line plain scalar printed raw broke the one-line contract (fuzzing).
std::string Shown(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '\n') {
      out += "\\n";
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return s.size() > 40 ? out + "..." : out;
}

std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return (ScalarIsPlain(n) ? "'" : "the quoted string '") + Shown(n.Scalar()) + "'";
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Null: return "nothing";
    default: return "an undefined value";
  }
}

using MarkMap = std::map<std::string, YAML::Mark>;

// Reads a Fields() description from a YAML mapping, strictly.
class YamlReader {
 public:
  YamlReader(const std::string& source, const YAML::Node& node, std::string prefix, MarkMap* marks)
      : source_(source), node_(node), prefix_(std::move(prefix)), marks_(marks) {}

  template <class T>
  void Section(const char* key, T& sub) {
    const YAML::Node child = Take(key);
    if (!child || child.IsNull()) return;  // absent or empty: keep the defaults
    if (!child.IsMap()) Fail(child, Path(key), "expected a mapping of fields, got " + Describe(child));
    YamlReader reader(source_, child, Path(key) + ".", marks_);
    sub.Fields(reader);
    reader.RejectUnknownKeys();
  }

  void Field(const char* key, double& x, const FieldSpec& spec) {
    const YAML::Node n = Take(key);
    if (n) x = ReadNumber(n, Path(key), spec);
  }

  void Field(const char* key, int& x, const FieldSpec& spec) {
    const YAML::Node n = Take(key);
    if (n) x = static_cast<int>(ReadInteger(n, Path(key), spec));
  }

  void Field(const char* key, std::int64_t& x, const FieldSpec& spec) {
    const YAML::Node n = Take(key);
    if (n) x = ReadInteger(n, Path(key), spec);
  }

  void Field(const char* key, bool& x, const FieldSpec& spec) {
    const YAML::Node n = Take(key);
    if (!n) return;
    bool b = false;
    const std::string t = n.IsScalar() ? n.Scalar() : "";
    if (!ScalarIsPlain(n) || (t != "true" && t != "false")) {
      std::string msg = "expected true or false, got " + Describe(n);
      if (!spec.doc.empty()) msg += " [" + spec.doc + "]";
      Fail(n, Path(key), msg);
    }
    b = t == "true";
    x = b;
  }

  void Field(const char* key, std::string& x, const FieldSpec& spec) {
    const YAML::Node n = Take(key);
    if (!n) return;
    if (!n.IsScalar() || !spec.Accepts(n.Scalar())) FailValue(n, Path(key), spec, false);
    x = n.Scalar();
  }

  template <std::size_t N>
  void Field(const char* key, std::array<double, N>& x, const FieldSpec& spec) {
    ReadArray(key, spec, [&](const YAML::Node& e, const std::string& path, std::size_t i) {
      x[i] = ReadNumber(e, path, spec);
    }, N);
  }

  template <std::size_t N>
  void Field(const char* key, std::array<int, N>& x, const FieldSpec& spec) {
    ReadArray(key, spec, [&](const YAML::Node& e, const std::string& path, std::size_t i) {
      x[i] = static_cast<int>(ReadInteger(e, path, spec));
    }, N);
  }

  void RejectUnknownKeys() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string key = it->first.Scalar();  // LoadStrictYaml: keys are plain scalars
      if (taken_.count(key)) continue;
      std::string known;
      for (const auto& k : order_) known += (known.empty() ? "" : ", ") + k;
      Fail(it->first, prefix_ + Shown(key), "unknown key (expected one of: " + known + ")");
    }
  }

 private:
  std::string Path(const char* key) const { return prefix_ + key; }

  YAML::Node Take(const char* key) {
    taken_.insert(key);
    order_.push_back(key);
    const YAML::Node n = node_[key];
    if (n) (*marks_)[Path(key)] = n.Mark();
    return n;
  }

  // "expected <what>, got <value> [<meaning of the field>]"
  [[noreturn]] void FailValue(const YAML::Node& n, const std::string& path, const FieldSpec& spec,
                              bool integer) const {
    std::string msg = "expected " + spec.Expected(integer) + ", got " + Describe(n);
    if (!spec.doc.empty() && spec.choices.empty()) msg += " [" + spec.doc + "]";
    Fail(n, path, msg);
  }

  [[noreturn]] void Fail(const YAML::Node& n, const std::string& path, const std::string& msg) const {
    const YAML::Mark m = n.Mark();
    throw ConfigError(source_, m.is_null() ? 0 : m.line + 1, m.is_null() ? 0 : m.column + 1, path, msg);
  }

  double ReadNumber(const YAML::Node& n, const std::string& path, const FieldSpec& spec) const {
    const std::optional<double> x =
        ScalarIsPlain(n) ? ParseStrictDecimal(n.Scalar()) : std::nullopt;
    if (!x) {
      Fail(n, path, "expected " + spec.Expected(false) + ", written as " + kDecimalGrammar +
                        ", got " + Describe(n));
    }
    if (!spec.Accepts(*x)) FailValue(n, path, spec, false);
    return *x;
  }

  std::int64_t ReadInteger(const YAML::Node& n, const std::string& path, const FieldSpec& spec) const {
    const std::optional<std::int64_t> x =
        ScalarIsPlain(n) ? ParseStrictInteger(n.Scalar()) : std::nullopt;
    if (!x) {
      Fail(n, path, "expected " + spec.Expected(true) + ", written as " + kIntegerGrammar +
                        ", got " + Describe(n));
    }
    if (!spec.Accepts(static_cast<double>(*x))) FailValue(n, path, spec, true);
    return *x;
  }

  template <class F>
  void ReadArray(const char* key, const FieldSpec& spec, F&& read_element, std::size_t count) {
    const YAML::Node n = Take(key);
    if (!n) return;
    if (!n.IsSequence() || n.size() != count) {
      Fail(n, Path(key), "expected a list of " + std::to_string(count) + " values (" + spec.doc +
                             "), got " + (n.IsSequence() ? std::to_string(n.size()) + " values" : Describe(n)));
    }
    for (std::size_t i = 0; i < count; ++i) {
      read_element(n[i], Path(key) + "[" + std::to_string(i) + "]", i);
    }
  }

  const std::string& source_;
  const YAML::Node node_;
  std::string prefix_;
  MarkMap* marks_;
  std::set<std::string> taken_;
  std::vector<std::string> order_;
};

// Writes a Fields() description as YAML, each field's meaning as a trailing comment.
class YamlWriter {
 public:
  explicit YamlWriter(YAML::Emitter& out) : out_(out) {}

  template <class T>
  void Section(const char* key, T& sub) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    sub.Fields(*this);
    out_ << YAML::EndMap;
  }

  void Field(const char* key, double& x, const FieldSpec& spec) {
    Scalar(key, FormatNumber(x), spec);
  }
  void Field(const char* key, int& x, const FieldSpec& spec) {
    Scalar(key, std::to_string(x), spec);
  }
  void Field(const char* key, std::int64_t& x, const FieldSpec& spec) {
    Scalar(key, std::to_string(x), spec);
  }
  void Field(const char* key, bool& x, const FieldSpec& spec) {
    Scalar(key, x ? "true" : "false", spec);
  }
  void Field(const char* key, std::string& x, const FieldSpec& spec) {
    out_ << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << x << YAML::Comment(Doc(spec));
  }
  template <std::size_t N>
  void Field(const char* key, std::array<double, N>& x, const FieldSpec& spec) {
    out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double e : x) out_ << YAML::Value << FormatNumber(e);
    out_ << YAML::EndSeq << YAML::Comment(spec.doc);
  }
  template <std::size_t N>
  void Field(const char* key, std::array<int, N>& x, const FieldSpec& spec) {
    out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int e : x) out_ << e;
    out_ << YAML::EndSeq << YAML::Comment(spec.doc);
  }

 private:
  static std::string Doc(const FieldSpec& spec) {
    if (spec.choices.empty()) return spec.doc;
    return spec.doc + "; " + spec.Expected();
  }
  void Scalar(const char* key, const std::string& text, const FieldSpec& spec) {
    out_ << YAML::Key << key << YAML::Value << text << YAML::Comment(spec.doc);
  }
  YAML::Emitter& out_;
};

Config ParseNode(const YAML::Node& root, const std::string& source) {
  Config config;
  if (root.IsNull()) return config;  // an empty document: all defaults
  if (!root.IsMap()) {
    const YAML::Mark m = root.Mark();
    throw ConfigError(source, m.line + 1, m.column + 1, "",
                      "expected a mapping of sections (camera, stereo, ...), got " + Describe(root));
  }
  MarkMap marks;
  YamlReader reader(source, root, "", &marks);
  config.Fields(reader);
  reader.RejectUnknownKeys();
  try {
    config.Validate();
  } catch (const ConfigError& e) {
    const auto it = marks.find(e.field());
    if (it == marks.end()) throw ConfigError(source, 0, 0, e.field(), e.message());
    throw ConfigError(source, it->second.line + 1, it->second.column + 1, e.field(), e.message());
  }
  return config;
}

}  // namespace

ConfigError::ConfigError(std::string source, int line, int column, std::string field,
                         std::string message)
    : InputError([&] {
        std::string s;
        if (!source.empty()) {
          s += source;
          if (line > 0) s += ":" + std::to_string(line) + ":" + std::to_string(column);
          s += ": ";
        }
        if (!field.empty()) s += field + ": ";
        s += message;
        for (char& c : s) {
          if (c == '\n' || c == '\r') c = ' ';  // one line, whatever a key or value holds
        }
        return s;
      }()),
      source_(std::move(source)),
      field_(std::move(field)),
      message_(std::move(message)),
      line_(line),
      column_(column) {}

CameraIntrinsics CameraConfig::ToIntrinsics() const {
  CameraIntrinsics k = CameraIntrinsics::FromFov(width_px, height_px, fov_x_deg);
  k.distortion = {distortion[0], distortion[1], distortion[2], distortion[3], distortion[4]};
  return k;
}

RigidTransform MountConfig::X_BS() const {
  const EulerZyx e{tilt_deg[0] * kDegToRad, tilt_deg[1] * kDegToRad, tilt_deg[2] * kDegToRad};
  const RigidTransform X_SS(RotationFromEulerZyx(e), Eigen::Vector3d::Zero());
  return DownLookingMount(Eigen::Vector3d(offset_m[0], offset_m[1], offset_m[2])) * X_SS;
}

void Config::Validate() const {
  auto wrap = [](const std::string& section, auto&& check) {
    try {
      check();
    } catch (const std::invalid_argument& e) {
      // Validate() messages read "field: expected ..."; split the field off into the path.
      const std::string what = e.what();
      const auto colon = what.find(": ");
      if (colon == std::string::npos) throw ConfigError("", 0, 0, section, what);
      throw ConfigError("", 0, 0, section + "." + what.substr(0, colon), what.substr(colon + 2));
    }
  };
  wrap("hsv", [&] { hsv.Validate(); });
  wrap("stereo", [&] { MakeStereoRig().Validate(); });
  wrap("vergence", [&] { MakeVergenceRig().Validate(); });
  if (simulation.camera_rate_hz > simulation.dynamics_rate_hz) {
    throw ConfigError("", 0, 0, "simulation.camera_rate_hz",
                      "expected a camera rate no higher than simulation.dynamics_rate_hz (" +
                          FormatNumber(simulation.dynamics_rate_hz) + " Hz)");
  }
}

StereoRig Config::MakeStereoRig() const {
  StereoRig rig;
  rig.camera = camera.ToIntrinsics();
  rig.baseline_m = stereo.baseline_m;
  rig.X_BS = stereo.mount.X_BS();
  return rig;
}

VergenceRig Config::MakeVergenceRig() const {
  return VergenceRig::Symmetric(camera.ToIntrinsics(), vergence.separation_m, vergence.mount.X_BS());
}

bool operator==(const Config& a, const Config& b) { return ConfigToYaml(a) == ConfigToYaml(b); }

Config ParseConfig(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = LoadStrictYaml(yaml_text);
  } catch (const YamlStrictError& e) {
    throw ConfigError(source, e.line(), e.column(), e.field(), e.message());
  }
  try {
    return ParseNode(root, source);
  } catch (const YAML::Exception& e) {
    // Not expected after LoadStrictYaml; kept so no yaml-cpp exception ever leaves the loader.
    throw ConfigError(source, e.mark.is_null() ? 0 : e.mark.line + 1,
                      e.mark.is_null() ? 0 : e.mark.column + 1, "", "invalid YAML: " + e.msg);
  }
}

Config LoadConfig(const std::string& path) {
  std::string text;
  try {
    text = ReadInputFile(path, kMaxTextFileBytes, "");
  } catch (const InputError& e) {
    // "<path>: expected a regular file, got a directory" -> the ConfigError form "<path>: ..."
    const std::string what = e.what();
    const std::string prefix = path + ": ";
    throw ConfigError(path, 0, 0, "", what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
  }
  return ParseConfig(text, path);
}

std::string ConfigToYaml(const Config& config) {
  Config copy = config;  // Fields() visits mutable references
  YAML::Emitter out;
  out << YAML::Comment("quadsight configuration. SI units unless a key names its unit.") << YAML::Newline;
  out << YAML::BeginMap;
  YamlWriter writer(out);
  copy.Fields(writer);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void SaveConfig(const Config& config, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw ConfigError(path, 0, 0, "", std::string("cannot write file: ") + std::strerror(errno));
    out << ConfigToYaml(config);
    out.flush();
    if (!out) throw ConfigError(path, 0, 0, "", "write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    std::remove(tmp.c_str());
    throw ConfigError(path, 0, 0, "", "cannot replace file: " + err);
  }
}

}  // namespace qs
