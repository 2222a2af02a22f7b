#include "core/hw/pantilt_device.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace qs {
namespace {

constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
const char* const kJointNames[4] = {"head 1 pan", "head 1 tilt", "head 2 pan", "head 2 tilt"};

std::int64_t Ns(double s) {
  return static_cast<std::int64_t>(std::llround(s * 1e9));
}

}  // namespace

std::int32_t AngleToUrad(double angle_rad) {
  if (!std::isfinite(angle_rad)) return 0;  // callers refuse non-finite angles first
  const double u = std::round(angle_rad * 1e6);
  const double lim = pantilt::kMaxAngleUrad;
  return static_cast<std::int32_t>(std::clamp(u, -lim, lim));
}

std::array<double, 4> JointArray(const HeadAngles& q) {
  return {q.head1.pan_rad, q.head1.tilt_rad, q.head2.pan_rad, q.head2.tilt_rad};
}

HeadAngles HeadAnglesFromArray(const std::array<double, 4>& a) {
  HeadAngles q;
  q.head1 = {a[0], a[1]};
  q.head2 = {a[2], a[3]};
  return q;
}

void PanTiltDeviceOptions::Validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("pan-tilt device options: ") + what);
  };
  need(read_timeout_ms >= 1 && read_timeout_ms <= 10000, "read_timeout_ms: expected 1..10000");
  need(std::isfinite(reconnect_period_s) && reconnect_period_s > 0 && reconnect_period_s <= 60,
       "reconnect_period_s: expected (0, 60] s");
  need(std::isfinite(identify_retry_s) && identify_retry_s > 0, "identify_retry_s: expected > 0 s");
  need(std::isfinite(identify_timeout_s) && identify_timeout_s >= identify_retry_s,
       "identify_timeout_s: expected >= identify_retry_s");
  need(ring_samples >= 2 && ring_samples <= 1 << 20, "ring_samples: expected 2..1048576");
  need(std::isfinite(max_sample_gap_s) && max_sample_gap_s > 0 && max_sample_gap_s <= 1,
       "max_sample_gap_s: expected (0, 1] s");
  need(std::isfinite(clock_window_s) && clock_window_s > 0, "clock_window_s: expected > 0 s");
}

PanTiltDevice::PanTiltDevice(std::unique_ptr<HidConnector> connector, PanTiltDeviceOptions options)
    : connector_(std::move(connector)), options_(std::move(options)) {
  if (!connector_) throw std::invalid_argument("pan-tilt device: no connector");
  options_.Validate();
  if (!options_.name.empty()) {
    name_ = options_.name;
  } else if (connector_->simulated()) {
    name_ = "pan-tilt (simulated)";
  } else {
    name_ = "pan-tilt " + connector_->describe();
  }
  simulated_ = connector_->simulated();
  next_connect_ns_ = host_now_ns();
  if (options_.threaded) {
    reader_ = std::thread([this] { ReaderLoop(); });
    writer_ = std::thread([this] { WriterLoop(); });
  }
}

PanTiltDevice::~PanTiltDevice() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  sample_cv_.notify_all();
  if (reader_.joinable()) reader_.join();
  if (writer_.joinable()) writer_.join();
}

