// SessionWriter: writes a session file (session.h) without ever blocking the frame loop.
//
// The caller's thread only queues: a message is moved into a queue under a mutex; the images of
// a frame are queued as cv::Mat references (no copy) and encoded on the writer's own thread
// (frame_codec.h). The writer thread commits in transactions at most commit_interval_s apart, in
// WAL mode with synchronous=NORMAL: a process killed at any moment leaves a file that opens and
// holds every message committed before the kill (SQLite's WAL is atomic per transaction), and
// each message carries its CRC-32 so that a reader never takes a damaged one for data.
//
// When the disk cannot keep up (more than max_queued_frames frames waiting to be encoded and
// written), a new frame's images are left out: its /frames message is still written, marked
// dropped, and frames_dropped counts it. Estimates, states, events and configs are never dropped.
// A write error (disk full, the file removed) stops the writing; error() says what it was and
// the caller's calls go on returning at once.
//
// Threads: every public method may be called from any one thread at a time (the frame loop);
// stats() from any thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/record/frame_codec.h"
#include "core/record/session.h"

struct sqlite3;

namespace qs {

struct SessionWriterOptions {
  FrameEncoding frames;             // lossless (default), jpeg:Q or none
  int max_queued_frames = 45;       // frames waiting for the writer before images are dropped (1.5 s at 30 Hz)
  double commit_interval_s = 0.25;  // longest time between commits
  bool overwrite = false;           // replace an existing file (otherwise: SessionError)
  // Called on the writer thread after each commit with the number of messages committed so far
  // (the crash test and `record --commit-log` watch it).
  std::function<void(std::int64_t committed)> on_commit;
};

struct SessionWriterStats {
  std::int64_t messages_queued = 0;
  std::int64_t messages_committed = 0;
  std::int64_t frames_written = 0;     // with their images
  std::int64_t frames_dropped = 0;     // images left out: the writer could not keep up
  std::int64_t bytes_committed = 0;    // message bytes
  std::int64_t queued_frames = 0;      // waiting now
  std::int64_t file_bytes = 0;         // database plus its write-ahead log, at the last commit
  double encode_ms = 0.0;              // mean time to encode one frame pair
  std::string error;                   // "" none: the writing stopped with this
};

class SessionWriter {
 public:
  // Creates `path` with the tables, the session rows and the channels, and starts the writer
  // thread. Throws SessionError naming the file when it exists (unless options.overwrite) or
  // cannot be created.
  SessionWriter(const std::string& path, const SessionInfo& info, const SessionWriterOptions& options = {});
  ~SessionWriter();  // Close()
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  // A frame: header fields from the pair (times, encoders, attitude), images encoded on the
  // writer thread (or the pair's own JPEG bytes stored as they came).
  void WriteFrame(std::int64_t index, const FramePair& pair);
  // A message of any other channel (text: JSON or YAML as the channel says).
  void Write(const char* channel, std::int64_t t_ns, std::string text);

  SessionWriterStats stats() const;
  const std::string& path() const { return path_; }

  // Writes what is queued, the closing session rows, folds the write-ahead log into the file
  // and closes it. Idempotent. Returns false when the writing had failed (stats().error).
  bool Close();

 private:
  struct Item {
    int channel = 0;
    std::int64_t t_ns = 0;
    std::string text;                 // non-frame messages
    bool is_frame = false;
    FrameMessageHeader header;        // frames
    cv::Mat left, right;              // frames with images
    std::shared_ptr<const std::vector<std::uint8_t>> left_jpeg, right_jpeg;
  };
  void Run();
  bool WriteItem(Item& item);
  void Fail(const std::string& what);

  std::string path_;
  SessionWriterOptions options_;
  sqlite3* db_ = nullptr;
  struct Statement;
  std::unique_ptr<Statement> insert_;
  std::vector<int> channel_ids_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Item> queue_;
  bool stop_ = false;
  bool closed_ = false;
  SessionWriterStats stats_;
  double encode_ms_sum_ = 0.0;
  std::thread thread_;
};

// The channel id of a session channel name (1-based, SessionChannels() order); 0 if none.
int SessionChannelId(const std::string& name);

}  // namespace qs
