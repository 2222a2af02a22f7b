// The session file end to end: recording through the station runner, the round trip (frames and
// estimates read back bit-exact), the seek (the estimates after a seek equal a straight play's),
// drops when the writer cannot keep up, a process killed mid-recording, and damaged files.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/pipeline/station_runner.h"
#include "core/record/mcap_export.h"
#include "core/record/recorder.h"
#include "core/record/replay_source.h"
#include "core/record/session.h"
#include "core/record/session_reader.h"
#include "core/record/session_writer.h"
#include "core/record/session_tools.h"
#include "core/sim/sim_sources.h"
#include "tests/record/mcap_check.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("qs_session_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

SourceRegistry Registry() {
  SourceRegistry r;
  RegisterSimulatedSources(&r, std::string(QS_SOURCE_DIR) + "/assets");
  RegisterReplaySource(&r);
  return r;
}

PipelineOptions FastOptions() {
  PipelineOptions o;
  o.dense_disparity = false;
  o.poc_surface = false;
  return o;
}

// A 2 s kinematic flight (deterministic), recorded lossless through the runner.
fs::path RecordKinematic(const fs::path& dir, const std::string& frames = "lossless", double seconds = 2.0) {
  const fs::path file = dir / "kinematic.qsdb";
  const SourceRegistry registry = Registry();
  RecordOptions o;
  o.source = SourceSpec::Parse("sim:kinematic");
  o.duration_s = seconds;
  o.writer.frames = FrameEncoding::Parse(frames);
  o.pipeline = FastOptions();
  const RecordResult r = RecordSession(file.string(), registry, Config{}, o);
  EXPECT_TRUE(r.recorder.writer.error.empty()) << r.recorder.writer.error;
  EXPECT_EQ(r.recorder.writer.frames_dropped, 0);
  return file;
}

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

TEST(Session, AFusionStateOfTheEarlierThreeComponentFormReadsIntoTheFirstComponents) {
  // Sessions recorded before the stereo and vergence bias states carry x = (h, v, b) and a 3 x 3
  // P: they read into the first components, the new biases absent; the present form round-trips.
  const std::string old_form =
      R"({"index":4,"t_ns":100,"frames":5,"stereo":{"left":%T,"right":%T},"vergence":{"left":%T,"right":%T},)"
      R"("fusion":{"initialized":true,"t_ns":100,"x":[1.5,0.01,0.002],"P":[1e-4,0,0,0,1e-2,0,0,0,4e-6],)"
      R"("bias_initialized":true,"monocular_sigma_m":0.002,"last_update_ns":100,"rejected_steps":0}})";
  PipelineState fresh;
  const std::string current = PipelineStateToJson(4, 100, fresh);
  // The trackers' JSON as the present writer makes it.
  const std::string key = "\"left\":";
  const std::size_t a = current.find(key) + key.size();
  std::size_t depth = 0, b = a;
  for (; b < current.size(); ++b) {
    if (current[b] == '{') ++depth;
    if (current[b] == '}' && --depth == 0) break;
  }
  const std::string tracker = current.substr(a, b + 1 - a);
  std::string text = old_form;
  for (std::size_t at; (at = text.find("%T")) != std::string::npos;) text.replace(at, 2, tracker);
  const PipelineState s = PipelineStateFromJson(text);
  EXPECT_EQ(s.fusion.x(HeightFusionState::kH), 1.5);
  EXPECT_EQ(s.fusion.x(HeightFusionState::kMonocularBias), 0.002);
  EXPECT_EQ(s.fusion.x(HeightFusionState::kStereoBias), 0.0);
  EXPECT_EQ(s.fusion.P(HeightFusionState::kMonocularBias, HeightFusionState::kMonocularBias), 4e-6);
  EXPECT_EQ(s.fusion.P(HeightFusionState::kStereoBias, HeightFusionState::kStereoBias), 0.0);
  EXPECT_EQ(s.fusion.bias_scale_m, Eigen::Vector3d::Zero());

  PipelineState t = s;
  t.fusion.x(HeightFusionState::kStereoBias) = -0.03;
  t.fusion.P(HeightFusionState::kStereoBias, HeightFusionState::kH) = -2e-4;
  t.fusion.P(HeightFusionState::kH, HeightFusionState::kStereoBias) = -2e-4;
  t.fusion.bias_scale_m = Eigen::Vector3d(0.0, 0.045, 0.0);
  const PipelineState u = PipelineStateFromJson(PipelineStateToJson(4, 100, t));
  EXPECT_EQ(u.fusion.x, t.fusion.x);
  EXPECT_EQ(u.fusion.P, t.fusion.P);
  EXPECT_EQ(u.fusion.bias_scale_m, t.fusion.bias_scale_m);
}

