#include "core/hw/pair_matcher.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace qs {
namespace {

std::int64_t Gap(std::int64_t a, std::int64_t b) {
  return a > b ? a - b : b - a;
}

}  // namespace

PairMatcher::PairMatcher(std::int64_t max_skew_ns, int max_queue) : max_skew_ns_(max_skew_ns) {
  if (max_skew_ns < 0)
    throw std::invalid_argument("max_skew_ns: expected >= 0, got " + std::to_string(max_skew_ns));
  if (max_queue < 1)
    throw std::invalid_argument("max_queue: expected >= 1, got " + std::to_string(max_queue));
  max_queue_ = static_cast<std::size_t>(max_queue);
}

bool PairMatcher::Add(std::deque<Entry>* side, std::optional<std::int64_t>* last,
                      std::int64_t* out_of_order, std::int64_t t_ns, std::int64_t id,
                      std::int64_t* unpaired) {
  if (*last && t_ns <= **last) {
    ++*out_of_order;
    return false;
  }
  *last = t_ns;
  side->push_back({t_ns, id});
  while (side->size() > max_queue_) {  // the other camera is silent
    side->pop_front();
    ++*unpaired;
  }
  return true;
}

std::optional<MatchedPair> PairMatcher::Pop() {
  while (!left_.empty() && !right_.empty()) {
    const Entry l = left_.front(), r = right_.front();
    const std::int64_t d = Gap(l.t_ns, r.t_ns);
    if (d <= max_skew_ns_) {
      // Each head's nearest on the other side is the other head unless a known successor is closer.
      if (left_.size() > 1 && Gap(left_[1].t_ns, r.t_ns) < d) {
        left_.pop_front();
        ++unpaired_left_;
        continue;
      }
      if (right_.size() > 1 && Gap(l.t_ns, right_[1].t_ns) < d) {
        right_.pop_front();
        ++unpaired_right_;
        continue;
      }
      left_.pop_front();
      right_.pop_front();
      ++pairs_;
      return MatchedPair{l.id, r.id, l.t_ns, r.t_ns};
    }
    // Beyond the limit: the earlier head x pairs with nothing in time (every frame of the other
    // side is later still). Its nearest is the other head y; the pair is rejected if x is also
    // y's nearest, else x is unpaired. That needs x's successor (or the end of the stream).
    const bool left_earlier = l.t_ns < r.t_ns;
    std::deque<Entry>& xs = left_earlier ? left_ : right_;
    std::deque<Entry>& ys = left_earlier ? right_ : left_;
    const Entry y = ys.front();
    if (xs.size() > 1) {
      if (Gap(xs[1].t_ns, y.t_ns) < d) {
        xs.pop_front();
        ++(left_earlier ? unpaired_left_ : unpaired_right_);
        continue;
      }
    } else if (!finished_) {
      return std::nullopt;  // wait for x's camera
    }
    xs.pop_front();
    ys.pop_front();
    ++rejected_;
    last_rejected_skew_ns_ = d;
  }
  if (finished_) {
    unpaired_left_ += static_cast<std::int64_t>(left_.size());
    unpaired_right_ += static_cast<std::int64_t>(right_.size());
    left_.clear();
    right_.clear();
  }
  return std::nullopt;
}

}  // namespace qs
