#include "core/record/session_writer.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>

namespace qs {
namespace {

using Clock = std::chrono::steady_clock;

const char* kCreateTables = R"sql(
CREATE TABLE session(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE channels(id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, type TEXT NOT NULL,
                      encoding TEXT NOT NULL, schema TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, channel INTEGER NOT NULL REFERENCES channels(id),
                      t_ns INTEGER NOT NULL, crc32 INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX messages_channel_t ON messages(channel, t_ns);
)sql";

std::int64_t FileBytes(const std::string& path) {
  std::int64_t total = 0;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) total += st.st_size;
  if (::stat((path + "-wal").c_str(), &st) == 0) total += st.st_size;
  return total;
}

}  // namespace

struct SessionWriter::Statement {
  sqlite3_stmt* stmt = nullptr;
  ~Statement() { sqlite3_finalize(stmt); }
};

int SessionChannelId(const std::string& name) {
  const auto& channels = SessionChannels();
  for (std::size_t i = 0; i < channels.size(); ++i)
    if (channels[i].name == name) return static_cast<int>(i) + 1;
  return 0;
}

SessionWriter::SessionWriter(const std::string& path, const SessionInfo& info, const SessionWriterOptions& options)
    : path_(path), options_(options), insert_(std::make_unique<Statement>()) {
  if (options_.max_queued_frames < 1) throw SessionError(path + ": max_queued_frames must be at least 1");
  if (!(options_.commit_interval_s > 0.0 && options_.commit_interval_s <= 10.0))
    throw SessionError(path + ": commit_interval_s must be in (0, 10] s");
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    if (!options_.overwrite) throw SessionError(path + ": the file exists (choose another name, or remove it)");
    if (std::filesystem::is_directory(path, ec)) throw SessionError(path + ": is a folder");
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::filesystem::remove(path + suffix, ec);
  }
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw SessionError(path + ": cannot create the session file (" + why + ")");
  }
  auto exec = [&](const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string why = err ? err : sqlite3_errmsg(db_);
      sqlite3_free(err);
      sqlite3_close_v2(db_);
      db_ = nullptr;
      throw SessionError(path + ": cannot create the session file (" + why + ")");
    }
  };
  // 16 KiB pages: a lossless frame (about 1 MB) is a chain of 64 overflow pages instead of 250 at
  // SQLite's 4 KiB, and reads several times faster; 64 KiB pages read no faster and waste 10 % of a
  // JPEG session in half-filled last pages (session_bench). Set before WAL, which fixes it.
  exec("PRAGMA page_size=16384");
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  exec("BEGIN");
  exec(kCreateTables);
  {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db_, "INSERT INTO session(key, value) VALUES(?, ?)", -1, &st, nullptr);
    auto put = [&](const char* key, const std::string& value) {
      sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
      sqlite3_bind_text(st, 2, value.c_str(), static_cast<int>(value.size()), SQLITE_TRANSIENT);
      sqlite3_step(st);
      sqlite3_reset(st);
    };
    put("schema_version", std::to_string(kSessionSchemaVersion));
    put("program_version", info.program_version.empty() ? QS_VERSION : info.program_version);
    put("source", info.source);
    put("rig", RigName(info.rig));
    put("config", info.config_yaml);
    put("calibration", info.calibration);
    put("started_utc", info.started_utc.empty() ? UtcNow() : info.started_utc);
    put("frames", options_.frames.ToString());
    sqlite3_finalize(st);
    sqlite3_prepare_v2(db_, "INSERT INTO channels(id, name, type, encoding, schema) VALUES(?, ?, ?, ?, ?)", -1, &st,
                       nullptr);
    const auto& channels = SessionChannels();
    for (std::size_t i = 0; i < channels.size(); ++i) {
      sqlite3_bind_int(st, 1, static_cast<int>(i) + 1);
      sqlite3_bind_text(st, 2, channels[i].name.c_str(), -1, SQLITE_STATIC);
      sqlite3_bind_text(st, 3, channels[i].type.c_str(), -1, SQLITE_STATIC);
      sqlite3_bind_text(st, 4, channels[i].encoding.c_str(), -1, SQLITE_STATIC);
      sqlite3_bind_text(st, 5, channels[i].schema.c_str(), -1, SQLITE_STATIC);
      sqlite3_step(st);
      sqlite3_reset(st);
    }
    sqlite3_finalize(st);
  }
  exec("COMMIT");
  if (sqlite3_prepare_v2(db_, "INSERT INTO messages(channel, t_ns, crc32, data) VALUES(?, ?, ?, ?)", -1,
                         &insert_->stmt, nullptr) != SQLITE_OK) {
    const std::string why = sqlite3_errmsg(db_);
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw SessionError(path + ": " + why);
  }
  stats_.file_bytes = FileBytes(path_);
  thread_ = std::thread([this] { Run(); });
}

