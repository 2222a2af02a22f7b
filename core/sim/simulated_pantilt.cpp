#include "core/sim/simulated_pantilt.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace qs {
namespace {

constexpr double kTwoPi = 2.0 * 3.14159265358979323846;

std::int64_t Ns(double s) {
  return static_cast<std::int64_t>(std::llround(s * 1e9));
}

std::uint64_t SplitMix(std::uint64_t* x) {
  std::uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// An encoder's counts per turn: 2 pi / step; an exact encoder ("ideal") reports 2^24.
double CountsPerTurn(const ServoParams& p) {
  return p.encoder_step_rad > 0 ? kTwoPi / p.encoder_step_rad : 16777216.0;
}

}  // namespace

void SimulatedPanTiltOptions::Validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("simulated pan-tilt: ") + what);
  };
  ServoParams::Profile(profile);  // throws naming the profiles
  need(std::isfinite(status_period_s) && status_period_s >= 1e-4 && status_period_s <= 1,
       "status_period_s: expected [0.0001, 1] s");
  need(std::isfinite(step_s) && step_s >= 1e-5 && step_s <= 0.01,
       "step_s: expected [0.00001, 0.01] s");
  need(boot_offset_us >= 0 && boot_offset_us < (std::int64_t{1} << 50),
       "boot_offset_us: expected >= 0");
  need(in_queue_reports >= 1 && in_queue_reports <= 100000, "in_queue_reports: expected 1..100000");
}

class SimulatedPanTilt::Transport : public HidTransport {
 public:
  Transport(std::shared_ptr<SimulatedPanTilt> device, std::uint64_t epoch)
      : device_(std::move(device)), epoch_(epoch) {}
  int Read(std::uint8_t* buffer, std::size_t size, int timeout_ms) override {
    const int n = device_->ReadFrom(epoch_, buffer, size, timeout_ms);
    if (n < 0) SetError();
    return n;
  }
  int Write(const std::uint8_t* report, std::size_t size) override {
    const int n = device_->WriteFrom(epoch_, report, size);
    if (n < 0) SetError();
    return n;
  }
  std::string error() const override {
    std::lock_guard<std::mutex> lk(mu_);
    return error_;
  }
  std::string path() const override { return "sim"; }
  bool simulated() const override { return true; }

 private:
  void SetError() {
    std::lock_guard<std::mutex> lk(mu_);
    error_ = "device disconnected";
  }
  std::shared_ptr<SimulatedPanTilt> device_;
  std::uint64_t epoch_;
  mutable std::mutex mu_;
  std::string error_;
};

std::shared_ptr<SimulatedPanTilt> SimulatedPanTilt::Create(const SimulatedPanTiltOptions& options) {
  return std::shared_ptr<SimulatedPanTilt>(new SimulatedPanTilt(options));
}

SimulatedPanTilt::SimulatedPanTilt(const SimulatedPanTiltOptions& options)
    : options_(options), rng_(options.seed) {
  options_.Validate();
  servos_ = HeadServos::FromProfile(options_.profile);
  state_ = ServoHeadsAt(options_.initial);
  command_ = options_.initial;
  steady_start_ns_ = SteadyNs();
  next_status_ns_ = 0;
}

std::int64_t SimulatedPanTilt::SteadyNs() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::int64_t SimulatedPanTilt::now_ns() const {
  if (options_.real_time) return SteadyNs();
  std::lock_guard<std::mutex> lk(mu_);
  return t_ns_;
}

