#include "core/config/yaml_strict.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

namespace qs {
namespace {

int Line(const YAML::Mark& m) { return m.is_null() ? 0 : m.line + 1; }
int Column(const YAML::Mark& m) { return m.is_null() ? 0 : m.column + 1; }

// Checks the event stream before any tree is built.
class StrictChecker : public YAML::EventHandler {
 public:
  explicit StrictChecker(const YamlLimits& limits) : max_depth_(limits.max_depth), allowed_tags_(limits.allowed_tags) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1) Fail(mark, "", "expected one YAML document, got a second ('---')");
  }
  void OnDocumentEnd() override {}

  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    CheckAnchor(mark, anchor);
    if (KeyExpected()) Fail(mark, Path(), "expected a plain scalar key, got an empty key");
    Node(mark);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    Fail(mark, Path(), "aliases (*name) are not supported: write the value out");
  }
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                const std::string& value) override {
    CheckAnchor(mark, anchor);
    CheckTag(mark, tag);
    if (KeyExpected()) {
      if (tag != "?") Fail(mark, Path(), "expected a plain key, got the quoted key '" + value + "'");
      if (value == "<<") Fail(mark, Path(), "merge keys (<<) are not supported: write the keys out");
      Frame& f = stack_.back();
      const std::string path = Join(f.path, value);
      const auto [it, inserted] = f.keys.emplace(value, mark);
      if (!inserted) {
        Fail(mark, path,
             "duplicate key (first at line " + std::to_string(Line(it->second)) + ", again at line " +
                 std::to_string(Line(mark)) + "): give each key once");
      }
      f.pending_key = value;
      f.expect_key = false;
      return;
    }
    Node(mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Open(mark, tag, anchor, false);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    Open(mark, tag, anchor, true);
  }
  void OnMapEnd() override { Close(); }
  void OnAnchor(const YAML::Mark& mark, const std::string&) override {
    Fail(mark, Path(), "anchors (&name) are not supported: write the value out");
  }

 private:
  struct Frame {
    bool is_map = false;
    bool expect_key = true;
    std::string path;         // of this node
    std::string pending_key;  // of the value that comes next (maps)
    std::size_t index = 0;    // of the next element (sequences)
    std::map<std::string, YAML::Mark> keys;
  };

  static std::string Join(const std::string& a, const std::string& b) {
    return a.empty() ? b : a + "." + b;
  }

  [[noreturn]] static void Fail(const YAML::Mark& mark, const std::string& field,
                                const std::string& message) {
    throw YamlStrictError(Line(mark), Column(mark), field, message);
  }

  bool KeyExpected() const { return !stack_.empty() && stack_.back().is_map && stack_.back().expect_key; }

  // The path of the value about to come.
  std::string Path() const {
    if (stack_.empty()) return "";
    const Frame& f = stack_.back();
    if (f.is_map) return f.expect_key ? f.path : Join(f.path, f.pending_key);
    return f.path + "[" + std::to_string(f.index) + "]";
  }

  void CheckAnchor(const YAML::Mark& mark, YAML::anchor_t anchor) const {
    if (anchor != YAML::NullAnchor)
      Fail(mark, Path(), "anchors (&name) are not supported: write the value out");
  }
  void CheckTag(const YAML::Mark& mark, const std::string& tag) const {
    if (!tag.empty() && tag != "?" && tag != "!" &&
        std::find(allowed_tags_.begin(), allowed_tags_.end(), tag) == allowed_tags_.end())
      Fail(mark, Path(), "explicit tags ('" + tag + "') are not supported");
  }

  // A value (not a key) has been read in the current container.
  void Node(const YAML::Mark&) {
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (f.is_map) {
      f.expect_key = true;
    } else {
      ++f.index;
    }
  }

  void Open(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor, bool is_map) {
    CheckAnchor(mark, anchor);
    CheckTag(mark, tag);
    if (KeyExpected()) {
      Fail(mark, Path(),
           std::string("expected a plain scalar key, got a ") + (is_map ? "mapping" : "sequence") +
               " as a key (a complex key)");
    }
    if (static_cast<int>(stack_.size()) >= max_depth_) {
      Fail(mark, Path(), "expected at most " + std::to_string(max_depth_) +
                             " levels of nested mappings and sequences, got more");
    }
    Frame f;
    f.is_map = is_map;
    f.path = Path();
    stack_.push_back(std::move(f));
  }

  void Close() {
    if (stack_.empty()) return;
    stack_.pop_back();
    if (!stack_.empty()) Node(YAML::Mark::null_mark());
  }

  int max_depth_;
  std::vector<std::string> allowed_tags_;
  int documents_ = 0;
  std::vector<Frame> stack_;
};

}  // namespace

YamlStrictError::YamlStrictError(int line, int column, std::string field, std::string message)
    : std::runtime_error(message), line_(line), column_(column), field_(std::move(field)),
      message_(std::move(message)) {}

YAML::Node LoadStrictYaml(const std::string& text, const YamlLimits& limits) {
  if (text.size() > limits.max_bytes) {
    throw YamlStrictError(0, 0, "", "expected at most " + std::to_string(limits.max_bytes) +
                                        " bytes of YAML, got " + std::to_string(text.size()));
  }
  try {
    {
      std::istringstream in(text);
      YAML::Parser parser(in);
      StrictChecker checker(limits);
      while (parser.HandleNextDocument(checker)) {
      }
    }
    return YAML::Load(text);
  } catch (const YamlStrictError&) {
    throw;
  } catch (const YAML::Exception& e) {
    std::string msg = e.msg;
    for (char& c : msg) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    throw YamlStrictError(Line(e.mark), Column(e.mark), "", "invalid YAML: " + msg);
  } catch (const std::exception& e) {
    throw YamlStrictError(0, 0, "", std::string("invalid YAML: ") + e.what());
  }
}

bool ScalarIsPlain(const YAML::Node& n) { return n.IsScalar() && n.Tag() == "?"; }

}  // namespace qs
