// The argument of a live source's specification (SourceSpec::argument, after "kind:"), one
// grammar for every hardware kind:
//
//   cameras:/dev/video0,/dev/video2;calib=stereo.yml;size=640x480;fps=30;fourcc=MJPG
//   videos:left.avi,right.avi;times=times.csv      video:side_by_side.mp4      images:DIR
//   heads:hid=/dev/hidraw3;cameras=/dev/video0,/dev/video2      heads:hid=sim
//
// Before the first ';': the positional items, separated by ','. After it: key=value options
// separated by ';' (a value may hold ',' but not ';'). Keys are lower case [a-z0-9_]; a key may
// appear once. An argument may be options only ("hid=sim;cameras=0,2", or ";hid=sim"): a first
// segment that starts with key= is an option, so an item cannot look like one (a file named
// "a=b.avi": write "./a=b.avi"). Paths with ';' cannot be given (none of ours need it).
//
// Throws std::invalid_argument with one line naming the kind and what was expected.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace qs {

class SpecOptions {
 public:
  // kind: for messages ("cameras"). An empty argument gives no items and no options.
  static SpecOptions Parse(const std::string& kind, const std::string& argument);

  const std::vector<std::string>& items() const { return items_; }
  bool has(const std::string& key) const { return options_.count(key) != 0; }
  std::string Text(const std::string& key, const std::string& fallback = "") const;
  // A finite number in [lo, hi]; fallback when absent. Throws naming the key otherwise.
  double Number(const std::string& key, double fallback, double lo, double hi) const;
  int Integer(const std::string& key, int fallback, int lo, int hi) const;
  // "640x480": both in [1, 16384].
  bool Size(const std::string& key, int* width, int* height) const;
  // Every key not in `known` is an error (a typo must not be ignored).
  void RejectUnknown(const std::vector<std::string>& known) const;
  // The options whose keys are not in `except`, as ";key=value" segments in key order (to pass
  // them on to another source's argument).
  std::string OptionsExcept(const std::vector<std::string>& except) const;
  // Back to text, options sorted: Parse(k, ToString()) == *this.
  std::string ToString() const;
  void set(const std::string& key, const std::string& value) { options_[key] = value; }
  void set_items(std::vector<std::string> items) { items_ = std::move(items); }

 private:
  std::string kind_;
  std::vector<std::string> items_;
  std::map<std::string, std::string> options_;
};

}  // namespace qs
