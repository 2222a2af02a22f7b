// HidapiTransport over a fake hidapi (HidapiCalls): the framing it writes, which handle each call
// uses, that a reader never waits forever, that a disconnect is fatal and named, and that a write
// is not held up by a read waiting on another thread (the reason for two handles).
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "hw/hidapi_transport.h"

namespace qs {
namespace {

const std::string kPath = "/fake/hidraw0";

// A device behind the hidapi calls. Handles are the addresses of slots_; every call is recorded
// with the index of the handle it used (0: opened first, the transport's reader).
class FakeHid {
 public:
  struct Call {
    int handle;
    std::vector<std::uint8_t> bytes;
    int timeout_ms;
  };

  HidapiCalls Calls() {
    HidapiCalls c;
    c.open_path = [this](const char* path) -> hid_device_* {
      std::lock_guard<std::mutex> lock(m_);
      EXPECT_EQ(std::string(path), kPath);
      if (opens_ == fail_open_at) return nullptr;
      return Handle(opens_++);
    };
    c.close = [this](hid_device_* d) {
      std::lock_guard<std::mutex> lock(m_);
      closed.push_back(Index(d));
    };
    c.read_timeout = [this](hid_device_* d, unsigned char* data, std::size_t size, int timeout_ms) {
      std::unique_lock<std::mutex> lock(m_);
      reads.push_back({Index(d), {}, timeout_ms});
      read_started_ = true;
      cv_.notify_all();
      if (read_result < 0) return read_result;
      if (echo_a_write) {  // the device answers a write: wait for one (generous bound, no sleep)
        if (!cv_.wait_for(lock, std::chrono::seconds(10), [&] { return !writes.empty(); })) return 0;
        const std::vector<std::uint8_t>& out = writes.front().bytes;
        const std::size_t n = std::min(size, out.size() - 1);
        std::copy(out.begin() + 1, out.begin() + 1 + static_cast<std::ptrdiff_t>(n), data);
        return static_cast<int>(n);
      }
      if (in_reports.empty()) return 0;  // "timed out" at once: nothing here waits for real
      const std::vector<std::uint8_t> report = in_reports.front();
      in_reports.pop_front();
      const std::size_t n = std::min(size, report.size());
      std::copy(report.begin(), report.begin() + static_cast<std::ptrdiff_t>(n), data);
      return static_cast<int>(n);
    };
    c.write = [this](hid_device_* d, const unsigned char* data, std::size_t size) {
      std::lock_guard<std::mutex> lock(m_);
      writes.push_back({Index(d), std::vector<std::uint8_t>(data, data + size), 0});
      cv_.notify_all();
      return static_cast<int>(size);
    };
    c.error = [this](hid_device_* d) -> std::string {
      std::lock_guard<std::mutex> lock(m_);
      return d == nullptr ? open_error : device_error;
    };
    return c;
  }

  void WaitForARead() {
    std::unique_lock<std::mutex> lock(m_);
    ASSERT_TRUE(cv_.wait_for(lock, std::chrono::seconds(10), [&] { return read_started_; }));
  }

  // Set before use (no lock needed then); read after the transport's threads are joined.
  int fail_open_at = -1;
  int read_result = 0;
  bool echo_a_write = false;
  std::string open_error = "Permission denied";
  std::string device_error = "Success";
  std::deque<std::vector<std::uint8_t>> in_reports;
  std::vector<Call> reads, writes;
  std::vector<int> closed;

 private:
  hid_device_* Handle(int i) { return reinterpret_cast<hid_device_*>(&slots_[i]); }
  int Index(hid_device_* d) const {
    for (int i = 0; i < 2; ++i)
      if (reinterpret_cast<const hid_device_*>(&slots_[i]) == d) return i;
    ADD_FAILURE() << "an unknown handle";
    return -1;
  }

