// The camera-pair sources (core/hw/camera_pair_source.h, hw_sources.h, video_camera.h,
// camera_reader.h): two videos written here with known frame times, a side-by-side video, a
// camera that does not exist, a camera lost and back (a fake Camera), the USB-bus message.
#include "core/hw/camera_pair_source.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "core/hw/camera.h"
#include "core/hw/hw_sources.h"
#include "core/hw/image_folder_source.h"
#include "core/hw/video_camera.h"
#include "core/pipeline/source_registry.h"
#include "core/pipeline/station_runner.h"
#include "core/sim/simulated_source.h"

namespace qs {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "qs_camera_pair_" + name;
}

// Frame i of a test video: grey level 10 + 10 i (so a pair's frames can be told apart after MJPG)
// and a red disk.
cv::Mat TestFrame(int i, cv::Size size = {160, 120}) {
  cv::Mat m(size, CV_8UC3, cv::Scalar::all(10 + 10 * i));
  cv::circle(m, {size.width / 2, size.height / 2}, size.height / 5, cv::Scalar(40, 30, 200),
             cv::FILLED);
  return m;
}

double CornerLevel(const cv::Mat& m) {
  return cv::mean(m(cv::Rect(0, 0, 16, 16)))[0];
}

void WriteVideo(const std::string& path, int frames, const std::function<cv::Mat(int)>& frame) {
  const cv::Mat first = frame(0);
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, first.size());
  ASSERT_TRUE(w.isOpened()) << path;
  for (int i = 0; i < frames; ++i) w.write(frame(i));
}

void WriteTimes(const std::string& path, const std::vector<std::int64_t>& ns, bool seconds) {
  std::ofstream out(path);
  out << "# frame times\n";
  for (std::int64_t t : ns) {
    char line[64];
    if (seconds)
      std::snprintf(line, sizeof line, "%.9f\n", static_cast<double>(t) * 1e-9);  // exact to the ns
    else
      std::snprintf(line, sizeof line, "%lld\n", static_cast<long long>(t));
    out << line;
  }
}

SourceRegistry Registry() {
  SourceRegistry r;
  RegisterHardwareSources(&r);
  return r;
}