SessionWriter::~SessionWriter() { Close(); }

void SessionWriter::WriteFrame(std::int64_t index, const FramePair& pair) {
  Item item;
  item.channel = SessionChannelId(channel::kFrames);
  item.t_ns = pair.t_ns;
  item.is_frame = true;
  FrameMessageHeader& h = item.header;
  h.index = index;
  h.t_ns = pair.t_ns;
  h.t_left_ns = pair.t_left_ns;
  h.t_right_ns = pair.t_right_ns;
  h.rig = pair.rig;
  h.measured = pair.measured;
  h.attitude = pair.attitude;
  h.left_jpeg_quality = pair.left_jpeg_quality;
  h.right_jpeg_quality = pair.right_jpeg_quality;
  const bool images = options_.frames.kind != FrameEncoding::Kind::kNone && !pair.left.empty() && !pair.right.empty() &&
                      pair.left.type() == CV_8UC3 && pair.right.type() == CV_8UC3 && pair.left.size() == pair.right.size();
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_ || !stats_.error.empty()) return;
  if (images) {
    if (stats_.queued_frames >= options_.max_queued_frames) {
      h.dropped = true;
      ++stats_.frames_dropped;
    } else {
      item.left = pair.left;
      item.right = pair.right;
      item.left_jpeg = pair.left_jpeg;
      item.right_jpeg = pair.right_jpeg;
      ++stats_.queued_frames;
    }
  }
  queue_.push_back(std::move(item));
  ++stats_.messages_queued;
  wake_.notify_one();
}

void SessionWriter::Write(const char* channel_name, std::int64_t t_ns, std::string text) {
  const int id = SessionChannelId(channel_name);
  if (id == 0) throw SessionError(path_ + ": no channel named " + channel_name);
  Item item;
  item.channel = id;
  item.t_ns = t_ns;
  item.text = std::move(text);
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_ || !stats_.error.empty()) return;
  queue_.push_back(std::move(item));
  ++stats_.messages_queued;
  wake_.notify_one();
}

SessionWriterStats SessionWriter::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void SessionWriter::Fail(const std::string& what) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stats_.error.empty()) stats_.error = path_ + ": " + what;
  queue_.clear();
  stats_.queued_frames = 0;
}

