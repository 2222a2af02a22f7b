// The frame codec of the session file (core/record/frame_codec.h), measured on one core: every
// lossless candidate (predictor x layout x entropy coder x zstd level) on three kinds of
// 640x480 BGR images, then Google Benchmark cases of the chosen default and of JPEG against
// OpenCV's imencode / imdecode (PNG at compression level 1, its fastest, for lossless).
//
// Image sets (each image checked to round-trip bit-exactly before it is timed):
//   sim    noisy rendered stereo pairs of the default sensor (read + shot noise, vignetting) over
//          the three floors (carpet, wood, tiles), at 0.6, 1.65 and 3 m;
//   photo  Middlebury photographs: Adirondack im0/im1 cropped to 640x480 (native pixels) and
//          Cones, Teddy, Aloe, Art left views resized to 640x480 (bicubic upscaling: smoother
//          than a native 640x480 photo, so these compress better than a camera's would);
//   mjpg   camera-like JPEG-decoded images: the OpenCV chessboard photos (real 640x480 JPEGs,
//          grey, as BGR), the Adirondack crops through JPEG quality 80, and rendered pairs from a
//          sensor with MJPG compression (jpeg_quality 75).
// The budget: recording 30 Hz stereo at >= 2x real time on one core, database write included,
// leaves well under 8 ms an image; the aim is 2-4 ms.
//
// Measured 2026-12-18 on the 2-core dev machine (AMD EPYC 2.1 GHz, shared with other builds, so
// ms are thread CPU time, median of 5), ratio = raw / compressed, mean over each set; the full
// table (50 codecs at level 1, 12 rows at other levels) prints when this runs. Rows that decided
// (enc ms, dec ms, ratio):
// clang-format off
//   codec, zstd level 1 unless said      sim             photo           mjpg
//   png (OpenCV, level 1)                20.7 6.0 1.61   21.0 9.3 1.67   14.4 6.1 3.03
//   lz4-sub-bgr8                          0.5 0.3 1.00    1.5 0.4 1.11    2.0 0.6 1.89
//   zstd-bgr8 (no predictor)              1.1 0.7 1.25    1.2 0.7 1.08    2.5 0.8 1.79
//   zstd-sub-bgr8                         1.1 0.7 1.63    2.1 0.9 1.70    2.8 1.0 2.62
//   zstd-sub-gdiff-planar-bgr8            1.4 1.0 1.74    2.6 1.2 1.88    1.5 0.9 4.59
//   zstd-up-gdiff-planar-bgr8             1.4 0.8 1.78    2.6 1.0 1.80    1.5 0.7 4.64
//   zstd-avg-planar-bgr8                  1.3 1.1 1.77    2.5 1.3 1.76    1.8 1.1 3.15
//   zstd-avg-gdiff-planar-bgr8 (default)  1.4 1.2 1.85    2.8 1.4 1.97    1.7 1.2 4.57
//   zstd-paeth-gdiff-planar-bgr8          2.1 3.4 1.74    3.2 3.5 1.96    2.3 3.1 4.86
//   zstd-med-gdiff-planar-bgr8            1.8 3.9 1.78    3.2 3.8 2.04    2.1 2.5 5.07
//   zstd-avg-gdiff-planar-bgr8 level 2    2.2 1.2 1.84    4.2 1.5 1.95    2.2 1.2 4.51
//   zstd-avg-gdiff-planar-bgr8 level 3    6.6 1.6 1.78    7.1 1.7 1.91    3.7 1.3 4.48
// clang-format on
// lz4 finds almost nothing in noisy residuals (it has no entropy stage); zstd's Huffman stage
// does the work, so a better predictor, the G difference and the planes all pay. MB/min at
// 30 Hz stereo: lossless 1794 (sim) / 1688 (photo) / 726 (mjpg), jpeg:90 258 / 302 / 227,
// jpeg:75 148 / 179 / 163, none 0 (metadata only), raw 3318.
// A zstd context made per image costs the same as one reused (zstd_context/fresh vs /reused,
// 1.02 vs 1.00 ms), so the codec keeps none.
//
// Run single-threaded (cv::setNumThreads(1)). The candidate table prints first; `--table=0`
// skips it. MB/min are for a 30 Hz stereo stream (60 images a second).
#include <zstd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/record/frame_codec.h"
#include "core/sim/pair_simulator.h"
#include "tests/bench/bench_ratio.h"