void SimulatedPanTilt::StepToLocked(std::int64_t t_ns) {
  const std::int64_t step_ns = Ns(options_.step_s);
  // A host that did not look for a long while (a debugger): jump over what is past 2 s.
  if (t_ns - t_ns_ > 2'000'000'000) {
    t_ns_ = t_ns - 2'000'000'000;
    next_status_ns_ = std::max(next_status_ns_, t_ns_);
  }
  while (t_ns_ < t_ns) {
    const std::int64_t dt_ns = std::min(step_ns, t_ns - t_ns_);
    const double dt = static_cast<double>(dt_ns) / 1e9;  // exactly the literal for whole ms
    const ServoHeadsState before = state_;
    state_ = StepServoHeads(state_, command_, dt, servos_, options_.step_s);
    for (std::size_t i = 0; i < 4; ++i) {
      if (!torque_[i] || stuck_[i]) {
        state_.joint[i] = before.joint[i];
        state_.joint[i].motor_rate_rad_s = 0.0;
      }
    }
    t_ns_ += dt_ns;
    if (t_ns_ >= next_status_ns_) {
      EmitStatusLocked();
      const std::int64_t period = Ns(options_.status_period_s);
      next_status_ns_ += period;
      if (next_status_ns_ <= t_ns_) next_status_ns_ = t_ns_ + period;
    }
  }
}

void SimulatedPanTilt::CatchUpLocked() {
  if (options_.real_time) StepToLocked(SteadyNs() - steady_start_ns_);
}

void SimulatedPanTilt::Advance(double dt_s) {
  if (options_.real_time || !std::isfinite(dt_s) || dt_s <= 0) return;
  {
    std::lock_guard<std::mutex> lk(mu_);
    StepToLocked(t_ns_ + Ns(dt_s));
  }
  cv_.notify_all();
}

void SimulatedPanTilt::EmitLocked(const std::vector<std::uint8_t>& report) {
  if (!plugged_) return;
  in_.push_back(report);
  while (in_.size() > static_cast<std::size_t>(options_.in_queue_reports)) {
    in_.pop_front();
    ++stats_.in_dropped;
  }
  cv_.notify_all();
}

void SimulatedPanTilt::EmitStatusLocked() {
  if (!plugged_) return;
  pantilt::Status s;
  s.device_time_us = static_cast<std::uint64_t>(options_.boot_offset_us + t_ns_ / 1000);
  const std::array<double, 4> measured{MeasuredAngle(state_.joint[0], servos_.joint[0]),
                                       MeasuredAngle(state_.joint[1], servos_.joint[1]),
                                       MeasuredAngle(state_.joint[2], servos_.joint[2]),
                                       MeasuredAngle(state_.joint[3], servos_.joint[3])};
  for (std::size_t i = 0; i < 4; ++i) {
    const ServoParams& p = servos_.joint[i];
    const double step = kTwoPi / CountsPerTurn(p);
    s.position_counts[i] = static_cast<std::int32_t>(std::llround(measured[i] / step));
    const ServoState& j = state_.joint[i];
    std::uint8_t f = 0;
    if (std::abs(j.motor_rate_rad_s) > 1e-9) f |= pantilt::kFlagMoving;
    if (j.motor_rad <= p.min_angle_rad + 1e-9 || j.motor_rad >= p.max_angle_rad - 1e-9)
      f |= pantilt::kFlagAtLimit;
    if (stuck_[i]) f |= pantilt::kFlagFault;
    if (torque_[i]) f |= pantilt::kFlagTorqueOn;
    s.flags[i] = f;
  }
  s.last_command_sequence = last_command_sequence_;
  s.rejected_commands = static_cast<std::uint16_t>(stats_.commands_rejected & 0xFFFF);
  const pantilt::Report r = pantilt::Encode(s, in_sequence_++);
  EmitLocked(std::vector<std::uint8_t>(r.begin(), r.end()));
  ++stats_.status_sent;
}

