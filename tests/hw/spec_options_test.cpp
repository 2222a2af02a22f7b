#include "core/hw/spec_options.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace qs {
namespace {

std::string ErrorOf(const std::string& kind, const std::string& argument) {
  try {
    SpecOptions::Parse(kind, argument);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SpecOptions, ItemsThenOptions) {
  const SpecOptions o = SpecOptions::Parse("cameras", "/dev/video0,/dev/video2;calib=s.yml;size=640x480;fps=30");
  ASSERT_EQ(o.items().size(), 2u);
  EXPECT_EQ(o.items()[0], "/dev/video0");
  EXPECT_EQ(o.items()[1], "/dev/video2");
  EXPECT_EQ(o.Text("calib"), "s.yml");
  int w = 0, h = 0;
  EXPECT_TRUE(o.Size("size", &w, &h));
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 480);
  EXPECT_EQ(o.Number("fps", 0, 1, 240), 30.0);
  EXPECT_EQ(o.Integer("fps", 0, 1, 240), 30);
  EXPECT_EQ(o.Number("missing", 7.5, 0, 10), 7.5);
  EXPECT_FALSE(o.Size("missing", &w, &h));
  EXPECT_NO_THROW(o.RejectUnknown({"calib", "size", "fps"}));
  try {
    SpecOptions::Parse("cameras", "0,1;calbi=x").RejectUnknown({"calib", "size"});
    ADD_FAILURE() << "a typo in an option must not be ignored";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "source 'cameras': unknown option 'calbi' (known: calib, size)");
  }
}

TEST(SpecOptions, OptionsOnlyInEitherForm) {
  for (const std::string arg : {"hid=sim;cameras=0,2", ";hid=sim;cameras=0,2", ";cameras=0,2;hid=sim"}) {
    const SpecOptions o = SpecOptions::Parse("heads", arg);
    EXPECT_TRUE(o.items().empty()) << arg;
    EXPECT_EQ(o.Text("hid"), "sim") << arg;
    EXPECT_EQ(o.Text("cameras"), "0,2") << arg;  // a value may hold ','
    EXPECT_EQ(o.ToString(), "cameras=0,2;hid=sim") << arg;
  }
  const SpecOptions items = SpecOptions::Parse("videos", "./a=b.avi,c.avi");
  EXPECT_EQ(items.items().size(), 2u) << "an item that does not start with a key is an item";
}

TEST(SpecOptions, RoundTripsThroughText) {
  for (const std::string arg : {"", "0,1", "0,1;fps=30", "hid=/dev/hidraw3", "a.avi,b.avi;calib=c.yml;times=t1,t2"}) {
    const SpecOptions o = SpecOptions::Parse("k", arg);
    const SpecOptions back = SpecOptions::Parse("k", o.ToString());
    EXPECT_EQ(back.items(), o.items()) << arg;
    EXPECT_EQ(back.ToString(), o.ToString()) << arg;
  }
}

TEST(SpecOptions, BadArgumentsNameTheKindAndTheOption) {
  struct Case {
    std::string argument, expected;
  };
  for (const Case& c : std::vector<Case>{{"0,,1", "empty item"},
                                         {"0,1;fps", "not key=value"},
                                         {"0,1;FPS=3", "lower-case"},
                                         {"0,1;fps=3;fps=4", "given twice"},
                                         {"0,1;=3", "lower-case"}}) {
    const std::string e = ErrorOf("cameras", c.argument);
    EXPECT_NE(e.find("source 'cameras'"), std::string::npos) << c.argument << ": " << e;
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.argument << ": " << e;
  }
  const SpecOptions o = SpecOptions::Parse("cameras", "0,1;fps=nan;size=0640x480;n=1e3;big=1e400;w=12x;neg=-3");
  auto number_error = [&](const std::string& key) {
    try {
      o.Number(key, 0, 1, 240);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(number_error("fps").find("fps='nan': expected a number from 1 to 240"), std::string::npos);
  EXPECT_NE(number_error("big"), "");
  EXPECT_NE(number_error("neg"), "");
  EXPECT_NE(number_error("n"), "") << "1000 is out of [1, 240]";
  int w = 0, h = 0;
  EXPECT_THROW(o.Size("size", &w, &h), std::invalid_argument) << "a leading zero is not a size";
  EXPECT_THROW(o.Size("w", &w, &h), std::invalid_argument);
  EXPECT_THROW(o.Integer("n", 0, 0, 100000), std::invalid_argument) << "1e3 is not an integer";
  EXPECT_THROW(o.Integer("neg", 0, 0, 10), std::invalid_argument);
}

}  // namespace
}  // namespace qs
