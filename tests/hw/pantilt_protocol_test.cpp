#include "core/hw/pantilt_protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace qs::pantilt {
namespace {

Identify SampleIdentify() {
  Identify id;
  id.firmware_major = 1;
  id.firmware_minor = 2;
  id.firmware_patch = 3;
  id.counts_per_turn = 1228.8f;
  id.backlash_urad = 5236;
  id.min_urad = {-2617994, -1000000, -2617994, -1000000};
  id.max_urad = {2617994, 1000000, 2617994, 1000000};
  const std::string name = "teensy 4.0";
  std::copy(name.begin(), name.end(), id.name.begin());
  return id;
}

// One message of every type with fields off zero, each a distinct value.
std::vector<Message> EveryMessage() {
  Status st;
  st.device_time_us = 0x0102030405060708ull;
  st.position_counts = {-8192, 8191, -1, 123456};
  st.flags = {kFlagMoving | kFlagTorqueOn, kFlagAtLimit, kFlagFault, 0};
  st.last_command_sequence = 65535;
  st.rejected_commands = 7;
  return {SetTargets{{-3141593, 3141593, 1, -250000}},
          Torque{0x05, 0},
          SetLimits{{-3141593, -2, 0, 100}, {3141593, -1, 1, 101}},
          SetSpeed{{0.5f, 6.18f, 100.0f, 1e-6f}},
          IdentifyRequest{},
          st,
          SampleIdentify()};
}

Direction DirectionOf(const Message& m) {
  return (static_cast<std::uint8_t>(TypeOf(m)) & 0x80) ? Direction::kToHost : Direction::kToDevice;
}

// A report with a correct CRC after its bytes were changed.
Report Resealed(Report r) {
  const std::uint16_t crc = Crc16(r.data(), kCrcOffset);
  r[62] = static_cast<std::uint8_t>(crc & 0xFF);
  r[63] = static_cast<std::uint8_t>(crc >> 8);
  return r;
}

DecodeError ErrorOf(const Report& r, Direction d) {
  return Decode(r.data(), r.size(), d).error;
}

TEST(PanTiltProtocol, Crc16IsCcittFalse) {
  // The catalogued check value of CRC-16/CCITT-FALSE (init 0xFFFF, poly 0x1021) for "123456789".
  const std::string check = "123456789";
  EXPECT_EQ(Crc16(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()), 0x29B1);
  EXPECT_EQ(Crc16(nullptr, 0), 0xFFFF);
}

TEST(PanTiltProtocol, EveryMessageRoundTrips) {
  std::uint16_t seq = 65530;
  for (const Message& m : EveryMessage()) {
    const Report r = Encode(m, seq);
    EXPECT_EQ(r[0], kPanTiltProtocolVersion);
    EXPECT_EQ(r[1], static_cast<std::uint8_t>(TypeOf(m)));
    const Decoded d = Decode(r.data(), r.size(), DirectionOf(m));
    ASSERT_TRUE(d.ok()) << static_cast<int>(TypeOf(m)) << ": " << DecodeErrorName(d.error) << " "
                        << d.detail;
    EXPECT_EQ(d.sequence, seq);
    EXPECT_TRUE(d.message == m) << static_cast<int>(TypeOf(m));
    EXPECT_EQ(Encode(d.message, d.sequence), r);  // byte for byte
    ++seq;                                        // wraps through 0
  }
}

// The byte layout of docs/pantilt_hid.md, written out by hand for two reports.
TEST(PanTiltProtocol, LayoutIsTheDocumentedOne) {
  const Report t = Encode(SetTargets{{0x01020304, -2, 0, 0}}, 0xABCD);
  const std::vector<std::uint8_t> head{1,    0x01, 0xCD, 0xAB, 0x04, 0x03,
                                       0x02, 0x01, 0xFE, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(std::vector<std::uint8_t>(t.begin(), t.begin() + 12), head);
  for (std::size_t i = 20; i < 62; ++i) EXPECT_EQ(t[i], 0) << i;
  const std::uint16_t crc = Crc16(t.data(), 62);
  EXPECT_EQ(t[62], crc & 0xFF);
  EXPECT_EQ(t[63], crc >> 8);

  Status s;
  s.device_time_us = 1'000'000;  // 0x0F4240
  s.position_counts = {-1, 0, 0, 0x7FFFFFFF};
  s.flags = {kFlagTorqueOn | kFlagMoving, 0, 0, 0};
  s.last_command_sequence = 0x1234;
  s.rejected_commands = 2;
  const Report r = Encode(s, 1);
  EXPECT_EQ(r[1], 0x81);
  EXPECT_EQ(r[4], 0x40);
  EXPECT_EQ(r[5], 0x42);
  EXPECT_EQ(r[6], 0x0F);
  for (std::size_t i = 12; i < 16; ++i) EXPECT_EQ(r[i], 0xFF);
  EXPECT_EQ(r[24], 0xFF);
  EXPECT_EQ(r[27], 0x7F);
  EXPECT_EQ(r[28], 0x09);
  EXPECT_EQ(r[32], 0x34);
  EXPECT_EQ(r[33], 0x12);
  EXPECT_EQ(r[34], 2);
}

TEST(PanTiltProtocol, EveryWrongLengthIsDropped) {
  const Report good = Encode(EveryMessage()[5], 3);
  std::vector<std::uint8_t> buffer(good.begin(), good.end());
  buffer.push_back(0);  // 65 bytes available
  Counters c;
  for (std::size_t n = 0; n <= 65; ++n) {
    const Decoded d = Decode(buffer.data(), n, Direction::kToHost);
    c.Count(d);
    if (n == 64) {
      EXPECT_TRUE(d.ok());
    } else {
      EXPECT_EQ(d.error, DecodeError::kWrongLength) << n;
      EXPECT_NE(d.detail.find(std::to_string(n) + " bytes"), std::string::npos) << d.detail;
    }
  }
  EXPECT_EQ(c.received, 66);
  EXPECT_EQ(c.accepted, 1);
  EXPECT_EQ(c.dropped[static_cast<std::size_t>(DecodeError::kWrongLength)], 65);
  EXPECT_EQ(c.dropped_total(), 65);
  EXPECT_EQ(Decode(nullptr, 64, Direction::kToHost).error, DecodeError::kWrongLength);
}

TEST(PanTiltProtocol, WrongVersionIsDroppedEvenWithItsCrc) {
  for (int v : {0, 2, 0x7F, 0xFF}) {
    Report r = Encode(EveryMessage()[0], 1);
    r[0] = static_cast<std::uint8_t>(v);
    EXPECT_EQ(ErrorOf(Resealed(r), Direction::kToDevice), DecodeError::kWrongVersion) << v;
    EXPECT_EQ(ErrorOf(r, Direction::kToDevice), DecodeError::kWrongVersion) << v;
  }
}

// CRC-16 detects every single-bit error: flip each bit after the version byte of each message.
TEST(PanTiltProtocol, EverySingleBitErrorIsABadCrc) {
  for (const Message& m : EveryMessage()) {
    const Report good = Encode(m, 42);
    for (std::size_t byte = 1; byte < kReportSize; ++byte) {
      for (int bit = 0; bit < 8; ++bit) {
        Report r = good;
        r[byte] ^= static_cast<std::uint8_t>(1 << bit);
        ASSERT_EQ(ErrorOf(r, DirectionOf(m)), DecodeError::kBadCrc)
            << "byte " << byte << " bit " << bit;
      }
    }
  }
}

TEST(PanTiltProtocol, UnknownTypesAndWrongDirectionsAreDropped) {
  int unknown = 0;
  for (int type = 0; type < 256; ++type) {
    Report r = Encode(IdentifyRequest{}, 9);
    r[1] = static_cast<std::uint8_t>(type);
    const Decoded to_device = Decode(Resealed(r).data(), 64, Direction::kToDevice);
    const Decoded to_host = Decode(Resealed(r).data(), 64, Direction::kToHost);
    const bool known = type == 0x01 || type == 0x02 || type == 0x03 || type == 0x04 ||
                       type == 0x05 || type == 0x81 || type == 0x82;
    if (!known) {
      ++unknown;
      EXPECT_EQ(to_device.error, DecodeError::kUnknownType) << type;
      EXPECT_EQ(to_host.error, DecodeError::kUnknownType) << type;
      EXPECT_EQ(to_host.sequence, 9);
    }
  }
  EXPECT_EQ(unknown, 249);
  for (const Message& m : EveryMessage()) {
    const Direction other =
        DirectionOf(m) == Direction::kToHost ? Direction::kToDevice : Direction::kToHost;
    EXPECT_EQ(ErrorOf(Encode(m, 1), other), DecodeError::kWrongDirection)
        << static_cast<int>(TypeOf(m));
  }
}

TEST(PanTiltProtocol, BadFieldValuesAreDroppedWithTheField) {
  struct Case {
    Message m;
    std::string field;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN(),
              inf = std::numeric_limits<float>::infinity();
  Identify bad_cpt = SampleIdentify(), tiny_cpt = SampleIdentify(), bad_backlash = SampleIdentify(),
           bad_name = SampleIdentify(), gap_name = SampleIdentify(), bad_limits = SampleIdentify();
  bad_cpt.counts_per_turn = nan;
  tiny_cpt.counts_per_turn = 8.0f;
  bad_backlash.backlash_urad = 100001;
  bad_name.name[0] = '\x07';
  gap_name.name = {'a', 'b', 0, 'c'};
  bad_limits.min_urad[2] = bad_limits.max_urad[2];
  Status bad_flags;
  bad_flags.flags[3] = 0x10;
  const std::vector<Case> cases{
      {SetTargets{{0, 0, 3141594, 0}}, "head 2 pan target"},
      {SetTargets{{std::numeric_limits<std::int32_t>::min(), 0, 0, 0}}, "head 1 pan target"},
      {Torque{0, 1}, "joint mask 0"},
      {Torque{0x10, 1}, "joint mask 16"},
      {Torque{0x0F, 2}, "enable 2"},
      {SetLimits{{0, 0, 0, 0}, {1, 1, 1, 0}}, "head 2 tilt"},
      {SetLimits{{-3141594, 0, 0, 0}, {1, 1, 1, 1}}, "head 1 pan"},
      {SetSpeed{{1, 1, nan, 1}}, "head 2 pan rate"},
      {SetSpeed{{inf, 1, 1, 1}}, "head 1 pan rate"},
      {SetSpeed{{1, 0.0f, 1, 1}}, "head 1 tilt rate"},
      {SetSpeed{{1, 1, 1, -1.0f}}, "head 2 tilt rate"},
      {SetSpeed{{1, 1, 1, 100.5f}}, "head 2 tilt rate"},
      {bad_flags, "head 2 tilt flags"},
      {bad_cpt, "counts per turn"},
      {tiny_cpt, "counts per turn"},
      {bad_backlash, "backlash"},
      {bad_name, "name"},
      {gap_name, "name"},
      {bad_limits, "head 2 pan limits"},
  };
  Counters c;
  for (const Case& k : cases) {
    const Decoded d = Decode(Encode(k.m, 5).data(), 64, DirectionOf(k.m));
    c.Count(d);
    EXPECT_EQ(d.error, DecodeError::kBadValue) << k.field;
    EXPECT_NE(d.detail.find(k.field), std::string::npos) << d.detail << " / " << k.field;
  }
  EXPECT_EQ(c.dropped[static_cast<std::size_t>(DecodeError::kBadValue)],
            static_cast<std::int64_t>(cases.size()));
  EXPECT_EQ(c.accepted, 0);
  // An unused byte that is not zero (other firmware, or a later version's field).
  for (const Message& m : EveryMessage()) {
    Report r = Encode(m, 1);
    r[61] = 1;
    EXPECT_EQ(ErrorOf(Resealed(r), DirectionOf(m)), DecodeError::kBadValue)
        << static_cast<int>(TypeOf(m));
  }
}

TEST(PanTiltProtocol, SequenceGapsDuplicatesAndResetsAreCounted) {
  Counters c;
  auto feed = [&c](std::uint16_t seq) {
    c.Count(Decode(Encode(IdentifyRequest{}, seq).data(), 64, Direction::kToDevice));
  };
  for (std::uint16_t s : {10, 11, 12}) feed(s);
  EXPECT_EQ(c.gaps, 0);
  feed(15);  // 13 and 14 missing
  EXPECT_EQ(c.gaps, 1);
  EXPECT_EQ(c.lost, 2);
  feed(15);
  EXPECT_EQ(c.duplicates, 1);
  feed(65535 - 1);  // far ahead: a restart, not 65518 lost reports
  EXPECT_EQ(c.resets, 1);
  feed(65535);
  feed(0);  // wraps without a gap
  feed(2);
  EXPECT_EQ(c.gaps, 2);
  EXPECT_EQ(c.lost, 3);
  c.Restart();
  feed(40000);  // a new connection starts anywhere
  EXPECT_EQ(c.gaps, 2);
  EXPECT_EQ(c.resets, 1);
  EXPECT_EQ(c.accepted, 10);
  // A dropped report does not move the sequence: the next good one counts its gap from the last
  // good.
  Report bad = Encode(IdentifyRequest{}, 40001);
  bad[10] ^= 1;
  c.Count(Decode(bad.data(), 64, Direction::kToDevice));
  feed(40002);
  EXPECT_EQ(c.gaps, 3);
  EXPECT_EQ(c.lost, 4);
  EXPECT_EQ(c.dropped[static_cast<std::size_t>(DecodeError::kBadCrc)], 1);
}

// Any bytes: an answer, never a crash; what decodes encodes back to the same bytes.
TEST(PanTiltProtocol, RandomBytesNeverDecodeWrongly) {
  std::mt19937_64 rng(7);
  int ok = 0;
  for (int k = 0; k < 20000; ++k) {
    std::vector<std::uint8_t> b(rng() % 70);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    if (b.size() >= 2 && k % 2) b[0] = kPanTiltProtocolVersion;
    if (b.size() == 64 && k % 4 == 1) {
      const std::uint16_t crc = Crc16(b.data(), 62);
      b[62] = static_cast<std::uint8_t>(crc & 0xFF);
      b[63] = static_cast<std::uint8_t>(crc >> 8);
    }
    for (Direction d : {Direction::kToDevice, Direction::kToHost}) {
      const Decoded r = Decode(b.data(), b.size(), d);
      if (r.ok()) {
        ++ok;
        const Report again = Encode(r.message, r.sequence);
        EXPECT_TRUE(std::equal(again.begin(), again.end(), b.begin()));
      } else {
        EXPECT_FALSE(r.detail.empty());
      }
    }
  }
  EXPECT_LT(ok, 200);  // random payloads almost never pass the zero-padding and range checks
}

// The fuzzer's seed corpus (tests/fuzz/corpus/pantilt) is exactly one valid report of every
// type; QS_WRITE_PANTILT_CORPUS=1 writes it again.
TEST(PanTiltProtocol, SeedCorpusHoldsOneValidReportOfEveryType) {
  const std::string dir = std::string(QS_SOURCE_DIR) + "/tests/fuzz/corpus/pantilt/";
  const bool write = std::getenv("QS_WRITE_PANTILT_CORPUS") != nullptr;
  std::uint16_t seq = 1;
  for (const Message& m : EveryMessage()) {
    char name[32];
    std::snprintf(name, sizeof name, "type_%02x.bin", static_cast<unsigned>(TypeOf(m)));
    const Report r = Encode(m, seq++);
    if (write) {
      std::ofstream out(dir + name, std::ios::binary);
      out.write(reinterpret_cast<const char*>(r.data()), static_cast<std::streamsize>(r.size()));
    }
    std::ifstream in(dir + name, std::ios::binary);
    ASSERT_TRUE(in) << dir + name << " missing (run with QS_WRITE_PANTILT_CORPUS=1)";
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    EXPECT_EQ(bytes, std::vector<std::uint8_t>(r.begin(), r.end())) << name;
    EXPECT_TRUE(Decode(bytes.data(), bytes.size(), DirectionOf(m)).ok()) << name;
  }
}

}  // namespace
}  // namespace qs::pantilt
