#include "core/record/session_reader.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <future>
#include <map>

#include "core/io/jpeg_quality.h"
#include "core/record/frame_codec.h"

namespace qs {
namespace {

// A prepared statement, finalized on scope exit.
struct Stmt {
  sqlite3_stmt* st = nullptr;
  Stmt(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) st = nullptr;
  }
  ~Stmt() { sqlite3_finalize(st); }
  explicit operator bool() const { return st != nullptr; }
};

std::string ColumnText(sqlite3_stmt* st, int i) {
  const unsigned char* t = sqlite3_column_text(st, i);
  return t ? std::string(reinterpret_cast<const char*>(t), static_cast<std::size_t>(sqlite3_column_bytes(st, i)))
           : std::string();
}

}  // namespace

SessionReader::SessionReader(const std::string& path) : path_(path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw SessionError(path + ": no such file");
  if (!S_ISREG(st.st_mode)) throw SessionError(path + ": not a regular file (expected a session file, .qsdb)");
  {
    std::ifstream f(path, std::ios::binary);
    char magic[16] = {};
    f.read(magic, 16);
    if (!f || std::memcmp(magic, "SQLite format 3", 16) != 0)
      throw SessionError(path + ": not a session file (not an SQLite 3 database)");
  }
  // Read-write when we may (a session cut off by a crash still has its write-ahead log, which
  // SQLite folds in on opening); read-only otherwise.
  int rc = sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
    rc = sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr);
  }
  if (rc != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw SessionError(path + ": cannot open (" + why + ")");
  }
  sqlite3_busy_timeout(db_, 2000);
  auto fail = [&](const std::string& what) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw SessionError(path + ": " + what);
  };
  {
    Stmt q(db_, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name IN ('session','channels','messages')");
    if (!q) fail(std::string("damaged or not a session file (") + sqlite3_errmsg(db_) + ")");
    if (sqlite3_step(q.st) != SQLITE_ROW) fail(std::string("damaged or not a session file (") + sqlite3_errmsg(db_) + ")");
    if (sqlite3_column_int(q.st, 0) != 3) fail("not a quadsight session (an SQLite database without the session tables)");
  }
  std::map<std::string, std::string> rows;
  {
    Stmt q(db_, "SELECT key, value FROM session");
    if (!q) fail(std::string("damaged session table (") + sqlite3_errmsg(db_) + ")");
    while ((rc = sqlite3_step(q.st)) == SQLITE_ROW) rows[ColumnText(q.st, 0)] = ColumnText(q.st, 1);
    if (rc != SQLITE_DONE) fail(std::string("damaged session table (") + sqlite3_errmsg(db_) + ")");
  }
  const auto get = [&](const char* key) {
    const auto it = rows.find(key);
    return it == rows.end() ? std::string() : it->second;
  };
  const std::string version = get("schema_version");
  int v = 0;
  try {
    std::size_t used = 0;
    v = std::stoi(version, &used);
    if (used != version.size()) v = 0;
  } catch (const std::exception&) {
    v = 0;
  }
  if (v < 1) fail("not a quadsight session (session.schema_version is '" + version + "', expected a number)");
  if (v > kSessionSchemaVersion)
    fail("written by a newer quadsight (session schema " + std::to_string(v) + "; this program reads up to " +
         std::to_string(kSessionSchemaVersion) + ")");
  info_.schema_version = v;
  info_.program_version = get("program_version");
  info_.source = get("source");
  if (!ParseRigName(get("rig"), &info_.rig)) fail("session.rig is '" + get("rig") + "', expected stereo or vergence");
  info_.config_yaml = get("config");
  info_.calibration = get("calibration");
  info_.started_utc = get("started_utc");
  info_.frames = get("frames");
  info_.ended_utc = get("ended_utc");
  auto num = [&](const char* key) -> std::int64_t {
    const std::string s = get(key);
    try {
      return s.empty() ? -1 : std::stoll(s);
    } catch (const std::exception&) {
      return -1;
    }
  };
  info_.frames_written = num("frames_written");
  info_.frames_dropped = num("frames_dropped");
  {
    Stmt q(db_, "SELECT id, name, type, encoding, schema FROM channels ORDER BY id");
    if (!q) fail(std::string("damaged channel table (") + sqlite3_errmsg(db_) + ")");
    while ((rc = sqlite3_step(q.st)) == SQLITE_ROW) {
      const int id = sqlite3_column_int(q.st, 0);
      if (id < 1 || id > 1000) fail("channel id " + std::to_string(id) + " out of range");
      if (static_cast<int>(channels_.size()) < id) channels_.resize(static_cast<std::size_t>(id));
      channels_[static_cast<std::size_t>(id - 1)] = {ColumnText(q.st, 1), ColumnText(q.st, 2), ColumnText(q.st, 3),
                                                     ColumnText(q.st, 4)};
    }
    if (rc != SQLITE_DONE) fail(std::string("damaged channel table (") + sqlite3_errmsg(db_) + ")");
  }
  if (Channel(channel::kFrames) == 0) fail("not a quadsight session (no /frames channel)");
}