  std::mutex m_;
  std::condition_variable cv_;
  int opens_ = 0;
  bool read_started_ = false;
  char slots_[2] = {0, 0};
};

std::vector<std::uint8_t> Report(std::uint8_t first) {
  std::vector<std::uint8_t> r(kHidReportSize);
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = static_cast<std::uint8_t>(first + i);
  return r;
}

TEST(HidapiTransportFake, OpensTheNodeTwiceAndClosesBothHandlesOnce) {
  FakeHid fake;
  {
    std::string error;
    auto t = HidapiTransport::OpenWith(kPath, fake.Calls(), &error);
    ASSERT_NE(t, nullptr) << error;
    EXPECT_EQ(t->path(), kPath);
    EXPECT_TRUE(fake.closed.empty());
  }
  EXPECT_EQ(fake.closed, (std::vector<int>{0, 1}));
}

TEST(HidapiTransportFake, WhenTheSecondOpenFailsTheFirstHandleIsClosed) {
  FakeHid fake;
  fake.fail_open_at = 1;
  std::string error;
  EXPECT_EQ(HidapiTransport::OpenWith(kPath, fake.Calls(), &error), nullptr);
  EXPECT_EQ(error, "cannot open " + kPath + ": Permission denied");
  EXPECT_EQ(fake.closed, std::vector<int>{0});
}

TEST(HidapiTransportFake, AWriteSends65BytesStartingWithZeroOnTheWriterHandle) {
  FakeHid fake;
  std::string error;
  auto t = HidapiTransport::OpenWith(kPath, fake.Calls(), &error);
  ASSERT_NE(t, nullptr) << error;
  const std::vector<std::uint8_t> report = Report(0x10);
  EXPECT_EQ(t->Write(report.data(), report.size()), 64);
  ASSERT_EQ(fake.writes.size(), 1u);
  EXPECT_EQ(fake.writes[0].handle, 1);
  ASSERT_EQ(fake.writes[0].bytes.size(), 65u);
  EXPECT_EQ(fake.writes[0].bytes[0], 0u);
  EXPECT_EQ(std::vector<std::uint8_t>(fake.writes[0].bytes.begin() + 1, fake.writes[0].bytes.end()), report);
  EXPECT_EQ(t->error(), "");
}

TEST(HidapiTransportFake, AnOversizedReportIsRefusedBeforeHidapiSeesIt) {
  FakeHid fake;
  std::string error;
  auto t = HidapiTransport::OpenWith(kPath, fake.Calls(), &error);
  ASSERT_NE(t, nullptr) << error;
  const std::vector<std::uint8_t> too_long(65, 1);
  EXPECT_EQ(t->Write(too_long.data(), too_long.size()), -1);
  EXPECT_EQ(t->error(), kPath + ": an OUT report of 65 bytes (expected 1 to 64)");
  EXPECT_TRUE(fake.writes.empty());
}

TEST(HidapiTransportFake, AReadUsesTheReaderHandleAndNeverWaitsForever) {
  FakeHid fake;
  fake.in_reports.push_back(Report(0x40));
  std::string error;
  auto t = HidapiTransport::OpenWith(kPath, fake.Calls(), &error);
  ASSERT_NE(t, nullptr) << error;
  std::uint8_t buffer[kHidReportSize] = {};
  EXPECT_EQ(t->Read(buffer, sizeof buffer, -1), 64);  // -1 is hidapi's "block": never passed on
  EXPECT_EQ(std::vector<std::uint8_t>(buffer, buffer + sizeof buffer), Report(0x40));
  EXPECT_EQ(t->Read(buffer, sizeof buffer, 20), 0);  // nothing there: a timeout, still alive
  ASSERT_EQ(fake.reads.size(), 2u);
  EXPECT_EQ(fake.reads[0].handle, 0);
  EXPECT_EQ(fake.reads[0].timeout_ms, 0);
  EXPECT_EQ(fake.reads[1].timeout_ms, 20);
  EXPECT_EQ(t->error(), "");
}

TEST(HidapiTransportFake, ADisconnectIsFatalAndNamed) {
  for (const std::string& hidapi_text :
       {std::string("Success"), std::string("hid_read_timeout: unexpected poll error (device disconnected)")}) {
    FakeHid fake;
    fake.read_result = -1;
    fake.device_error = hidapi_text;
    std::string error;
    auto t = HidapiTransport::OpenWith(kPath, fake.Calls(), &error);
    ASSERT_NE(t, nullptr) << error;
    std::uint8_t buffer[kHidReportSize];
    EXPECT_EQ(t->Read(buffer, sizeof buffer, 10), -1);
    const std::string expected = kPath + ": " + (hidapi_text == "Success" ? "device disconnected" : hidapi_text);
    EXPECT_EQ(t->error(), expected);
    // Dead: later calls fail at once without touching the device, and the first cause stays.
    const std::vector<std::uint8_t> report = Report(0);
    EXPECT_EQ(t->Write(report.data(), report.size()), -1);
    EXPECT_EQ(t->Read(buffer, sizeof buffer, 10), -1);
    EXPECT_TRUE(fake.writes.empty());
    EXPECT_EQ(fake.reads.size(), 1u);
    EXPECT_EQ(t->error(), expected);
  }
}

// The reader thread waits inside a read until the device answers; the device answers only a
// write. If the write had to wait for the read (one handle behind one lock), the read would give
// up after its bound and return 0.
TEST(HidapiTransportFake, AWriteIsNotHeldUpByAReadWaitingOnAnotherThread) {
  FakeHid fake;
  fake.echo_a_write = true;
  std::string error;
  auto t = HidapiTransport::OpenWith(kPath, fake.Calls(), &error);
  ASSERT_NE(t, nullptr) << error;
  std::uint8_t buffer[kHidReportSize] = {};
  int read = -2;
  std::thread reader([&] { read = t->Read(buffer, sizeof buffer, 10000); });
  fake.WaitForARead();
  const std::vector<std::uint8_t> report = Report(0x80);
  const int written = t->Write(report.data(), report.size());
  reader.join();
  EXPECT_EQ(written, 64);
  EXPECT_EQ(read, 64);
  EXPECT_EQ(std::vector<std::uint8_t>(buffer, buffer + sizeof buffer), report);
  EXPECT_EQ(fake.reads[0].handle, 0);
  EXPECT_EQ(fake.writes[0].handle, 1);
}

}  // namespace
}  // namespace qs