TEST(Session, FramesAndEstimatesReadBackBitExact) {
  const fs::path dir = TempDir("roundtrip");
  const fs::path file = RecordKinematic(dir);
  // The same flight again, frame by frame, and the pipeline over it from a fresh state.
  const SourceRegistry registry = Registry();
  std::unique_ptr<FrameSource> again = registry.Make(SourceSpec::Parse("sim:kinematic"), Config{});
  Pipeline pipeline(Config{}, FastOptions());
  PipelineState state;
  SessionReader reader(file.string());
  EXPECT_EQ(reader.info().frames, "lossless");
  EXPECT_FALSE(reader.info().ended_utc.empty());
  const std::int64_t n = reader.frame_count();
  ASSERT_GE(n, 55);
  std::int64_t t = *reader.first_frame_t_ns() - 1;
  for (std::int64_t k = 0; k < n; ++k) {
    const std::optional<RecordedFrame> f = reader.ReadFrameAfter(t);
    ASSERT_TRUE(f) << "frame " << k;
    const std::optional<FramePair> truth_pair = again->Next();
    ASSERT_TRUE(truth_pair);
    t = f->pair.t_ns;
    EXPECT_EQ(f->index, k);
    EXPECT_EQ(f->pair.t_ns, truth_pair->t_ns);
    EXPECT_EQ(f->pair.t_left_ns, truth_pair->t_left_ns);
    EXPECT_EQ(f->pair.t_right_ns, truth_pair->t_right_ns);
    ASSERT_TRUE(f->has_images);
    EXPECT_TRUE(SameImage(f->pair.left, truth_pair->left)) << "left image of frame " << k;
    EXPECT_TRUE(SameImage(f->pair.right, truth_pair->right)) << "right image of frame " << k;
    EXPECT_EQ(f->pair.attitude.valid, truth_pair->attitude.valid);
    EXPECT_EQ(f->pair.attitude.R_WB, truth_pair->attitude.R_WB);
    EXPECT_EQ(f->pair.attitude.tilt_sigma_rad, truth_pair->attitude.tilt_sigma_rad);
    ASSERT_TRUE(f->pair.truth);
    EXPECT_EQ(f->pair.truth->height_m, truth_pair->truth->height_m);
    EXPECT_EQ(f->pair.truth->X_WS.translation(), truth_pair->truth->X_WS.translation());
    EXPECT_EQ(f->pair.truth->landmark_left.centroid_px, truth_pair->truth->landmark_left.centroid_px);
    // The estimates recorded are those of the pipeline on these frames, to the last bit.
    const PipelineSnapshot snap = pipeline.Step(*truth_pair, &state);
    const std::optional<RecordedEstimates> e = reader.ReadEstimates(t);
    ASSERT_TRUE(e);
    ASSERT_EQ(e->estimates.size(), snap.estimates.size());
    for (std::size_t i = 0; i < snap.estimates.size(); ++i) {
      EXPECT_EQ(e->estimates[i].source, snap.estimates[i].source);
      EXPECT_EQ(e->estimates[i].valid, snap.estimates[i].valid);
      EXPECT_EQ(e->estimates[i].h_m, snap.estimates[i].h_m);
      EXPECT_EQ(e->estimates[i].sigma_m, snap.estimates[i].sigma_m);
      EXPECT_EQ(e->estimates[i].reason, snap.estimates[i].reason);
    }
    // The state checkpoint is the pipeline's state after the frame.
    const std::optional<PipelineState> s = reader.ReadState(t);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->fusion.x, state.fusion.x);
    EXPECT_EQ(s->fusion.P, state.fusion.P);
    EXPECT_EQ(s->stereo.left.last_centroid_px, state.stereo.left.last_centroid_px);
    EXPECT_EQ(s->frames, state.frames);
  }
  EXPECT_FALSE(reader.ReadFrameAfter(t));
  EXPECT_EQ(reader.corrupt_messages(), 0);
  const SessionSummary sum = reader.Summarize();
  EXPECT_EQ(sum.frames, n);
  EXPECT_EQ(sum.frames_with_images, n);
  EXPECT_TRUE(sum.gaps.empty());
  fs::remove_all(dir);
}