SessionReader::~SessionReader() { sqlite3_close_v2(db_); }

int SessionReader::Channel(const char* name) const {
  for (std::size_t i = 0; i < channels_.size(); ++i)
    if (channels_[i].name == name) return static_cast<int>(i) + 1;
  return 0;
}

Config SessionReader::config() const {
  const auto configs = Configs();
  if (!configs.empty()) return configs.front().second;
  try {
    return ParseConfig(info_.config_yaml, path_ + ": session.config");
  } catch (const std::exception& e) {
    throw SessionError(e.what());
  }
}

std::int64_t SessionReader::frame_count() const {
  Stmt q(db_, "SELECT count(*) FROM messages WHERE channel = ?");
  if (!q) return 0;
  sqlite3_bind_int(q.st, 1, Channel(channel::kFrames));
  return sqlite3_step(q.st) == SQLITE_ROW ? sqlite3_column_int64(q.st, 0) : 0;
}

std::optional<std::int64_t> SessionReader::TimeQuery(const char* sql, std::int64_t t_ns) const {
  Stmt q(db_, sql);
  if (!q) return std::nullopt;
  sqlite3_bind_int(q.st, 1, Channel(channel::kFrames));
  sqlite3_bind_int64(q.st, 2, t_ns);
  if (sqlite3_step(q.st) != SQLITE_ROW || sqlite3_column_type(q.st, 0) == SQLITE_NULL) return std::nullopt;
  return sqlite3_column_int64(q.st, 0);
}

std::optional<std::int64_t> SessionReader::first_frame_t_ns() const {
  return TimeQuery("SELECT min(t_ns) FROM messages WHERE channel = ?1 AND ?2 = ?2", 0);
}
std::optional<std::int64_t> SessionReader::last_frame_t_ns() const {
  return TimeQuery("SELECT max(t_ns) FROM messages WHERE channel = ?1 AND ?2 = ?2", 0);
}
std::optional<std::int64_t> SessionReader::FrameAtOrBefore(std::int64_t t_ns) const {
  auto t = TimeQuery("SELECT max(t_ns) FROM messages WHERE channel = ?1 AND t_ns <= ?2", t_ns);
  return t ? t : first_frame_t_ns();
}
std::optional<std::int64_t> SessionReader::FrameAfter(std::int64_t t_ns) const {
  return TimeQuery("SELECT min(t_ns) FROM messages WHERE channel = ?1 AND t_ns > ?2", t_ns);
}
std::optional<std::int64_t> SessionReader::FrameBefore(std::int64_t t_ns) const {
  return TimeQuery("SELECT max(t_ns) FROM messages WHERE channel = ?1 AND t_ns < ?2", t_ns);
}
std::int64_t SessionReader::FramesBefore(std::int64_t t_ns) const {
  return TimeQuery("SELECT count(*) FROM messages WHERE channel = ?1 AND t_ns < ?2", t_ns).value_or(0);
}

