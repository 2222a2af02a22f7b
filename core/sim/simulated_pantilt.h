// SimulatedPanTilt: a two-head pan-tilt controller in software, speaking the raw-HID protocol of
// docs/pantilt_hid.md behind the HidTransport interface, so that the host client
// (core/hw/pantilt_device.h) cannot tell it from the microcontroller.
//
// Firmware emulation: an OUT report is decoded (pantilt_protocol.h) and acted on only when valid
// (a malformed one is counted in Status::rejected_commands and changes nothing); it answers an
// identify request with the servo profile's encoder resolution, backlash and joint limits, and
// sends a status report every status_period_s of its own clock (µs since its boot, which is
// boot_offset_us before the simulation's zero). The joints are the servo model's
// (core/sim/servo.h, servo_heads.h), stepped in step_s sub-steps towards the last targets.
// Torque off, or a stuck joint: the joint stays where it is (no gravity in the simulation).
// The device boots with torque off, as servo controllers do; the host switches it on.
//
// Clocks: manual (the default, tests): the simulation advances only by Advance(dt), and
// now_ns() is its time in ns from 0. Real time (the GUI, "heads:hid=sim"): the simulation
// follows std::chrono::steady_clock (the host's CLOCK_MONOTONIC), catching up whenever it is
// read, written or asked for its angles; now_ns() is then the steady clock's ns.
//
// Faults for tests: Unplug() (every open transport then reads and writes -1 with "device
// disconnected", and Connect fails until Replug()), InjectGarbage() (malformed IN reports:
// random bytes, a status with a flipped byte, a short report), SetStuck().
//
// The IN queue holds at most in_queue_reports reports (like hidraw's buffer): when the host does
// not read, the oldest are dropped and the host sees a sequence gap.
//
// Threads: every method may be called from any thread (one mutex). Units: rad, s, ns.
// Throws: the constructor throws std::invalid_argument for a bad profile or options.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/geometry/rigs.h"
#include "core/hw/hid_transport.h"
#include "core/hw/pantilt_protocol.h"
#include "core/sim/servo_heads.h"

namespace qs {

struct SimulatedPanTiltOptions {
  std::string profile = "14bit";   // ServoParams::Profile: "14bit", "ax12", "ideal"
  double status_period_s = 0.002;  // 500 Hz
  double step_s = 0.001;           // servo sub-step
  bool real_time = false;
  std::int64_t boot_offset_us = 7'000'000;  // the device clock at the simulation's zero
  HeadAngles initial;                       // joints at rest here at power-up
  int in_queue_reports = 64;
  std::uint64_t seed = 1;  // of the garbage reports

  void Validate() const;  // throws std::invalid_argument naming the field
};

class SimulatedPanTilt : public std::enable_shared_from_this<SimulatedPanTilt> {
 public:
  static std::shared_ptr<SimulatedPanTilt> Create(const SimulatedPanTiltOptions& options = {});

  // Manual clock only (a bug in real time: ignored there): advance by dt_s > 0.
  void Advance(double dt_s);
  std::int64_t now_ns() const;  // manual: simulation time; real time: steady_clock ns

  // The physical state (in real time: now), for a renderer and for scoring (never for an
  // estimator).
  HeadAngles TrueAngles();          // the cameras (after the backlash)
  HeadAngles MeasuredAngles();      // what the encoders read
  HeadAngles command() const;       // the targets the firmware steers to
  bool torque_on(int joint) const;  // joint 0..3
  const HeadServos& servos() const { return servos_; }

  void Unplug();
  void Replug();
  bool plugged() const;
  void InjectGarbage(int count);
  void SetStuck(int joint, bool stuck);  // joint 0..3

  struct Stats {
    std::int64_t commands_accepted = 0, commands_rejected = 0, status_sent = 0, in_dropped = 0;
  };
  Stats stats() const;

  // Opens a transport to the device (the connector's Connect): nullptr with *error while
  // unplugged.
  std::unique_ptr<HidTransport> Open(std::string* error);

 private:
  explicit SimulatedPanTilt(const SimulatedPanTiltOptions& options);
  class Transport;
  friend class Transport;

  int ReadFrom(std::uint64_t epoch, std::uint8_t* buffer, std::size_t size, int timeout_ms);
  int WriteFrom(std::uint64_t epoch, const std::uint8_t* report, std::size_t size);

  // With mu_ held.
  void StepToLocked(std::int64_t t_ns);
  void CatchUpLocked();  // real time: to the steady clock now
  void EmitLocked(const std::vector<std::uint8_t>& report);
  void EmitStatusLocked();
  void ActLocked(const pantilt::Message& m);
  pantilt::Identify IdentityLocked() const;
  std::int64_t SteadyNs() const;

  SimulatedPanTiltOptions options_;
  HeadServos servos_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  ServoHeadsState state_;
  std::int64_t t_ns_ = 0;
  std::int64_t next_status_ns_ = 0;
  std::deque<std::vector<std::uint8_t>> in_;
  Stats stats_;
  std::uint16_t in_sequence_ = 0;
  std::int64_t steady_start_ns_ = 0;
  HeadAngles command_;
  std::array<bool, 4> torque_{};
  std::array<bool, 4> stuck_{};
  std::uint16_t last_command_sequence_ = 0;
  bool plugged_ = true;
  std::uint64_t epoch_ = 1;  // a replug opens a new epoch; older transports are dead
  std::uint64_t rng_;
};

// The connector for the simulated controller: describe() "sim", simulated() true.
class SimulatedPanTiltConnector : public HidConnector {
 public:
  explicit SimulatedPanTiltConnector(std::shared_ptr<SimulatedPanTilt> device)
      : device_(std::move(device)) {}
  std::unique_ptr<HidTransport> Connect(std::string* error) override {
    return device_->Open(error);
  }
  std::string describe() const override { return "sim"; }
  bool simulated() const override { return true; }

 private:
  std::shared_ptr<SimulatedPanTilt> device_;
};

}  // namespace qs
