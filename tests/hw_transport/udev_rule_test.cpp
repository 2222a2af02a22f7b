// assets/udev/70-quadsight-pantilt.rules against the code it serves: the rule must grant the
// device the connector looks for by default (HidFilter's VID/PID), on hidraw nodes, early enough
// for logind's uaccess, and the permission message and docs/devices.md must name that file.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "hw/hidapi_transport.h"

namespace qs {
namespace {

const std::string kRulePath = "assets/udev/70-quadsight-pantilt.rules";

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Hex4(std::uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", static_cast<unsigned>(v));
  return buf;
}

// KEY{attr}OP"value" terms of one rule line, keyed by KEY{attr}OP.
std::map<std::string, std::string> Terms(const std::string& line) {
  static const std::regex term(R"re(([A-Z]+(?:\{[^}]*\})?)\s*(==|!=|\+=|-=|:=|=)\s*"([^"]*)")re");
  std::map<std::string, std::string> out;
  for (auto it = std::sregex_iterator(line.begin(), line.end(), term); it != std::sregex_iterator(); ++it)
    out[(*it)[1].str() + (*it)[2].str()] = (*it)[3].str();
  return out;
}

TEST(UdevRule, GrantsTheDefaultControllerOnItsHidrawNodes) {
  const std::string text = ReadFile(std::string(QS_SOURCE_DIR) + "/" + kRulePath);
  ASSERT_FALSE(text.empty()) << kRulePath;
  std::vector<std::string> active, commented;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("KERNEL==") == std::string::npos) continue;
    (line[0] == '#' ? commented : active).push_back(line[0] == '#' ? line.substr(1) : line);
  }
  ASSERT_EQ(active.size(), 1u) << "one active rule";
  ASSERT_EQ(commented.size(), 1u) << "one commented alternative";
  for (const std::string& rule : {active[0], commented[0]}) {
    const auto t = Terms(rule);
    EXPECT_EQ(t.count("KERNEL=="), 1u) << rule;
    EXPECT_EQ(t.at("KERNEL=="), "hidraw*");
    EXPECT_EQ(t.at("ATTRS{idVendor}=="), Hex4(kTeensyVendorId));  // lower-case hex, as sysfs writes it
    EXPECT_EQ(t.at("ATTRS{idProduct}=="), Hex4(kTeensyRawHidProductId));
  }
  EXPECT_EQ(Terms(active[0]).at("TAG+="), "uaccess");
  EXPECT_EQ(Terms(commented[0]).at("GROUP="), "plugdev");
  EXPECT_EQ(Terms(commented[0]).at("MODE="), "0660");
  // uaccess is applied by 73-seat-late.rules: the file must sort before it.
  const std::string name = kRulePath.substr(kRulePath.rfind('/') + 1);
  EXPECT_LT(name, "73-seat-late.rules");
}

TEST(UdevRule, ThePermissionMessageAndTheDocsNameTheRuleFile) {
  EXPECT_NE(HidOpenErrorMessage("/dev/hidraw0", EACCES).find(kRulePath), std::string::npos);
  const std::string docs = ReadFile(std::string(QS_SOURCE_DIR) + "/docs/devices.md");
  EXPECT_NE(docs.find("sudo cp " + kRulePath + " /etc/udev/rules.d/"), std::string::npos);
  EXPECT_NE(docs.find("sudo udevadm control --reload-rules && sudo udevadm trigger"), std::string::npos);
}

}  // namespace
}  // namespace qs