TEST(CameraFailure, ENOSPCSaysTheUsbBusIsFullAndWhatToDo) {
  for (const std::string& m :
       {DescribeCameraFailure("/dev/video2", ENOSPC, ""),
        DescribeCameraFailure("/dev/video2", 0, "VIDIOC_STREAMON: No space left on device")}) {
    EXPECT_NE(m.find("/dev/video2"), std::string::npos) << m;
    EXPECT_NE(m.find("USB bus is full"), std::string::npos) << m;
    EXPECT_NE(m.find("MJPG"), std::string::npos) << m;
    EXPECT_NE(m.find("lower size"), std::string::npos) << m;
    EXPECT_NE(m.find("another USB port"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  const std::string other = DescribeCameraFailure("/dev/video5", EBUSY, "");
  EXPECT_EQ(other.find("USB bus"), std::string::npos) << other;
  EXPECT_NE(other.find("busy"), std::string::npos) << other;
  EXPECT_NE(DescribeCameraFailure("/dev/video9", ENOENT, "").find("no such device"),
            std::string::npos);
}

TEST(FrameTimes, SecondsAndNanosecondsAndBadLines) {
  const std::string path = TempPath("times.txt");
  {
    std::ofstream out(path);
    out << "# t\n0.5\n\n1500000000\n2.25e0\n";
  }
  EXPECT_EQ(LoadFrameTimes(path),
            (std::vector<std::int64_t>{500'000'000, 1'500'000'000, 2'250'000'000}));
  {
    std::ofstream out(path);
    out << "0.1\n0.2\nabc\n";
  }
  try {
    LoadFrameTimes(path);
    ADD_FAILURE() << "accepted 'abc'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3:"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(path);
    out << "0.2\n0.1\n";
  }
  EXPECT_THROW(LoadFrameTimes(path), std::invalid_argument);
}

// Two videos whose times file gives the right camera a skew of 5 ms for frames 0-9 and 12 ms for
// 10-19; with max_skew_ms=8 the first ten pair with their known skew and the last ten are
// rejected and counted.
TEST(CameraPairSource, TwoVideosPairWithTheKnownSkewAndRejectBeyondTheLimit) {
  const std::string l = TempPath("l.avi"), r = TempPath("r.avi"), tl = TempPath("tl.txt"),
                    tr = TempPath("tr.txt");
  WriteVideo(l, 20, [](int i) { return TestFrame(i); });
  WriteVideo(r, 20, [](int i) { return TestFrame(i); });
  std::vector<std::int64_t> left_ns, right_ns;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t t = 1'000'000'000LL + i * 33'333'333LL;
    left_ns.push_back(t);
    right_ns.push_back(t + (i < 10 ? 5 : 12) * kMs);
  }
  WriteTimes(tl, left_ns, false);
  WriteTimes(tr, right_ns, true);
  auto source = Registry().Make(
      SourceSpec::Parse("videos:" + l + "," + r + ";times=" + tl + "," + tr + ";max_skew_ms=8"),
      Config{});
  auto* reporter = dynamic_cast<DeviceReporter*>(source.get());
  ASSERT_NE(reporter, nullptr);
  EXPECT_EQ(source->rig(), RigKind::kStereo);
  EXPECT_FALSE(source->stereo_rig());  // uncalibrated: the config's rig
  std::vector<FramePair> pairs;
  std::vector<double> pacing;
  while (std::optional<FramePair> p = source->Next()) {
    pairs.push_back(*p);
    pacing.push_back(source->pacing_period_s());
    ASSERT_LT(pairs.size(), 100u);
  }
  ASSERT_EQ(pairs.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    const FramePair& p = pairs[static_cast<std::size_t>(i)];
    EXPECT_EQ(p.t_left_ns, left_ns[static_cast<std::size_t>(i)]);
    EXPECT_EQ(p.t_right_ns, right_ns[static_cast<std::size_t>(i)]);
    EXPECT_EQ(p.t_ns, p.t_left_ns);
    EXPECT_FALSE(p.attitude.valid);
    EXPECT_FALSE(p.truth);
    ASSERT_EQ(p.left.type(), CV_8UC3);
    EXPECT_NEAR(CornerLevel(p.left), 10 + 10 * i, 4.0) << i;  // frame i of each file
    EXPECT_NEAR(CornerLevel(p.right), 10 + 10 * i, 4.0) << i;
    if (i < 9) {
      EXPECT_NEAR(pacing[static_cast<std::size_t>(i)], 0.0333333, 1e-6);  // the files' own times
    }
  }
  const std::vector<DeviceStatus> st = reporter->device_status();
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[2].kind, "pair");
  EXPECT_EQ(st[2].frames, 10);
  EXPECT_EQ(st[2].rejected, 10);
  EXPECT_NEAR(st[2].max_skew_ms, 5.0, 1e-6);
  EXPECT_EQ(st[0].frames, 20);
  EXPECT_EQ(st[1].frames, 20);
}

TEST(CameraPairSource, TheDefaultLimitIsHalfAFramePeriod) {
  const std::string l = TempPath("dl.avi"), r = TempPath("dr.avi"), tl = TempPath("dtl.txt"),
                    tr = TempPath("dtr.txt");
  WriteVideo(l, 6, [](int i) { return TestFrame(i); });
  WriteVideo(r, 6, [](int i) { return TestFrame(i); });
  std::vector<std::int64_t> a, b;
  for (int i = 0; i < 6; ++i) {
    a.push_back(i * 33'333'333LL);
    b.push_back(i * 33'333'333LL +
                (i % 2 == 0 ? 15 : 18) * kMs);  // 15 ms pairs; 18 ms nearer the next left
  }
  WriteTimes(tl, a, false);
  WriteTimes(tr, b, false);
  auto source = Registry().Make(
      SourceSpec::Parse("videos:" + l + "," + r + ";times=" + tl + "," + tr), Config{});
  int n = 0;
  while (std::optional<FramePair> p = source->Next()) {
    EXPECT_LE(std::llabs(p->t_right_ns - p->t_left_ns), 16'666'667);
    ++n;
  }
  EXPECT_GT(n, 0);
  const auto st = dynamic_cast<DeviceReporter*>(source.get())->device_status();
  EXPECT_EQ(st[2].details[0].first, "max_skew_ms");
  EXPECT_NEAR(std::stod(st[2].details[0].second), 16.6667, 1e-3);
}

// A rendered hover at a known height, recorded as two MJPG videos with the simulator's frame
// times, played through the station runner: the stereo estimate from the videos is the true
// height (the pairs are the rendered ones, exposure times and all), and the source ends.
TEST(CameraPairSource, RecordedSimulatedPairsGiveTheTrueHeightThroughTheRunner) {
  Config config;
  config.simulation.hover_height_m = 1.2;
  SimulatedFrameSource sim(config, RigKind::kStereo);
  const std::string l = TempPath("hl.avi"), r = TempPath("hr.avi"), tl = TempPath("htl.txt"),
                    tr = TempPath("htr.txt");
  std::vector<std::int64_t> left_ns, right_ns;
  std::vector<double> truth_m;
  {
    cv::VideoWriter wl, wr;
    for (int i = 0; i < 12; ++i) {
      const std::optional<FramePair> p = sim.Next();
      ASSERT_TRUE(p && p->truth);
      if (!wl.isOpened()) {
        wl.open(l, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, p->left.size());
        wr.open(r, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, p->right.size());
      }
      wl.write(p->left);
      wr.write(p->right);
      left_ns.push_back(p->t_left_ns +
                        1);  // + 1 ns: the first time is 0, keep it positive and distinct
      right_ns.push_back(p->t_right_ns + 1);
      truth_m.push_back(p->truth->height_m);
    }
  }
  WriteTimes(tl, left_ns, false);
  WriteTimes(tr, right_ns, false);
  const SourceRegistry registry = Registry();
  PipelineOptions options;
  options.dense_disparity = false;
  StationRunner runner(registry, config,
                       SourceSpec::Parse("videos:" + l + "," + r + ";times=" + tl + "," + tr),
                       options,
                       /*threaded=*/false);
  int frames = 0;
  for (int turn = 0; turn < 40 && frames < 12; ++turn) {
    runner.Pump();
    const RunnerStatus st = runner.status();
    if (st.frames == frames) continue;
    frames = static_cast<int>(st.frames);
    const auto snap = runner.Latest();
    ASSERT_TRUE(snap);
    EXPECT_EQ(snap->t_ns, left_ns[static_cast<std::size_t>(frames - 1)]);
    EXPECT_FALSE(snap->truth);  // a recording carries none
    bool stereo = false;
    for (const HeightEstimate& e : snap->estimates) {
      if (e.source != HeightSource::kStereo) continue;
      stereo = true;
      ASSERT_TRUE(e.valid) << e.reason;
      EXPECT_NEAR(e.h_m, truth_m[static_cast<std::size_t>(frames - 1)], 0.02 * truth_m[0])
          << "frame " << frames;
    }
    EXPECT_TRUE(stereo);
    ASSERT_EQ(st.devices.size(), 3u);
    EXPECT_EQ(st.devices[2].rejected, 0);
  }
  EXPECT_EQ(frames, 12);
  runner.Pump();
  EXPECT_FALSE(runner.status().running);
  EXPECT_EQ(runner.status().error, "the source ended");
}

TEST(CameraPairSource, ASideBySideVideoSplitsIntoTheTwoHalves) {
  const std::string path = TempPath("sbs.avi");
  WriteVideo(path, 8, [](int i) {
    cv::Mat m(120, 320, CV_8UC3);
    m.colRange(0, 160).setTo(cv::Scalar::all(20 + 10 * i));
    m.colRange(160, 320).setTo(cv::Scalar::all(200 - 10 * i));
    return m;
  });
  auto source = Registry().Make(SourceSpec::Parse("video:" + path), Config{});
  int i = 0;
  while (std::optional<FramePair> p = source->Next()) {
    ASSERT_EQ(p->left.size(), cv::Size(160, 120));
    ASSERT_EQ(p->right.size(), cv::Size(160, 120));
    EXPECT_NEAR(cv::mean(p->left)[0], 20 + 10 * i, 4.0) << i;
    EXPECT_NEAR(cv::mean(p->right)[0], 200 - 10 * i, 4.0) << i;
    EXPECT_EQ(p->t_left_ns, p->t_right_ns);
    ++i;
  }
  EXPECT_EQ(i, 8);
}

TEST(CameraPairSource, LiveVideosPlayThroughTheReaderThreads) {
  const std::string l = TempPath("ll.avi"), r = TempPath("lr.avi");
  WriteVideo(l, 10, [](int i) { return TestFrame(i); });
  WriteVideo(r, 10, [](int i) { return TestFrame(i); });
  auto source = Registry().Make(SourceSpec::Parse("videos:" + l + "," + r + ";live=1"), Config{});
  EXPECT_EQ(source->pacing_period_s(), 0.0);
  int n = 0;
  std::int64_t last = 0;
  for (;;) {
    std::optional<FramePair> p;
    try {
      p = source->Next();
    } catch (const FrameTimeout&) {
      continue;  // a loaded machine; the stream goes on
    }
    if (!p) break;
    EXPECT_GT(p->t_ns, last);
    last = p->t_ns;
    EXPECT_EQ(p->t_left_ns, p->t_right_ns);  // the same frame times, one epoch
    ++n;
    ASSERT_LT(n, 100);
  }
  EXPECT_GE(n, 1);  // newest-frame readers may drop frames under load; never more than written
  EXPECT_LE(n, 10);
}

TEST(CameraPairSource, BadSpecsNameTheOption) {
  const SourceRegistry reg = Registry();
  auto message = [&](const std::string& spec) {
    try {
      reg.Make(SourceSpec::Parse(spec), Config{});
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message("cameras:0,1;fsp=30").find("unknown option 'fsp'"), std::string::npos);
  EXPECT_NE(message("videos:a.avi").find("two video files"), std::string::npos);
  EXPECT_NE(message("videos:a.avi,b.avi;max_skew_ms=-1").find("max_skew_ms"), std::string::npos);
  EXPECT_NE(message("videos:/nonexistent/a.avi,/nonexistent/b.avi")
                .find("/nonexistent/a.avi: no such file"),
            std::string::npos);
  EXPECT_NE(message("cameras:0,1;attitude=1,2").find("roll,pitch,yaw"), std::string::npos);
  EXPECT_NE(message("cameras:0,1;fourcc=MJ").find("fourcc"), std::string::npos);
  try {
    reg.Make(SourceSpec::Parse("cameras:0,1", RigKind::kVergence), Config{});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stereo rig"), std::string::npos);
  }
}

TEST(CameraPairSource, CamerasThatDoNotExistGiveOneClearLine) {
  try {
    Registry().Make(SourceSpec::Parse("cameras:/dev/video97,/dev/video98"), Config{});
    ADD_FAILURE() << "opened /dev/video97";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("/dev/video97"), std::string::npos) << m;
    EXPECT_NE(m.find("no such device"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

TEST(CameraPairSource, AFixedAttitudeIsGivenToEveryPair) {
  const std::string path = TempPath("att.avi");
  WriteVideo(path, 2, [](int) { return cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(90)); });
  auto source = Registry().Make(SourceSpec::Parse("video:" + path + ";attitude=0,10,0"), Config{});
  const std::optional<FramePair> p = source->Next();
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->attitude.valid);
  // Pitch 10 deg about y: R_WB(2, 0) = -sin(pitch).
  EXPECT_NEAR(p->attitude.R_WB(2, 0), -std::sin(10 * M_PI / 180), 1e-12);
}

// A camera the test drives: frames pushed, unplugged and plugged back.
class FakeCamera : public Camera {
 public:
  struct Control {
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<CameraFrame> frames;
    bool plugged = true, cancelled = false;
    cv::Size size{64, 48};   // what size() reports (0x0: unknown before a frame)
    cv::Size frame{64, 48};  // what the frames are
    int failed_opens = 0;
  };
  FakeCamera(std::string name, std::shared_ptr<Control> c)
      : name_(std::move(name)), c_(std::move(c)) {}
  std::string name() const override { return name_; }
  std::string Open() override {
    std::lock_guard<std::mutex> lock(c_->mutex);
    if (c_->plugged) return "";
    ++c_->failed_opens;
    c_->cv.notify_all();
    return name_ + ": the device is gone (unplugged)";
  }
  void Close() override {}
  CameraRead Read(CameraFrame* frame, std::string* error) override {
    std::unique_lock<std::mutex> lock(c_->mutex);
    c_->cv.wait(lock, [&] { return c_->cancelled || !c_->plugged || !c_->frames.empty(); });
    if (c_->cancelled) return CameraRead::kEnd;
    if (!c_->plugged) {
      *error = name_ + ": read failed (unplugged?)";
      return CameraRead::kFailed;
    }
    *frame = c_->frames.front();
    c_->frames.pop_front();
    return CameraRead::kFrame;
  }
  double fps() const override { return 30.0; }
  cv::Size size() const override {
    std::lock_guard<std::mutex> lock(c_->mutex);
    return c_->size;
  }
  void Cancel() override {
    std::lock_guard<std::mutex> lock(c_->mutex);
    c_->cancelled = true;
    c_->cv.notify_all();
  }

  static void Push(Control* c, std::int64_t t_ns) {
    CameraFrame f;
    std::lock_guard<std::mutex> lock(c->mutex);
    f.image = cv::Mat(c->frame, CV_8UC3, cv::Scalar::all(static_cast<double>(t_ns / kMs % 200)));
    f.t_ns = t_ns;
    c->frames.push_back(f);
    c->cv.notify_all();
  }
  // A frame as an MJPG camera delivers it: the bytes at `quality` and the image decoded from them.
  static void PushJpeg(Control* c, std::int64_t t_ns, int quality) {
    CameraFrame f;
    std::lock_guard<std::mutex> lock(c->mutex);
    cv::Mat image(c->frame, CV_8UC3);
    cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
    f.image = cv::imdecode(bytes, cv::IMREAD_COLOR);
    f.jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
    f.t_ns = t_ns;
    c->frames.push_back(f);
    c->cv.notify_all();
  }
  static void SetPlugged(Control* c, bool plugged) {
    std::lock_guard<std::mutex> lock(c->mutex);
    c->plugged = plugged;
    c->failed_opens = 0;
    c->cv.notify_all();
  }
  // Waits (generously) until the reader has tried to reopen the unplugged camera n times.
  static bool WaitFailedOpens(Control* c, int n) {
    std::unique_lock<std::mutex> lock(c->mutex);
    return c->cv.wait_for(lock, std::chrono::seconds(30), [&] { return c->failed_opens >= n; });
  }

 private:
  std::string name_;
  std::shared_ptr<Control> c_;
};

// Next() until a pair comes, through FrameTimeouts (a loaded machine), at most 30 s of them.
std::optional<FramePair> NextPair(FrameSource* source) {
  for (int i = 0; i < 150; ++i) {
    try {
      return source->Next();
    } catch (const FrameTimeout&) {
    }
  }
  return std::nullopt;
}

TEST(CameraPairSource, ALostCameraTimesOutIsReportedAndResumesWhenBack) {
  auto lc = std::make_shared<FakeCamera::Control>(), rc = std::make_shared<FakeCamera::Control>();
  CameraPairOptions o;
  o.name = "cameras:fake";
  o.timeout_s = 0.2;
  o.retry_s = 0.01;
  CameraPairSource source(std::make_unique<FakeCamera>("fakeL", lc),
                          std::make_unique<FakeCamera>("fakeR", rc), o);
  FakeCamera::Push(lc.get(), 100 * kMs);
  FakeCamera::Push(rc.get(), 101 * kMs);
  std::optional<FramePair> p = NextPair(&source);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->t_left_ns, 100 * kMs);
  EXPECT_EQ(p->t_right_ns, 101 * kMs);

  FakeCamera::SetPlugged(rc.get(), false);
  ASSERT_TRUE(FakeCamera::WaitFailedOpens(rc.get(), 2));  // lost, retried
  FakeCamera::Push(lc.get(), 133 * kMs);
  try {
    source.Next();
    ADD_FAILURE() << "a pair without the right camera";
  } catch (const FrameTimeout& e) {
    EXPECT_NE(std::string(e.what()).find("right fakeR lost"), std::string::npos) << e.what();
  }
  std::vector<DeviceStatus> st = source.device_status();
  ASSERT_EQ(st.size(), 3u);
  EXPECT_TRUE(st[0].connected);
  EXPECT_FALSE(st[1].connected);
  EXPECT_NE(st[1].last_error.find("unplugged"), std::string::npos) << st[1].last_error;
  EXPECT_FALSE(st[2].connected);

  FakeCamera::SetPlugged(rc.get(), true);
  FakeCamera::Push(rc.get(), 134 * kMs);
  p = NextPair(&source);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->t_left_ns, 133 * kMs);
  EXPECT_EQ(p->t_right_ns, 134 * kMs);
  st = source.device_status();
  EXPECT_TRUE(st[1].connected);
  EXPECT_EQ(st[1].reconnects, 1);
  EXPECT_EQ(st[2].frames, 2);
  // The controls go to the reader of the named camera.
  EXPECT_EQ(source.SetControl("left", "exposure", 100), "");
  EXPECT_NE(source.SetControl("middle", "exposure", 100).find("unknown device"), std::string::npos);
}

TEST(CameraPairSource, ASlowConsumerGetsTheNewestFramesAndTheDropsAreCounted) {
  auto lc = std::make_shared<FakeCamera::Control>(), rc = std::make_shared<FakeCamera::Control>();
  CameraPairOptions o;
  o.name = "cameras:fake";
  o.timeout_s = 0.2;
  CameraPairSource source(std::make_unique<FakeCamera>("fakeL", lc),
                          std::make_unique<FakeCamera>("fakeR", rc), o);
  for (int i = 0; i < 5; ++i) {
    FakeCamera::Push(lc.get(), (100 + 33 * i) * kMs);
    FakeCamera::Push(rc.get(), (101 + 33 * i) * kMs);
  }
  // Wait (generously) until both readers have published all five.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  std::vector<DeviceStatus> st = source.device_status();
  while ((st[0].frames < 5 || st[1].frames < 5) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::yield();
    st = source.device_status();
  }
  ASSERT_EQ(st[0].frames, 5);
  ASSERT_EQ(st[1].frames, 5);
  std::optional<FramePair> p = NextPair(&source);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->t_left_ns, (100 + 33 * 4) * kMs);  // the newest, not the oldest buffered
  EXPECT_EQ(p->t_right_ns, (101 + 33 * 4) * kMs);
  st = source.device_status();
  EXPECT_EQ(st[0].dropped, 4);  // superseded before the consumer took them
  EXPECT_EQ(st[1].dropped, 4);
  EXPECT_EQ(st[2].frames, 1);
}

