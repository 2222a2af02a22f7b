// assets/udev/70-quadsight-pantilt.rules against the code it serves: the rule must grant the
// device the connector looks for by default (HidFilter's VID/PID), on hidraw nodes, early enough
// for logind's uaccess, and the permission message and docs/devices.md must name that file.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <map>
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

// KEY{attr}OP"value" terms of one rule line (terms separated by ','; our values hold none),
// keyed by KEY{attr}OP: {"KERNEL==": "hidraw*", "TAG+=": "uaccess", ...}.
std::map<std::string, std::string> Terms(const std::string& line) {
  std::map<std::string, std::string> out;
  std::istringstream terms(line);
  for (std::string term; std::getline(terms, term, ',');) {
    const auto eq = term.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    std::size_t key_end = eq, op_end = eq + 1;
    if (op_end < term.size() && term[op_end] == '=') {
      ++op_end;  // ==
    } else if (std::string("!+-:").find(term[eq - 1]) != std::string::npos) {
      --key_end;  // != += -= :=
    }
    const auto key_begin = term.find_first_not_of(' ');
    std::string value = term.substr(op_end);
    const auto q0 = value.find('"'), q1 = value.rfind('"');
    if (q0 == std::string::npos || q1 <= q0) continue;
    out[term.substr(key_begin, key_end - key_begin) + term.substr(key_end, op_end - key_end)] =
        value.substr(q0 + 1, q1 - q0 - 1);
  }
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