namespace {

struct ImageSet {
  std::string name;
  std::vector<cv::Mat> images;
};

std::vector<cv::Mat> RenderPairs(const std::string& floor, int jpeg_quality, std::uint64_t seed) {
  qs::Config config;
  config.scene.floor = floor;
  config.sensor.jpeg_quality = jpeg_quality;
  const qs::Scene scene = qs::Scene::FromConfig(config);
  const qs::StereoRig rig = config.MakeStereoRig();
  const qs::StereoPairSimulator sim(rig, qs::SensorModel::FromConfig(config.sensor));
  std::vector<cv::Mat> out;
  for (double h : {0.6, 1.65, 3.0}) {
    const qs::FramePair pair = sim.Render(
        scene, qs::BodyPoseForRigHeight(rig.X_BS, 0.05, 0.02, h, 0.02, -0.01, 0.3), 0, seed++);
    out.push_back(pair.left);
    out.push_back(pair.right);
  }
  return out;
}

cv::Mat Crop640(const cv::Mat& m) {  // centre crop, native pixels
  return m(cv::Rect((m.cols - 640) / 2, (m.rows - 480) / 2, 640, 480)).clone();
}
cv::Mat Resize640(const cv::Mat& m) {
  cv::Mat out;
  cv::resize(m, out, cv::Size(640, 480), 0, 0, cv::INTER_CUBIC);
  return out;
}
cv::Mat ThroughJpeg(const cv::Mat& m, int quality) {
  std::vector<std::uint8_t> buf;
  cv::imencode(".jpg", m, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return cv::imdecode(buf, cv::IMREAD_COLOR);
}

const std::vector<ImageSet>& Sets() {
  static const std::vector<ImageSet> sets = [] {
    std::vector<ImageSet> s;
    ImageSet sim{"sim", {}};
    std::uint64_t seed = 1;
    for (const char* floor : {"carpet", "wood", "tiles"})
      for (const cv::Mat& m : RenderPairs(floor, 0, seed += 10)) sim.images.push_back(m);
    s.push_back(sim);

    const std::string data = std::string(QS_DATA_DIR) + "/stereo/";
    ImageSet photo{"photo", {}};
    std::vector<cv::Mat> adirondack;
    for (const char* f :
         {"middlebury2014_Q/Adirondack/im0.png", "middlebury2014_Q/Adirondack/im1.png"}) {
      const cv::Mat m = cv::imread(data + f, cv::IMREAD_COLOR);
      if (!m.empty() && m.cols >= 640 && m.rows >= 480) adirondack.push_back(Crop640(m));
    }
    for (const cv::Mat& m : adirondack) photo.images.push_back(m);
    for (const char* f :
         {"middlebury_v2/Cones/imL.png", "middlebury_v2/Teddy/imL.png",
          "middlebury_v2/Aloe_thirdsize/view1.png", "middlebury_v2/Art_thirdsize/view1.png"}) {
      const cv::Mat m = cv::imread(data + f, cv::IMREAD_COLOR);
      if (!m.empty()) photo.images.push_back(Resize640(m));
    }
    if (!photo.images.empty()) s.push_back(photo);

    ImageSet mjpg{"mjpg", {}};
    for (const char* f : {"left01.jpg", "right01.jpg", "left07.jpg", "right07.jpg"}) {
      const cv::Mat m = cv::imread(data + "opencv_chessboard_pairs/" + f, cv::IMREAD_COLOR);
      if (!m.empty()) mjpg.images.push_back(m);
    }
    for (const cv::Mat& m : adirondack) mjpg.images.push_back(ThroughJpeg(m, 80));
    std::vector<cv::Mat> rendered = RenderPairs("carpet", 75, 100);
    mjpg.images.insert(mjpg.images.end(), rendered.begin(), rendered.begin() + 4);
    s.push_back(mjpg);
    return s;
  }();
  return sets;
}

const cv::Mat& SetImage(const std::string& set, std::size_t i = 0) {
  for (const ImageSet& s : Sets())
    if (s.name == set) return s.images.at(i);
  return Sets().front().images.at(i);
}

double MbPerMinute(double bytes_per_image) {
  return bytes_per_image * 60.0 * 60.0 / 1e6;
}

double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// Median of `reps` runs of f, in ms of this thread's CPU time: the machine is shared (other
// builds run beside the benchmark), and CPU time is what the recorder's one core spends.
template <class F>
double MedianMs(int reps, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const double t0 = ThreadCpuMs();
    f();
    t.push_back(ThreadCpuMs() - t0);
  }
  std::nth_element(t.begin(), t.begin() + reps / 2, t.end());
  return t[static_cast<std::size_t>(reps / 2)];
}

struct Candidate {
  std::string codec;
  int level = qs::kDefaultZstdLevel;
  std::string Label() const {
    return codec.rfind("zstd", 0) == 0 ? codec + " L" + std::to_string(level) : codec;
  }
};

std::vector<Candidate> Candidates() {
  std::vector<Candidate> c = {{"raw-bgr8"}, {"png"}};
  for (const char* e : {"lz4", "zstd"})
    for (const char* p : {"", "-sub", "-up", "-avg", "-paeth", "-med"})
      for (const char* l : {"", "-planar", "-gdiff", "-gdiff-planar"})
        c.push_back({std::string(e) + p + l + "-bgr8"});
  for (int level : {-1, 2, 3, 5})
    for (const char* codec :
         {"zstd-sub-bgr8", "zstd-avg-gdiff-planar-bgr8", "zstd-med-gdiff-planar-bgr8"})
      c.push_back({codec, level});
  return c;
}

void PrintCandidateTable() {
  std::printf(
      "Lossless candidates, 640x480 BGR (921600 raw bytes), one core; ms = median of 5 runs "
      "(thread CPU time), "
      "averaged over the set's images; ratio = raw / compressed; MB/min at 30 Hz stereo.\n");
  std::printf("%-30s", "codec");
  for (const ImageSet& s : Sets())
    std::printf(" | %-6s %5s %5s %5s %7s",
                (s.name + "(" + std::to_string(s.images.size()) + ")").c_str(), "enc", "dec",
                "ratio", "MB/min");
  std::printf("\n");
  for (const Candidate& c : Candidates()) {
    std::printf("%-30s", c.Label().c_str());
    for (const ImageSet& s : Sets()) {
      double enc_ms = 0, dec_ms = 0, bytes = 0;
      bool exact = true;
      for (const cv::Mat& m : s.images) {
        qs::EncodedImage e;
        enc_ms += MedianMs(5, [&] { e = qs::EncodeLossless(m, c.codec, c.level); });
        cv::Mat d;
        dec_ms += MedianMs(5, [&] { d = qs::DecodeImage(e); });
        exact = exact && cv::norm(d, m, cv::NORM_INF) == 0;
        bytes += static_cast<double>(e.bytes.size());
      }
      const double n = static_cast<double>(s.images.size());
      std::printf(" | %6s %5.2f %5.2f %5.2f %7.0f", exact ? "" : "NOTEXACT", enc_ms / n, dec_ms / n,
                  921600.0 * n / bytes, MbPerMinute(bytes / n));
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("\nMB/min at 30 Hz stereo, per --frames choice (mean image size):\n%-22s", "choice");
  for (const ImageSet& s : Sets()) std::printf(" %10s", s.name.c_str());
  std::printf("\n");
  for (const char* choice : {"lossless", "jpeg:90", "jpeg:75", "none"}) {
    std::printf("%-22s", choice);
    for (const ImageSet& s : Sets()) {
      double bytes = 0;
      for (const cv::Mat& m : s.images)
        bytes +=
            static_cast<double>(qs::EncodeImage(m, qs::FrameEncoding::Parse(choice)).bytes.size());
      std::printf(" %10.1f", MbPerMinute(bytes / static_cast<double>(s.images.size())));
    }
    std::printf("\n");
  }
  std::printf("(none: metadata only, no image bytes)\n\n");
  std::fflush(stdout);
}

void Report(benchmark::State& state, double bytes) {
  state.counters["KB"] = bytes / 1e3;
  state.counters["MB_per_min"] = MbPerMinute(bytes);
}

// Encode: ours (the default lossless codec) against PNG at OpenCV's fastest level.
void BM_Lossless_ours(benchmark::State& state, const std::string& set) {
  cv::setNumThreads(1);
  const cv::Mat& m = SetImage(set);
  qs::EncodedImage e;
  for (auto _ : state) {
    e = qs::EncodeImage(m, qs::FrameEncoding{});
    benchmark::DoNotOptimize(e.bytes.data());
  }
  Report(state, static_cast<double>(e.bytes.size()));
}
void BM_Lossless_opencv(benchmark::State& state, const std::string& set) {
  cv::setNumThreads(1);
  const cv::Mat& m = SetImage(set);
  std::vector<std::uint8_t> buf;
  for (auto _ : state) {
    cv::imencode(".png", m, buf, {cv::IMWRITE_PNG_COMPRESSION, 1});
    benchmark::DoNotOptimize(buf.data());
  }
  Report(state, static_cast<double>(buf.size()));
}
void BM_LosslessDecode_ours(benchmark::State& state, const std::string& set) {
  cv::setNumThreads(1);
  const qs::EncodedImage e = qs::EncodeImage(SetImage(set), qs::FrameEncoding{});
  for (auto _ : state) benchmark::DoNotOptimize(qs::DecodeImage(e).data);
}
void BM_LosslessDecode_opencv(benchmark::State& state, const std::string& set) {
  cv::setNumThreads(1);
  std::vector<std::uint8_t> buf;
  cv::imencode(".png", SetImage(set), buf, {cv::IMWRITE_PNG_COMPRESSION, 1});
  for (auto _ : state) benchmark::DoNotOptimize(cv::imdecode(buf, cv::IMREAD_COLOR).data);
}

// JPEG: ours encodes through imencode (so the bytes are OpenCV's; the ratio shows the wrapper
// costs nothing) and decodes through libjpeg directly, strictly, straight into BGR.
void BM_Jpeg_ours(benchmark::State& state, const std::string& set, int quality) {
  cv::setNumThreads(1);
  const cv::Mat& m = SetImage(set);
  qs::FrameEncoding enc;
  enc.kind = qs::FrameEncoding::Kind::kJpeg;
  enc.jpeg_quality = quality;
  qs::EncodedImage e;
  for (auto _ : state) {
    e = qs::EncodeImage(m, enc);
    benchmark::DoNotOptimize(e.bytes.data());
  }
  Report(state, static_cast<double>(e.bytes.size()));
}
void BM_Jpeg_opencv(benchmark::State& state, const std::string& set, int quality) {
  cv::setNumThreads(1);
  const cv::Mat& m = SetImage(set);
  std::vector<std::uint8_t> buf;
  for (auto _ : state) {
    cv::imencode(".jpg", m, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
    benchmark::DoNotOptimize(buf.data());
  }
  Report(state, static_cast<double>(buf.size()));
}
void BM_JpegDecode_ours(benchmark::State& state, const std::string& set) {
  cv::setNumThreads(1);
  qs::FrameEncoding enc;
  enc.kind = qs::FrameEncoding::Kind::kJpeg;
  const qs::EncodedImage e = qs::EncodeImage(SetImage(set), enc);
  for (auto _ : state) benchmark::DoNotOptimize(qs::DecodeImage(e).data);
}
void BM_JpegDecode_opencv(benchmark::State& state, const std::string& set) {
  cv::setNumThreads(1);
  std::vector<std::uint8_t> buf;
  cv::imencode(".jpg", SetImage(set), buf, {cv::IMWRITE_JPEG_QUALITY, 90});
  for (auto _ : state) benchmark::DoNotOptimize(cv::imdecode(buf, cv::IMREAD_COLOR).data);
}

// Whether holding a ZSTD_CCtx per thread matters: zstd level 1 (checksum on) of one rendered
// image's residuals with one context reused across images, against a context made and freed
// for each image (what ZSTD_compress does).
std::vector<std::uint8_t> SimResiduals() {
  // The default codec's residuals: its bytes after the 8-byte size header, decompressed.
  const qs::EncodedImage e = qs::EncodeImage(SetImage("sim"), qs::FrameEncoding{});
  std::vector<std::uint8_t> r(SetImage("sim").total() * 3);
  ZSTD_decompress(r.data(), r.size(), e.bytes.data() + 8, e.bytes.size() - 8);
  return r;
}
void ZstdOnce(ZSTD_CCtx* c, const std::vector<std::uint8_t>& src, std::vector<std::uint8_t>* dst) {
  ZSTD_CCtx_reset(c, ZSTD_reset_session_and_parameters);
  ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, qs::kDefaultZstdLevel);
  ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 1);
  benchmark::DoNotOptimize(ZSTD_compress2(c, dst->data(), dst->size(), src.data(), src.size()));
}
void BM_ZstdContext_reused(benchmark::State& state) {
  const std::vector<std::uint8_t> src = SimResiduals();
  std::vector<std::uint8_t> dst(ZSTD_compressBound(src.size()));
  ZSTD_CCtx* c = ZSTD_createCCtx();
  for (auto _ : state) ZstdOnce(c, src, &dst);
  ZSTD_freeCCtx(c);
}
void BM_ZstdContext_fresh(benchmark::State& state) {
  const std::vector<std::uint8_t> src = SimResiduals();
  std::vector<std::uint8_t> dst(ZSTD_compressBound(src.size()));
  for (auto _ : state) {
    ZSTD_CCtx* c = ZSTD_createCCtx();
    ZstdOnce(c, src, &dst);
    ZSTD_freeCCtx(c);
  }
}

void RegisterAll() {
  for (const char* set : {"sim", "photo", "mjpg"}) {
    const std::string s = set;
    benchmark::RegisterBenchmark(("lossless_" + s + "/ours").c_str(), BM_Lossless_ours, s)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("lossless_" + s + "/opencv").c_str(), BM_Lossless_opencv, s)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("lossless_decode_" + s + "/ours").c_str(), BM_LosslessDecode_ours,
                                 s)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("lossless_decode_" + s + "/opencv").c_str(),
                                 BM_LosslessDecode_opencv, s)
        ->Unit(benchmark::kMillisecond);
    for (int q : {90, 75}) {
      const std::string c = "jpeg" + std::to_string(q) + "_" + s;
      benchmark::RegisterBenchmark((c + "/ours").c_str(), BM_Jpeg_ours, s, q)
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark((c + "/opencv").c_str(), BM_Jpeg_opencv, s, q)
          ->Unit(benchmark::kMillisecond);
    }
    benchmark::RegisterBenchmark(("jpeg_decode_" + s + "/ours").c_str(), BM_JpegDecode_ours, s)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("jpeg_decode_" + s + "/opencv").c_str(), BM_JpegDecode_opencv, s)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("zstd_context/reused", BM_ZstdContext_reused)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("zstd_context/fresh", BM_ZstdContext_fresh)
      ->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  bool table = true;
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--table=0") == 0) {
      table = false;
      std::memmove(argv + i, argv + i + 1, static_cast<std::size_t>(argc - i) * sizeof(char*));
      --argc;
      break;
    }
  if (table) PrintCandidateTable();
  RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  qs::bench::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
