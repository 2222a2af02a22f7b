// Strict YAML (core/config/yaml_strict.h) through the config loader, and the one number grammar
// (core/base/strict_number.h): each class of issue 19 that yaml-cpp alone lets through.
#include <gtest/gtest.h>

#include <string>

#include "core/base/strict_number.h"
#include "core/config/config.h"
#include "core/config/yaml_strict.h"

namespace qs {
namespace {

ConfigError Reject(const std::string& yaml) {
  try {
    ParseConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << e.what();
    return ConfigError("", 0, 0, "", "");
  }
  ADD_FAILURE() << "accepted:\n" << yaml;
  return ConfigError("", 0, 0, "", "");
}

void ExpectError(const std::string& yaml, int line, const std::string& field,
                 const std::string& words) {
  const ConfigError e = Reject(yaml);
  const std::string what = e.what();
  EXPECT_EQ(e.line(), line) << what;
  EXPECT_EQ(e.field(), field) << what;
  EXPECT_NE(what.find(words), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
}

TEST(StrictNumber, OneDecimalGrammar) {
  EXPECT_EQ(ParseStrictDecimal("640"), 640.0);
  EXPECT_EQ(ParseStrictDecimal("-0.25"), -0.25);
  EXPECT_EQ(ParseStrictDecimal("+1.5e-3"), 1.5e-3);
  EXPECT_EQ(ParseStrictDecimal("0"), 0.0);
  EXPECT_EQ(ParseStrictDecimal("0.5"), 0.5);
  for (const char* bad : {"0640", "0x10", "0o17", ".inf", "-.inf", ".nan", "nan", "inf", "1_000",
                          "", " 1", "1 ", "1.", ".5", "1e", "1e+", "--1", "1e999", "0b11", "1,5"}) {
    EXPECT_FALSE(ParseStrictDecimal(bad)) << bad;
  }
  EXPECT_EQ(ParseStrictInteger("640"), 640);
  EXPECT_EQ(ParseStrictInteger("-3"), -3);
  for (const char* bad : {"0640", "640.0", "6e2", "0x280", "99999999999999999999", "", "+"}) {
    EXPECT_FALSE(ParseStrictInteger(bad)) << bad;
  }
}

TEST(StrictYaml, OctalHexAndSpecialNumbersAreRefusedNotReinterpreted) {
  // yaml-cpp reads 0640 as octal 416 and 0x280 as 640.
  ExpectError("camera:\n  width_px: 0640\n", 2, "camera.width_px", "no leading zeros");
  ExpectError("camera:\n  width_px: 0x280\n", 2, "camera.width_px", "got '0x280'");
  ExpectError("camera:\n  fov_x_deg: .inf\n", 2, "camera.fov_x_deg", "decimal number");
  ExpectError("camera:\n  fov_x_deg: 6_0\n", 2, "camera.fov_x_deg", "decimal number");
  ExpectError("camera:\n  fov_x_deg: 1e999\n", 2, "camera.fov_x_deg", "decimal number");
  // A quoted number is a string.
  ExpectError("camera:\n  width_px: \"640\"\n", 2, "camera.width_px", "the quoted string '640'");
  ExpectError("scene:\n  distractors: yes\n", 2, "scene.distractors", "true or false");
  EXPECT_EQ(ParseConfig("camera:\n  width_px: 640\n  fov_x_deg: 6.0e1\n").camera.fov_x_deg, 60.0);
}

TEST(StrictYaml, ComplexKeysAreAConfigErrorNotAnAbort) {
  ExpectError("? [a, b]\n: 1\n", 1, "", "complex key");
  ExpectError("camera:\n  ? {x: 1}\n  : 2\n", 2, "camera", "complex key");
  ExpectError("camera:\n  \"width_px\": 640\n", 2, "camera", "quoted key");
}

TEST(StrictYaml, DuplicateKeysNameTheKeyAndBothLines) {
  const ConfigError e = Reject("camera:\n  width_px: 640\n  fov_x_deg: 60\n  width_px: 320\n");
  const std::string what = e.what();
  EXPECT_EQ(e.field(), "camera.width_px") << what;
  EXPECT_EQ(e.line(), 4) << what;
  EXPECT_NE(what.find("first at line 2, again at line 4"), std::string::npos) << what;
  ExpectError("stereo: {baseline_m: 0.1}\nstereo: {baseline_m: 0.2}\n", 2, "stereo", "duplicate key");
}

TEST(StrictYaml, AnchorsAliasesMergeKeysAndTagsAreRefusedClearly) {
  ExpectError("camera: &c {width_px: 640}\n", 1, "camera", "anchors");
  ExpectError("camera:\n  width_px: 640\nstereo:\n  mount: *c\n", 4, "", "anchor");
  ExpectError("camera:\n  <<: {width_px: 640}\n", 2, "camera", "merge keys");
  ExpectError("camera:\n  width_px: !!int 640\n", 2, "camera.width_px", "explicit tags");
  ExpectError("camera: {}\n---\ncamera: {}\n", 2, "", "one YAML document");
}

TEST(StrictYaml, DeepNestingAndHugeTextAreBoundedBeforeYamlCppRecurses) {
  // 100000 levels would overflow the stack inside yaml-cpp's recursive parser.
  const ConfigError nested = Reject(std::string(100, '[') + std::string(100, ']'));
  EXPECT_NE(std::string(nested.what()).find("at most 32 levels of nested"), std::string::npos)
      << nested.what();
  const ConfigError open = Reject(std::string(100000, '['));
  EXPECT_GT(open.line(), 0) << open.what();
  std::string dashes;
  for (int i = 0; i < 50000; ++i) dashes += "- ";
  const ConfigError deep = Reject(dashes + "x\n");  // block sequences, two bytes a level
  EXPECT_NE(std::string(deep.what()).find("levels of nested"), std::string::npos) << deep.what();
  const std::string big(2u << 20, '#');
  ExpectError(big, 0, "", "bytes of YAML");
  // Every yaml-cpp exception is a ConfigError with line and column.
  const ConfigError e = Reject("camera: {width_px: 640\n");
  EXPECT_GT(e.line(), 0) << e.what();
  EXPECT_GT(e.column(), 0) << e.what();
}

TEST(StrictYaml, AMultiLineValueIsShownOnOneLine) {
  // Found by fuzz_config: the value "0\n\nx:hsv20" was printed raw, three lines.
  const ConfigError e = Reject(std::string("0\n\nx:hsv20\n\n"));
  EXPECT_NE(std::string(e.what()).find("got '0\\nx:hsv20'"), std::string::npos) << e.what();
}

TEST(StrictYaml, RejectsWhatItShouldOnlyStrictYamlWithoutConfig) {
  EXPECT_NO_THROW(LoadStrictYaml("a: [1, 2, {b: c}]\nd: 'x'\n"));
  EXPECT_THROW(LoadStrictYaml("a: 1\na: 2\n"), YamlStrictError);
  try {
    LoadStrictYaml("x:\n  y:\n    z: 1\n    z: 2\n");
    FAIL();
  } catch (const YamlStrictError& err) {
    EXPECT_EQ(err.field(), "x.y.z");
    EXPECT_EQ(err.line(), 4);
  }
}

}  // namespace
}  // namespace qs