// Every estimate a runner publishes over a replay, by frame time.
std::map<std::int64_t, std::vector<HeightEstimate>> Collect(StationRunner* runner, int frames) {
  std::map<std::int64_t, std::vector<HeightEstimate>> out;
  for (int i = 0; i < frames; ++i) {
    runner->Pump();
    const auto snap = runner->Latest();
    if (snap) out[snap->t_ns] = snap->estimates;
  }
  return out;
}

void ExpectSameEstimates(const std::vector<HeightEstimate>& a, const std::vector<HeightEstimate>& b, std::int64_t t) {
  ASSERT_EQ(a.size(), b.size()) << "t_ns " << t;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].valid, b[i].valid) << "t_ns " << t << " " << HeightSourceName(a[i].source);
    EXPECT_EQ(a[i].h_m, b[i].h_m) << "t_ns " << t << " " << HeightSourceName(a[i].source);
    EXPECT_EQ(a[i].sigma_m, b[i].sigma_m) << "t_ns " << t << " " << HeightSourceName(a[i].source);
  }
}

TEST(Session, EstimatesAfterASeekEqualAStraightPlay) {
  const fs::path dir = TempDir("seek");
  const fs::path file = RecordKinematic(dir);
  const SourceRegistry registry = Registry();
  const SourceSpec spec = SourceSpec::Parse("replay:" + file.string());
  StationRunner straight(registry, Config{}, spec, FastOptions(), /*threaded=*/false);
  const auto play = Collect(&straight, 200);
  ASSERT_GE(play.size(), 55u);
  EXPECT_EQ(straight.status().error, "the source ended");
  // The straight replay equals what was recorded live.
  SessionReader reader(file.string());
  for (const auto& [t, est] : play) ExpectSameEstimates(est, reader.ReadEstimates(t)->estimates, t);

  StationRunner seeking(registry, Config{}, spec, FastOptions(), /*threaded=*/false);
  seeking.SetPaused(true);
  seeking.Pump();  // builds the source
  std::vector<std::int64_t> times;
  for (const auto& [t, est] : play) times.push_back(t);
  const std::int64_t t0 = times.front();
  std::mt19937 rng(7);
  for (int trial = 0; trial < 8; ++trial) {
    const std::size_t k = std::uniform_int_distribution<std::size_t>(0, times.size() - 4)(rng);
    // Somewhere inside frame k's period: the seek lands on frame k.
    seeking.Seek(1e-9 * static_cast<double>(times[k] + 1000) );
    seeking.Pump();
    auto snap = seeking.Latest();
    ASSERT_TRUE(snap);
    ASSERT_EQ(snap->t_ns, times[k]) << "trial " << trial;
    ExpectSameEstimates(snap->estimates, play.at(times[k]), times[k]);
    ASSERT_TRUE(seeking.status().playback);
    EXPECT_EQ(seeking.status().playback->frame, static_cast<std::int64_t>(k) + 1);
    // Two frames on, one back: still the straight play's.
    seeking.StepFrames(2);
    seeking.Pump();
    snap = seeking.Latest();
    ASSERT_EQ(snap->t_ns, times[k + 2]);
    ExpectSameEstimates(snap->estimates, play.at(times[k + 2]), times[k + 2]);
    seeking.StepFrames(-1);
    seeking.Pump();
    snap = seeking.Latest();
    ASSERT_EQ(snap->t_ns, times[k + 1]);
    ExpectSameEstimates(snap->estimates, play.at(times[k + 1]), times[k + 1]);
  }
  (void)t0;
  fs::remove_all(dir);
}

