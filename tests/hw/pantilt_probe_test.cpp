#include "core/hw/pantilt_probe.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include "core/hw/pantilt_protocol.h"
#include "core/sim/simulated_pantilt.h"

namespace qs {
namespace {

// A device that is not ours: it answers every write with the reports it was given.
class ScriptedTransport : public HidTransport {
 public:
  explicit ScriptedTransport(std::vector<std::vector<std::uint8_t>> answers) : answers_(std::move(answers)) {}
  int Read(std::uint8_t* buffer, std::size_t size, int) override {
    if (queue_.empty()) return 0;
    const std::vector<std::uint8_t> r = queue_.front();
    queue_.pop_front();
    const std::size_t n = std::min(size, r.size());
    std::memcpy(buffer, r.data(), n);
    return static_cast<int>(n);
  }
  int Write(const std::uint8_t*, std::size_t size) override {
    ++writes;
    for (const auto& a : answers_) queue_.push_back(a);
    return fail_write ? -1 : static_cast<int>(size);
  }
  std::string error() const override { return fail_write ? "device disconnected" : ""; }
  std::string path() const override { return "/dev/hidraw-test"; }
  int writes = 0;
  bool fail_write = false;

 private:
  std::vector<std::vector<std::uint8_t>> answers_;
  std::deque<std::vector<std::uint8_t>> queue_;
};

TEST(PanTiltProbe, TheSimulatedControllerIdentifiesItself) {
  auto device = SimulatedPanTilt::Create();
  device->Advance(0.01);  // status reports queued before the identify reply: skipped
  std::string error;
  auto transport = device->Open(&error);
  ASSERT_TRUE(transport) << error;
  EXPECT_EQ(ProbePanTiltProtocol(*transport, 50), pantilt::kPanTiltProtocolVersion);
}

TEST(PanTiltProbe, OtherDevicesAreNotOurs) {
  // Random bytes, a valid status but no identify, and an identify of another protocol version
  // (byte 0 changed, CRC fixed): each is "not ours".
  std::vector<std::uint8_t> noise(64);
  for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = static_cast<std::uint8_t>(i * 37 + 11);
  const pantilt::Report status = pantilt::Encode(pantilt::Message{pantilt::Status{}}, 3);
  pantilt::Identify id;
  id.firmware_major = 1;
  id.counts_per_turn = 16384.0f;
  for (std::size_t i = 0; i < 4; ++i) {
    id.min_urad[i] = -1'500'000;
    id.max_urad[i] = 1'500'000;
  }
  const std::string name = "teensy";
  std::copy(name.begin(), name.end(), id.name.begin());
  pantilt::Report other = pantilt::Encode(pantilt::Message{id}, 4);
  other[0] = 2;
  const std::uint16_t crc = pantilt::Crc16(other.data(), pantilt::kCrcOffset);
  other[pantilt::kCrcOffset] = static_cast<std::uint8_t>(crc & 0xff);
  other[pantilt::kCrcOffset + 1] = static_cast<std::uint8_t>(crc >> 8);
  ScriptedTransport t({noise, std::vector<std::uint8_t>(status.begin(), status.end()),
                       std::vector<std::uint8_t>(other.begin(), other.end())});
  EXPECT_EQ(ProbePanTiltProtocol(t, 20), 0);
  EXPECT_EQ(t.writes, 1);
  // A valid identify after the noise is ours.
  const pantilt::Report mine = pantilt::Encode(pantilt::Message{id}, 5);
  ASSERT_TRUE(pantilt::Decode(mine.data(), mine.size(), pantilt::Direction::kToHost).ok());
  ScriptedTransport ok({noise, std::vector<std::uint8_t>(mine.begin(), mine.end())});
  EXPECT_EQ(ProbePanTiltProtocol(ok, 20), pantilt::kPanTiltProtocolVersion);
  // A write that fails: not ours, no wait.
  ScriptedTransport dead({});
  dead.fail_write = true;
  EXPECT_EQ(ProbePanTiltProtocol(dead, 1000), 0);
}

}  // namespace
}  // namespace qs
