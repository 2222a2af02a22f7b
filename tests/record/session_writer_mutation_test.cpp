// Mutation checks (issue 19, docs/mutation_checks.md): the writer's queue bound, exactly.
#include <gtest/gtest.h>

#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <string>
#include <unistd.h>

#include "core/record/session_writer.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

// With the writer thread held (inside its first commit's callback), frames with images queue up
// to max_queued_frames; every one after that has its images dropped and counted.
TEST(SessionWriterMutation, AtMostMaxQueuedFramesWaitAndTheRestAreDropped) {
  const fs::path dir = fs::temp_directory_path() / ("qs_writer_mutation_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::mutex m;
  std::condition_variable cv;
  bool in_callback = false, release = false;
  SessionWriterOptions o;
  o.frames = FrameEncoding::Parse("jpeg:80");
  o.max_queued_frames = 3;
  o.on_commit = [&](std::int64_t) {
    std::unique_lock<std::mutex> lock(m);
    in_callback = true;
    cv.notify_all();
    cv.wait(lock, [&] { return release; });
  };
  {
    SessionWriter writer((dir / "s.qsdb").string(), SessionInfo{}, o);
    writer.Write(channel::kEvents, 1, "{\"kind\": \"start\"}");
    {
      std::unique_lock<std::mutex> lock(m);
      cv.wait(lock, [&] { return in_callback; });  // the writer thread is held from here on
    }
    FramePair pair;
    pair.left = cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30));
    pair.right = pair.left.clone();
    for (int i = 0; i < 5; ++i) {
      pair.t_ns = 1000 + i;
      writer.WriteFrame(i, pair);
    }
    const SessionWriterStats held = writer.stats();
    EXPECT_EQ(held.queued_frames, 3);
    EXPECT_EQ(held.frames_dropped, 2);
    {
      std::lock_guard<std::mutex> lock(m);
      release = true;
    }
    cv.notify_all();
    writer.Close();
    const SessionWriterStats done = writer.stats();
    EXPECT_EQ(done.frames_written, 3);
    EXPECT_EQ(done.frames_dropped, 2);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qs
