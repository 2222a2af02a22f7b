// The pan-tilt controller's raw-HID protocol (docs/pantilt_hid.md), as a pure codec: messages
// to and from 64-byte reports, no I/O, no hidapi. The host client (pantilt_device.h) and the
// simulated controller's firmware emulation (core/sim/simulated_pantilt.h) both speak it here.
//
// Every report: byte 0 the protocol version (kPanTiltProtocolVersion), byte 1 the message type,
// bytes 2-3 the sender's sequence number (u16, +1 per report sent, wrapping), bytes 4-61 the
// payload (unused bytes zero), bytes 62-63 CRC-16/CCITT-FALSE of bytes 0-61. Little-endian.
// Joint order everywhere: head 1 pan, head 1 tilt, head 2 pan, head 2 tilt (HeadAngles).
//
// Units on the wire: angles in integer microradians (targets, limits, backlash), encoder
// positions in signed counts from the joint's zero (counts_per_turn in the identify reply),
// rates in rad/s (float32), the device clock in microseconds (u64).
//
// Decode is total: any bytes of any length give a message or an error kind, never UB or an
// exception. Encode asserts nothing and never throws: a message with out-of-range fields
// encodes as given (a test writes such reports on purpose) and Decode then rejects it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

namespace qs::pantilt {

inline constexpr std::uint8_t kPanTiltProtocolVersion = 1;
inline constexpr std::size_t kReportSize = 64;
inline constexpr std::size_t kPayloadOffset = 4, kPayloadSize = 58, kCrcOffset = 62;
// Largest |angle| a target or limit may carry (urad): a joint turns at most half a turn each way.
inline constexpr std::int32_t kMaxAngleUrad = 3'141'593;
inline constexpr float kMaxRateRadS = 100.0f;

using Report = std::array<std::uint8_t, kReportSize>;

enum class MessageType : std::uint8_t {
  // host -> device (OUT reports)
  kSetTargets = 0x01,
  kTorque = 0x02,
  kSetLimits = 0x03,
  kSetSpeed = 0x04,
  kIdentifyRequest = 0x05,
  // device -> host (IN reports)
  kStatus = 0x81,
  kIdentify = 0x82,
};

// Per-joint status flags of a status report (other bits must be zero).
inline constexpr std::uint8_t kFlagMoving = 0x01, kFlagAtLimit = 0x02, kFlagFault = 0x04,
                              kFlagTorqueOn = 0x08;
inline constexpr std::uint8_t kFlagsKnown = 0x0F;

struct SetTargets {  // move the four joints to these angles (clamped to the limits by the device)
  std::array<std::int32_t, 4> target_urad{};  // each in [-kMaxAngleUrad, kMaxAngleUrad]
  bool operator==(const SetTargets& o) const { return target_urad == o.target_urad; }
};
struct Torque {  // torque on (enable = 1) or off (0) for the joints in mask (bit i: joint i)
  std::uint8_t mask = 0x0F;  // 1..15
  std::uint8_t enable = 1;   // 0 or 1
  bool operator==(const Torque& o) const { return mask == o.mask && enable == o.enable; }
};
struct SetLimits {  // travel limits per joint; min < max, both within +-kMaxAngleUrad
  std::array<std::int32_t, 4> min_urad{}, max_urad{};
  bool operator==(const SetLimits& o) const {
    return min_urad == o.min_urad && max_urad == o.max_urad;
  }
};
struct SetSpeed {  // rate limit per joint (rad/s), finite, in (0, kMaxRateRadS]
  std::array<float, 4> max_rate_rad_s{};
  bool operator==(const SetSpeed& o) const { return max_rate_rad_s == o.max_rate_rad_s; }
};
struct IdentifyRequest {
  bool operator==(const IdentifyRequest&) const { return true; }
};
struct Status {  // the device's state, sent unrequested at its status rate (500 Hz-1 kHz)
  std::uint64_t device_time_us = 0;               // the device's clock at the encoder read
  std::array<std::int32_t, 4> position_counts{};  // encoder readings
  std::array<std::uint8_t, 4> flags{};            // kFlag* bits
  std::uint16_t last_command_sequence = 0;        // sequence of the last OUT report acted on
  std::uint16_t rejected_commands = 0;  // OUT reports the device dropped (malformed), wrapping
  bool operator==(const Status& o) const {
    return device_time_us == o.device_time_us && position_counts == o.position_counts &&
           flags == o.flags && last_command_sequence == o.last_command_sequence &&
           rejected_commands == o.rejected_commands;
  }
};
struct Identify {  // the answer to IdentifyRequest
  std::uint8_t firmware_major = 0, firmware_minor = 0, firmware_patch = 0;
  float counts_per_turn = 0.0f;                        // encoder resolution, finite, in [16, 2^24]
  std::uint32_t backlash_urad = 0;                     // total dead band width, <= 100000 (0.1 rad)
  std::array<std::int32_t, 4> min_urad{}, max_urad{};  // the joint limits in force
  std::array<char, 12> name{};                         // printable ASCII, zero padded ("sim 14bit")
  bool operator==(const Identify& o) const {
    return firmware_major == o.firmware_major && firmware_minor == o.firmware_minor &&
           firmware_patch == o.firmware_patch && counts_per_turn == o.counts_per_turn &&
           backlash_urad == o.backlash_urad && min_urad == o.min_urad && max_urad == o.max_urad &&
           name == o.name;
  }
  std::string name_text() const;  // name up to its first zero
};

using Message =
    std::variant<SetTargets, Torque, SetLimits, SetSpeed, IdentifyRequest, Status, Identify>;
MessageType TypeOf(const Message& m);

// Which way a report travels: a host accepts only device messages and a device only host ones.
enum class Direction { kToDevice, kToHost };

enum class DecodeError {
  kNone = 0,
  kWrongLength,     // not kReportSize bytes
  kWrongVersion,    // byte 0 is not kPanTiltProtocolVersion
  kBadCrc,          // bytes 62-63 do not match
  kUnknownType,     // a type byte this version does not define
  kWrongDirection,  // a valid message that travels the other way
  kBadValue,        // a field out of range, non-finite, a reserved bit or byte not zero
};
inline constexpr int kDecodeErrorCount = 7;
const char* DecodeErrorName(DecodeError e);  // "ok", "wrong length", ...

struct Decoded {
  DecodeError error = DecodeError::kNone;
  std::string detail;  // the field and what was expected, when error != kNone
  std::uint16_t sequence =
      0;            // valid when error is kNone, kUnknownType, kWrongDirection or kBadValue
  Message message;  // valid when error == kNone
  bool ok() const { return error == DecodeError::kNone; }
};

// CRC-16/CCITT-FALSE: polynomial 0x1021, initial 0xFFFF, no reflection, no final xor
// (check value 0x29B1 for "123456789").
std::uint16_t Crc16(const std::uint8_t* data, std::size_t size);

Report Encode(const Message& message, std::uint16_t sequence);
Decoded Decode(const std::uint8_t* data, std::size_t size, Direction direction);

// What a receiver counts of the reports it got: accepted, dropped by reason, and the sequence
// numbers' gaps. Plain and copyable.
struct Counters {
  std::int64_t received = 0;  // every report, good or not
  std::int64_t accepted = 0;
  std::array<std::int64_t, kDecodeErrorCount> dropped{};  // by DecodeError (index 0 unused)
  std::int64_t lost = 0;        // reports missing between accepted ones (sum of the gaps)
  std::int64_t gaps = 0;        // times one or more reports were missing
  std::int64_t duplicates = 0;  // the same sequence number again (accepted, counted)
  std::int64_t resets = 0;      // a jump back or too far ahead (>= 32768): the sender restarted
  bool has_sequence = false;
  std::uint16_t last_sequence = 0;

  std::int64_t dropped_total() const;
  // Counts one decode result; for an accepted one, also its sequence number against the last.
  void Count(const Decoded& d);
  // Forget the last sequence number (a new connection: its first report is no gap).
  void Restart() { has_sequence = false; }
};

}  // namespace qs::pantilt
