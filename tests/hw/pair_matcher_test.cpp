// PairMatcher (core/hw/pair_matcher.h): nearest-timestamp pairing of two free-running cameras.
#include "core/hw/pair_matcher.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <vector>

namespace qs {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::vector<MatchedPair> Drain(PairMatcher* m) {
  std::vector<MatchedPair> out;
  while (std::optional<MatchedPair> p = m->Pop()) out.push_back(*p);
  return out;
}

TEST(PairMatcher, KnownSkewPairsEveryFrameWithThatSkew) {
  PairMatcher m(16 * kMs);
  std::vector<MatchedPair> pairs;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t t = i * 33'333'333LL;
    ASSERT_TRUE(m.AddLeft(t, i));
    ASSERT_TRUE(m.AddRight(t + 5 * kMs, 100 + i));
    for (const MatchedPair& p : Drain(&m)) pairs.push_back(p);
  }
  ASSERT_EQ(pairs.size(), 20u);  // emitted at once, not held for the next frame
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(pairs[static_cast<std::size_t>(i)].left_id, i);
    EXPECT_EQ(pairs[static_cast<std::size_t>(i)].right_id, 100 + i);
    EXPECT_EQ(pairs[static_cast<std::size_t>(i)].skew_ns(), 5 * kMs);
  }
  EXPECT_EQ(m.rejected(), 0);
  EXPECT_EQ(m.unpaired_left() + m.unpaired_right(), 0);
}

TEST(PairMatcher, NegativeSkewIsRightBeforeLeft) {
  PairMatcher m(10 * kMs);
  m.AddRight(100 * kMs, 7);
  m.AddLeft(104 * kMs, 3);
  const auto pairs = Drain(&m);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].skew_ns(), -4 * kMs);
  EXPECT_EQ(pairs[0].t_left_ns, 104 * kMs);
}

TEST(PairMatcher, TakesTheNearestFrameNotTheOldest) {
  PairMatcher m(16 * kMs);
  m.AddLeft(0, 0);
  m.AddLeft(33 * kMs, 1);
  m.AddRight(30 * kMs, 10);
  const auto pairs = Drain(&m);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left_id, 1);  // 3 ms away, not the 30 ms one
  EXPECT_EQ(pairs[0].right_id, 10);
  EXPECT_EQ(m.unpaired_left(), 1);
  EXPECT_EQ(m.rejected(), 0);
}

TEST(PairMatcher, AKnownCloserSuccessorWinsEvenWithinTheLimit) {
  PairMatcher m(16 * kMs);
  m.AddRight(10 * kMs, 10);
  m.AddRight(20 * kMs, 11);
  m.AddLeft(19 * kMs, 0);  // 9 ms from the first right frame, 1 ms from the second
  const auto pairs = Drain(&m);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].right_id, 11);
  EXPECT_EQ(m.unpaired_right(), 1);
}

TEST(PairMatcher, PairsBeyondTheLimitAreRejectedAndCounted) {
  PairMatcher m(10 * kMs);
  for (int i = 0; i < 3; ++i) {
    m.AddLeft(i * 100 * kMs, i);
    m.AddRight(i * 100 * kMs + 20 * kMs, 10 + i);
  }
  EXPECT_TRUE(Drain(&m).empty());
  // The last pair waits: the left camera's next frame might still be nearer the right one.
  EXPECT_EQ(m.rejected(), 2);
  EXPECT_EQ(m.last_rejected_skew_ns(), 20 * kMs);
  m.Finish();
  EXPECT_TRUE(Drain(&m).empty());
  EXPECT_EQ(m.rejected(), 3);
  EXPECT_EQ(m.pairs(), 0);
  EXPECT_EQ(m.unpaired_left() + m.unpaired_right(), 0);
}

TEST(PairMatcher, EachFrameIsUsedOnce) {
  PairMatcher m(15 * kMs);
  m.AddLeft(0, 0);
  m.AddLeft(20 * kMs, 1);
  m.AddRight(10 * kMs, 10);  // equally near both left frames
  auto pairs = Drain(&m);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left_id, 0);
  m.Finish();
  EXPECT_TRUE(Drain(&m).empty());  // left 1 does not get right 10 a second time
  EXPECT_EQ(m.unpaired_left(), 1);
}

