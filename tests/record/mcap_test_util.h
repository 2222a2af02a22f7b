// A structural MCAP checker for the tests, written from the spec (foxglove/mcap,
// website/docs/spec/index.md) and independent of core/record/mcap_writer.cpp: it walks every
// record of a file and reports each way the file breaks the spec's layout, as text in
// McapLayout::errors (empty when the file is sound). It checks the magic at both ends, that each
// record fits and has an opcode allowed where it stands, chunk CRCs and time ranges, the Message
// Index records after each chunk, the Data End CRC, the summary groups against the Summary Offset
// records, the Chunk Index and Statistics records against the data section, and the footer's
// offsets and CRC. Compressed chunks are reported as errors (the writer writes none).
#pragma once

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

namespace qs::mcap_test {

struct McapChunkInfo {
  std::uint64_t offset = 0;
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint64_t records_size = 0;
  std::map<std::uint16_t, std::uint64_t> messages_per_channel;
};

struct McapLayout {
  std::vector<std::string> errors;
  std::string profile;
  std::string library;
  std::vector<std::uint8_t> opcodes;  // top-level records in file order
  std::vector<McapChunkInfo> chunks;
  std::map<std::uint16_t, std::uint64_t> messages_per_channel;    // found in chunks
  std::map<std::uint16_t, std::vector<std::uint32_t>> sequences;  // per channel, in file order
  std::uint64_t message_count = 0;
  std::uint32_t data_end_crc = 0;
  std::uint32_t summary_crc = 0;
  std::uint32_t first_chunk_crc = 0;
};

inline std::vector<std::uint8_t> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

namespace detail {

inline std::uint32_t Crc(const std::uint8_t* p, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(0, p, static_cast<uInt>(n)));
}

// Little-endian reads from [pos, end); a read past the end sets `bad` and returns zeros.
class Cursor {
 public:
  Cursor(const std::vector<std::uint8_t>& b, std::uint64_t pos, std::uint64_t end)
      : b_(b), pos_(pos), end_(end) {}
  std::uint64_t Le(int n) {
    if (!Has(static_cast<std::uint64_t>(n))) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= std::uint64_t{b_[pos_ + static_cast<std::uint64_t>(i)]} << (8 * i);
    pos_ += static_cast<std::uint64_t>(n);
    return v;
  }
  std::uint8_t U8() { return static_cast<std::uint8_t>(Le(1)); }
  std::uint16_t U16() { return static_cast<std::uint16_t>(Le(2)); }
  std::uint32_t U32() { return static_cast<std::uint32_t>(Le(4)); }
  std::uint64_t U64() { return Le(8); }
  std::string String() {
    const std::uint32_t n = U32();
    if (!Has(n)) return {};
    std::string s(b_.begin() + static_cast<std::ptrdiff_t>(pos_),
                  b_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += n;
    return s;
  }
  bool Has(std::uint64_t n) {
    if (pos_ + n > end_ || pos_ + n < pos_) {
      bad = true;
      return false;
    }
    return true;
  }
  void Skip(std::uint64_t n) {
    if (Has(n)) pos_ += n;
  }
  std::uint64_t pos() const { return pos_; }
  std::uint64_t end() const { return end_; }
  bool bad = false;

 private:
  const std::vector<std::uint8_t>& b_;
  std::uint64_t pos_;
  std::uint64_t end_;
};

struct Rec {
  std::uint8_t opcode;
  std::uint64_t offset;   // of the opcode
  std::uint64_t content;  // offset of the content
  std::uint64_t length;   // content length
  std::uint64_t total() const { return 9 + length; }
};

}  // namespace detail

inline McapLayout ParseMcapLayout(const std::vector<std::uint8_t>& f) {
  using detail::Cursor;
  using detail::Rec;
  McapLayout out;
  auto err = [&](const std::string& e) { out.errors.push_back(e); };
  static const std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
  constexpr std::uint64_t kFooterTotal = 9 + 20;
  if (f.size() < 8 + 9 + kFooterTotal + 8) {
    err("file too short: " + std::to_string(f.size()) + " bytes");
    return out;
  }
  if (!std::equal(kMagic, kMagic + 8, f.begin())) err("bad leading magic");
  if (!std::equal(kMagic, kMagic + 8, f.end() - 8)) err("bad trailing magic");

  // Every top-level record between the magics.
  std::vector<Rec> recs;
  {
    Cursor c(f, 8, f.size() - 8);
    while (c.pos() < c.end()) {
      const std::uint64_t at = c.pos();
      const std::uint8_t op = c.U8();
      const std::uint64_t len = c.U64();
      if (c.bad || !c.Has(len)) {
        err("record at " + std::to_string(at) + " runs past the end of the file");
        return out;
      }
      recs.push_back({op, at, c.pos(), len});
      out.opcodes.push_back(op);
      c.Skip(len);
    }
  }
  if (recs.empty() || recs.front().opcode != 0x01) {
    err("first record is not a Header");
    return out;
  }
  if (recs.back().opcode != 0x02 || recs.back().length != 20 ||
      recs.back().offset != f.size() - 8 - kFooterTotal) {
    err("last record is not a 20-byte Footer before the trailing magic");
    return out;
  }
  {
    Cursor h(f, recs[0].content, recs[0].content + recs[0].length);
    out.profile = h.String();
    out.library = h.String();
    if (h.bad || h.pos() != h.end()) err("Header fields do not fill its length");
  }

  // Data section up to Data End.
  std::size_t i = 1;
  std::set<std::uint16_t> schemas{0};
  std::map<std::uint16_t, std::vector<std::uint8_t>> channel_records;  // id -> the record's content
  std::map<std::uint64_t, McapChunkInfo> chunk_at;                     // chunk offset -> info
  std::map<std::uint64_t, Rec> message_index_at;                       // offset -> record
  std::uint64_t first_message_ns = UINT64_MAX, last_message_ns = 0;
  const std::set<std::uint8_t> data_ops{0x03, 0x04, 0x05, 0x06, 0x07, 0x09, 0x0C};
  auto content_of = [&](const Rec& r) {
    return std::vector<std::uint8_t>(f.begin() + static_cast<std::ptrdiff_t>(r.content),
                                     f.begin() + static_cast<std::ptrdiff_t>(r.content + r.length));
  };
  for (; i < recs.size() && recs[i].opcode != 0x0F; ++i) {
    const Rec& r = recs[i];
    const std::string where = " at " + std::to_string(r.offset);
    if (!data_ops.count(r.opcode)) {
      err("opcode " + std::to_string(r.opcode) + " not allowed in the data section" + where);
      continue;
    }
    Cursor c(f, r.content, r.content + r.length);
    if (r.opcode == 0x03) {
      schemas.insert(c.U16());
    } else if (r.opcode == 0x04) {
      const std::uint16_t id = c.U16();
      if (!schemas.count(c.U16())) err("Channel names an unknown schema" + where);
      channel_records[id] = content_of(r);
    } else if (r.opcode == 0x05) {
      err("Message outside a chunk in an indexed file" + where);
    } else if (r.opcode == 0x06) {
      McapChunkInfo chunk;
      chunk.offset = r.offset;
      chunk.start_ns = c.U64();
      chunk.end_ns = c.U64();
      const std::uint64_t uncompressed_size = c.U64();
      const std::uint32_t crc = c.U32();
      const std::string compression = c.String();
      const std::uint64_t records_size = c.U64();
      chunk.records_size = records_size;
      if (c.bad || !c.Has(records_size) || c.pos() + records_size != c.end()) {
        err("Chunk fields do not fill its length" + where);
        continue;
      }
      if (!compression.empty()) err("Chunk compression '" + compression + "'" + where);
      if (records_size != uncompressed_size) err("Chunk sizes differ" + where);
      if (out.chunks.empty()) out.first_chunk_crc = crc;
      if (crc != 0 && crc != detail::Crc(f.data() + c.pos(), records_size))
        err("Chunk CRC mismatch" + where);
      // The records inside; message offsets for the Message Index check that follows.
      std::map<std::uint16_t, std::set<std::pair<std::uint64_t, std::uint64_t>>> index;
      std::uint64_t lo = UINT64_MAX, hi = 0;
      const std::uint64_t base = c.pos();
      Cursor in(f, base, base + records_size);
      while (in.pos() < in.end()) {
        const std::uint64_t at = in.pos() - base;
        const std::uint8_t op = in.U8();
        const std::uint64_t len = in.U64();
        if (in.bad || !in.Has(len)) {
          err("record in chunk runs past the chunk" + where);
          break;
        }
        Cursor m(f, in.pos(), in.pos() + len);
        if (op == 0x05) {
          const std::uint16_t channel = m.U16();
          const std::uint32_t sequence = m.U32();
          const std::uint64_t t = m.U64();
          m.U64();
          if (m.bad) err("Message too short" + where);
          if (!channel_records.count(channel)) err("Message on a channel not yet recorded" + where);
          index[channel].insert({t, at});
          lo = std::min(lo, t);
          hi = std::max(hi, t);
          ++chunk.messages_per_channel[channel];
          ++out.messages_per_channel[channel];
          out.sequences[channel].push_back(sequence);
          ++out.message_count;
        } else if (op == 0x04) {
          channel_records[m.U16()] = {};
        } else if (op != 0x03) {
          err("opcode " + std::to_string(op) + " inside a chunk" + where);
        }
        in.Skip(len);
      }
      if (chunk.messages_per_channel.empty()) {
        if (chunk.start_ns != 0 || chunk.end_ns != 0) err("empty Chunk with nonzero times" + where);
      } else if (chunk.start_ns != lo || chunk.end_ns != hi) {
        err("Chunk times [" + std::to_string(chunk.start_ns) + ", " + std::to_string(chunk.end_ns) +
            "] but its messages span [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" +
            where);
      }
      first_message_ns = std::min(first_message_ns, lo);
      last_message_ns = std::max(last_message_ns, hi);
      // Exactly one Message Index per channel in the chunk, right after it.
      std::set<std::uint16_t> indexed;
      while (i + 1 < recs.size() && recs[i + 1].opcode == 0x07) {
        ++i;
        const Rec& mi = recs[i];
        message_index_at[mi.offset] = mi;
        Cursor x(f, mi.content, mi.content + mi.length);
        const std::uint16_t channel = x.U16();
        const std::uint32_t bytes = x.U32();
        if (x.bad || bytes % 16 != 0 || x.pos() + bytes != x.end()) {
          err("Message Index fields do not fill its length at " + std::to_string(mi.offset));
          continue;
        }
        std::set<std::pair<std::uint64_t, std::uint64_t>> entries;
        for (std::uint32_t k = 0; k < bytes / 16; ++k) {
          const std::uint64_t t = x.U64();
          entries.insert({t, x.U64()});
        }
        if (!indexed.insert(channel).second)
          err("two Message Index records for one channel" + where);
        if (entries != index[channel])
          err("Message Index for channel " + std::to_string(channel) +
              " does not list its messages" + where);
      }
      for (const auto& [channel, entries] : index) {
        if (!indexed.count(channel))
          err("no Message Index for channel " + std::to_string(channel) + where);
      }
      chunk_at[chunk.offset] = chunk;
      out.chunks.push_back(chunk);
    } else if (r.opcode == 0x07) {
      err("Message Index not right after a chunk" + where);
    }
  }
  if (i >= recs.size()) {
    err("no Data End record");
    return out;
  }
  const Rec& data_end = recs[i];
  {
    Cursor c(f, data_end.content, data_end.content + data_end.length);
    out.data_end_crc = c.U32();
    if (c.bad || data_end.length != 4) err("Data End is not 4 bytes");
    if (out.data_end_crc != 0 && out.data_end_crc != detail::Crc(f.data(), data_end.offset)) {
      err("Data End CRC mismatch");
    }
  }

  // Footer.
  const Rec& footer = recs.back();
  Cursor fc(f, footer.content, footer.content + footer.length);
  const std::uint64_t summary_start = fc.U64();
  const std::uint64_t summary_offset_start = fc.U64();
  out.summary_crc = fc.U32();
  const std::uint64_t after_data_end = data_end.offset + data_end.total();
  if (summary_start != (after_data_end == footer.offset ? 0 : after_data_end)) {
    err("footer summary_start " + std::to_string(summary_start) + ", summary begins at " +
        std::to_string(after_data_end));
  }
  if (out.summary_crc != 0 && summary_start != 0 &&
      out.summary_crc !=
          detail::Crc(f.data() + summary_start, footer.content + 16 - summary_start)) {
    err("summary CRC mismatch");
  }

  // Summary records, grouped by opcode, then Summary Offset records naming each group.
  std::size_t j = i + 1;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>>
      groups;  // opcode -> (start, length)
  const std::set<std::uint8_t> summary_ops{0x03, 0x04, 0x08, 0x0A, 0x0B, 0x0D};
  std::uint64_t chunk_index_count = 0;
  for (; j + 1 < recs.size() && recs[j].opcode != 0x0E; ++j) {
    const Rec& r = recs[j];
    const std::string where = " at " + std::to_string(r.offset);
    if (!summary_ops.count(r.opcode))
      err("opcode " + std::to_string(r.opcode) + " in the summary" + where);
    if (groups.count(r.opcode) && groups[r.opcode].first + groups[r.opcode].second != r.offset) {
      err("summary records of opcode " + std::to_string(r.opcode) + " are not grouped" + where);
    }
    if (!groups.count(r.opcode)) groups[r.opcode] = {r.offset, 0};
    groups[r.opcode].second += r.total();
    Cursor c(f, r.content, r.content + r.length);
    if (r.opcode == 0x04) {
      const std::uint16_t id = c.U16();
      if (!channel_records.count(id))
        err("summary Channel not in the data section" + where);
      else if (!channel_records[id].empty() && channel_records[id] != content_of(r)) {
        err("summary Channel differs from the data section's" + where);
      }
    } else if (r.opcode == 0x08) {
      ++chunk_index_count;
      const std::uint64_t start = c.U64(), end = c.U64(), offset = c.U64(), length = c.U64();
      const std::uint32_t map_bytes = c.U32();
      std::map<std::uint16_t, std::uint64_t> mi;
      for (std::uint32_t k = 0; k < map_bytes / 10 && !c.bad; ++k) {
        const std::uint16_t channel = c.U16();
        mi[channel] = c.U64();
      }
      const std::uint64_t mi_length = c.U64();
      const std::string compression = c.String();
      const std::uint64_t compressed = c.U64(), uncompressed = c.U64();
      if (c.bad || c.pos() != c.end()) err("Chunk Index fields do not fill its length" + where);
      if (!chunk_at.count(offset)) {
        err("Chunk Index points at no chunk" + where);
        continue;
      }
      const McapChunkInfo& chunk = chunk_at[offset];
      const auto rec =
          std::find_if(recs.begin(), recs.end(), [&](const Rec& x) { return x.offset == offset; });
      if (rec->total() != length) err("Chunk Index length differs from its chunk's" + where);
      if (start != chunk.start_ns || end != chunk.end_ns)
        err("Chunk Index times differ from its chunk's" + where);
      if (!compression.empty() || compressed != chunk.records_size ||
          uncompressed != chunk.records_size) {
        err("Chunk Index sizes or compression differ from its chunk's" + where);
      }
      std::uint64_t total = 0;
      for (const auto& [channel, mi_offset] : mi) {
        if (!message_index_at.count(mi_offset)) {
          err("Chunk Index names no Message Index for channel " + std::to_string(channel) + where);
          continue;
        }
        const Rec& m = message_index_at[mi_offset];
        Cursor x(f, m.content, m.content + m.length);
        if (x.U16() != channel)
          err("Chunk Index message index offset names another channel" + where);
        total += m.total();
      }
      if (total != mi_length)
        err("Chunk Index message_index_length is not the sum of its records" + where);
      if (mi.size() != chunk.messages_per_channel.size())
        err("Chunk Index lists the wrong channels" + where);
    } else if (r.opcode == 0x0B) {
      const std::uint64_t messages = c.U64();
      c.U16();
      const std::uint32_t channels = c.U32();
      c.U32();
      c.U32();
      const std::uint32_t chunks = c.U32();
      const std::uint64_t start = c.U64(), end = c.U64();
      const std::uint32_t map_bytes = c.U32();
      std::map<std::uint16_t, std::uint64_t> counts;
      for (std::uint32_t k = 0; k < map_bytes / 10 && !c.bad; ++k) {
        const std::uint16_t channel = c.U16();
        const std::uint64_t n = c.U64();
        if (n > 0) counts[channel] = n;
      }
      if (c.bad || c.pos() != c.end()) err("Statistics fields do not fill its length" + where);
      if (messages != out.message_count) err("Statistics message_count is wrong" + where);
      if (chunks != out.chunks.size()) err("Statistics chunk_count is wrong" + where);
      if (channels != channel_records.size()) err("Statistics channel_count is wrong" + where);
      if (counts != out.messages_per_channel)
        err("Statistics channel_message_counts are wrong" + where);
      if (out.message_count > 0 && (start != first_message_ns || end != last_message_ns)) {
        err("Statistics time range is wrong" + where);
      }
    }
  }
  if (chunk_index_count != out.chunks.size()) err("not one Chunk Index per chunk");
  const std::uint64_t offsets_at = recs[j].offset;
  if (summary_offset_start != (recs[j].opcode == 0x0E ? offsets_at : 0))
    err("footer summary_offset_start is wrong");
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> named;
  for (; j + 1 < recs.size(); ++j) {
    const Rec& r = recs[j];
    if (r.opcode != 0x0E) {
      err("opcode " + std::to_string(r.opcode) + " among the Summary Offset records");
      continue;
    }
    Cursor c(f, r.content, r.content + r.length);
    const std::uint8_t op = c.U8();
    const std::uint64_t start = c.U64();
    named[op] = {start, c.U64()};
  }
  if (named != groups) err("Summary Offset records do not match the summary groups");
  return out;
}

inline McapLayout ParseMcapLayout(const std::string& path) {
  return ParseMcapLayout(ReadFileBytes(path));
}

}  // namespace qs::mcap_test