TEST(Session, AReplayUnderOtherThresholdsWarmsUpAndDiffers) {
  const fs::path dir = TempDir("whatif");
  const fs::path file = RecordKinematic(dir);
  Config other;
  other.hsv.s_lo = 250;  // almost nothing is red enough: the landmark is lost
  const ReplayComparison c = ReplaySession(file.string(), other, FastOptions(), ReplayOptions{});
  EXPECT_FALSE(c.state_restored);
  ASSERT_FALSE(c.estimators.empty());
  const ReplayComparison same = ReplaySession(file.string(), Config{}, FastOptions(), ReplayOptions{});
  EXPECT_TRUE(same.state_restored);
  for (const EstimatorComparison& s : same.estimators) {
    ASSERT_TRUE(s.rmse_rerun_vs_recorded_m) << s.source;
    EXPECT_EQ(*s.rmse_rerun_vs_recorded_m, 0.0) << s.source;
    EXPECT_EQ(s.valid_rerun, s.valid_recorded);
    ASSERT_TRUE(s.rmse_rerun_vs_truth_m);
    EXPECT_LT(*s.rmse_rerun_vs_truth_m, 0.01) << s.source;
  }
  for (const EstimatorComparison& s : c.estimators) {
    EXPECT_LT(s.valid_rerun, s.valid_recorded) << s.source << ": the strict thresholds lose the landmark";
  }
  // The outputs.
  WriteReplayComparison(c, file.string(), "other.yaml", (dir / "out").string());
  for (const char* f : {"comparison.csv", "summary.json", "comparison.png"}) EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  fs::remove_all(dir);
}