TEST(PairMatcher, DuplicateAndOutOfOrderTimesAreRefusedAndCounted) {
  PairMatcher m(10 * kMs);
  EXPECT_TRUE(m.AddLeft(100 * kMs, 0));
  EXPECT_FALSE(m.AddLeft(100 * kMs, 1));  // duplicate
  EXPECT_FALSE(m.AddLeft(50 * kMs, 2));   // back in time
  EXPECT_TRUE(m.AddLeft(133 * kMs, 3));
  EXPECT_TRUE(m.AddRight(101 * kMs, 10));
  EXPECT_FALSE(m.AddRight(90 * kMs, 11));
  EXPECT_EQ(m.out_of_order_left(), 2);
  EXPECT_EQ(m.out_of_order_right(), 1);
  const auto pairs = Drain(&m);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left_id, 0);
  EXPECT_EQ(pairs[0].right_id, 10);
}

TEST(PairMatcher, ASilentCameraHoldsAtMostMaxQueueFrames) {
  PairMatcher m(10 * kMs, 4);
  for (int i = 0; i < 10; ++i) m.AddLeft(i * 33 * kMs, i);
  EXPECT_EQ(m.waiting_left(), 4u);
  EXPECT_EQ(m.unpaired_left(), 6);
  m.AddRight(9 * 33 * kMs + kMs, 10);
  const auto pairs = Drain(&m);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left_id, 9);
}

TEST(PairMatcher, RefusesANegativeLimit) {
  EXPECT_THROW(PairMatcher(-1), std::invalid_argument);
}

// Two jittered free-running cameras, frames delivered in random interleavings (each camera in
// order): the pairs are exactly the frames within the limit of each other (with the limit
// under half the shortest frame interval there is at most one such partner), whatever the
// interleaving, and every frame is accounted for once.
TEST(PairMatcher, RandomStreamsGiveTheBruteForcePairsInAnyInterleaving) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> jitter(-3.0, 3.0), offset(-16.0, 16.0), delay(0.0, 40.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double period_ms = 33.3, limit_ms = 12.0;  // shortest interval 27.3 ms > 2 x 12
    const double off = offset(rng);
    std::vector<std::int64_t> tl, tr;
    for (int i = 0; i < 60; ++i) {
      tl.push_back(static_cast<std::int64_t>((i * period_ms + jitter(rng)) * kMs));
      tr.push_back(static_cast<std::int64_t>((i * period_ms + off + jitter(rng)) * kMs));
    }
    std::set<std::pair<std::int64_t, std::int64_t>> expected;
    for (std::size_t i = 0; i < tl.size(); ++i)
      for (std::size_t j = 0; j < tr.size(); ++j)
        if (std::llabs(tl[i] - tr[j]) <= static_cast<std::int64_t>(limit_ms * kMs))
          expected.insert({static_cast<std::int64_t>(i), static_cast<std::int64_t>(j)});
    // Arrival = exposure + a random transfer delay, kept in order per camera.
    struct Arrival {
      double at;
      bool left;
      std::size_t index;
    };
    std::vector<Arrival> arrivals;
    double last_l = -1e9, last_r = -1e9;
    for (std::size_t i = 0; i < tl.size(); ++i) {
      last_l = std::max(last_l, static_cast<double>(tl[i]) / kMs + delay(rng));
      arrivals.push_back({last_l, true, i});
      last_r = std::max(last_r, static_cast<double>(tr[i]) / kMs + delay(rng));
      arrivals.push_back({last_r, false, i});
    }
    std::stable_sort(arrivals.begin(), arrivals.end(),
                     [](const Arrival& a, const Arrival& b) { return a.at < b.at; });
    PairMatcher m(static_cast<std::int64_t>(limit_ms * kMs));
    std::set<std::pair<std::int64_t, std::int64_t>> got;
    std::set<std::int64_t> used_l, used_r;
    auto take = [&] {
      while (std::optional<MatchedPair> p = m.Pop()) {
        EXPECT_TRUE(used_l.insert(p->left_id).second);
        EXPECT_TRUE(used_r.insert(p->right_id).second);
        got.insert({p->left_id, p->right_id});
      }
    };
    for (const Arrival& a : arrivals) {
      if (a.left)
        ASSERT_TRUE(m.AddLeft(tl[a.index], static_cast<std::int64_t>(a.index)));
      else
        ASSERT_TRUE(m.AddRight(tr[a.index], static_cast<std::int64_t>(a.index)));
      take();
    }
    m.Finish();
    take();
    EXPECT_EQ(got, expected) << "trial " << trial << " offset " << off << " ms";
    EXPECT_EQ(2 * m.pairs() + 2 * m.rejected() + m.unpaired_left() + m.unpaired_right(), 120)
        << "trial " << trial;
  }
}

}  // namespace
}  // namespace qs
