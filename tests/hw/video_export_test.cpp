// A recorded session exported as two videos with their times files (ExportVideos) plays back
// through the `videos:` source (core/hw) with the recorded exposure times, the recorded pairs'
// images (up to Motion JPEG's loss) and the recorded height.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/hw/hw_sources.h"
#include "core/pipeline/pipeline.h"
#include "core/record/replay_source.h"
#include "core/record/session_tools.h"
#include "core/sim/sim_sources.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

TEST(VideoExport, ASessionPlaysBackAsTwoVideosWithItsTimes) {
  const fs::path dir = fs::temp_directory_path() / ("qs_video_export_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  SourceRegistry registry;
  RegisterSimulatedSources(&registry, std::string(QS_SOURCE_DIR) + "/assets");
  RegisterReplaySource(&registry);
  RegisterHardwareSources(&registry);
  RecordOptions o;
  o.source = SourceSpec::Parse("sim:kinematic");
  o.duration_s = 1.0;
  o.writer.frames = FrameEncoding::Parse("lossless");
  o.pipeline.dense_disparity = false;
  o.pipeline.poc_surface = false;
  const std::string session = (dir / "s.qsdb").string();
  const RecordResult r = RecordSession(session, registry, Config{}, o);
  ASSERT_GT(r.frames, 20);

  const VideoExportStats v = ExportVideos(session, (dir / "videos").string(), 95);
  EXPECT_EQ(v.frames, r.frames);
  EXPECT_EQ(v.skipped, 0);
  for (const char* f : {"left.avi", "right.avi", "left_times.txt", "right_times.txt"})
    EXPECT_TRUE(fs::exists(dir / "videos" / f)) << f;
  for (const auto& e : fs::directory_iterator(dir / "videos"))
    EXPECT_EQ(e.path().filename().string().find(".part"), std::string::npos) << "a temporary file was left";

  const std::string d = (dir / "videos").string();
  Config config;
  auto videos = registry.Make(
      SourceSpec::Parse("videos:" + d + "/left.avi," + d + "/right.avi;times=" + d + "/left_times.txt," + d +
                        "/right_times.txt"),
      config);
  ReplaySource replay(session);
  PipelineOptions po;
  po.dense_disparity = false;
  Pipeline a(config, po), b(config, po);
  PipelineState sa, sb;
  std::int64_t n = 0;
  double worst_height_diff = 0.0;
  while (std::optional<FramePair> p = videos->Next()) {
    std::optional<FramePair> q = replay.Next();
    ASSERT_TRUE(q);
    EXPECT_EQ(p->t_left_ns, q->t_left_ns) << "frame " << n;
    EXPECT_EQ(p->t_right_ns, q->t_right_ns) << "frame " << n;
    ASSERT_EQ(p->left.size(), q->left.size());
    EXPECT_GT(cv::PSNR(p->left, q->left), 30.0) << "frame " << n;
    EXPECT_GT(cv::PSNR(p->right, q->right), 30.0) << "frame " << n;
    // The same pairs give the same height, within what JPEG moves the landmark's edge.
    const PipelineSnapshot x = a.Step(*p, &sa);
    const PipelineSnapshot y = b.Step(WithoutTruth(*q), &sb);
    ASSERT_FALSE(x.estimates.empty());
    ASSERT_TRUE(x.estimates[0].valid && y.estimates[0].valid) << x.estimates[0].reason;
    worst_height_diff = std::max(worst_height_diff, std::abs(x.estimates[0].h_m - y.estimates[0].h_m));
    ++n;
  }
  EXPECT_EQ(n, r.frames);
  EXPECT_LT(worst_height_diff, 0.01) << "m";
  // A session without any image cannot become a video.
  const std::string none = (dir / "none.qsdb").string();
  o.writer.frames = FrameEncoding::Parse("none");
  RecordSession(none, registry, Config{}, o);
  EXPECT_THROW(ExportVideos(none, (dir / "v2").string()), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qs