pantilt::Identify SimulatedPanTilt::IdentityLocked() const {
  pantilt::Identify id;
  id.firmware_major = 1;
  id.firmware_minor = 0;
  id.firmware_patch = 0;
  id.counts_per_turn = static_cast<float>(CountsPerTurn(servos_.joint[0]));
  id.backlash_urad = static_cast<std::uint32_t>(std::llround(servos_.joint[0].backlash_rad * 1e6));
  for (std::size_t i = 0; i < 4; ++i) {
    id.min_urad[i] = static_cast<std::int32_t>(std::max<long long>(
        std::llround(servos_.joint[i].min_angle_rad * 1e6), -pantilt::kMaxAngleUrad));
    id.max_urad[i] = static_cast<std::int32_t>(std::min<long long>(
        std::llround(servos_.joint[i].max_angle_rad * 1e6), pantilt::kMaxAngleUrad));
  }
  const std::string name = ("sim " + options_.profile).substr(0, 12);
  std::copy(name.begin(), name.end(), id.name.begin());
  return id;
}

void SimulatedPanTilt::ActLocked(const pantilt::Message& m) {
  if (const auto* t = std::get_if<pantilt::SetTargets>(&m)) {
    std::array<double, 4> a;
    for (std::size_t i = 0; i < 4; ++i) a[i] = static_cast<double>(t->target_urad[i]) * 1e-6;
    command_.head1 = {a[0], a[1]};
    command_.head2 = {a[2], a[3]};
  } else if (const auto* q = std::get_if<pantilt::Torque>(&m)) {
    for (std::size_t i = 0; i < 4; ++i) {
      if (q->mask & (1u << i)) torque_[i] = q->enable != 0;
    }
  } else if (const auto* l = std::get_if<pantilt::SetLimits>(&m)) {
    for (std::size_t i = 0; i < 4; ++i) {
      servos_.joint[i].min_angle_rad = static_cast<double>(l->min_urad[i]) * 1e-6;
      servos_.joint[i].max_angle_rad = static_cast<double>(l->max_urad[i]) * 1e-6;
    }
  } else if (const auto* v = std::get_if<pantilt::SetSpeed>(&m)) {
    for (std::size_t i = 0; i < 4; ++i)
      servos_.joint[i].max_rate_rad_s = static_cast<double>(v->max_rate_rad_s[i]);
  } else if (std::holds_alternative<pantilt::IdentifyRequest>(m)) {
    const pantilt::Report r = pantilt::Encode(IdentityLocked(), in_sequence_++);
    EmitLocked(std::vector<std::uint8_t>(r.begin(), r.end()));
  }
}

int SimulatedPanTilt::ReadFrom(std::uint64_t epoch, std::uint8_t* buffer, std::size_t size,
                               int timeout_ms) {
  std::unique_lock<std::mutex> lk(mu_);
  auto dead = [&] { return !plugged_ || epoch != epoch_; };
  if (dead()) return -1;
  CatchUpLocked();
  if (in_.empty() && timeout_ms > 0) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (in_.empty() && !dead()) {
      auto until = deadline;
      if (options_.real_time) {
        // Wake when the next status report is due.
        const auto due = std::chrono::steady_clock::time_point(
            std::chrono::nanoseconds(steady_start_ns_ + next_status_ns_));
        until = std::min(until, due);
      }
      cv_.wait_until(lk, until);
      CatchUpLocked();
      if (std::chrono::steady_clock::now() >= deadline) break;
    }
  }
  if (dead()) return -1;
  if (in_.empty()) return 0;
  const std::vector<std::uint8_t> r = std::move(in_.front());
  in_.pop_front();
  const std::size_t n = std::min(size, r.size());
  if (n > 0) std::memcpy(buffer, r.data(), n);
  return static_cast<int>(n);
}

int SimulatedPanTilt::WriteFrom(std::uint64_t epoch, const std::uint8_t* report, std::size_t size) {
  std::lock_guard<std::mutex> lk(mu_);
  if (!plugged_ || epoch != epoch_) return -1;
  CatchUpLocked();
  const pantilt::Decoded d = pantilt::Decode(report, size, pantilt::Direction::kToDevice);
  if (!d.ok()) {
    ++stats_.commands_rejected;  // never acted on
  } else {
    ++stats_.commands_accepted;
    last_command_sequence_ = d.sequence;
    ActLocked(d.message);
  }
  return static_cast<int>(size);
}