// Webcams report their size only with the first frame: the rectification is built for the size
// asked of them (its rig known at once, for the runner), and a camera that delivers another size
// stops the source with both sizes named.
TEST(CameraPairSource, ACalibratedPairIsRectifiedForTheAskedSizeAndRefusesAnother) {
  StereoCalibration calib;
  calib.left = calib.right = CameraIntrinsics::FromFov(640, 480, 60.0);
  calib.p_CrCl = Eigen::Vector3d(-0.12, 0.0, 0.0);
  auto lc = std::make_shared<FakeCamera::Control>(), rc = std::make_shared<FakeCamera::Control>();
  for (FakeCamera::Control* c : {lc.get(), rc.get()}) {
    c->size = cv::Size();
    c->frame = cv::Size(320, 240);
  }
  CameraPairOptions o;
  o.name = "cameras:fake";
  o.timeout_s = 0.2;
  o.calibration = calib;
  o.calibration_label = "stereo.yml";
  o.expected_size = cv::Size(640, 480);
  CameraPairSource source(std::make_unique<FakeCamera>("fakeL", lc),
                          std::make_unique<FakeCamera>("fakeR", rc), o);
  ASSERT_TRUE(source.stereo_rig());
  EXPECT_NEAR(source.stereo_rig()->baseline_m, 0.12, 1e-12);
  EXPECT_EQ(source.stereo_rig()->camera.width_px, 640);
  FakeCamera::Push(lc.get(), 100 * kMs);
  FakeCamera::Push(rc.get(), 101 * kMs);
  try {
    NextPair(&source);
    ADD_FAILURE() << "320x240 frames rectified with a 640x480 calibration";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("640x480"), std::string::npos) << m;
    EXPECT_NE(m.find("320x240"), std::string::npos) << m;
  }
  // Asked for another size than the calibration's: refused at once.
  o.expected_size = cv::Size(1280, 720);
  try {
    CameraPairSource other(std::make_unique<FakeCamera>("fakeL", lc),
                           std::make_unique<FakeCamera>("fakeR", rc), o);
    ADD_FAILURE() << "a 640x480 calibration accepted for 1280x720 cameras";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("640x480"), std::string::npos) << m;
    EXPECT_NE(m.find("1280x720"), std::string::npos) << m;
  }
}

