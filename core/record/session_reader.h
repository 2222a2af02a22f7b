// SessionReader: reads a session file (session.h) lazily: opening reads the session rows and
// the channel table only; every query goes through the (channel, t_ns) index, so a seek costs
// O(log n) and nothing reads the whole file (info's counts and gaps aside).
//
// Integrity: a message whose CRC-32 does not match, or that does not parse, is skipped and
// counted (corrupt_messages()); the rest of the session still reads. A file that is not a
// session, whose schema is newer than this program's, or that SQLite reports as damaged throws
// SessionError with one line naming the file.
//
// JPEG quality (FramePair::left_jpeg_quality/right_jpeg_quality): images stored as JPEG carry
// their stored bytes' quality (core/io/jpeg_quality.h), whether the camera's own MJPG or the
// recorder's --frames jpeg:Q; images stored lossless (or not stored) the live frame's, from the
// frame header (0 in files written before it was recorded).
//
// Threads: one thread at a time (each reader has its own SQLite connection).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/record/session.h"

struct sqlite3;

namespace qs {

struct ChannelSummary {
  ChannelSpec spec;
  int id = 0;
  std::int64_t count = 0;
  std::int64_t first_t_ns = 0, last_t_ns = 0;
  std::int64_t bytes = 0;
};

struct SessionSummary {
  SessionInfo info;
  std::vector<ChannelSummary> channels;
  std::int64_t frames = 0, frames_with_images = 0, frames_dropped = 0;
  double duration_s = 0.0;
  std::int64_t file_bytes = 0;
  // Gaps between consecutive frames longer than 1.5 frame periods (median spacing): (t, length s).
  std::vector<std::pair<double, double>> gaps;
  std::int64_t corrupt_messages = 0;  // failed their CRC or did not parse
  std::vector<RecordedEvent> events;
};

class SessionReader {
 public:
  explicit SessionReader(const std::string& path);  // throws SessionError
  ~SessionReader();
  SessionReader(const SessionReader&) = delete;
  SessionReader& operator=(const SessionReader&) = delete;

  const std::string& path() const { return path_; }
  const SessionInfo& info() const { return info_; }
  // The session's config (the /config message at its start, or the session row).
  Config config() const;

  std::int64_t frame_count() const;                 // /frames messages (an index count)
  std::optional<std::int64_t> first_frame_t_ns() const;
  std::optional<std::int64_t> last_frame_t_ns() const;
  // Times of frames through the index: the frame at or before t (or the first), the first after
  // t, the last before t.
  std::optional<std::int64_t> FrameAtOrBefore(std::int64_t t_ns) const;
  std::optional<std::int64_t> FrameAfter(std::int64_t t_ns) const;
  std::optional<std::int64_t> FrameBefore(std::int64_t t_ns) const;
  // The number of frames before t (for "frame k of n"; counts over the index range).
  std::int64_t FramesBefore(std::int64_t t_ns) const;

  // The frame recorded at exactly t_ns, decoded (images when it has them). nullopt: none there,
  // or it was damaged (counted). With its truth and vehicle sample when the session has them.
  std::optional<RecordedFrame> ReadFrame(std::int64_t t_ns) const;
  // The next frame after t_ns in time order (std::nullopt at the end); damaged ones are skipped.
  std::optional<RecordedFrame> ReadFrameAfter(std::int64_t t_ns) const;

  // The JSON (or YAML) text of `channel` at exactly t_ns (the first such message), if any.
  std::optional<std::string> ReadText(const char* channel, std::int64_t t_ns) const;
  // Every intact message of `channel` in [t0, t1], in time order: (t_ns, text).
  std::vector<std::pair<std::int64_t, std::string>> ReadRange(const char* channel, std::int64_t t0_ns,
                                                              std::int64_t t1_ns) const;

  std::optional<RecordedEstimates> ReadEstimates(std::int64_t t_ns) const;
  // The recorded pipeline state after the frame at t_ns, when there is one.
  std::optional<PipelineState> ReadState(std::int64_t t_ns) const;
  // The last intact state recorded before t_ns, with its time.
  std::optional<std::pair<std::int64_t, PipelineState>> ReadStateBefore(std::int64_t t_ns) const;
  std::vector<RecordedEvent> Events() const;
  // The configs recorded, in time order (the first at the session's start).
  std::vector<std::pair<std::int64_t, Config>> Configs() const;

  // Everything `info` prints (reads the whole index; the frame headers for dropped counts).
  SessionSummary Summarize() const;

  std::int64_t corrupt_messages() const { return *corrupt_; }

 private:
  struct Query;
  std::optional<std::vector<std::uint8_t>> Blob(int channel, std::int64_t t_ns) const;
  std::optional<RecordedFrame> DecodeFrame(std::int64_t t_ns, const std::vector<std::uint8_t>& data) const;
  std::optional<std::int64_t> TimeQuery(const char* sql, std::int64_t t_ns) const;
  int Channel(const char* name) const;

  std::string path_;
  sqlite3* db_ = nullptr;
  SessionInfo info_;
  std::vector<ChannelSpec> channels_;  // by id - 1
  std::unique_ptr<std::int64_t> corrupt_ = std::make_unique<std::int64_t>(0);
};

}  // namespace qs