HeadAngles SimulatedPanTilt::TrueAngles() {
  std::lock_guard<std::mutex> lk(mu_);
  CatchUpLocked();
  return TrueHeadAngles(state_);
}

HeadAngles SimulatedPanTilt::MeasuredAngles() {
  std::lock_guard<std::mutex> lk(mu_);
  CatchUpLocked();
  return MeasuredHeadAngles(state_, servos_);
}

HeadAngles SimulatedPanTilt::command() const {
  std::lock_guard<std::mutex> lk(mu_);
  return command_;
}

bool SimulatedPanTilt::torque_on(int joint) const {
  std::lock_guard<std::mutex> lk(mu_);
  return joint >= 0 && joint < 4 && torque_[static_cast<std::size_t>(joint)];
}

void SimulatedPanTilt::Unplug() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    CatchUpLocked();
    plugged_ = false;
    in_.clear();
  }
  cv_.notify_all();
}

void SimulatedPanTilt::Replug() {
  std::lock_guard<std::mutex> lk(mu_);
  if (plugged_) return;
  CatchUpLocked();
  plugged_ = true;
  ++epoch_;
  // A power cycle: torque off, the firmware's sequence numbers from 0, the joints where they are.
  torque_.fill(false);
  in_sequence_ = 0;
  command_ = TrueHeadAngles(state_);
  for (std::size_t i = 0; i < 4; ++i) state_.joint[i].motor_rate_rad_s = 0.0;
}

bool SimulatedPanTilt::plugged() const {
  std::lock_guard<std::mutex> lk(mu_);
  return plugged_;
}

void SimulatedPanTilt::InjectGarbage(int count) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    CatchUpLocked();
    for (int k = 0; k < count; ++k) {
      std::vector<std::uint8_t> r(kHidReportSize);
      switch (k % 3) {
        case 0:  // bytes from other firmware
          for (auto& b : r) b = static_cast<std::uint8_t>(SplitMix(&rng_) & 0xFF);
          break;
        case 1: {  // a plausible status whose positions were corrupted in transit (the CRC says so)
          pantilt::Status s;
          s.device_time_us = static_cast<std::uint64_t>(options_.boot_offset_us + t_ns_ / 1000);
          for (auto& c : s.position_counts)
            c = static_cast<std::int32_t>(SplitMix(&rng_) % 4000) - 2000;
          const pantilt::Report good = pantilt::Encode(s, in_sequence_);
          std::copy(good.begin(), good.end(), r.begin());
          r[12 + SplitMix(&rng_) % 16] ^= 0x5A;
          break;
        }
        default:  // a short report
          r.resize(1 + SplitMix(&rng_) % 63);
          for (auto& b : r) b = static_cast<std::uint8_t>(SplitMix(&rng_) & 0xFF);
          break;
      }
      EmitLocked(r);
    }
  }
  cv_.notify_all();
}

void SimulatedPanTilt::SetStuck(int joint, bool stuck) {
  std::lock_guard<std::mutex> lk(mu_);
  if (joint >= 0 && joint < 4) stuck_[static_cast<std::size_t>(joint)] = stuck;
}

SimulatedPanTilt::Stats SimulatedPanTilt::stats() const {
  std::lock_guard<std::mutex> lk(mu_);
  return stats_;
}

std::unique_ptr<HidTransport> SimulatedPanTilt::Open(std::string* error) {
  std::lock_guard<std::mutex> lk(mu_);
  if (!plugged_) {
    if (error) *error = "no device: the simulated controller is unplugged";
    return nullptr;
  }
  in_.clear();  // a new open sees reports from now on
  return std::make_unique<Transport>(shared_from_this(), epoch_);
}

}  // namespace qs