// Every pair says what MJPG quality each camera's frame came at (read from the camera's bytes),
// whether its pixels are the bytes' (no calibration) or rectified from them; a camera that gives
// decoded frames only says 0.
TEST(CameraPairSource, EachPairSaysTheMjpgQualityOfEachCameraRectifiedOrNot) {
  for (const bool rectified : {false, true}) {
    auto lc = std::make_shared<FakeCamera::Control>(), rc = std::make_shared<FakeCamera::Control>();
    CameraPairOptions o;
    o.name = "cameras:fake";
    o.timeout_s = 0.2;
    if (rectified) {
      StereoCalibration calib;
      calib.left = calib.right = CameraIntrinsics::FromFov(64, 48, 60.0);
      calib.p_CrCl = Eigen::Vector3d(-0.12, 0.0, 0.0);
      o.calibration = calib;
      o.calibration_label = "stereo.yml";
    }
    CameraPairSource source(std::make_unique<FakeCamera>("fakeL", lc),
                            std::make_unique<FakeCamera>("fakeR", rc), o);
    FakeCamera::PushJpeg(lc.get(), 100 * kMs, 70);
    FakeCamera::PushJpeg(rc.get(), 101 * kMs, 85);
    std::optional<FramePair> p = NextPair(&source);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->left_jpeg_quality, 70) << "rectified " << rectified;
    EXPECT_EQ(p->right_jpeg_quality, 85) << "rectified " << rectified;
    EXPECT_EQ(static_cast<bool>(p->left_jpeg), !rectified);  // the bytes only with their own pixels
    FakeCamera::Push(lc.get(), 133 * kMs);  // decoded frames, no bytes
    FakeCamera::PushJpeg(rc.get(), 134 * kMs, 40);
    p = NextPair(&source);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->left_jpeg_quality, 0);
    EXPECT_EQ(p->right_jpeg_quality, 40);
  }
}

