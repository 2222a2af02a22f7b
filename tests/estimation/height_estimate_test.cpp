#include "core/estimation/height_estimate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace qs {
namespace {

TEST(HeightEstimate, AValidEstimateIsFiniteWithPositiveSigmaAndPlausible) {
  const HeightEstimate ok = MakeHeightEstimate(1, HeightSource::kStereo, true, 1.5, 0.002, "");
  EXPECT_TRUE(ok.valid);
  EXPECT_EQ(ok.h_m, 1.5);
  // Absurd parameters gave 1e305 m, valid; NaN and zero sigmas are not measurements either.
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& [h, sigma] : {std::pair<double, double>{1e305, 1.0}, {NAN, 0.01}, {inf, 0.01}, {-1.0, 0.01},
                                 {0.0, 0.01}, {1.5, NAN}, {1.5, 0.0}, {1.5, -0.1}, {1.5, inf},
                                 {kMaxPlausibleHeightM * 1.01, 1.0}}) {
    const HeightEstimate e = MakeHeightEstimate(1, HeightSource::kVergence, true, h, sigma, "");
    EXPECT_FALSE(e.valid) << h << " +- " << sigma;
    EXPECT_FALSE(e.reason.empty());
    EXPECT_EQ(e.h_m, 0.0);
    EXPECT_EQ(e.sigma_m, 0.0);
  }
  // An invalid one keeps its own reason.
  EXPECT_EQ(MakeHeightEstimate(1, HeightSource::kMonocular, false, NAN, NAN, "lost").reason, "lost");
}

TEST(HeightEstimate, TheRigBoundsTheHeightItCanMeasure) {
  // A 554 px camera sees a 0.1 m landmark at 1 px radius from 55.4 m.
  EXPECT_NEAR(MaxVisibleHeightM(554.0, 0.1), 55.4, 1e-9);
  EXPECT_EQ(MaxVisibleHeightM(1e300, 0.1), kMaxPlausibleHeightM);
  EXPECT_EQ(MaxVisibleHeightM(NAN, 0.1), kMaxPlausibleHeightM);
  EXPECT_EQ(ImplausibleHeightReason(10.0, 0.1, 55.4), "");
  EXPECT_NE(ImplausibleHeightReason(60.0, 0.1, 55.4).find("beyond"), std::string::npos);
}

}  // namespace
}  // namespace qs
