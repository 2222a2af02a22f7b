// PairMatcher: pairs the frames of two free-running cameras by their timestamps (issue 17). Pure
// logic, no threads, no clocks: the camera-pair source (camera_pair_source.h) feeds it the
// frames as they arrive and takes the pairs it forms.
//
// Rules, for each camera's frames in time order (left L, right R):
//   - nearest neighbour: a pair is two frames that are each other's nearest among the frames
//     known so far; each frame is used at most once;
//   - a pair whose skew |t_right - t_left| is within max_skew_ns is emitted at once (not held
//     for the camera's next frame: that would add a frame period of latency). This equals the
//     mutual nearest neighbour whenever max_skew_ns is at most half of either camera's frame
//     interval, which is the default limit of the source;
//   - a nearest pair beyond max_skew_ns is rejected (both frames consumed, rejected() counts it);
//   - a frame that is nobody's nearest (its camera delivered a closer one) is unpaired
//     (unpaired_left/right());
//   - a frame whose time is not after its camera's previous frame (a duplicate or an
//     out-of-order timestamp) is refused by Add (out_of_order_left/right()): a camera's clock
//     runs forward, and the matcher needs each side sorted;
//   - when one camera delivers nothing, at most max_queue frames of the other wait; older ones
//     are unpaired.
// Finish() says no more frames will come (the end of a finite stream): frames then pair or are
// rejected without waiting for successors.
//
// Units: ns of the cameras' common clock. Ids: any caller-chosen numbers, returned with the pair.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace qs {

struct MatchedPair {
  std::int64_t left_id = 0, right_id = 0;
  std::int64_t t_left_ns = 0, t_right_ns = 0;
  std::int64_t skew_ns() const { return t_right_ns - t_left_ns; }  // signed: right minus left
};

class PairMatcher {
 public:
  // max_skew_ns >= 0; max_queue >= 1. Throws std::invalid_argument otherwise.
  explicit PairMatcher(std::int64_t max_skew_ns, int max_queue = 64);

  // False (and counted) for a time not after the side's previous frame.
  bool AddLeft(std::int64_t t_ns, std::int64_t id) {
    return Add(&left_, &last_left_ns_, &out_of_order_left_, t_ns, id, &unpaired_left_);
  }
  bool AddRight(std::int64_t t_ns, std::int64_t id) {
    return Add(&right_, &last_right_ns_, &out_of_order_right_, t_ns, id, &unpaired_right_);
  }
  // The next pair within the limit, oldest first; nullopt until one can be decided.
  std::optional<MatchedPair> Pop();
  void Finish() { finished_ = true; }

  std::int64_t max_skew_ns() const { return max_skew_ns_; }
  std::int64_t pairs() const { return pairs_; }
  std::int64_t rejected() const { return rejected_; }
  std::int64_t unpaired_left() const { return unpaired_left_; }
  std::int64_t unpaired_right() const { return unpaired_right_; }
  std::int64_t out_of_order_left() const { return out_of_order_left_; }
  std::int64_t out_of_order_right() const { return out_of_order_right_; }
  std::size_t waiting_left() const { return left_.size(); }
  // The oldest frame still waiting on each side (nullopt: none): the caller may free the frames
  // of older ids, which the matcher will never return.
  std::optional<std::int64_t> oldest_left_id() const {
    return left_.empty() ? std::nullopt : std::optional<std::int64_t>(left_.front().id);
  }
  std::optional<std::int64_t> oldest_right_id() const {
    return right_.empty() ? std::nullopt : std::optional<std::int64_t>(right_.front().id);
  }
  std::size_t waiting_right() const { return right_.size(); }
  // |skew| of the last rejected pair (ns); 0 before any.
  std::int64_t last_rejected_skew_ns() const { return last_rejected_skew_ns_; }

 private:
  struct Entry {
    std::int64_t t_ns, id;
  };
  bool Add(std::deque<Entry>* side, std::optional<std::int64_t>* last, std::int64_t* out_of_order,
           std::int64_t t_ns, std::int64_t id, std::int64_t* unpaired);

  std::int64_t max_skew_ns_;
  std::size_t max_queue_;
  std::deque<Entry> left_, right_;
  std::optional<std::int64_t> last_left_ns_, last_right_ns_;
  bool finished_ = false;
  std::int64_t pairs_ = 0, rejected_ = 0, unpaired_left_ = 0, unpaired_right_ = 0;
  std::int64_t out_of_order_left_ = 0, out_of_order_right_ = 0, last_rejected_skew_ns_ = 0;
};

}  // namespace qs
