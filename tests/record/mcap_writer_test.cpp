// MCAP writer tests (issue 16): the file layout against a structural checker written from the
// spec (mcap_test_util.h), and the files against Foxglove's own reader (mcap_check.h).
#include "core/record/mcap_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/record/foxglove.h"
#include "tests/record/mcap_check.h"
#include "tests/record/mcap_test_util.h"

namespace qs {
namespace {

namespace fs = std::filesystem;
using mcap_test::McapLayout;
using mcap_test::ParseMcapLayout;
using mcap_test::ReadFileBytes;
using mcap_test::RunMcapCheck;
using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return (fs::path(::testing::TempDir()) / ("qs_mcap_" + name)).string();
}

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

void WriteText(McapWriter& w, std::uint16_t channel, std::uint64_t t_ns, const std::string& text) {
  w.Write(channel, t_ns, t_ns, text.data(), text.size());
}

// A realistic epoch (2024, in ns): past 2^53, so a reader that goes through doubles would show it.
constexpr std::uint64_t kT0 = 1'717'000'000'123'456'789ull;

TEST(Base64, Rfc4648TestVectors) {
  // RFC 4648, section 10.
  const std::vector<std::pair<std::string, std::string>> vectors = {{"", ""},
                                                                    {"f", "Zg=="},
                                                                    {"fo", "Zm8="},
                                                                    {"foo", "Zm9v"},
                                                                    {"foob", "Zm9vYg=="},
                                                                    {"fooba", "Zm9vYmE="},
                                                                    {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, encoded] : vectors) {
    const std::vector<std::uint8_t> bytes(plain.begin(), plain.end());
    EXPECT_EQ(Base64Encode(bytes), encoded) << "'" << plain << "'";
  }
}

TEST(Base64, UsesTheStandardAlphabetForHighBytes) {
  // 0xFB 0xFF 0xBF: all 6-bit groups 62 or 63, the two symbols where base64 variants differ.
  EXPECT_EQ(Base64Encode(std::vector<std::uint8_t>{0xFB, 0xFF, 0xBF}), "+/+/");
  EXPECT_EQ(Base64Encode(std::vector<std::uint8_t>{0x00, 0x00, 0x00, 0xFF}), "AAAA/w==");
}

TEST(Foxglove, SchemasAreJsonSchemasNamedAsFoxgloveNamesThem) {
  const std::vector<std::pair<McapSchema, std::vector<std::string>>> schemas = {
      {FoxgloveCompressedImageSchema(), {"timestamp", "frame_id", "data", "format"}},
      {FoxgloveRawImageSchema(),
       {"timestamp", "frame_id", "width", "height", "encoding", "step", "data"}},
      {FoxglovePoseInFrameSchema(), {"timestamp", "frame_id", "pose"}}};
  for (const auto& [schema, fields] : schemas) {
    SCOPED_TRACE(schema.name);
    EXPECT_EQ(schema.encoding, "jsonschema");
    const auto j = nlohmann::json::parse(schema.data, nullptr, false);
    ASSERT_TRUE(j.is_object()) << schema.data;
    EXPECT_EQ(j["title"], schema.name);
    EXPECT_EQ(j["type"], "object");
    EXPECT_EQ(j["properties"].size(), fields.size());
    for (const auto& field : fields) EXPECT_TRUE(j["properties"].contains(field)) << field;
    EXPECT_EQ(j["properties"]["timestamp"]["properties"]["nsec"]["maximum"], 999999999);
    if (j["properties"].contains("data")) {
      EXPECT_EQ(j["properties"]["data"]["contentEncoding"], "base64");
    }
  }
  const auto pose =
      nlohmann::json::parse(FoxglovePoseInFrameSchema().data)["properties"]["pose"]["properties"];
  EXPECT_EQ(pose["orientation"]["properties"].size(), 4u);
  EXPECT_EQ(pose["position"]["title"], "foxglove.Vector3");
}

TEST(Foxglove, MessagesCarryTimestampBase64AndPose) {
  const std::vector<std::uint8_t> bytes = {'f', 'o', 'o', 'b'};
  const auto image = nlohmann::json::parse(CompressedImageJson(kT0, "cam_left", bytes, "png"));
  EXPECT_EQ(image["timestamp"]["sec"], 1'717'000'000u);
  EXPECT_EQ(image["timestamp"]["nsec"], 123'456'789u);
  EXPECT_EQ(image["frame_id"], "cam_left");
  EXPECT_EQ(image["data"], "Zm9vYg==");
  EXPECT_EQ(image["format"], "png");
  EXPECT_THROW(CompressedImageJson(kT0, "cam", bytes, "bmp"), std::invalid_argument);

  const std::vector<std::uint8_t> pixels(2 * 3 * 3, 7);  // 3 wide, 2 high, bgr8
  const auto raw = nlohmann::json::parse(RawImageJson(kT0, "cam", 3, 2, "bgr8", 9, pixels));
  EXPECT_EQ(raw["width"], 3);
  EXPECT_EQ(raw["height"], 2);
  EXPECT_EQ(raw["step"], 9);
  EXPECT_EQ(raw["encoding"], "bgr8");
  EXPECT_EQ(raw["data"], Base64Encode(pixels));
  EXPECT_THROW(RawImageJson(kT0, "cam", 3, 2, "bgr8", 8, pixels), std::invalid_argument);

  const Eigen::Quaterniond q_WB(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  const auto pose =
      nlohmann::json::parse(PoseInFrameJson(5, "world", Eigen::Vector3d(1, 2, 3), q_WB));
  EXPECT_EQ(pose["timestamp"]["sec"], 0);
  EXPECT_EQ(pose["timestamp"]["nsec"], 5);
  EXPECT_EQ(pose["pose"]["position"]["z"], 3.0);
  EXPECT_DOUBLE_EQ(pose["pose"]["orientation"]["z"].get<double>(), std::sin(0.15));
  EXPECT_DOUBLE_EQ(pose["pose"]["orientation"]["w"].get<double>(), std::cos(0.15));
  EXPECT_THROW(
      PoseInFrameJson(5, "world", Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond(2, 0, 0, 0)),
      std::invalid_argument);
  EXPECT_THROW(PoseInFrameJson(5, "world", Eigen::Vector3d(NAN, 2, 3), q_WB),
               std::invalid_argument);
}

TEST(McapWriter, EmptyFileIsWellFormed) {
  const std::string path = TempPath("empty.mcap");
  McapWriter::Options options;
  options.library = "test lib";
  McapWriter w(path, options);
  w.Close();
  const McapLayout layout = ParseMcapLayout(path);
  EXPECT_TRUE(layout.errors.empty()) << Join(layout.errors);
  EXPECT_EQ(layout.library, "test lib");
  EXPECT_EQ(layout.message_count, 0u);
  EXPECT_TRUE(layout.chunks.empty());
}

TEST(McapWriter, LayoutFollowsTheSpec) {
  const std::string path = TempPath("layout.mcap");
  McapWriter::Options options;
  options.profile = "qs-test";
  options.chunk_size_bytes = 300;
  McapWriter w(path, options);
  EXPECT_EQ(McapDefaultLibrary(), std::string("quadsight ") + QS_VERSION);
  const auto schema = w.AddSchema("qs.Text", "jsonschema", R"({"type":"object"})");
  const auto a = w.AddChannel(schema, "/a", "json", {{"k", "v"}});
  const auto b = w.AddChannel(0, "/b", "application/octet-stream");
  for (int k = 0; k < 40; ++k) {
    WriteText(w, k % 3 == 0 ? b : a, 1000 + 10 * static_cast<std::uint64_t>(k),
              R"({"k":)" + std::to_string(k) + "}");
  }
  w.Close();
  EXPECT_FALSE(fs::exists(path + ".partial"));

  const McapLayout layout = ParseMcapLayout(path);
  EXPECT_TRUE(layout.errors.empty()) << Join(layout.errors);
  EXPECT_EQ(layout.profile, "qs-test");
  EXPECT_EQ(layout.message_count, 40u);
  EXPECT_GT(layout.chunks.size(), 2u);
  EXPECT_EQ(layout.messages_per_channel.at(a), 26u);
  EXPECT_EQ(layout.messages_per_channel.at(b), 14u);
  EXPECT_NE(layout.data_end_crc, 0u);
  EXPECT_NE(layout.summary_crc, 0u);
  // Sequence numbers count per channel from 0.
  for (const auto& [channel, sequences] : layout.sequences) {
    for (std::size_t k = 0; k < sequences.size(); ++k)
      EXPECT_EQ(sequences[k], k) << "channel " << channel;
  }
  // The order of record kinds: Header, Schema, 2 Channels, chunks with their indexes, Data End,
  // then the summary groups.
  ASSERT_GT(layout.opcodes.size(), 6u);
  EXPECT_EQ(layout.opcodes[0], 0x01);
  EXPECT_EQ(layout.opcodes[1], 0x03);
  EXPECT_EQ(layout.opcodes[2], 0x04);
  EXPECT_EQ(layout.opcodes[3], 0x04);
  EXPECT_EQ(layout.opcodes[4], 0x06);
  EXPECT_EQ(layout.opcodes.back(), 0x02);
}

// The checker must be able to fail: a flipped byte in a chunk, a cut file, a wrong footer.
TEST(McapWriter, LayoutCheckerCatchesCorruption) {
  const std::string path = TempPath("corrupt.mcap");
  {
    McapWriter w(path);
    const auto c = w.AddChannel(0, "/x", "application/octet-stream");
    for (int k = 0; k < 10; ++k) WriteText(w, c, static_cast<std::uint64_t>(k), "payload");
  }
  const std::vector<std::uint8_t> good = ReadFileBytes(path);
  ASSERT_TRUE(ParseMcapLayout(good).errors.empty()) << Join(ParseMcapLayout(good).errors);

  // The last byte of the first message's payload, inside the first chunk.
  std::vector<std::uint8_t> flipped = good;
  const std::string payload = "payload";
  const auto at = std::search(flipped.begin(), flipped.end(), payload.begin(), payload.end());
  ASSERT_NE(at, flipped.end());
  *(at + 6) ^= 0x01;
  EXPECT_THAT(Join(ParseMcapLayout(flipped).errors), HasSubstr("Chunk CRC mismatch"));

  std::vector<std::uint8_t> cut(good.begin(), good.end() - 20);
  EXPECT_FALSE(ParseMcapLayout(cut).errors.empty());

  std::vector<std::uint8_t> footer = good;
  footer[footer.size() - 8 - 20] ^= 0x01;  // summary_start, low byte
  EXPECT_FALSE(ParseMcapLayout(footer).errors.empty());
}

TEST(McapWriter, ChunksCloseOnDurationEvenWhenSmall) {
  const std::string path = TempPath("duration.mcap");
  McapWriter::Options options;
  options.chunk_duration_ns = 500'000'000;
  McapWriter w(path, options);
  const auto c = w.AddChannel(0, "/tick", "application/octet-stream");
  for (int k = 0; k <= 300; ++k)
    WriteText(w, c, kT0 + static_cast<std::uint64_t>(k) * 10'000'000, "x");  // 3 s
  w.Close();
  const McapLayout layout = ParseMcapLayout(path);
  ASSERT_TRUE(layout.errors.empty()) << Join(layout.errors);
  EXPECT_GE(layout.chunks.size(), 6u);
  for (const auto& chunk : layout.chunks)
    EXPECT_LE(chunk.end_ns - chunk.start_ns, options.chunk_duration_ns);
}

TEST(McapWriter, ChunksCloseOnceTheyExceedTheSizeLimit) {
  const std::string path = TempPath("size.mcap");
  McapWriter::Options options;
  options.chunk_size_bytes = 10'000;
  options.chunk_duration_ns = 0;  // no time limit
  McapWriter w(path, options);
  const auto c = w.AddChannel(0, "/blob", "application/octet-stream");
  const std::vector<std::uint8_t> blob(3000, 0xAB);
  for (int k = 0; k < 20; ++k)
    w.Write(c, static_cast<std::uint64_t>(k), static_cast<std::uint64_t>(k), blob.data(),
            blob.size());
  w.Close();
  const McapLayout layout = ParseMcapLayout(path);
  ASSERT_TRUE(layout.errors.empty()) << Join(layout.errors);
  ASSERT_EQ(layout.chunks.size(), 5u);  // 4 messages (12,124 bytes of records) pass 10,000
  for (const auto& chunk : layout.chunks) EXPECT_EQ(chunk.messages_per_channel.at(c), 4u);
}

TEST(McapWriter, NoCrcWritesZeros) {
  const std::string path = TempPath("nocrc.mcap");
  McapWriter::Options options;
  options.crc = false;
  {
    McapWriter w(path, options);
    const auto c = w.AddChannel(0, "/x", "application/octet-stream");
    WriteText(w, c, 1, "x");
  }
  const McapLayout layout = ParseMcapLayout(path);
  EXPECT_TRUE(layout.errors.empty()) << Join(layout.errors);
  EXPECT_EQ(layout.first_chunk_crc, 0u);
  EXPECT_EQ(layout.data_end_crc, 0u);
  EXPECT_EQ(layout.summary_crc, 0u);
}

TEST(McapWriter, WritesToPartialUntilClosedAndClosesTwice) {
  const std::string path = TempPath("partial.mcap");
  fs::remove(path);
  McapWriter w(path);
  const auto c = w.AddChannel(0, "/x", "application/octet-stream");
  WriteText(w, c, 1, "x");
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::exists(path + ".partial"));
  w.Close();
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  const auto size = fs::file_size(path);
  EXPECT_NO_THROW(w.Close());
  EXPECT_EQ(fs::file_size(path), size);
  EXPECT_THROW(WriteText(w, c, 2, "x"), std::logic_error);
}

TEST(McapWriter, DestructorCloses) {
  const std::string path = TempPath("dtor.mcap");
  fs::remove(path);
  {
    McapWriter w(path);
    WriteText(w, w.AddChannel(0, "/x", "application/octet-stream"), 1, "x");
  }
  const McapLayout layout = ParseMcapLayout(path);
  EXPECT_TRUE(layout.errors.empty()) << Join(layout.errors);
  EXPECT_EQ(layout.message_count, 1u);
}

TEST(McapWriter, UnwritablePathThrowsNamingIt) {
  const std::string path = "/nonexistent_qs_dir/sub/out.mcap";
  try {
    McapWriter w(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST(McapWriter, CallerBugsThrowLogicError) {
  McapWriter w(TempPath("bugs.mcap"));
  EXPECT_THROW(w.AddChannel(3, "/x", "json"), std::logic_error);
  EXPECT_THROW(WriteText(w, 1, 0, "x"), std::logic_error);
  McapWriter::Options options;
  options.chunk_size_bytes = 0;
  EXPECT_THROW(McapWriter(TempPath("bad_options.mcap"), options), std::invalid_argument);
}

// The file Foxglove would open: four kinds of channel, messages a little out of order, many chunks;
// read back by @mcap/core, both through its index and linearly.
TEST(McapInterop, FoxgloveReaderReadsWhatWeWrite) {
  const std::string path = TempPath("interop.mcap");
  McapWriter::Options options;
  options.profile = "";
  options.chunk_size_bytes = 64 * 1024;
  options.chunk_duration_ns = 250'000'000;
  McapWriter w(path, options);

  const auto status_schema = w.AddSchema(
      "quadsight.Status", "jsonschema",
      R"({"type":"object","properties":{"height_m":{"type":"number"},"valid":{"type":"boolean"}}})");
  const McapSchema image_schema = FoxgloveCompressedImageSchema();
  const McapSchema pose_schema = FoxglovePoseInFrameSchema();
  const McapSchema raw_schema = FoxgloveRawImageSchema();
  const auto status = w.AddChannel(status_schema, "/quadsight/status", "json");
  const auto image =
      w.AddChannel(w.AddSchema(image_schema.name, image_schema.encoding, image_schema.data),
                   "/camera/left/compressed", "json", {{"camera", "left"}});
  const auto pose = w.AddChannel(
      w.AddSchema(pose_schema.name, pose_schema.encoding, pose_schema.data), "/quad/pose", "json");
  const auto raw = w.AddChannel(w.AddSchema(raw_schema.name, raw_schema.encoding, raw_schema.data),
                                "/camera/left/raw", "json");
  const auto binary =
      w.AddChannel(w.AddSchema("quadsight.Packet", "", ""), "/rig/packet", "quadsight.packet");

  // A real JPEG: a disk drawn by OpenCV.
  cv::Mat bgr(48, 64, CV_8UC3, cv::Scalar(40, 90, 160));
  cv::circle(bgr, {32, 24}, 12, cv::Scalar(0, 0, 255), cv::FILLED);
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg));
  ASSERT_GT(jpeg.size(), 100u);
  cv::Mat small;
  cv::resize(bgr, small, {8, 6});
  const std::vector<std::uint8_t> pixels(small.data, small.data + small.total() * small.elemSize());

  // 3 s at 50 Hz; within each 10-message window the order is shuffled (a few ms out of order).
  std::mt19937 rng(16);
  std::vector<std::uint64_t> times;
  for (int k = 0; k < 150; ++k) times.push_back(kT0 + static_cast<std::uint64_t>(k) * 20'000'000);
  for (std::size_t k = 0; k < times.size(); k += 10)
    std::shuffle(times.begin() + static_cast<long>(k), times.begin() + static_cast<long>(k + 10),
                 rng);
  std::map<std::uint16_t, int> written;
  int n = 0;
  for (const std::uint64_t t : times) {
    const std::string s = R"({"height_m":)" + std::to_string(0.5 + 0.001 * n) + R"(,"valid":true})";
    WriteText(w, status, t, s);
    ++written[status];
    if (n % 2 == 0) {
      WriteText(w, image, t, CompressedImageJson(t, "cam_left", jpeg, "jpeg"));
      ++written[image];
    }
    if (n % 3 == 0) {
      const Eigen::Quaterniond q_WB(Eigen::AngleAxisd(0.01 * n, Eigen::Vector3d::UnitZ()));
      WriteText(w, pose, t + 1,
                PoseInFrameJson(t + 1, "world", Eigen::Vector3d(0.1, 0.2, 0.5 + 0.001 * n), q_WB));
      ++written[pose];
    }
    if (n % 10 == 0) {
      WriteText(w, raw, t, RawImageJson(t, "cam_left", 8, 6, "bgr8", 24, pixels));
      ++written[raw];
    }
    const std::uint8_t packet[5] = {0x00, 0xFF, static_cast<std::uint8_t>(n), 0x7B,
                                    0x0A};  // not JSON
    w.Write(binary, t + 2, t, packet, sizeof packet);
    ++written[binary];
    ++n;
  }
  w.Close();

  const McapLayout layout = ParseMcapLayout(path);
  ASSERT_TRUE(layout.errors.empty()) << Join(layout.errors);
  EXPECT_GE(layout.chunks.size(), 10u);  // 3 s in chunks of at most 0.25 s

  const nlohmann::json check = RunMcapCheck(path);
  ASSERT_TRUE(check.contains("errors")) << check.dump(2);
  EXPECT_TRUE(check["errors"].empty()) << check.dump(2);
  EXPECT_EQ(check["exitCode"], 0) << check.dump(2);
  EXPECT_EQ(check["profile"], "");
  EXPECT_EQ(check["library"], McapDefaultLibrary());
  EXPECT_EQ(check["timeOrdered"], true);
  EXPECT_EQ(check["jsonValid"], true);
  EXPECT_EQ(check["chunkCount"], layout.chunks.size());
  int total = 0;
  for (const auto& [channel, count] : written) total += count;
  EXPECT_EQ(check["messageCount"], total);
  EXPECT_EQ(check["startTime"], std::to_string(kT0));
  EXPECT_EQ(check["endTime"], std::to_string(kT0 + 149 * 20'000'000ull + 2));

  struct Expected {
    std::uint16_t id;
    std::string topic, encoding, schema_name, schema_encoding;
  };
  const std::vector<Expected> expected = {
      {status, "/quadsight/status", "json", "quadsight.Status", "jsonschema"},
      {image, "/camera/left/compressed", "json", "foxglove.CompressedImage", "jsonschema"},
      {pose, "/quad/pose", "json", "foxglove.PoseInFrame", "jsonschema"},
      {raw, "/camera/left/raw", "json", "foxglove.RawImage", "jsonschema"},
      {binary, "/rig/packet", "quadsight.packet", "quadsight.Packet", ""}};
  ASSERT_EQ(check["channels"].size(), expected.size()) << check.dump(2);
  for (const auto& e : expected) {
    SCOPED_TRACE(e.topic);
    const auto it = std::find_if(check["channels"].begin(), check["channels"].end(),
                                 [&](const nlohmann::json& c) { return c["id"] == e.id; });
    ASSERT_NE(it, check["channels"].end());
    EXPECT_EQ((*it)["topic"], e.topic);
    EXPECT_EQ((*it)["messageEncoding"], e.encoding);
    EXPECT_EQ((*it)["schemaName"], e.schema_name);
    EXPECT_EQ((*it)["schemaEncoding"], e.schema_encoding);
    EXPECT_EQ((*it)["count"], written[e.id]);
  }
}

TEST(McapInterop, FoxgloveReaderReadsAnEmptyFileAndOneWithoutCrcs) {
  const std::string empty = TempPath("interop_empty.mcap");
  McapWriter(empty).Close();
  const nlohmann::json a = RunMcapCheck(empty);
  EXPECT_TRUE(a["errors"].empty()) << a.dump(2);
  EXPECT_EQ(a["messageCount"], 0);

  const std::string nocrc = TempPath("interop_nocrc.mcap");
  {
    McapWriter::Options options;
    options.crc = false;
    McapWriter w(nocrc, options);
    const auto c = w.AddChannel(0, "/x", "json");
    WriteText(w, c, 2, "[1]");
    WriteText(w, c, 1, "{}");
  }
  const nlohmann::json b = RunMcapCheck(nocrc);
  EXPECT_TRUE(b["errors"].empty()) << b.dump(2);
  EXPECT_EQ(b["messageCount"], 2);
  EXPECT_EQ(b["startTime"], "1");
  EXPECT_EQ(b["endTime"], "2");
  EXPECT_EQ(b["timeOrdered"], true);
}

// The Node check itself must be able to fail: a file with a broken chunk CRC.
TEST(McapInterop, FoxgloveReaderRejectsACorruptChunk) {
  const std::string path = TempPath("interop_corrupt.mcap");
  {
    McapWriter w(path);
    const auto c = w.AddChannel(0, "/x", "json");
    for (int k = 0; k < 5; ++k)
      WriteText(w, c, static_cast<std::uint64_t>(k), R"({"value":12345})");
  }
  std::vector<std::uint8_t> bytes = ReadFileBytes(path);
  const std::string needle = "12345";
  const auto at = std::search(bytes.begin(), bytes.end(), needle.begin(), needle.end());
  ASSERT_NE(at, bytes.end());
  *at = '9';  // still JSON; only the CRC can tell
  const std::string corrupt = TempPath("interop_corrupt_flipped.mcap");
  {
    std::ofstream out(corrupt, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  const nlohmann::json check = RunMcapCheck(corrupt);
  EXPECT_NE(check["exitCode"], 0) << check.dump(2);
  EXPECT_THAT(check["errors"].dump(), HasSubstr("CRC")) << check.dump(2);
}

}  // namespace
}  // namespace qs