std::int64_t PanTiltDevice::host_now_ns() const {
  if (options_.clock_ns) return options_.clock_ns();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void PanTiltDevice::TryConnectLocked(std::int64_t now_ns) {
  next_connect_ns_ = now_ns + Ns(options_.reconnect_period_s);
  std::string error;
  // The connector is only ever called from the reader thread (or Pump), so the lock can be held:
  // no other thread waits on it for longer than an open takes.
  std::unique_ptr<HidTransport> t = connector_->Connect(&error);
  if (!t) {
    last_error_ = error.empty() ? "cannot open " + connector_->describe() : error;
    return;
  }
  simulated_ = t->simulated() || connector_->simulated();
  transport_ = std::move(t);
  if (ever_connected_) ++connects_;
  ever_connected_ = true;
  link_ = Link::kIdentifying;
  write_failed_ = false;
  write_error_.clear();
  connected_ns_ = identify_sent_ns_ = now_ns;
  counters_.Restart();
  ring_.clear();
  offsets_.clear();
  queue_.clear();
  QueueLocked(pantilt::IdentifyRequest{});
  cv_.notify_all();
}

void PanTiltDevice::DropLocked(const std::string& error, std::int64_t now_ns) {
  transport_.reset();
  link_ = Link::kAway;
  last_error_ = error;
  ring_.clear();
  offsets_.clear();
  queue_.clear();
  write_failed_ = false;
  next_connect_ns_ = now_ns + Ns(options_.reconnect_period_s);
  cv_.notify_all();
  sample_cv_.notify_all();
}

void PanTiltDevice::CheckIdentifyLocked(std::int64_t now_ns) {
  if (link_ != Link::kIdentifying) return;
  if (now_ns - connected_ns_ >= Ns(options_.identify_timeout_s)) {
    DropLocked("no identify reply from " + connector_->describe() + " within " +
                   std::to_string(options_.identify_timeout_s).substr(0, 4) +
                   " s: not a pan-tilt controller (docs/pantilt_hid.md), or other firmware",
               now_ns);
    return;
  }
  if (now_ns - identify_sent_ns_ >= Ns(options_.identify_retry_s)) {
    identify_sent_ns_ = now_ns;
    QueueLocked(pantilt::IdentifyRequest{});
  }
}

void PanTiltDevice::QueueLocked(const pantilt::Message& m) {
  if (queue_.size() >= 64) queue_.pop_front();  // a device that takes no writes: keep the newest
  queue_.push_back(m);
  cv_.notify_all();
}

std::vector<pantilt::Message> PanTiltDevice::TakeWritesLocked() {
  std::vector<pantilt::Message> out(queue_.begin(), queue_.end());
  queue_.clear();
  if (link_ == Link::kReady && targets_slot_) {
    out.emplace_back(*targets_slot_);
    targets_slot_.reset();
  }
  return out;
}

void PanTiltDevice::WriteAll(const std::shared_ptr<HidTransport>& t,
                             const std::vector<pantilt::Message>& msgs) {
  for (const pantilt::Message& m : msgs) {
    std::uint16_t seq;
    {
      std::lock_guard<std::mutex> lk(mu_);
      seq = out_sequence_++;
    }
    const pantilt::Report r = pantilt::Encode(m, seq);
    const int n = t->Write(r.data(), r.size());
    std::lock_guard<std::mutex> lk(mu_);
    if (n != static_cast<int>(r.size())) {
      if (t == transport_) {
        write_failed_ = true;
        const std::string e = t->error();
        write_error_ = e.empty() ? "write failed" : e;
        cv_.notify_all();
      }
      return;
    }
    ++writes_;
  }
}

void PanTiltDevice::HandleLocked(const std::uint8_t* data, int size, std::int64_t now_ns) {
  const pantilt::Decoded d =
      pantilt::Decode(data, static_cast<std::size_t>(size), pantilt::Direction::kToHost);
  counters_.Count(d);
  if (!d.ok()) return;  // dropped and counted; never acted on
  if (const auto* id = std::get_if<pantilt::Identify>(&d.message)) {
    identify_ = *id;
    if (link_ == Link::kIdentifying) {
      link_ = Link::kReady;
      last_error_.clear();
      QueueLocked(pantilt::Torque{0x0F, static_cast<std::uint8_t>(torque_on_ ? 1 : 0)});
      if (targets_) {
        pantilt::SetTargets st;
        const auto a = JointArray(*targets_);
        for (std::size_t i = 0; i < 4; ++i) st.target_urad[i] = AngleToUrad(a[i]);
        targets_slot_ = st;
      }
      cv_.notify_all();
    }
    return;
  }
  const auto* status = std::get_if<pantilt::Status>(&d.message);
  if (status == nullptr || link_ != Link::kReady || !identify_) return;
  // A clock beyond 2^62 ns (146 years) cannot be a boot clock; ignore it rather than overflow.
  if (status->device_time_us > (std::uint64_t{1} << 62) / 1000) return;
  const std::int64_t device_ns = static_cast<std::int64_t>(status->device_time_us) * 1000;
  if (!ring_.empty() && device_ns <= ring_.back().device_ns) {
    // The device clock went back without a disconnect (a reset): start the mapping again.
    ring_.clear();
    offsets_.clear();
  }
  const std::int64_t offset = now_ns - device_ns;
  while (!offsets_.empty() && offsets_.back().second >= offset) offsets_.pop_back();
  offsets_.emplace_back(now_ns, offset);
  while (offsets_.size() > 1 && offsets_.front().first < now_ns - Ns(options_.clock_window_s))
    offsets_.pop_front();
  Sample s;
  s.device_ns = device_ns;
  s.received_ns = now_ns;
  s.flags = status->flags;
  const double step = kTwoPi / static_cast<double>(identify_->counts_per_turn);
  std::array<double, 4> a;
  for (std::size_t i = 0; i < 4; ++i) a[i] = static_cast<double>(status->position_counts[i]) * step;
  s.angles = HeadAnglesFromArray(a);
  ring_.push_back(s);
  while (ring_.size() > static_cast<std::size_t>(options_.ring_samples)) ring_.pop_front();
  sample_cv_.notify_all();
}

std::int64_t PanTiltDevice::OffsetLocked() const {
  return offsets_.empty() ? 0 : offsets_.front().second;
}

void PanTiltDevice::ReaderLoop() {
  std::unique_lock<std::mutex> lk(mu_);
  std::array<std::uint8_t, 2 * kHidReportSize> buf{};
  while (!stop_) {
    std::int64_t now = host_now_ns();
    if (transport_ && write_failed_) DropLocked(write_error_, now);
    if (!transport_) {
      if (now >= next_connect_ns_) {
        TryConnectLocked(now);
      } else {
        const auto wait =
            std::chrono::nanoseconds(std::min<std::int64_t>(next_connect_ns_ - now, 100'000'000));
        cv_.wait_for(lk, wait, [this] { return stop_; });
      }
      continue;
    }
    CheckIdentifyLocked(now);
    if (!transport_) continue;
    const std::shared_ptr<HidTransport> t = transport_;
    lk.unlock();
    const int n = t->Read(buf.data(), buf.size(), options_.read_timeout_ms);
    lk.lock();
    if (t != transport_) continue;
    now = host_now_ns();
    if (n < 0) {
      const std::string e = t->error();
      DropLocked(e.empty() ? "read failed" : e, now);
    } else if (n > 0) {
      HandleLocked(buf.data(), n, now);
    }
  }
}

void PanTiltDevice::WriterLoop() {
  std::unique_lock<std::mutex> lk(mu_);
  while (true) {
    cv_.wait(lk, [this] {
      return stop_ || (transport_ && !write_failed_ &&
                       (!queue_.empty() || (link_ == Link::kReady && targets_slot_)));
    });
    if (stop_) return;
    const std::shared_ptr<HidTransport> t = transport_;
    const std::vector<pantilt::Message> msgs = TakeWritesLocked();
    lk.unlock();
    WriteAll(t, msgs);
    lk.lock();
  }
}

void PanTiltDevice::Pump() {
  if (options_.threaded) return;
  std::array<std::uint8_t, 2 * kHidReportSize> buf{};
  std::unique_lock<std::mutex> lk(mu_);
  std::int64_t now = host_now_ns();
  if (transport_ && write_failed_) DropLocked(write_error_, now);
  if (!transport_ && now >= next_connect_ns_) TryConnectLocked(now);
  if (!transport_) return;
  CheckIdentifyLocked(now);
  auto flush = [&] {
    if (!transport_) return;
    const std::shared_ptr<HidTransport> t = transport_;
    const std::vector<pantilt::Message> msgs = TakeWritesLocked();
    lk.unlock();
    WriteAll(t, msgs);
    lk.lock();
    if (transport_ && write_failed_) DropLocked(write_error_, host_now_ns());
  };
  flush();
  // Everything available now; bounded, in case a transport never runs dry.
  for (int k = 0; k < 100000 && transport_; ++k) {
    const std::shared_ptr<HidTransport> t = transport_;
    lk.unlock();
    const int n = t->Read(buf.data(), buf.size(), 0);
    lk.lock();
    if (t != transport_) break;
    if (n == 0) break;
    now = host_now_ns();
    if (n < 0) {
      const std::string e = t->error();
      DropLocked(e.empty() ? "read failed" : e, now);
      break;
    }
    HandleLocked(buf.data(), n, now);
  }
  flush();  // what the reports asked for (the torque and targets after an identify reply)
}

bool PanTiltDevice::connected() const {
  std::lock_guard<std::mutex> lk(mu_);
  return link_ == Link::kReady;
}

std::optional<pantilt::Identify> PanTiltDevice::identify() const {
  std::lock_guard<std::mutex> lk(mu_);
  return identify_;
}

std::optional<EncoderSpec> PanTiltDevice::encoder_spec() const {
  std::lock_guard<std::mutex> lk(mu_);
  if (!identify_) return std::nullopt;
  return EncoderSpec{kTwoPi / static_cast<double>(identify_->counts_per_turn),
                     static_cast<double>(identify_->backlash_urad) * 1e-6, 0.0};
}

std::optional<EncoderReading> PanTiltDevice::EncoderAt(std::int64_t t_ns) const {
  std::lock_guard<std::mutex> lk(mu_);
  if (link_ != Link::kReady || ring_.empty()) return std::nullopt;
  const std::int64_t offset = OffsetLocked();
  const std::int64_t max_gap = Ns(options_.max_sample_gap_s);
  const std::int64_t target = t_ns - offset;  // in device time
  const auto after =
      std::lower_bound(ring_.begin(), ring_.end(), target,
                       [](const Sample& s, std::int64_t t) { return s.device_ns < t; });
  EncoderReading r;
  r.t_ns = t_ns;
  auto hold = [&](const Sample& s) -> std::optional<EncoderReading> {
    const std::int64_t gap = std::llabs(target - s.device_ns);
    if (gap > max_gap) return std::nullopt;
    r.angles = s.angles;
    r.gap_ms = static_cast<double>(gap) * 1e-6;
    r.flags = s.flags;
    return r;
  };
  if (after == ring_.end()) return hold(ring_.back());
  if (after->device_ns == target || after == ring_.begin()) return hold(*after);
  const Sample& b = *after;
  const Sample& a = *(after - 1);
  if (b.device_ns - a.device_ns > max_gap) {
    return hold(target - a.device_ns <= b.device_ns - target ? a : b);
  }
  const double w =
      static_cast<double>(target - a.device_ns) / static_cast<double>(b.device_ns - a.device_ns);
  const auto qa = JointArray(a.angles), qb = JointArray(b.angles);
  std::array<double, 4> q;
  for (std::size_t i = 0; i < 4; ++i) q[i] = qa[i] + w * (qb[i] - qa[i]);
  r.angles = HeadAnglesFromArray(q);
  r.gap_ms = static_cast<double>(std::min(target - a.device_ns, b.device_ns - target)) * 1e-6;
  r.flags = w < 0.5 ? a.flags : b.flags;
  return r;
}

bool PanTiltDevice::WaitForSample(std::int64_t t_ns, double timeout_s) const {
  std::unique_lock<std::mutex> lk(mu_);
  auto have = [&] {
    return stop_ || link_ != Link::kReady ||
           (!ring_.empty() && ring_.back().device_ns + OffsetLocked() >= t_ns);
  };
  if (options_.threaded && !have()) {
    sample_cv_.wait_for(lk, std::chrono::nanoseconds(Ns(std::max(0.0, timeout_s))), have);
  }
  return link_ == Link::kReady && !ring_.empty() && ring_.back().device_ns + OffsetLocked() >= t_ns;
}

std::optional<std::int64_t> PanTiltDevice::newest_sample_ns() const {
  std::lock_guard<std::mutex> lk(mu_);
  if (ring_.empty()) return std::nullopt;
  return ring_.back().device_ns + OffsetLocked();
}

void PanTiltDevice::SetTargets(const HeadAngles& targets_rad) {
  const auto a = JointArray(targets_rad);
  std::lock_guard<std::mutex> lk(mu_);
  for (double v : a) {
    if (!std::isfinite(v)) {
      last_error_ = "a non-finite target was ignored";
      return;
    }
  }
  pantilt::SetTargets st;
  for (std::size_t i = 0; i < 4; ++i) st.target_urad[i] = AngleToUrad(a[i]);
  targets_ = targets_rad;
  targets_slot_ = st;
  cv_.notify_all();
}

void PanTiltDevice::SetTorque(bool on) {
  std::lock_guard<std::mutex> lk(mu_);
  torque_on_ = on;
  if (transport_) QueueLocked(pantilt::Torque{0x0F, static_cast<std::uint8_t>(on ? 1 : 0)});
}

void PanTiltDevice::SetLimits(const std::array<double, 4>& min_rad,
                              const std::array<double, 4>& max_rad) {
  pantilt::SetLimits m;
  for (std::size_t i = 0; i < 4; ++i) {
    if (!std::isfinite(min_rad[i]) || !std::isfinite(max_rad[i]) || !(min_rad[i] < max_rad[i])) {
      std::lock_guard<std::mutex> lk(mu_);
      last_error_ =
          std::string("limits of ") + kJointNames[i] + " refused: expected finite min < max";
      return;
    }
    m.min_urad[i] = AngleToUrad(min_rad[i]);
    m.max_urad[i] = AngleToUrad(max_rad[i]);
  }
  std::lock_guard<std::mutex> lk(mu_);
  if (transport_) QueueLocked(m);
}

void PanTiltDevice::SetSpeed(const std::array<double, 4>& max_rate_rad_s) {
  pantilt::SetSpeed m;
  for (std::size_t i = 0; i < 4; ++i) {
    const double v = max_rate_rad_s[i];
    if (!std::isfinite(v) || !(v > 0) || v > pantilt::kMaxRateRadS) {
      std::lock_guard<std::mutex> lk(mu_);
      last_error_ = std::string("speed of ") + kJointNames[i] + " refused: expected (0, 100] rad/s";
      return;
    }
    m.max_rate_rad_s[i] = static_cast<float>(v);
  }
  std::lock_guard<std::mutex> lk(mu_);
  if (transport_) QueueLocked(m);
}

pantilt::Counters PanTiltDevice::counters() const {
  std::lock_guard<std::mutex> lk(mu_);
  return counters_;
}

DeviceStatus PanTiltDevice::status() const {
  const std::int64_t now = host_now_ns();
  std::lock_guard<std::mutex> lk(mu_);
  DeviceStatus s;
  s.name = name_;
  s.kind = "pantilt";
  s.connected = link_ == Link::kReady;
  s.simulated = simulated_;
  s.frames = counters_.accepted;
  s.dropped = counters_.dropped_total();
  s.reconnects = connects_;
  s.last_error = last_error_;
  s.targets = targets_;
  if (!ring_.empty()) {
    const Sample& newest = ring_.back();
    s.angles = newest.angles;
    std::int64_t n = 0;
    for (auto it = ring_.rbegin(); it != ring_.rend() && it->received_ns > now - 1'000'000'000;
         ++it)
      ++n;
    const double span_s = std::clamp(static_cast<double>(now - connected_ns_) * 1e-9, 1e-3, 1.0);
    s.frames_per_s = static_cast<double>(n) / span_s;
    s.encoder_gap_ms = static_cast<double>(now - (newest.device_ns + OffsetLocked())) * 1e-6;
    bool torque_off = false;
    for (std::size_t i = 0; i < 4; ++i) {
      if (newest.flags[i] & pantilt::kFlagAtLimit)
        s.faults.push_back(std::string(kJointNames[i]) + " at limit");
      if (newest.flags[i] & pantilt::kFlagFault)
        s.faults.push_back(std::string(kJointNames[i]) + " fault");
      if (!(newest.flags[i] & pantilt::kFlagTorqueOn)) torque_off = true;
    }
    if (torque_off) s.faults.push_back("torque off");
  }
  if (identify_) {
    const auto& id = *identify_;
    s.details.emplace_back("firmware", id.name_text() + " " + std::to_string(id.firmware_major) +
                                           "." + std::to_string(id.firmware_minor) + "." +
                                           std::to_string(id.firmware_patch));
    s.details.emplace_back(
        "encoder",
        std::to_string(static_cast<double>(id.counts_per_turn)).substr(0, 7) + " counts/turn");
  }
  const char* names[] = {"",         "wrong length", "wrong version",
                         "bad CRC",  "unknown type", "wrong direction",
                         "bad value"};
  for (std::size_t i = 1; i < counters_.dropped.size(); ++i) {
    if (counters_.dropped[i] > 0)
      s.details.emplace_back(std::string("dropped: ") + names[i],
                             std::to_string(counters_.dropped[i]));
  }
  if (counters_.lost > 0) s.details.emplace_back("reports lost", std::to_string(counters_.lost));
  return s;
}

}  // namespace qs