std::optional<std::vector<std::uint8_t>> SessionReader::Blob(int channel_id, std::int64_t t_ns) const {
  if (channel_id == 0) return std::nullopt;
  Stmt q(db_, "SELECT crc32, data FROM messages WHERE channel = ? AND t_ns = ? ORDER BY id");
  if (!q) return std::nullopt;
  sqlite3_bind_int(q.st, 1, channel_id);
  sqlite3_bind_int64(q.st, 2, t_ns);
  int rc;
  while ((rc = sqlite3_step(q.st)) == SQLITE_ROW) {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(q.st, 1));
    const std::size_t n = static_cast<std::size_t>(sqlite3_column_bytes(q.st, 1));
    const std::uint32_t crc = static_cast<std::uint32_t>(sqlite3_column_int64(q.st, 0));
    if (MessageCrc(p, n) != crc) {
      ++*corrupt_;
      continue;  // a damaged copy: another message at this time may be intact
    }
    return std::vector<std::uint8_t>(p, p + n);
  }
  if (rc != SQLITE_DONE) ++*corrupt_;
  return std::nullopt;
}

std::optional<std::string> SessionReader::ReadText(const char* channel_name, std::int64_t t_ns) const {
  auto blob = Blob(Channel(channel_name), t_ns);
  if (!blob) return std::nullopt;
  return std::string(blob->begin(), blob->end());
}

std::vector<std::pair<std::int64_t, std::string>> SessionReader::ReadRange(const char* channel_name, std::int64_t t0,
                                                                           std::int64_t t1) const {
  std::vector<std::pair<std::int64_t, std::string>> out;
  const int id = Channel(channel_name);
  if (id == 0) return out;
  Stmt q(db_, "SELECT t_ns, crc32, data FROM messages WHERE channel = ? AND t_ns BETWEEN ? AND ? ORDER BY t_ns, id");
  if (!q) return out;
  sqlite3_bind_int(q.st, 1, id);
  sqlite3_bind_int64(q.st, 2, t0);
  sqlite3_bind_int64(q.st, 3, t1);
  int rc;
  while ((rc = sqlite3_step(q.st)) == SQLITE_ROW) {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(q.st, 2));
    const std::size_t n = static_cast<std::size_t>(sqlite3_column_bytes(q.st, 2));
    if (MessageCrc(p, n) != static_cast<std::uint32_t>(sqlite3_column_int64(q.st, 1))) {
      ++*corrupt_;
      continue;
    }
    out.emplace_back(sqlite3_column_int64(q.st, 0), std::string(p, n));
  }
  if (rc != SQLITE_DONE) ++*corrupt_;
  return out;
}

