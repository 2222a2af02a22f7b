// Mutation checks (issue 19, docs/mutation_checks.md): WithoutTruth strips all the simulator's
// truth, the vehicle sample included (DESIGN.md: no estimator reads the truth), and nothing else.
#include <gtest/gtest.h>

#include "core/frames/frame_pair.h"

namespace qs {
namespace {

TEST(FramePairMutation, WithoutTruthDropsTheTruthAndTheVehicleSampleAndKeepsTheRest) {
  FramePair p;
  p.t_ns = 123;
  p.left = cv::Mat(4, 6, CV_8UC3, cv::Scalar(1, 2, 3));
  p.right = cv::Mat(4, 6, CV_8UC3, cv::Scalar(4, 5, 6));
  p.attitude.valid = true;
  p.truth = FramePairTruth{};
  p.truth->height_m = 1.5;
  p.vehicle = VehicleSample{};
  const FramePair q = WithoutTruth(p);
  EXPECT_FALSE(q.truth.has_value());
  EXPECT_FALSE(q.vehicle.has_value());
  EXPECT_EQ(q.t_ns, 123);
  EXPECT_EQ(q.left.data, p.left.data);  // the pixels are shared, not copied
  EXPECT_EQ(q.right.data, p.right.data);
  EXPECT_TRUE(q.attitude.valid);
}

}  // namespace
}  // namespace qs
