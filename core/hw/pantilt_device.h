// PanTiltDevice: the host side of the two-head pan-tilt controller (docs/pantilt_hid.md) over
// any HidTransport its HidConnector opens (hidapi's hidraw device outside core, the simulated
// controller in core/sim). It
//   - connects, asks the controller to identify itself (protocol version, encoder resolution,
//     backlash, joint limits: encoder_spec() for the vergence estimator's noise model), then
//     switches the torque to what was asked (on by default) and sends the latest targets again;
//   - reads the status reports (decoded by pantilt_protocol.h; a malformed report is dropped,
//     counted by reason and never acted on; sequence gaps are counted), keeps a ring of encoder
//     samples stamped on the host's clock, and answers EncoderAt(t_ns): the four joint angles
//     interpolated to a camera frame's exposure time, with the gap to the samples used;
//   - sends targets through a latest-wins slot and other commands through a queue, so that no
//     caller ever waits on a write (hidapi's write has no timeout);
//   - on a failed read or write (-1: unplugged) marks itself disconnected, keeps the error, and
//     reconnects through the connector once every reconnect_period_s.
//
// The device clock: each status report carries the device's time (us) at the encoder read. Host
// time of a sample = device time + offset, offset = the minimum over the last clock_window_s of
// (host receive time - device time): the report with the least transfer and scheduling delay
// sets it, so the mapping is late by that least delay only (sub-ms on USB full speed), and
// drift is followed within the window. It restarts with every connection.
// Host clock: CLOCK_MONOTONIC ns (std::chrono::steady_clock on Linux), the clock of V4L2 frame
// timestamps; options.clock_ns replaces it (tests: the simulated controller's manual clock).
//
// Threads: threaded = true runs a reader and a writer thread (joined by the destructor);
// threaded = false runs none and the caller turns the device with Pump() (deterministic tests).
// Every public method may be called from any thread. Units: rad, ns, s.
// Errors: nothing throws after construction; faults show in status() (connected, last_error).
// The constructor throws std::invalid_argument for a null connector or bad options.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/estimation/encoder_spec.h"
#include "core/geometry/rigs.h"
#include "core/hw/hid_transport.h"
#include "core/hw/pantilt_protocol.h"
#include "core/pipeline/devices.h"

namespace qs {

struct PanTiltDeviceOptions {
  bool threaded = true;
  int read_timeout_ms = 100;        // of each Read in the reader thread
  double reconnect_period_s = 1.0;  // between connection attempts while away
  double identify_retry_s = 0.2;    // identify request sent again after this without a reply
  double identify_timeout_s = 1.0;  // no reply within: not our firmware; disconnect, retry later
  int ring_samples = 4096;          // encoder samples kept (about 8 s at 500 Hz)
  // EncoderAt interpolates between samples at most this far apart and holds the nearest one at
  // most this far from the asked time; beyond it: no reading (s).
  double max_sample_gap_s = 0.02;
  double clock_window_s = 2.0;             // of the clock offset's minimum (s)
  std::string name;                        // DeviceStatus::name; "": "pan-tilt <connector>"
  std::function<std::int64_t()> clock_ns;  // host monotonic clock; empty: steady_clock

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct EncoderReading {
  HeadAngles angles;      // rad
  std::int64_t t_ns = 0;  // the time asked for (host clock)
  double gap_ms = 0.0;    // from t_ns to the nearest sample used (0: a sample at t_ns)
  std::array<std::uint8_t, 4> flags{};  // of the nearest sample
};

class PanTiltDevice {
 public:
  PanTiltDevice(std::unique_ptr<HidConnector> connector, PanTiltDeviceOptions options = {});
  ~PanTiltDevice();
  PanTiltDevice(const PanTiltDevice&) = delete;
  PanTiltDevice& operator=(const PanTiltDevice&) = delete;

  // Non-threaded mode: connect when due, send what is queued, read every report available
  // (without waiting). Does nothing in threaded mode.
  void Pump();