std::optional<RecordedFrame> SessionReader::DecodeFrame(std::int64_t t_ns, const std::vector<std::uint8_t>& data) const {
  try {
    const FrameMessageView v = UnpackFrameMessage(data.data(), data.size());
    RecordedFrame f;
    f.index = v.header.index;
    FramePair& p = f.pair;
    p.t_ns = v.header.t_ns;
    if (p.t_ns != t_ns) throw SessionError("/frames: the header's t_ns differs from the message's");
    p.t_left_ns = v.header.t_left_ns;
    p.t_right_ns = v.header.t_right_ns;
    p.rig = v.header.rig;
    p.measured = v.header.measured;
    p.attitude = v.header.attitude;
    f.codec = v.header.codec;
    f.stored_bytes = v.header.left_bytes + v.header.right_bytes;
    if (v.header.codec != "none") {
      EncodedImage l, r;
      l.codec = r.codec = v.header.codec;
      l.width = r.width = v.header.width;
      l.height = r.height = v.header.height;
      l.bytes.assign(v.left, v.left + v.header.left_bytes);
      r.bytes.assign(v.right, v.right + v.header.right_bytes);
      // The two images decode in parallel (each about 1.2 ms lossless, session_bench).
      std::future<cv::Mat> right = std::async(std::launch::async, [&r] { return DecodeImage(r); });
      try {
        p.left = DecodeImage(l);
      } catch (...) {
        right.wait();
        throw;
      }
      p.right = right.get();
      f.has_images = true;
      if (v.header.codec == "jpeg") {
        p.left_jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::move(l.bytes));
        p.right_jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::move(r.bytes));
      }
    }
    // The quality the images went through: a stored JPEG's own (the camera's bytes, or the
    // recorder's --frames jpeg:Q), else the live frame's as recorded (lossless images are its
    // pixels; no images: what they were).
    if (p.left_jpeg) {
      p.left_jpeg_quality = JpegQualityOrZero(p.left_jpeg.get());
      p.right_jpeg_quality = JpegQualityOrZero(p.right_jpeg.get());
    } else {
      p.left_jpeg_quality = v.header.left_jpeg_quality;
      p.right_jpeg_quality = v.header.right_jpeg_quality;
    }
    if (auto truth = ReadText(channel::kTruth, t_ns)) p.truth = TruthFromJson(*truth);
    if (auto vehicle = ReadText(channel::kVehicle, t_ns)) p.vehicle = VehicleFromJson(*vehicle);
    return f;
  } catch (const std::exception&) {
    ++*corrupt_;
    return std::nullopt;
  }
}

std::optional<RecordedFrame> SessionReader::ReadFrame(std::int64_t t_ns) const {
  auto blob = Blob(Channel(channel::kFrames), t_ns);
  if (!blob) return std::nullopt;
  return DecodeFrame(t_ns, *blob);
}

std::optional<RecordedFrame> SessionReader::ReadFrameAfter(std::int64_t t_ns) const {
  std::optional<std::int64_t> t = FrameAfter(t_ns);
  while (t) {
    if (auto f = ReadFrame(*t)) return f;
    t = FrameAfter(*t);  // damaged: the next one
  }
  return std::nullopt;
}

std::optional<RecordedEstimates> SessionReader::ReadEstimates(std::int64_t t_ns) const {
  auto text = ReadText(channel::kEstimates, t_ns);
  if (!text) return std::nullopt;
  try {
    return EstimatesFromJson(*text);
  } catch (const std::exception&) {
    ++*corrupt_;
    return std::nullopt;
  }
}

std::optional<PipelineState> SessionReader::ReadState(std::int64_t t_ns) const {
  auto text = ReadText(channel::kState, t_ns);
  if (!text) return std::nullopt;
  try {
    return PipelineStateFromJson(*text);
  } catch (const std::exception&) {
    ++*corrupt_;
    return std::nullopt;
  }
}

std::optional<std::pair<std::int64_t, PipelineState>> SessionReader::ReadStateBefore(std::int64_t t_ns) const {
  const int id = Channel(channel::kState);
  if (id == 0) return std::nullopt;
  Stmt q(db_, "SELECT t_ns, crc32, data FROM messages WHERE channel = ? AND t_ns < ? ORDER BY t_ns DESC, id DESC LIMIT 4");
  if (!q) return std::nullopt;
  sqlite3_bind_int(q.st, 1, id);
  sqlite3_bind_int64(q.st, 2, t_ns);
  while (sqlite3_step(q.st) == SQLITE_ROW) {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(q.st, 2));
    const std::size_t n = static_cast<std::size_t>(sqlite3_column_bytes(q.st, 2));
    if (MessageCrc(p, n) != static_cast<std::uint32_t>(sqlite3_column_int64(q.st, 1))) {
      ++*corrupt_;
      continue;
    }
    try {
      return std::make_pair(static_cast<std::int64_t>(sqlite3_column_int64(q.st, 0)), PipelineStateFromJson(std::string(p, n)));
    } catch (const std::exception&) {
      ++*corrupt_;
    }
  }
  return std::nullopt;
}

