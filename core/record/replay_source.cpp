#include "core/record/replay_source.h"

#include <algorithm>
#include <cmath>

namespace qs {

ReplaySource::ReplaySource(const std::string& path, const ReplayOptions& options)
    : path_(path), options_(options), reader_(std::make_unique<SessionReader>(path)) {
  if (options_.read_ahead < 1) throw SessionError(path + ": read_ahead must be at least 1");
  info_ = reader_->info();
  if (info_.frames == "none")
    throw SessionError(path + ": this session was recorded with --frames none: it has no images to replay "
                              "(info and export still read it)");
  configs_ = reader_->Configs();
  const std::optional<std::int64_t> first = reader_->first_frame_t_ns(), last = reader_->last_frame_t_ns();
  if (!first || !last) throw SessionError(path + ": the session holds no frames");
  begin_ns_ = *first;
  end_ns_ = *last;
  if (options_.from_s) {
    if (!std::isfinite(*options_.from_s) || *options_.from_s < 0) throw SessionError(path + ": --from must be >= 0 s");
    const auto t = reader_->FrameAfter(*first + Offset(*options_.from_s) - 1);
    if (!t || *t > *last) throw SessionError(path + ": --from is after the session's last frame");
    begin_ns_ = *t;
  }
  if (options_.to_s) {
    if (!std::isfinite(*options_.to_s)) throw SessionError(path + ": --to must be a number of seconds");
    const auto t = reader_->FrameAtOrBefore(*first + Offset(*options_.to_s));
    if (!t || *t < begin_ns_) throw SessionError(path + ": --to is before --from (or the first frame)");
    end_ns_ = *t;
  }
  begin_count_ = reader_->FramesBefore(begin_ns_);
  frames_ = reader_->FramesBefore(end_ns_) + 1 - begin_count_;
  if (const auto second = reader_->FrameAfter(begin_ns_); second && *second > begin_ns_)
    period_s_ = 1e-9 * static_cast<double>(*second - begin_ns_);
  else if (!configs_.empty())
    period_s_ = 1.0 / configs_.front().second.simulation.camera_rate_hz;
  // The read-ahead thread has its own connection.
  auto ahead_reader = std::make_shared<SessionReader>(path);
  ResetTo(begin_ns_);
  thread_ = std::thread([this, ahead_reader] {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] {
        return stop_ || (ahead_from_ && static_cast<int>(ahead_.size()) < options_.read_ahead);
      });
      if (stop_) return;
      const std::int64_t from = *ahead_from_, gen = generation_, end = end_ns_;
      std::int64_t number = ahead_frame_;
      lock.unlock();
      Prefetched p;
      std::int64_t skipped = 0;
      std::optional<std::int64_t> t = ahead_reader->FrameAfter(from);
      while (t && *t <= end) {
        p.frame = ahead_reader->ReadFrame(*t);
        if (p.frame) break;
        ++skipped;  // damaged: skip it
        ++number;
        t = ahead_reader->FrameAfter(*t);
      }
      p.frame_number = number;
      if (!t || *t > end) p.frame.reset();
      if (p.frame) {
        p.t_ns = *t;
        p.estimates = ahead_reader->ReadEstimates(*t);
      }
      lock.lock();
      skipped_ += skipped;
      ahead_corrupt_ = ahead_reader->corrupt_messages();  // read under this thread, kept under mutex_
      if (gen != generation_) continue;  // a seek came meanwhile
      if (p.frame) {
        ahead_from_ = p.t_ns;
        ahead_frame_ = number + 1;
      } else {
        ahead_from_.reset();  // the end: nothing more to read until a seek
      }
      ahead_.push_back(std::move(p));
      ready_.notify_all();
    }
  });
}

ReplaySource::~ReplaySource() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  ready_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::int64_t ReplaySource::Offset(double s) const { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

std::string ReplaySource::name() const { return "replay:" + path_; }
RigKind ReplaySource::rig() const { return info_.rig; }

double ReplaySource::pacing_period_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (last_t_ && next_t_ && *next_t_ > *last_t_) return 1e-9 * static_cast<double>(*next_t_ - *last_t_);
  return period_s_;
}

void ReplaySource::ResetTo(std::int64_t t) {
  next_t_ = t;
  // Read ahead already: drop what comes before it, keep the rest.
  const auto ahead = std::find_if(ahead_.begin(), ahead_.end(), [&](const Prefetched& p) { return p.frame && p.t_ns == t; });
  if (ahead != ahead_.end()) {
    frame_ = ahead->frame_number;
    ahead_.erase(ahead_.begin(), ahead);
    return;
  }
  ahead_.clear();
  ++generation_;
  const auto recent = std::find_if(recent_.begin(), recent_.end(), [&](const Prefetched& p) { return p.t_ns == t; });
  if (recent != recent_.end()) {  // returned lately (a step back): again, without reading it
    frame_ = recent->frame_number;
    ahead_.push_back(*recent);
    ahead_from_ = t;
    ahead_frame_ = frame_ + 1;
  } else {
    frame_ = reader_->FramesBefore(t) - begin_count_;
    ahead_from_ = t - 1;
    ahead_frame_ = frame_;
  }
  wake_.notify_all();
}

