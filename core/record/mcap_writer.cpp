#include "core/record/mcap_writer.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace qs {
namespace {

// Record opcodes (MCAP spec, "Records").
constexpr std::uint8_t kOpHeader = 0x01;
constexpr std::uint8_t kOpFooter = 0x02;
constexpr std::uint8_t kOpSchema = 0x03;
constexpr std::uint8_t kOpChannel = 0x04;
constexpr std::uint8_t kOpMessage = 0x05;
constexpr std::uint8_t kOpChunk = 0x06;
constexpr std::uint8_t kOpMessageIndex = 0x07;
constexpr std::uint8_t kOpChunkIndex = 0x08;
constexpr std::uint8_t kOpStatistics = 0x0B;
constexpr std::uint8_t kOpSummaryOffset = 0x0E;
constexpr std::uint8_t kOpDataEnd = 0x0F;

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

// Appends little-endian fields to a byte buffer, whatever the host's byte order.
class Bytes {
 public:
  explicit Bytes(std::vector<std::uint8_t>* out) : out_(out) {}
  void U8(std::uint8_t v) { out_->push_back(v); }
  void U16(std::uint16_t v) { Le(v, 2); }
  void U32(std::uint32_t v) { Le(v, 4); }
  void U64(std::uint64_t v) { Le(v, 8); }
  void Raw(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    out_->insert(out_->end(), p, p + size);
  }
  // A u32 length prefix: strings, maps and arrays.
  void Length32(std::size_t size) {
    if (size > std::numeric_limits<std::uint32_t>::max()) {
      throw std::logic_error("McapWriter: a string, map or array longer than 4 GiB");
    }
    U32(static_cast<std::uint32_t>(size));
  }
  void String(const std::string& s) {
    Length32(s.size());
    Raw(s.data(), s.size());
  }

 private:
  void Le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_->push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t>* out_;
};

// opcode, u64 content length, content.
std::vector<std::uint8_t> Record(std::uint8_t opcode, const std::vector<std::uint8_t>& content) {
  std::vector<std::uint8_t> record;
  record.reserve(9 + content.size());
  Bytes b(&record);
  b.U8(opcode);
  b.U64(content.size());
  b.Raw(content.data(), content.size());
  return record;
}

// zlib's crc32 takes a uInt length; feed it in pieces so any size_t works.
std::uint32_t Crc32Update(std::uint32_t crc, const std::uint8_t* data, std::size_t size) {
  uLong c = crc;
  while (size > 0) {
    const auto n = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    c = crc32(c, data, n);
    data += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(c);
}

}  // namespace

std::string McapDefaultLibrary() {
  return std::string("quadsight ") + QS_VERSION;
}

void McapWriterOptions::Validate() const {
  if (chunk_size_bytes == 0)
    throw std::invalid_argument("McapWriterOptions: chunk_size_bytes must be > 0");
}

McapWriter::McapWriter(const std::string& path, Options options)
    : path_(path), partial_path_(path + ".partial"), options_(std::move(options)) {
  options_.Validate();
  file_ = std::fopen(partial_path_.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("McapWriter: cannot create " + partial_path_ + " (for " + path_ +
                             "): " + std::strerror(errno));
  }
  try {
    Put(kMagic, sizeof kMagic);
    std::vector<std::uint8_t> header;
    Bytes b(&header);
    b.String(options_.profile);
    b.String(options_.library);
    Put(Record(kOpHeader, header));
  } catch (...) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove(partial_path_.c_str());
    throw;
  }
}

McapWriter::~McapWriter() {
  try {
    Close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw; the .partial stays
  }
}

std::uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  if (closed_) throw std::logic_error("McapWriter::AddSchema after Close (" + path_ + ")");
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::logic_error("McapWriter::AddSchema: more than 65535 schemas");
  }
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  std::vector<std::uint8_t> content;
  Bytes b(&content);
  b.U16(id);
  b.String(name);
  b.String(encoding);
  b.String(data);  // uint32 length-prefixed bytes: the same layout as a string
  schemas_.push_back(Record(kOpSchema, content));
  // In the data section, ahead of any chunk that can hold a message of a channel using it.
  Put(schemas_.back());
  return id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     std::map<std::string, std::string> metadata) {
  if (closed_) throw std::logic_error("McapWriter::AddChannel after Close (" + path_ + ")");
  if (schema_id > schemas_.size()) {
    throw std::logic_error("McapWriter::AddChannel(" + topic + "): unknown schema id " +
                           std::to_string(schema_id));
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::logic_error("McapWriter::AddChannel: more than 65535 channels");
  }
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  std::vector<std::uint8_t> map;
  Bytes m(&map);
  for (const auto& [key, value] : metadata) {
    m.String(key);
    m.String(value);
  }
  std::vector<std::uint8_t> content;
  Bytes b(&content);
  b.U16(id);
  b.U16(schema_id);
  b.String(topic);
  b.String(message_encoding);
  b.Length32(map.size());
  b.Raw(map.data(), map.size());
  Channel channel;
  channel.record = Record(kOpChannel, content);
  channels_.push_back(std::move(channel));
  Put(channels_.back().record);
  return id;
}

