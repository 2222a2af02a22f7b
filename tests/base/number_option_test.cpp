#include "core/base/number_option.h"

#include <gtest/gtest.h>

#include <string>

namespace qs {
namespace {

std::string Refusal(const std::string& name, const std::string& text, const NumberRange& r) {
  try {
    ParseNumberOption(name, text, r);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(NumberOption, AcceptsFiniteDecimalsInRange) {
  EXPECT_DOUBLE_EQ(ParseNumberOption("--fx", "554.3", NumberRange::Positive("px")), 554.3);
  EXPECT_DOUBLE_EQ(ParseNumberOption("--fx", "1e3", NumberRange::Positive("px")), 1000.0);
  EXPECT_DOUBLE_EQ(ParseNumberOption("--x", "-0.25", NumberRange::Any("m")), -0.25);
  EXPECT_DOUBLE_EQ(ParseNumberOption("--x", "+2", NumberRange::Between(-3, 3, "m")), 2.0);
  EXPECT_DOUBLE_EQ(ParseNumberOption("--d", "0", NumberRange::NonNegative("s")), 0.0);
}

TEST(NumberOption, RefusesNonFiniteAndMalformedText) {
  const NumberRange fx = NumberRange::Positive("px");
  EXPECT_EQ(Refusal("--fx", "nan", fx), "--fx: expected a finite number > 0 (px), got 'nan'");
  for (const char* bad : {"inf", "-inf", "NaN", "infinity", "1e999", "-1e999", "", " 5", "5 ", "5px", "0x10", "1,5", "--",
                          "1e", "."}) {
    EXPECT_NE(Refusal("--fx", bad, fx), "") << bad;
  }
}

TEST(NumberOption, RefusesOutOfRangeAndSaysTheRangeReadably) {
  EXPECT_EQ(Refusal("--baseline", "0", NumberRange::Positive("m")), "--baseline: expected a finite number > 0 (m), got '0'");
  EXPECT_EQ(Refusal("--d", "-1", NumberRange::NonNegative("s")), "--d: expected a finite number >= 0 (s), got '-1'");
  EXPECT_EQ(Refusal("--h", "2000", NumberRange::Between(0.5, 1000, "m")),
            "--h: expected a finite number from 0.5 to 1000 (m), got '2000'");
  NumberRange half_open = NumberRange::Between(0, 1, "");
  half_open.min_inclusive = false;
  EXPECT_EQ(Refusal("--band-limit", "0", half_open), "--band-limit: expected a finite number > 0 and <= 1, got '0'");
  // No DBL_MAX digits, ever: a one-sided range says only its one side.
  EXPECT_EQ(NumberRange::Positive("px").Describe().find("1797"), std::string::npos);
}

TEST(NumberOption, IntegersAreIntegers) {
  const NumberRange window = NumberRange::Integer(8, 4096, "px");
  EXPECT_EQ(ParseIntegerOption("--window", "64", window), 64);
  EXPECT_EQ(ParseIntegerOption("--window", "+64", window), 64);
  for (const char* bad : {"2.5", "64.0", "1e2", "nan", "inf", "7", "4097", "-8", "99999999999999999999", "", "8 "}) {
    try {
      ParseIntegerOption("--window", bad, window);
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), std::string("--window: expected an integer from 8 to 4096 (px), got '") + bad + "'");
    }
  }
  EXPECT_EQ(NumberRange::Integer(0, std::nullopt).Describe(), "an integer >= 0");
  EXPECT_EQ(NumberRange::Integer(1, 100000).Describe(), "an integer from 1 to 100000");
  // ParseNumberOption on an integer range takes the integer path.
  EXPECT_THROW(ParseNumberOption("--frames", "2.5", NumberRange::Integer(1, 10)), InputError);
}

TEST(NumberOption, NarrowedRangeSaysWhy) {
  EXPECT_EQ(NarrowedRangeMessage("--window", "8", "the image is 1 px wide, smaller than the 8 px minimum"),
            "--window 8: the image is 1 px wide, smaller than the 8 px minimum");
}

}  // namespace
}  // namespace qs
