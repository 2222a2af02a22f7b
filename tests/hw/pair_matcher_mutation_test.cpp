// Mutation checks (issue 19, docs/mutation_checks.md): the limit of PairMatcher is inclusive
// (header: "the next pair within the limit"), which no other test pinned down.
#include <gtest/gtest.h>

#include "core/hw/pair_matcher.h"

namespace qs {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(PairMatcherMutation, APairExactlyMaxSkewApartIsPairedAndOneNanosecondMoreIsNot) {
  for (const std::int64_t sign : {1, -1}) {
    SCOPED_TRACE(sign > 0 ? "right after left" : "right before left");
    PairMatcher m(10 * kMs);
    m.AddLeft(100 * kMs, 1);
    m.AddRight(100 * kMs + sign * 10 * kMs, 2);
    m.Finish();
    const std::optional<MatchedPair> p = m.Pop();
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(p->skew_ns(), sign * 10 * kMs);
    EXPECT_EQ(m.rejected(), 0);

    PairMatcher beyond(10 * kMs);
    beyond.AddLeft(100 * kMs, 1);
    beyond.AddRight(100 * kMs + sign * (10 * kMs + 1), 2);
    beyond.Finish();
    EXPECT_FALSE(beyond.Pop().has_value());
    EXPECT_EQ(beyond.rejected(), 1);
    EXPECT_EQ(beyond.last_rejected_skew_ns(), 10 * kMs + 1);
  }
}

}  // namespace
}  // namespace qs