void McapWriter::Write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, const void* data, std::size_t size) {
  if (closed_) throw std::logic_error("McapWriter::Write after Close (" + path_ + ")");
  if (channel_id == 0 || channel_id > channels_.size()) {
    throw std::logic_error("McapWriter::Write: unknown channel id " + std::to_string(channel_id));
  }
  if (size > 0 && data == nullptr) throw std::logic_error("McapWriter::Write: null data");

  // Close the chunk before this message would stretch it past the duration limit, so that no
  // chunk spans more than chunk_duration_ns (out-of-order messages widen it on either side).
  if (!chunk_records_.empty() && options_.chunk_duration_ns > 0) {
    const std::uint64_t lo = std::min(chunk_start_ns_, log_time_ns);
    const std::uint64_t hi = std::max(chunk_end_ns_, log_time_ns);
    if (hi - lo > options_.chunk_duration_ns) FlushChunk();
  }

  Channel& channel = channels_[channel_id - 1];
  const std::uint64_t offset_in_chunk = chunk_records_.size();
  Bytes b(&chunk_records_);
  b.U8(kOpMessage);
  b.U64(2 + 4 + 8 + 8 + static_cast<std::uint64_t>(size));
  b.U16(channel_id);
  b.U32(channel.next_sequence++);
  b.U64(log_time_ns);
  b.U64(publish_time_ns);
  b.Raw(data, size);

  if (offset_in_chunk == 0) {
    chunk_start_ns_ = chunk_end_ns_ = log_time_ns;
  } else {
    chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
    chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  }
  chunk_message_index_[channel_id].emplace_back(log_time_ns, offset_in_chunk);

  if (message_count_ == 0) {
    start_time_ns_ = end_time_ns_ = log_time_ns;
  } else {
    start_time_ns_ = std::min(start_time_ns_, log_time_ns);
    end_time_ns_ = std::max(end_time_ns_, log_time_ns);
  }
  ++message_count_;
  ++channel.message_count;

  if (chunk_records_.size() > options_.chunk_size_bytes) FlushChunk();
}

void McapWriter::FlushChunk() {
  if (chunk_records_.empty()) return;
  ChunkIndex index;
  index.start_time_ns = chunk_start_ns_;
  index.end_time_ns = chunk_end_ns_;
  index.chunk_offset = offset_;
  index.records_size = chunk_records_.size();

  const std::uint32_t records_crc =
      options_.crc ? Crc32Update(0, chunk_records_.data(), chunk_records_.size()) : 0;
  std::vector<std::uint8_t> prefix;  // the chunk record up to its records' bytes
  Bytes b(&prefix);
  const std::string compression;  // "": none
  const std::uint64_t content_length =
      8 + 8 + 8 + 4 + (4 + compression.size()) + 8 + chunk_records_.size();
  b.U8(kOpChunk);
  b.U64(content_length);
  b.U64(chunk_start_ns_);
  b.U64(chunk_end_ns_);
  b.U64(chunk_records_.size());
  b.U32(records_crc);
  b.String(compression);
  b.U64(chunk_records_.size());
  Put(prefix);
  Put(chunk_records_);
  index.chunk_length = offset_ - index.chunk_offset;

  const std::uint64_t message_index_start = offset_;
  for (auto& [channel_id, entries] : chunk_message_index_) {
    // Sorted by log time (then offset), so a reader can binary-search without sorting first.
    std::sort(entries.begin(), entries.end());
    std::vector<std::uint8_t> content;
    Bytes m(&content);
    m.U16(channel_id);
    m.Length32(entries.size() * 16);
    for (const auto& [log_time_ns, offset] : entries) {
      m.U64(log_time_ns);
      m.U64(offset);
    }
    index.message_index_offsets.emplace_back(channel_id, offset_);
    Put(Record(kOpMessageIndex, content));
  }
  index.message_index_length = offset_ - message_index_start;
  chunk_indexes_.push_back(std::move(index));

  chunk_records_.clear();  // keeps its capacity: the next chunk reuses the buffer
  chunk_message_index_.clear();
}

