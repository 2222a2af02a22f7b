#include "core/vision/hsv_thresholds.h"

#include <gtest/gtest.h>

namespace qs {
namespace {

TEST(HsvThresholds, RedWrapsThroughZero) {
  const HsvThresholds red{170, 10, 100, 255, 60, 255};
  red.Validate();
  EXPECT_TRUE(red.WrapsHue());
  EXPECT_TRUE(red.Contains(175, 200, 200));
  EXPECT_TRUE(red.Contains(0, 200, 200));
  EXPECT_TRUE(red.Contains(10, 200, 200));
  EXPECT_FALSE(red.Contains(11, 200, 200));   // orange
  EXPECT_FALSE(red.Contains(169, 200, 200));  // magenta
  EXPECT_FALSE(red.Contains(0, 99, 200));     // too pale
  EXPECT_FALSE(red.Contains(0, 200, 59));     // too dark
  const HsvThresholds green{40, 80, 50, 255, 50, 255};
  EXPECT_FALSE(green.WrapsHue());
  EXPECT_TRUE(green.Contains(60, 100, 100));
  EXPECT_FALSE(green.Contains(0, 100, 100));
}

TEST(HsvThresholds, ValidateNamesTheField) {
  HsvThresholds t;
  t.h_hi = 180;
  try {
    t.Validate("hsv.");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("hsv.h_hi:", 0), 0u) << e.what();
  }
  t = HsvThresholds{};
  t.s_lo = 200;
  t.s_hi = 100;
  EXPECT_THROW(t.Validate(), std::invalid_argument);
  t = HsvThresholds{};
  t.v_lo = -1;
  EXPECT_THROW(t.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace qs