  bool connected() const;  // a transport is open and the controller identified itself
  std::optional<pantilt::Identify> identify() const;
  std::optional<EncoderSpec> encoder_spec() const;  // from the identify reply
  // The joints at host time t_ns; nullopt while away or when no sample is within
  // max_sample_gap_s (never a stale reading).
  std::optional<EncoderReading> EncoderAt(std::int64_t t_ns) const;
  // Threaded mode: waits up to timeout_s for a sample at or after t_ns (a frame's exposure is
  // then bracketed); true when there is one. Non-threaded: answers without waiting.
  bool WaitForSample(std::int64_t t_ns, double timeout_s) const;
  // The host time of the newest sample (nullopt: none since the connection).
  std::optional<std::int64_t> newest_sample_ns() const;

  // Never block. Non-finite targets, limits with min >= max and rates outside (0, 100] rad/s are
  // refused (and said in the status: last_error).
  void SetTargets(const HeadAngles& targets_rad);
  void SetTorque(bool on);
  void SetLimits(const std::array<double, 4>& min_rad, const std::array<double, 4>& max_rad);
  void SetSpeed(const std::array<double, 4>& max_rate_rad_s);

  DeviceStatus status() const;
  pantilt::Counters counters() const;
  std::string name() const { return name_; }
  std::int64_t host_now_ns() const;

 private:
  struct Sample {
    std::int64_t device_ns = 0;
    std::int64_t received_ns = 0;
    HeadAngles angles;
    std::array<std::uint8_t, 4> flags{};
  };
  enum class Link { kAway, kIdentifying, kReady };

  void ReaderLoop();
  void WriterLoop();
  // With mu_ held.
  void TryConnectLocked(std::int64_t now_ns);
  void DropLocked(const std::string& error, std::int64_t now_ns);
  void HandleLocked(const std::uint8_t* data, int size, std::int64_t now_ns);
  void CheckIdentifyLocked(std::int64_t now_ns);
  void QueueLocked(const pantilt::Message& m);
  std::int64_t OffsetLocked() const;
  // Takes what is to be written (queue first, then the targets slot).
  std::vector<pantilt::Message> TakeWritesLocked();
  void WriteAll(const std::shared_ptr<HidTransport>& t, const std::vector<pantilt::Message>& msgs);

  std::unique_ptr<HidConnector> connector_;
  PanTiltDeviceOptions options_;
  std::string name_;

  mutable std::mutex mu_;
  mutable std::condition_variable cv_;         // the reader's and writer's wake-up
  mutable std::condition_variable sample_cv_;  // a new sample arrived
  bool stop_ = false;
  std::shared_ptr<HidTransport> transport_;
  Link link_ = Link::kAway;
  bool simulated_ = false;
  bool ever_connected_ = false;
  std::int64_t connects_ = 0;
  std::int64_t next_connect_ns_ = 0;
  std::int64_t connected_ns_ = 0, identify_sent_ns_ = 0;
  std::string last_error_;
  std::optional<pantilt::Identify> identify_;
  pantilt::Counters counters_;
  std::deque<Sample> ring_;
  std::deque<std::pair<std::int64_t, std::int64_t>>
      offsets_;  // (received_ns, offset), increasing offsets
  std::uint16_t out_sequence_ = 0;
  std::deque<pantilt::Message> queue_;
  std::optional<pantilt::SetTargets> targets_slot_;
  std::optional<HeadAngles> targets_;  // the last targets asked for
  bool torque_on_ = true;
  bool write_failed_ = false;
  std::string write_error_;
  std::int64_t writes_ = 0;

  std::thread reader_, writer_;
};

// Joint angles <-> the protocol's microradians (rounded, clamped to +-kMaxAngleUrad).
std::int32_t AngleToUrad(double angle_rad);
std::array<double, 4> JointArray(const HeadAngles& q);
HeadAngles HeadAnglesFromArray(const std::array<double, 4>& a);

}  // namespace qs
