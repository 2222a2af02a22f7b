#include "core/base/number_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>

namespace qs {
namespace {

// The definition: the first of %.1g .. %.17g that reads back as x.
std::string ByDefinition(double x) {
  char buf[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, x);
    if (std::strtod(buf, nullptr) == x) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

TEST(ShortestDecimal, ReadsBackExactlyAndIsNoLongerThanTheShortestG) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> mantissa(-10.0, 10.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  std::uniform_int_distribution<std::uint64_t> bits;
  std::vector<double> xs = {0.0, -0.0, 1.0, 100.0, 0.1, 1.5, 0.0001, 1e-5, 123456789.0, 1e16, 1e17, 1.0 / 3.0,
                            std::numeric_limits<double>::min(), std::numeric_limits<double>::max(),
                            std::numeric_limits<double>::denorm_min(), 14468.4, -0.65};
  for (int i = 0; i < 20000; ++i) xs.push_back(mantissa(rng) * std::pow(10.0, exponent(rng)));
  for (int i = 0; i < 20000; ++i) {
    double x;
    const std::uint64_t b = bits(rng);
    std::memcpy(&x, &b, sizeof x);
    if (std::isfinite(x)) xs.push_back(x);
  }
  for (double x : xs) {
    const std::string s = ShortestDecimal(x), d = ByDefinition(x);
    ASSERT_EQ(std::strtod(s.c_str(), nullptr), x) << s;
    ASSERT_LE(s.size(), d.size()) << s << " against " << d;
  }
  EXPECT_EQ(ShortestDecimal(std::nan("")), "nan");
  EXPECT_EQ(ShortestDecimal(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(ShortestDecimal(0.1), "0.1");
  EXPECT_EQ(ShortestDecimal(100.0), "100");
  EXPECT_EQ(ShortestDecimal(1e-5), "1e-05");
  EXPECT_EQ(ShortestDecimal(123456789.0), "123456789");
  EXPECT_EQ(ShortestDecimal(14468.4), "14468.4");
}

}  // namespace
}  // namespace qs