std::optional<FramePair> ReplaySource::Next() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (!next_t_) return std::nullopt;
    ready_.wait(lock, [&] { return stop_ || !ahead_.empty(); });
    if (stop_) return std::nullopt;
    Prefetched p = std::move(ahead_.front());
    ahead_.pop_front();
    wake_.notify_all();
    if (!p.frame) {  // the end of the range
      next_t_.reset();
      return std::nullopt;
    }
    // Position: past this frame (and any damaged ones the read-ahead skipped).
    frame_ = p.frame_number + 1;
    recent_.push_back(p);
    while (recent_.size() > 16) recent_.pop_front();
    std::optional<std::int64_t> next = reader_->FrameAfter(p.t_ns);
    if (next && *next > end_ns_) next.reset();
    if (!next && options_.loop) {
      ResetTo(begin_ns_);  // at once, so that the runner sees the wrap before the next frame
    } else {
      next_t_ = next;
    }
    if (!p.frame->has_images) {
      ++skipped_;
      last_t_ = p.t_ns;
      continue;
    }
    last_t_ = p.t_ns;
    has_last_ = true;
    last_recorded_ = RecordedOutputs{};
    last_recorded_.t_ns = p.t_ns;
    if (p.estimates) {
      last_recorded_.estimates = p.estimates->estimates;
      last_recorded_.p_WS_estimated = p.estimates->p_WS_estimated;
    }
    return p.frame->pair;  // shares the pixels with recent_ (nothing writes into a pair's images)
  }
}

PlaybackPosition ReplaySource::position() const {
  std::lock_guard<std::mutex> lock(mutex_);
  PlaybackPosition p;
  p.frames = frames_;
  p.begin_ns = begin_ns_;
  p.end_ns = end_ns_;
  p.frame = next_t_ ? frame_ : frames_;
  p.t_ns = next_t_ ? *next_t_ : end_ns_;
  return p;
}

void ReplaySource::Seek(std::int64_t t_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::int64_t t = std::clamp(t_ns, begin_ns_, end_ns_);
  std::optional<std::int64_t> at = reader_->FrameAtOrBefore(t);
  if (!at || *at < begin_ns_) at = begin_ns_;
  ResetTo(*at);
}

void ReplaySource::StepFrames(std::int64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::int64_t t = last_t_ ? *last_t_ : (next_t_ ? *next_t_ : end_ns_);
  if (!last_t_ && n > 0) --n;  // nothing shown yet: the first step shows the next frame
  for (; n > 0; --n) {
    const auto next = reader_->FrameAfter(t);
    if (!next || *next > end_ns_) break;
    t = *next;
  }
  for (; n < 0; ++n) {
    const auto prev = reader_->FrameBefore(t);
    if (!prev || *prev < begin_ns_) break;
    t = *prev;
  }
  ResetTo(t);
}

void ReplaySource::SetLoop(bool loop) {
  std::lock_guard<std::mutex> lock(mutex_);
  options_.loop = loop;
  if (loop && !next_t_) ResetTo(begin_ns_);
}

std::optional<PipelineState> ReplaySource::StateBeforeNext(const Config& config) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!next_t_) return std::nullopt;
  const auto state = reader_->ReadStateBefore(*next_t_);
  if (!state) return std::nullopt;
  // It must be the state just before this frame: after the previous frame, or the recorder's
  // initial state when this is the session's first frame.
  const std::optional<std::int64_t> prev = reader_->FrameBefore(*next_t_);
  if (prev ? state->first != *prev : state->first != *next_t_ - 1) return std::nullopt;
  // Made under which config?
  const Config* recorded = nullptr;
  for (const auto& [t, c] : configs_)
    if (t <= state->first + 1) recorded = &c;
  if (!recorded && !configs_.empty()) recorded = &configs_.front().second;
  if (!recorded || !Pipeline::StateCarriesOver(*recorded, config)) return std::nullopt;
  return state->second;
}

std::int64_t ReplaySource::skipped_frames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return skipped_;
}
std::int64_t ReplaySource::corrupt_messages() const {
  std::lock_guard<std::mutex> lock(mutex_);
  // Frames are read by the read-ahead thread's connection: its damaged messages count too.
  return reader_->corrupt_messages() + ahead_corrupt_;
}

void RegisterReplaySource(SourceRegistry* registry) {
  registry->Register("replay", [](const SourceSpec& spec, const Config&) -> std::unique_ptr<FrameSource> {
    if (spec.argument.empty()) throw std::invalid_argument("replay: expected replay:FILE.qsdb");
    return std::make_unique<ReplaySource>(spec.argument);
  });
}

}  // namespace qs
