// Strict YAML for every file quadsight reads with yaml-cpp (the config, ROS camera_info): one
// document whose mapping keys are plain scalars, each key once per mapping, no anchors, aliases,
// merge keys (<<) or explicit tags, nesting and size bounded before yaml-cpp builds a tree.
// yaml-cpp itself accepts complex keys (and then throws from as<std::string>() far from the
// parse), keeps the first of two equal keys silently, and recurses once per nesting level.
//
// LoadStrictYaml throws YamlStrictError (line and column 1-based, 0 when unknown; field the
// key path such as "camera.width_px" where known) for text outside these rules and for every
// yaml-cpp exception; it never lets a YAML::Exception escape. Scalars are left as yaml-cpp
// holds them: numbers are read with ParseStrictDecimal / ParseStrictInteger (base/strict_number.h)
// and ScalarIsPlain tells a quoted "640" (a string) from a plain 640.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace qs {

class YamlStrictError : public std::runtime_error {
 public:
  YamlStrictError(int line, int column, std::string field, std::string message);
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  int line_, column_;
  std::string field_, message_;
};

struct YamlLimits {
  std::size_t max_bytes = std::size_t{1} << 20;  // configs and camera_info files are a few KB
  int max_depth = 32;                            // nested mappings and sequences
  // Explicit tags accepted as they are (as yaml-cpp expands them: "!!opencv-matrix" is
  // "tag:yaml.org,2002:opencv-matrix"); any other tag is refused.
  std::vector<std::string> allowed_tags;
};

YAML::Node LoadStrictYaml(const std::string& text, const YamlLimits& limits = {});

// True for a plain (unquoted, untagged) scalar: the only kind a number or boolean may be.
bool ScalarIsPlain(const YAML::Node& n);

}  // namespace qs
