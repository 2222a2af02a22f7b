#include "core/hw/pantilt_protocol.h"

#include <cmath>
#include <cstring>

namespace qs::pantilt {
namespace {

void PutU16(Report* r, std::size_t at, std::uint16_t v) {
  (*r)[at] = static_cast<std::uint8_t>(v & 0xFF);
  (*r)[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void PutU32(Report* r, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i)
    (*r)[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
void PutU64(Report* r, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i)
    (*r)[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
void PutI32(Report* r, std::size_t at, std::int32_t v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  PutU32(r, at, u);
}
void PutF32(Report* r, std::size_t at, float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  PutU32(r, at, u);
}

std::uint16_t GetU16(const std::uint8_t* d, std::size_t at) {
  return static_cast<std::uint16_t>(d[at] | (d[at + 1] << 8));
}
std::uint32_t GetU32(const std::uint8_t* d, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(d[at + i]) << (8 * i);
  return v;
}
std::uint64_t GetU64(const std::uint8_t* d, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(d[at + i]) << (8 * i);
  return v;
}
std::int32_t GetI32(const std::uint8_t* d, std::size_t at) {
  const std::uint32_t u = GetU32(d, at);
  std::int32_t v;
  std::memcpy(&v, &u, 4);
  return v;
}
float GetF32(const std::uint8_t* d, std::size_t at) {
  const std::uint32_t u = GetU32(d, at);
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

// Bytes of payload each type uses (the rest up to the CRC must be zero).
std::size_t PayloadLength(MessageType t) {
  switch (t) {
    case MessageType::kSetTargets:
      return 16;
    case MessageType::kTorque:
      return 2;
    case MessageType::kSetLimits:
      return 32;
    case MessageType::kSetSpeed:
      return 16;
    case MessageType::kIdentifyRequest:
      return 0;
    case MessageType::kStatus:
      return 32;
    case MessageType::kIdentify:
      return 56;
  }
  return 0;
}

bool KnownType(std::uint8_t t) {
  switch (static_cast<MessageType>(t)) {
    case MessageType::kSetTargets:
    case MessageType::kTorque:
    case MessageType::kSetLimits:
    case MessageType::kSetSpeed:
    case MessageType::kIdentifyRequest:
    case MessageType::kStatus:
    case MessageType::kIdentify:
      return true;
  }
  return false;
}

bool ToDevice(MessageType t) {
  return (static_cast<std::uint8_t>(t) & 0x80) == 0;
}

bool AngleOk(std::int32_t a) {
  return a >= -kMaxAngleUrad && a <= kMaxAngleUrad;
}

const char* kJointNames[4] = {"head 1 pan", "head 1 tilt", "head 2 pan", "head 2 tilt"};

struct Writer {
  Report* r;
  void operator()(const SetTargets& m) const {
    for (std::size_t i = 0; i < 4; ++i) PutI32(r, 4 + 4 * i, m.target_urad[i]);
  }
  void operator()(const Torque& m) const {
    (*r)[4] = m.mask;
    (*r)[5] = m.enable;
  }
  void operator()(const SetLimits& m) const {
    for (std::size_t i = 0; i < 4; ++i) {
      PutI32(r, 4 + 4 * i, m.min_urad[i]);
      PutI32(r, 20 + 4 * i, m.max_urad[i]);
    }
  }
  void operator()(const SetSpeed& m) const {
    for (std::size_t i = 0; i < 4; ++i) PutF32(r, 4 + 4 * i, m.max_rate_rad_s[i]);
  }
  void operator()(const IdentifyRequest&) const {}
  void operator()(const Status& m) const {
    PutU64(r, 4, m.device_time_us);
    for (std::size_t i = 0; i < 4; ++i) {
      PutI32(r, 12 + 4 * i, m.position_counts[i]);
      (*r)[28 + i] = m.flags[i];
    }
    PutU16(r, 32, m.last_command_sequence);
    PutU16(r, 34, m.rejected_commands);
  }
  void operator()(const Identify& m) const {
    (*r)[4] = m.firmware_major;
    (*r)[5] = m.firmware_minor;
    (*r)[6] = m.firmware_patch;
    PutF32(r, 8, m.counts_per_turn);
    PutU32(r, 12, m.backlash_urad);
    for (std::size_t i = 0; i < 4; ++i) {
      PutI32(r, 16 + 4 * i, m.min_urad[i]);
      PutI32(r, 32 + 4 * i, m.max_urad[i]);
    }
    for (std::size_t i = 0; i < 12; ++i) (*r)[48 + i] = static_cast<std::uint8_t>(m.name[i]);
  }
};

// The payload of a report whose header, CRC and type were checked. Sets out->error to kBadValue
// with a detail for a field out of range.
void ReadPayload(const std::uint8_t* d, MessageType type, Decoded* out) {
  auto bad = [out](std::string detail) {
    out->error = DecodeError::kBadValue;
    out->detail = std::move(detail);
  };
  switch (type) {
    case MessageType::kSetTargets: {
      SetTargets m;
      for (std::size_t i = 0; i < 4; ++i) {
        m.target_urad[i] = GetI32(d, 4 + 4 * i);
        if (!AngleOk(m.target_urad[i]))
          return bad(std::string("set targets: ") + kJointNames[i] + " target " +
                     std::to_string(m.target_urad[i]) + " urad outside +-3141593");
      }
      out->message = m;
      return;
    }
    case MessageType::kTorque: {
      Torque m;
      m.mask = d[4];
      m.enable = d[5];
      if (m.mask == 0 || (m.mask & ~0x0F) != 0)
        return bad("torque: joint mask " + std::to_string(m.mask) + ", expected 1..15");
      if (m.enable > 1)
        return bad("torque: enable " + std::to_string(m.enable) + ", expected 0 or 1");
      out->message = m;
      return;
    }
    case MessageType::kSetLimits: {
      SetLimits m;
      for (std::size_t i = 0; i < 4; ++i) {
        m.min_urad[i] = GetI32(d, 4 + 4 * i);
        m.max_urad[i] = GetI32(d, 20 + 4 * i);
        if (!AngleOk(m.min_urad[i]) || !AngleOk(m.max_urad[i]) || m.min_urad[i] >= m.max_urad[i]) {
          return bad(std::string("set limits: ") + kJointNames[i] + " [" +
                     std::to_string(m.min_urad[i]) + ", " + std::to_string(m.max_urad[i]) +
                     "] urad, expected min < max within +-3141593");
        }
      }
      out->message = m;
      return;
    }
    case MessageType::kSetSpeed: {
      SetSpeed m;
      for (std::size_t i = 0; i < 4; ++i) {
        const float v = GetF32(d, 4 + 4 * i);
        if (!std::isfinite(v) || !(v > 0.0f) || v > kMaxRateRadS) {
          return bad(std::string("set speed: ") + kJointNames[i] + " rate not in (0, 100] rad/s");
        }
        m.max_rate_rad_s[i] = v;
      }
      out->message = m;
      return;
    }
    case MessageType::kIdentifyRequest:
      out->message = IdentifyRequest{};
      return;
    case MessageType::kStatus: {
      Status m;
      m.device_time_us = GetU64(d, 4);
      for (std::size_t i = 0; i < 4; ++i) {
        m.position_counts[i] = GetI32(d, 12 + 4 * i);
        m.flags[i] = d[28 + i];
        if ((m.flags[i] & ~kFlagsKnown) != 0) {
          return bad(std::string("status: ") + kJointNames[i] + " flags " +
                     std::to_string(m.flags[i]) + " set reserved bits");
        }
      }
      m.last_command_sequence = GetU16(d, 32);
      m.rejected_commands = GetU16(d, 34);
      out->message = m;
      return;
    }
    case MessageType::kIdentify: {
      Identify m;
      m.firmware_major = d[4];
      m.firmware_minor = d[5];
      m.firmware_patch = d[6];
      if (d[7] != 0) return bad("identify: reserved byte 7 not zero");
      m.counts_per_turn = GetF32(d, 8);
      if (!std::isfinite(m.counts_per_turn) || !(m.counts_per_turn >= 16.0f) ||
          m.counts_per_turn > 16777216.0f) {
        return bad("identify: counts per turn not a finite number in [16, 2^24]");
      }
      m.backlash_urad = GetU32(d, 12);
      if (m.backlash_urad > 100000)
        return bad("identify: backlash " + std::to_string(m.backlash_urad) + " urad > 100000");
      for (std::size_t i = 0; i < 4; ++i) {
        m.min_urad[i] = GetI32(d, 16 + 4 * i);
        m.max_urad[i] = GetI32(d, 32 + 4 * i);
        if (!AngleOk(m.min_urad[i]) || !AngleOk(m.max_urad[i]) || m.min_urad[i] >= m.max_urad[i]) {
          return bad(std::string("identify: ") + kJointNames[i] +
                     " limits, expected min < max within +-3141593");
        }
      }
      bool ended = false;
      for (std::size_t i = 0; i < 12; ++i) {
        const std::uint8_t c = d[48 + i];
        if (c == 0) {
          ended = true;
        } else if (ended || c < 0x20 || c > 0x7E) {
          return bad("identify: name is not printable ASCII padded with zeros");
        }
        m.name[i] = static_cast<char>(c);
      }
      out->message = m;
      return;
    }
  }
}

}  // namespace

std::string Identify::name_text() const {
  std::string s;
  for (char c : name) {
    if (c == 0) break;
    s += c;
  }
  return s;
}

MessageType TypeOf(const Message& m) {
  static constexpr MessageType kTypes[] = {MessageType::kSetTargets,      MessageType::kTorque,
                                           MessageType::kSetLimits,       MessageType::kSetSpeed,
                                           MessageType::kIdentifyRequest, MessageType::kStatus,
                                           MessageType::kIdentify};
  return kTypes[m.index()];
}

const char* DecodeErrorName(DecodeError e) {
  switch (e) {
    case DecodeError::kNone:
      return "ok";
    case DecodeError::kWrongLength:
      return "wrong length";
    case DecodeError::kWrongVersion:
      return "wrong version";
    case DecodeError::kBadCrc:
      return "bad CRC";
    case DecodeError::kUnknownType:
      return "unknown type";
    case DecodeError::kWrongDirection:
      return "wrong direction";
    case DecodeError::kBadValue:
      return "bad value";
  }
  return "?";
}

std::uint16_t Crc16(const std::uint8_t* data, std::size_t size) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < size; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (static_cast<std::uint16_t>(data[i]) << 8));
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                           : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

Report Encode(const Message& message, std::uint16_t sequence) {
  Report r{};
  r[0] = kPanTiltProtocolVersion;
  r[1] = static_cast<std::uint8_t>(TypeOf(message));
  PutU16(&r, 2, sequence);
  std::visit(Writer{&r}, message);
  PutU16(&r, kCrcOffset, Crc16(r.data(), kCrcOffset));
  return r;
}

Decoded Decode(const std::uint8_t* data, std::size_t size, Direction direction) {
  Decoded out;
  if (data == nullptr || size != kReportSize) {
    out.error = DecodeError::kWrongLength;
    out.detail = std::to_string(size) + " bytes, expected 64";
    return out;
  }
  if (data[0] != kPanTiltProtocolVersion) {
    out.error = DecodeError::kWrongVersion;
    out.detail = "version " + std::to_string(data[0]) + ", expected 1";
    return out;
  }
  if (Crc16(data, kCrcOffset) != GetU16(data, kCrcOffset)) {
    out.error = DecodeError::kBadCrc;
    out.detail = "CRC-16 does not match bytes 0-61";
    return out;
  }
  out.sequence = GetU16(data, 2);
  if (!KnownType(data[1])) {
    out.error = DecodeError::kUnknownType;
    out.detail = "type " + std::to_string(data[1]);
    return out;
  }
  const auto type = static_cast<MessageType>(data[1]);
  if (ToDevice(type) != (direction == Direction::kToDevice)) {
    out.error = DecodeError::kWrongDirection;
    out.detail = "type " + std::to_string(data[1]) +
                 (direction == Direction::kToDevice ? " is a device report" : " is a host command");
    return out;
  }
  for (std::size_t i = kPayloadOffset + PayloadLength(type); i < kCrcOffset; ++i) {
    if (data[i] != 0) {
      out.error = DecodeError::kBadValue;
      out.detail = "unused byte " + std::to_string(i) + " not zero";
      return out;
    }
  }
  ReadPayload(data, type, &out);
  return out;
}

std::int64_t Counters::dropped_total() const {
  std::int64_t n = 0;
  for (std::size_t i = 1; i < dropped.size(); ++i) n += dropped[i];
  return n;
}

void Counters::Count(const Decoded& d) {
  ++received;
  if (!d.ok()) {
    ++dropped[static_cast<std::size_t>(d.error)];
    return;
  }
  ++accepted;
  if (has_sequence) {
    const auto delta = static_cast<std::uint16_t>(d.sequence - last_sequence);
    if (delta == 0) {
      ++duplicates;
    } else if (delta >= 32768) {
      ++resets;
    } else if (delta > 1) {
      ++gaps;
      lost += delta - 1;
    }
  }
  has_sequence = true;
  last_sequence = d.sequence;
}

}  // namespace qs::pantilt