void McapWriter::Close() {
  if (closed_) return;
  closed_ = true;
  try {
    Finish();
  } catch (...) {
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

void McapWriter::Finish() {
  FlushChunk();
  chunk_records_ = {};  // release the buffer

  {  // Data End: the CRC of every byte before it.
    std::vector<std::uint8_t> content;
    Bytes(&content).U32(options_.crc ? crc_ : 0);
    Put(Record(kOpDataEnd, content));
  }

  // Summary: groups of records with one opcode each, then one Summary Offset per group.
  crc_ = 0;
  const std::uint64_t summary_start = offset_;
  struct Group {
    std::uint8_t opcode;
    std::uint64_t start;
    std::uint64_t length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t opcode, auto&& write_records) {
    const std::uint64_t start = offset_;
    write_records();
    if (offset_ > start) groups.push_back({opcode, start, offset_ - start});
  };
  group(kOpSchema, [&] {
    for (const auto& schema : schemas_) Put(schema);
  });
  group(kOpChannel, [&] {
    for (const auto& channel : channels_) Put(channel.record);
  });
  group(kOpStatistics, [&] {
    std::vector<std::uint8_t> content;
    Bytes b(&content);
    b.U64(message_count_);
    b.U16(static_cast<std::uint16_t>(schemas_.size()));
    b.U32(static_cast<std::uint32_t>(channels_.size()));
    b.U32(0);  // attachments
    b.U32(0);  // metadata
    b.U32(static_cast<std::uint32_t>(chunk_indexes_.size()));
    b.U64(start_time_ns_);
    b.U64(end_time_ns_);
    b.Length32(channels_.size() * (2 + 8));
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      b.U16(static_cast<std::uint16_t>(i + 1));
      b.U64(channels_[i].message_count);
    }
    Put(Record(kOpStatistics, content));
  });
  group(kOpChunkIndex, [&] {
    for (const auto& index : chunk_indexes_) {
      std::vector<std::uint8_t> content;
      Bytes b(&content);
      b.U64(index.start_time_ns);
      b.U64(index.end_time_ns);
      b.U64(index.chunk_offset);
      b.U64(index.chunk_length);
      b.Length32(index.message_index_offsets.size() * (2 + 8));
      for (const auto& [channel_id, offset] : index.message_index_offsets) {
        b.U16(channel_id);
        b.U64(offset);
      }
      b.U64(index.message_index_length);
      b.String("");               // compression
      b.U64(index.records_size);  // compressed size
      b.U64(index.records_size);  // uncompressed size
      Put(Record(kOpChunkIndex, content));
    }
  });

  const std::uint64_t summary_offset_start = offset_;
  for (const auto& g : groups) {
    std::vector<std::uint8_t> content;
    Bytes b(&content);
    b.U8(g.opcode);
    b.U64(g.start);
    b.U64(g.length);
    Put(Record(kOpSummaryOffset, content));
  }

  // Footer: the summary CRC runs from summary_start through the footer's summary_offset_start.
  std::vector<std::uint8_t> footer;
  Bytes f(&footer);
  f.U8(kOpFooter);
  f.U64(8 + 8 + 4);
  f.U64(summary_start);
  f.U64(summary_offset_start);
  const std::uint32_t summary_crc = Crc32Update(crc_, footer.data(), footer.size());
  f.U32(options_.crc ? summary_crc : 0);
  Put(footer);
  Put(kMagic, sizeof kMagic);

  if (std::fflush(file_) != 0) Fail("cannot write");
  std::FILE* file = file_;
  file_ = nullptr;
  if (std::fclose(file) != 0) Fail("cannot close");
  if (std::rename(partial_path_.c_str(), path_.c_str()) != 0) {
    throw std::runtime_error("McapWriter: cannot rename " + partial_path_ + " to " + path_ + ": " +
                             std::strerror(errno));
  }
}

void McapWriter::Put(const std::vector<std::uint8_t>& bytes) {
  Put(bytes.data(), bytes.size());
}

void McapWriter::Put(const std::uint8_t* bytes, std::size_t size) {
  if (size == 0) return;
  if (std::fwrite(bytes, 1, size, file_) != size) Fail("cannot write");
  if (options_.crc) crc_ = Crc32Update(crc_, bytes, size);
  offset_ += size;
}

void McapWriter::Fail(const std::string& what) const {
  throw std::runtime_error("McapWriter: " + what + " " + partial_path_ + " (for " + path_ +
                           "): " + std::strerror(errno));
}

}  // namespace qs