// A replayed frame says what JPEG quality its images went through: a camera's MJPG bytes (stored
// as they came) theirs, read from the stored bytes; a frame the recorder stored as jpeg:Q, Q from
// its bytes; images stored lossless the live frame's (the simulator's MJPG effect: no bytes), from
// the frame header; 0 stays 0.
TEST(Session, AReplayedFrameSaysWhatJpegQualityItsImagesWentThrough) {
  const fs::path dir = TempDir("jpeg_quality");
  cv::Mat image(48, 64, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  auto jpeg = [&](int quality) {
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
    return std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
  };
  auto at = [](std::int64_t t_ns) {
    FramePair p;
    p.t_ns = p.t_left_ns = p.t_right_ns = t_ns;
    return p;
  };
  FramePair camera = at(1000);  // an MJPG camera's frame
  camera.left_jpeg = jpeg(65);
  camera.right_jpeg = jpeg(72);
  camera.left = cv::imdecode(*camera.left_jpeg, cv::IMREAD_COLOR);
  camera.right = cv::imdecode(*camera.right_jpeg, cv::IMREAD_COLOR);
  camera.left_jpeg_quality = 65;
  camera.right_jpeg_quality = 72;
  FramePair simulated = at(2000);  // the simulator's MJPG effect: pixels only
  simulated.left = simulated.right = image;
  simulated.left_jpeg_quality = 80;
  simulated.right_jpeg_quality = 60;
  FramePair clean = at(3000);
  clean.left = clean.right = image;
  struct Expect {
    std::string frames;
    std::array<std::pair<int, int>, 3> quality;  // camera, simulated, clean
  };
  for (const Expect& e : {Expect{"lossless", {{{65, 72}, {80, 60}, {0, 0}}}},
                          Expect{"jpeg:90", {{{65, 72}, {90, 90}, {90, 90}}}},
                          Expect{"none", {{{65, 72}, {80, 60}, {0, 0}}}}}) {
    const fs::path file = dir / ("q_" + e.frames.substr(0, 4) + ".qsdb");
    SessionWriterOptions o;
    o.frames = FrameEncoding::Parse(e.frames);
    {
      SessionWriter w(file.string(), SessionInfo{}, o);
      w.WriteFrame(0, camera);
      w.WriteFrame(1, simulated);
      w.WriteFrame(2, clean);
      ASSERT_TRUE(w.Close()) << w.stats().error;
    }
    SessionReader reader(file.string());
    std::int64_t t = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      const std::optional<RecordedFrame> f = reader.ReadFrameAfter(t);
      ASSERT_TRUE(f) << e.frames << " frame " << k;
      t = f->pair.t_ns;
      EXPECT_EQ(f->pair.left_jpeg_quality, e.quality[k].first) << e.frames << " frame " << k;
      EXPECT_EQ(f->pair.right_jpeg_quality, e.quality[k].second) << e.frames << " frame " << k;
      EXPECT_EQ(f->has_images, e.frames != "none");
    }
  }
  // The header field: written, read back, range-checked; a file from before it reads 0.
  FrameMessageHeader h;
  h.codec = "lossless";
  h.left_jpeg_quality = 55;
  h.right_jpeg_quality = 56;
  const std::vector<std::uint8_t> packed = PackFrameMessage(h, {}, {});
  const FrameMessageView back = UnpackFrameMessage(packed.data(), packed.size());
  EXPECT_EQ(back.header.left_jpeg_quality, 55);
  EXPECT_EQ(back.header.right_jpeg_quality, 56);
  auto with_header = [](std::string text) {
    std::vector<std::uint8_t> m = {'Q', 'S', 'F', 'P', 0, 0, 0, 0};
    for (int i = 0; i < 4; ++i) m[4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(text.size() >> (8 * i));
    m.insert(m.end(), text.begin(), text.end());
    return m;
  };
  std::string text(packed.begin() + 8, packed.end());
  for (const char* key : {"\"left_jpeg_quality\":55,", "\"right_jpeg_quality\":56,"}) {
    const std::size_t pos = text.find(key);
    ASSERT_NE(pos, std::string::npos) << text;
    text.erase(pos, std::string(key).size());
  }
  const std::vector<std::uint8_t> old = with_header(text);
  EXPECT_EQ(UnpackFrameMessage(old.data(), old.size()).header.left_jpeg_quality, 0);
  std::string bad(packed.begin() + 8, packed.end());
  bad.replace(bad.find("56"), 2, "101");
  const std::vector<std::uint8_t> refused = with_header(bad);
  try {
    UnpackFrameMessage(refused.data(), refused.size());
    ADD_FAILURE() << "quality 101 accepted";
  } catch (const SessionError& err) {
    EXPECT_NE(std::string(err.what()).find("right_jpeg_quality"), std::string::npos) << err.what();
  }
  fs::remove_all(dir);
}

TEST(SessionWriter, DropsImagesNotEstimatesWhenTheDiskCannotKeepUp) {
  const fs::path dir = TempDir("drops");
  const fs::path file = dir / "drops.qsdb";
  SessionWriterOptions o;
  o.max_queued_frames = 2;
  // A writer stalled for 0.4 s after its first commit, as a slow disk would.
  std::atomic<int> commits{0};
  o.on_commit = [&](std::int64_t) {
    if (commits++ == 0) std::this_thread::sleep_for(std::chrono::milliseconds(400));
  };
  const SourceRegistry registry = Registry();
  std::unique_ptr<FrameSource> src = registry.Make(SourceSpec::Parse("sim:kinematic"), Config{});
  std::vector<FramePair> pairs;
  for (int i = 0; i < 12; ++i) pairs.push_back(*src->Next());
  {
    SessionWriter w(file.string(), SessionInfo{}, o);
    w.WriteFrame(0, pairs[0]);
    w.Write(channel::kEvents, pairs[0].t_ns, EventToJson({pairs[0].t_ns, "note", "first"}));
    while (commits.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    for (int i = 1; i < 12; ++i) {
      w.WriteFrame(i, pairs[static_cast<std::size_t>(i)]);
      w.Write(channel::kEvents, pairs[static_cast<std::size_t>(i)].t_ns, EventToJson({pairs[static_cast<std::size_t>(i)].t_ns, "note", std::to_string(i)}));
    }
    EXPECT_TRUE(w.Close());
    const SessionWriterStats s = w.stats();
    EXPECT_GE(s.frames_dropped, 8);  // 11 frames while stalled, 2 may wait
    EXPECT_EQ(s.frames_written + s.frames_dropped, 12);
  }
  SessionReader reader(file.string());
  const SessionSummary sum = reader.Summarize();
  EXPECT_EQ(sum.frames, 12);  // every frame's message is there...
  EXPECT_GE(sum.frames_dropped, 8);  // ...the dropped ones without images, marked
  EXPECT_EQ(sum.frames_with_images + sum.frames_dropped, 12);
  EXPECT_EQ(reader.Events().size(), 12u);  // no event dropped
  EXPECT_EQ(reader.info().frames_dropped, sum.frames_dropped);
  fs::remove_all(dir);
}

// Runs the CLI recording a simulated flight, kills it with SIGKILL `kill_after_s` after its first
// commit (starting up takes a while on a loaded machine), and returns the commit counts it
// printed with the time each arrived (s since the start).
struct KilledRun {
  std::vector<std::pair<double, std::int64_t>> commits;
  double killed_at_s = 0.0;
};
KilledRun RecordAndKill(const fs::path& file, const std::string& frames, double kill_after_s) {
  int out[2];
  EXPECT_EQ(::pipe(out), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::close(out[0]);
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 2);
    ::execl(QS_CLI, QS_CLI, "record", "--duration", "600", "--frames", frames.c_str(), "--commit-log",
            file.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(out[1]);
  KilledRun run;
  const auto start = std::chrono::steady_clock::now();
  auto now_s = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::string buffer;
  double deadline = 120.0;  // no commit in two minutes: give up (the expectations below fail)
  while (now_s() < deadline) {
    pollfd p{out[0], POLLIN, 0};
    if (::poll(&p, 1, 5) > 0 && (p.revents & POLLIN)) {
      char chunk[512];
      const ssize_t n = ::read(out[0], chunk, sizeof chunk);
      if (n <= 0) break;
      buffer.append(chunk, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buffer.find('\n')) != std::string::npos) {
        const std::string line = buffer.substr(0, nl);
        buffer.erase(0, nl + 1);
        long long c = 0;
        if (std::sscanf(line.c_str(), "committed %lld", &c) == 1) {
          if (run.commits.empty()) deadline = now_s() + kill_after_s;
          run.commits.emplace_back(now_s(), c);
        }
      }
    }
  }
  ::kill(pid, SIGKILL);
  run.killed_at_s = now_s();
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(out[0]);
  EXPECT_TRUE(WIFSIGNALED(status)) << "the recorder ended before it was killed";
  return run;
}

TEST(Session, AKilledRecorderLeavesEveryMessageCommittedBeforeTheKill) {
  const fs::path dir = TempDir("crash");
  std::mt19937 rng(20261218);
  const char* frames[] = {"jpeg:75", "lossless", "jpeg:90"};
  for (int seed = 0; seed < 3; ++seed) {
    const fs::path file = dir / ("crash" + std::to_string(seed) + ".qsdb");
    const double kill_at = std::uniform_real_distribution<double>(1.0, 2.5)(rng);
    const KilledRun run = RecordAndKill(file, frames[seed], kill_at);
    // The commits reported at least 0.5 s before the kill must all be in the file.
    std::int64_t must_have = 0;
    for (const auto& [t, c] : run.commits)
      if (t <= run.killed_at_s - 0.5) must_have = c;
    ASSERT_GT(must_have, 0) << "seed " << seed << ": nothing committed in " << kill_at << " s";
    SessionReader reader(file.string());  // opens: the write-ahead log is folded in
    EXPECT_TRUE(reader.info().ended_utc.empty()) << "the session was cut off, not closed";
    const SessionSummary s = reader.Summarize();
    std::int64_t messages = 0;
    for (const ChannelSummary& c : s.channels) messages += c.count;
    EXPECT_GE(messages, must_have) << "seed " << seed;
    EXPECT_EQ(s.corrupt_messages, 0) << "seed " << seed;
    // Every frame there is whole: it decodes, images and all.
    std::int64_t t = *reader.first_frame_t_ns() - 1, decoded = 0;
    while (auto f = reader.ReadFrameAfter(t)) {
      EXPECT_TRUE(f->has_images);
      EXPECT_EQ(f->pair.left.cols, 640);
      t = f->pair.t_ns;
      ++decoded;
    }
    EXPECT_EQ(decoded, s.frames) << "seed " << seed;
    EXPECT_EQ(reader.corrupt_messages(), 0) << "seed " << seed;
    // And it replays.
    ReplaySource replay(file.string());
    EXPECT_TRUE(replay.Next());
  }
  fs::remove_all(dir);
}

TEST(Session, ExportsAnMcapThatFoxglovesReaderReads) {
  const fs::path dir = TempDir("mcap");
  const fs::path file = RecordKinematic(dir, "jpeg:85", 1.0);
  const fs::path mcap = dir / "out.mcap";
  SessionReader reader(file.string());
  const McapExportStats stats = ExportMcap(reader, mcap.string());
  const std::int64_t frames = reader.frame_count();
  const nlohmann::json j = mcap_test::RunMcapCheck(mcap.string());
  EXPECT_TRUE(j["errors"].empty()) << j.dump();
  EXPECT_EQ(j["messageCount"], stats.messages);
  EXPECT_EQ(j["timeOrdered"], true);
  EXPECT_EQ(j["jsonValid"], true);
  std::map<std::string, std::pair<std::string, std::int64_t>> channels;
  for (const auto& c : j["channels"]) channels[c["topic"]] = {c["schemaName"], c["count"]};
  EXPECT_EQ(channels["/camera/left"], std::make_pair(std::string("foxglove.CompressedImage"), frames));
  EXPECT_EQ(channels["/camera/right"], std::make_pair(std::string("foxglove.CompressedImage"), frames));
  EXPECT_EQ(channels["/pose/true"], std::make_pair(std::string("foxglove.PoseInFrame"), frames));
  EXPECT_EQ(channels["/pose/estimated"].first, "foxglove.PoseInFrame");
  EXPECT_EQ(channels["/estimates"], std::make_pair(std::string("qs.Estimates"), frames));
  EXPECT_EQ(channels["/tracks"].second, frames);
  EXPECT_GE(channels["/events"].second, 1);
  // The CSV export, too.
  ExportCsv(reader, (dir / "csv").string());
  std::ifstream est(dir / "csv" / "estimates.csv");
  std::string line;
  std::int64_t lines = 0;
  while (std::getline(est, line)) ++lines;
  EXPECT_EQ(lines, 1 + 3 * frames);  // a header, then stereo, monocular and fused of every frame
  fs::remove_all(dir);
}

void Exec(const fs::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

std::string OpenError(const fs::path& file) {
  try {
    SessionReader r(file.string());
  } catch (const SessionError& e) {
    return e.what();
  }
  return "";
}

TEST(Session, BadFilesGetOneClearLine) {
  const fs::path dir = TempDir("bad");
  EXPECT_NE(OpenError(dir / "missing.qsdb").find("no such file"), std::string::npos);
  EXPECT_NE(OpenError(dir).find("not a regular file"), std::string::npos);
  std::ofstream(dir / "text.qsdb") << "hello, this is not a database\n";
  EXPECT_NE(OpenError(dir / "text.qsdb").find("not a session file"), std::string::npos);
  std::ofstream(dir / "empty.qsdb");
  EXPECT_NE(OpenError(dir / "empty.qsdb").find("not a session file"), std::string::npos);
  Exec(dir / "other.db", "CREATE TABLE t(x)");
  EXPECT_NE(OpenError(dir / "other.db").find("not a quadsight session"), std::string::npos);

  const fs::path good = RecordKinematic(dir, "jpeg:80", 1.0);
  const fs::path newer = dir / "newer.qsdb";
  fs::copy_file(good, newer);
  Exec(newer, "UPDATE session SET value = '99' WHERE key = 'schema_version'");
  EXPECT_NE(OpenError(newer).find("newer quadsight (session schema 99; this program reads up to 1)"), std::string::npos)
      << OpenError(newer);

  // A truncated file: an error line, or a session whose intact part reads; never a crash.
  const fs::path cut = dir / "cut.qsdb";
  {
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  const std::string cut_error = OpenError(cut);
  if (cut_error.empty()) {
    SessionReader r(cut.string());
    (void)r.Summarize();
  } else {
    EXPECT_NE(cut_error.find(cut.string()), std::string::npos);
  }

  // A message whose bytes changed after its CRC was written: left out, counted, the rest plays.
  const fs::path flipped = dir / "flipped.qsdb";
  fs::copy_file(good, flipped);
  std::int64_t frames = 0;
  {
    SessionReader r(good.string());
    frames = r.frame_count();
  }
  Exec(flipped,
       "UPDATE messages SET data = CAST(substr(data, 1, 30) || 'X' || substr(data, 32) AS BLOB) WHERE id = (SELECT "
       "id FROM messages WHERE channel = 1 ORDER BY t_ns LIMIT 1 OFFSET 3)");
  ReplaySource replay(flipped.string());
  std::int64_t played = 0;
  while (replay.Next()) ++played;
  EXPECT_EQ(played, frames - 1);
  // Counted where it was met: the read-ahead thread's connection (was 0: only the main one's).
  EXPECT_EQ(replay.corrupt_messages(), 1);
  EXPECT_EQ(replay.skipped_frames(), 1);

  // A frame whose image bytes are garbage under a correct CRC (written so by a broken recorder):
  // the strict decoder refuses it, it is left out and counted like a CRC failure.
  for (const std::string codec : {"jpeg:80", "lossless"}) {
    const fs::path garbage_dir = dir / ("garbage_" + codec.substr(0, 4));
    fs::create_directories(garbage_dir);
    const fs::path garbage = RecordKinematic(garbage_dir, codec, 1.0);
    std::int64_t garbage_frames = 0;
    {
      SessionReader r(garbage.string());
      garbage_frames = r.frame_count();
    }
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(garbage.string().c_str(), &db), SQLITE_OK);
    sqlite3_stmt* q = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT id, data FROM messages WHERE channel = 1 ORDER BY t_ns LIMIT 1 OFFSET 2",
                                 -1, &q, nullptr),
              SQLITE_OK);
    ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
    const std::int64_t id = sqlite3_column_int64(q, 0);
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(q, 1));
    std::vector<std::uint8_t> data(p, p + sqlite3_column_bytes(q, 1));
    sqlite3_finalize(q);
    const std::uint32_t header = data[4] | (data[5] << 8) | (data[6] << 16) | (std::uint32_t{data[7]} << 24);
    std::mt19937 rng(7);
    for (std::size_t i = 8 + header + 700; i + 4 < data.size(); ++i) data[i] = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(sqlite3_prepare_v2(db, "UPDATE messages SET data = ?1, crc32 = ?2 WHERE id = ?3", -1, &q, nullptr), SQLITE_OK);
    sqlite3_bind_blob(q, 1, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
    sqlite3_bind_int64(q, 2, MessageCrc(data.data(), data.size()));
    sqlite3_bind_int64(q, 3, id);
    ASSERT_EQ(sqlite3_step(q), SQLITE_DONE);
    sqlite3_finalize(q);
    sqlite3_close(db);
    ReplaySource garbage_replay(garbage.string());
    std::int64_t garbage_played = 0;
    while (garbage_replay.Next()) ++garbage_played;
    EXPECT_EQ(garbage_played, garbage_frames - 1) << codec;
    EXPECT_EQ(garbage_replay.corrupt_messages(), 1) << codec;
  }

  // A session without images: info reads it, replay says why it cannot.
  const fs::path none_dir = dir / "none";
  fs::create_directories(none_dir);
  const fs::path none = RecordKinematic(none_dir, "none", 1.0);
  try {
    ReplaySource r(none.string());
    ADD_FAILURE() << "a --frames none session replayed";
  } catch (const SessionError& e) {
    EXPECT_NE(std::string(e.what()).find("--frames none"), std::string::npos) << e.what();
  }
  SessionReader none_reader(none.string());
  EXPECT_GT(none_reader.Summarize().frames, 20);
  EXPECT_EQ(none_reader.Summarize().frames_with_images, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qs