// A folder of pairs: each JPEG file's quality from its bytes, 0 for a PNG, pair by pair.
TEST(ImageFolderSource, EachPairSaysTheJpegQualityOfItsFiles) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "qs_folder_jpeg_quality";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  cv::Mat image(48, 64, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  ASSERT_TRUE(cv::imwrite((dir / "left01.jpg").string(), image, {cv::IMWRITE_JPEG_QUALITY, 63}));
  ASSERT_TRUE(cv::imwrite((dir / "right01.jpg").string(), image, {cv::IMWRITE_JPEG_QUALITY, 88}));
  ASSERT_TRUE(cv::imwrite((dir / "left02.png").string(), image));
  ASSERT_TRUE(cv::imwrite((dir / "right02.jpg").string(), image, {cv::IMWRITE_JPEG_QUALITY, 12}));
  ImageFolderSource source(dir.string(), {});
  ASSERT_EQ(source.pair_count(), 2u);
  const std::optional<FramePair> a = source.Next(), b = source.Next(), again = source.Next();
  ASSERT_TRUE(a && b && again);
  EXPECT_EQ(a->left_jpeg_quality, 63);
  EXPECT_EQ(a->right_jpeg_quality, 88);
  EXPECT_EQ(b->left_jpeg_quality, 0);
  EXPECT_EQ(b->right_jpeg_quality, 12);
  EXPECT_EQ(again->left_jpeg_quality, 63);  // the loop
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace qs
