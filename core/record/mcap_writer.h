// MCAP writer (issue 16): the container Foxglove opens, written without the mcap library.
//
// The file is indexed the way Foxglove's readers expect (foxglove/mcap, website/docs/spec):
//   magic, Header, data section (Schema and Channel records as they are added, then Chunks, each
//   followed by one Message Index record per channel in it, then Data End), summary section
//   (Schemas, Channels, Statistics, Chunk Indexes, grouped by opcode), one Summary Offset record
//   per group, Footer, magic. Chunks are uncompressed (compression ""); all integers little-endian.
//
// Inputs: schemas and channels, then messages with log and publish times in nanoseconds on the
// caller's epoch (any order; chunk and file time ranges are computed from what was written).
// Output: the file at `path`. Until Close() succeeds it is `path + ".partial"`, so a crash never
// leaves a half-written file under the final name (a reader can still recover the .partial
// linearly: everything before the last complete chunk is valid).
//
// Memory: only the chunk being filled is buffered (about chunk_size_bytes plus its message index);
// the summary keeps one small record per schema, channel and chunk.
//
// Throws std::runtime_error naming the file when it cannot be created, written or renamed;
// std::invalid_argument for bad Options (the field named); std::logic_error for a caller's bug
// (an unknown schema or channel id, writing after Close, more than 65535 schemas or channels).
// Not thread-safe: one writer, one thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace qs {

// "quadsight <version>", the default library string of the MCAP Header.
std::string McapDefaultLibrary();

// The writer's options (McapWriter::Options), a namespace-scope struct so that it can be a
// defaulted constructor argument.
struct McapWriterOptions {
  std::string profile;                         // Header profile; "" is none
  std::string library = McapDefaultLibrary();  // Header library
  std::uint64_t chunk_size_bytes = 1u << 20;  // a chunk closes once its records exceed this [bytes]
  // A chunk also closes before a message would make it span more than this [ns] (0: no limit).
  // Foxglove loads a whole chunk to show one message, so short chunks make scrubbing quick.
  std::uint64_t chunk_duration_ns = 500'000'000;
  bool crc = true;  // chunk, data section and summary CRC32s; false writes 0 ("not computed")

  void Validate() const;  // throws std::invalid_argument naming the field
};

class McapWriter {
 public:
  using Options = McapWriterOptions;

  // Creates `path + ".partial"` and writes the magic and Header.
  explicit McapWriter(const std::string& path, Options options = {});
  // Closes the file if Close() was not called; never throws (an error then leaves the .partial).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Returns the new schema's id (1, 2, ...). encoding "" means no schema; then data should be
  // empty. data is the schema text or bytes, e.g. a JSON schema with encoding "jsonschema".
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);

  // Returns the new channel's id (1, 2, ...). schema_id 0 is "no schema", else one AddSchema gave.
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           std::map<std::string, std::string> metadata = {});

  // One message; its sequence number is the count of messages written on the channel before it.
  void Write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             const void* data, std::size_t size);

  // Flushes the last chunk, writes Data End, summary and footer, and renames the .partial onto the
  // path. Idempotent: a second call does nothing (also after a failed first call).
  void Close();

  const std::string& path() const { return path_; }
  std::uint64_t message_count() const { return message_count_; }
  std::uint32_t chunk_count() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct Channel {
    std::vector<std::uint8_t> record;  // the whole Channel record, as written in the data section
    std::uint32_t next_sequence = 0;
    std::uint64_t message_count = 0;
  };
  struct ChunkIndex {
    std::uint64_t start_time_ns = 0;
    std::uint64_t end_time_ns = 0;
    std::uint64_t chunk_offset = 0;
    std::uint64_t chunk_length = 0;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
    std::uint64_t message_index_length = 0;
    std::uint64_t records_size = 0;
  };

  void Put(const std::vector<std::uint8_t>& bytes);
  void Put(const std::uint8_t* bytes, std::size_t size);
  void FlushChunk();
  void Finish();
  [[noreturn]] void Fail(const std::string& what) const;

  std::string path_;
  std::string partial_path_;
  Options options_;
  std::FILE* file_ = nullptr;
  bool closed_ = false;
  std::uint64_t offset_ = 0;  // bytes written so far
  std::uint32_t crc_ = 0;     // running CRC32 of the section being written (data, then summary)

  std::vector<std::vector<std::uint8_t>> schemas_;  // whole Schema records; schema id = index + 1
  std::vector<Channel> channels_;                   // channel id = index + 1

  // The chunk being filled.
  std::vector<std::uint8_t> chunk_records_;
  std::uint64_t chunk_start_ns_ = 0;
  std::uint64_t chunk_end_ns_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>>
      chunk_message_index_;

  std::vector<ChunkIndex> chunk_indexes_;
  std::uint64_t message_count_ = 0;
  std::uint64_t start_time_ns_ = 0;
  std::uint64_t end_time_ns_ = 0;
};

}  // namespace qs