std::vector<RecordedEvent> SessionReader::Events() const {
  std::vector<RecordedEvent> out;
  for (const auto& [t, text] : ReadRange(channel::kEvents, INT64_MIN, INT64_MAX)) {
    try {
      out.push_back(EventFromJson(text));
    } catch (const std::exception&) {
      ++*corrupt_;
    }
  }
  return out;
}

std::vector<std::pair<std::int64_t, Config>> SessionReader::Configs() const {
  std::vector<std::pair<std::int64_t, Config>> out;
  for (const auto& [t, text] : ReadRange(channel::kConfig, INT64_MIN, INT64_MAX)) {
    try {
      out.emplace_back(t, ParseConfig(text, path_ + ": /config"));
    } catch (const std::exception&) {
      ++*corrupt_;
    }
  }
  return out;
}

SessionSummary SessionReader::Summarize() const {
  SessionSummary s;
  s.info = info_;
  struct stat st {};
  if (::stat(path_.c_str(), &st) == 0) s.file_bytes = st.st_size;
  if (::stat((path_ + "-wal").c_str(), &st) == 0) s.file_bytes += st.st_size;
  {
    Stmt q(db_, "SELECT channel, count(*), min(t_ns), max(t_ns), sum(length(data)) FROM messages GROUP BY channel");
    std::map<int, ChannelSummary> by_id;
    if (q) {
      while (sqlite3_step(q.st) == SQLITE_ROW) {
        ChannelSummary c;
        c.id = sqlite3_column_int(q.st, 0);
        c.count = sqlite3_column_int64(q.st, 1);
        c.first_t_ns = sqlite3_column_int64(q.st, 2);
        c.last_t_ns = sqlite3_column_int64(q.st, 3);
        c.bytes = sqlite3_column_int64(q.st, 4);
        by_id[c.id] = c;
      }
    }
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      ChannelSummary c = by_id.count(static_cast<int>(i) + 1) ? by_id[static_cast<int>(i) + 1] : ChannelSummary{};
      c.id = static_cast<int>(i) + 1;
      c.spec = channels_[i];
      s.channels.push_back(c);
    }
  }
  // Frames: headers only (the image bytes are not decoded), for the dropped count and the gaps.
  std::vector<std::int64_t> times;
  {
    Stmt q(db_, "SELECT t_ns, crc32, data FROM messages WHERE channel = ? ORDER BY t_ns");
    if (q) {
      sqlite3_bind_int(q.st, 1, Channel(channel::kFrames));
      int rc;
      while ((rc = sqlite3_step(q.st)) == SQLITE_ROW) {
        const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(q.st, 2));
        const std::size_t n = static_cast<std::size_t>(sqlite3_column_bytes(q.st, 2));
        if (MessageCrc(p, n) != static_cast<std::uint32_t>(sqlite3_column_int64(q.st, 1))) {
          ++*corrupt_;
          continue;
        }
        try {
          const FrameMessageView v = UnpackFrameMessage(p, n);
          ++s.frames;
          if (v.header.codec != "none") ++s.frames_with_images;
          if (v.header.dropped) ++s.frames_dropped;
          times.push_back(sqlite3_column_int64(q.st, 0));
        } catch (const std::exception&) {
          ++*corrupt_;
        }
      }
      if (rc != SQLITE_DONE) ++*corrupt_;
    }
  }
  if (times.size() >= 2) {
    s.duration_s = 1e-9 * static_cast<double>(times.back() - times.front());
    std::vector<std::int64_t> d;
    for (std::size_t i = 1; i < times.size(); ++i) d.push_back(times[i] - times[i - 1]);
    std::vector<std::int64_t> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double median = static_cast<double>(sorted[sorted.size() / 2]);
    for (std::size_t i = 0; i < d.size(); ++i)
      if (static_cast<double>(d[i]) > 1.5 * median)
        s.gaps.emplace_back(1e-9 * static_cast<double>(times[i] - times.front()), 1e-9 * static_cast<double>(d[i]));
  }
  s.events = Events();
  s.corrupt_messages = *corrupt_;
  return s;
}

}  // namespace qs