bool SessionWriter::WriteItem(Item& item) {
  std::vector<std::uint8_t> frame;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  bool wrote_images = false;
  if (item.is_frame) {
    std::vector<std::uint8_t> left, right;
    if (!item.left.empty()) {
      const auto t0 = Clock::now();
      try {
        EncodedImage l = item.left_jpeg ? StoreJpeg(*item.left_jpeg, item.left.cols, item.left.rows)
                                        : EncodeImage(item.left, options_.frames);
        EncodedImage r = item.right_jpeg ? StoreJpeg(*item.right_jpeg, item.right.cols, item.right.rows)
                                         : EncodeImage(item.right, options_.frames);
        if (l.codec != r.codec) {  // one side's camera bytes were not a JPEG: encode both alike
          l = EncodeImage(item.left, options_.frames);
          r = EncodeImage(item.right, options_.frames);
        }
        item.header.codec = l.codec;
        item.header.width = l.width;
        item.header.height = l.height;
        left = std::move(l.bytes);
        right = std::move(r.bytes);
        wrote_images = true;
      } catch (const std::exception& e) {
        item.header.codec = "none";
        item.header.dropped = true;
      }
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      std::lock_guard<std::mutex> lock(mutex_);
      encode_ms_sum_ += ms;
      --stats_.queued_frames;
      if (wrote_images) {
        ++stats_.frames_written;
        stats_.encode_ms = encode_ms_sum_ / static_cast<double>(stats_.frames_written);
      } else {
        ++stats_.frames_dropped;
      }
      item.left.release();
      item.right.release();
    }
    frame = PackFrameMessage(item.header, left, right);
    data = frame.data();
    size = frame.size();
  } else {
    data = reinterpret_cast<const std::uint8_t*>(item.text.data());
    size = item.text.size();
  }
  sqlite3_stmt* st = insert_->stmt;
  sqlite3_bind_int(st, 1, item.channel);
  sqlite3_bind_int64(st, 2, item.t_ns);
  sqlite3_bind_int64(st, 3, static_cast<sqlite3_int64>(MessageCrc(data, size)));
  sqlite3_bind_blob64(st, 4, size ? data : reinterpret_cast<const std::uint8_t*>(""), size, SQLITE_STATIC);
  const int rc = sqlite3_step(st);
  sqlite3_reset(st);
  sqlite3_clear_bindings(st);
  if (rc != SQLITE_DONE) {
    Fail(std::string("writing stopped: ") + sqlite3_errmsg(db_));
    return false;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.bytes_committed += static_cast<std::int64_t>(size);  // counted as committed with the transaction
  return true;
}

void SessionWriter::Run() {
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.commit_interval_s * 0.8));
  std::int64_t committed = 0;
  for (;;) {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty() && stop_) return;
    if (!stats_.error.empty()) {
      queue_.clear();
      if (stop_) return;
      continue;
    }
    lock.unlock();
    // One transaction: what comes within 0.8 of the interval (encoding included), then commit.
    const auto begin = Clock::now();
    if (sqlite3_exec(db_, "BEGIN", nullptr, nullptr, nullptr) != SQLITE_OK) {
      Fail(std::string("writing stopped: ") + sqlite3_errmsg(db_));
      continue;
    }
    std::int64_t in_txn = 0;
    bool ok = true;
    for (;;) {
      lock.lock();
      const auto deadline = begin + interval;
      wake_.wait_until(lock, deadline, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty() || Clock::now() >= deadline) {
        lock.unlock();
        break;
      }
      Item item = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      if (!WriteItem(item)) {
        ok = false;
        break;
      }
      ++in_txn;
    }
    if (!ok) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      continue;
    }
    if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) {
      Fail(std::string("writing stopped: ") + sqlite3_errmsg(db_));
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      continue;
    }
    committed += in_txn;
    {
      std::lock_guard<std::mutex> guard(mutex_);
      stats_.messages_committed = committed;
      stats_.file_bytes = FileBytes(path_);
    }
    if (options_.on_commit) options_.on_commit(committed);
  }
}

bool SessionWriter::Close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return stats_.error.empty();
    closed_ = true;
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  bool ok;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ok = stats_.error.empty();
  }
  if (db_) {
    insert_.reset();
    if (ok) {
      sqlite3_stmt* st = nullptr;
      sqlite3_prepare_v2(db_, "INSERT OR REPLACE INTO session(key, value) VALUES(?, ?)", -1, &st, nullptr);
      auto put = [&](const char* key, const std::string& value) {
        sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 2, value.c_str(), static_cast<int>(value.size()), SQLITE_TRANSIENT);
        if (sqlite3_step(st) != SQLITE_DONE) ok = false;
        sqlite3_reset(st);
      };
      put("ended_utc", UtcNow());
      put("frames_written", std::to_string(stats_.frames_written));
      put("frames_dropped", std::to_string(stats_.frames_dropped));
      sqlite3_finalize(st);
      // Fold the write-ahead log into the database: one self-contained file to copy or send.
      sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr, nullptr);
      sqlite3_exec(db_, "PRAGMA journal_mode=DELETE", nullptr, nullptr, nullptr);
    }
    sqlite3_close_v2(db_);
    db_ = nullptr;
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.file_bytes = FileBytes(path_);
    if (!ok && stats_.error.empty()) stats_.error = path_ + ": could not write the closing rows";
  }
  return ok;
}

}  // namespace qs
