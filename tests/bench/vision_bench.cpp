// Landmark segmentation plus moments of a rendered 640x480 frame (default scene, 1.65 m):
// ours (HsvSegmenter: one pass, table lookup) against OpenCV's cvtColor + two inRange (red wraps)
// + bitwise_or + moments, in the same run; the masks are checked equal before timing. Then the
// same with a tracked region of interest around the landmark (the tracker's usual ROI: the
// landmark's box grown by its radius on each side).
#include <opencv2/imgproc.hpp>

#include "core/io/config.h"
#include "core/sim/pair_simulator.h"
#include "core/vision/segmenter.h"
#include "tests/bench/bench_ratio.h"

namespace {

struct Frame {
  cv::Mat bgr;
  cv::Rect roi;
};

const Frame& BenchFrame() {
  static const Frame frame = [] {
    const qs::Config config;
    const qs::Scene scene = qs::Scene::FromConfig(config);
    const qs::StereoRig rig = config.MakeStereoRig();
    const qs::StereoPairSimulator sim(rig, qs::SensorModel::FromConfig(config.sensor));
    const qs::FramePair pair = sim.Render(scene, qs::BodyPoseForRigHeight(rig.X_BS, 0.05, 0.02, 1.65, 0.02, -0.01, 0.3), 0, 1);
    Frame f;
    f.bgr = pair.left;
    const qs::DiskImage& d = pair.truth->landmark_left;
    const int r = static_cast<int>(std::ceil(d.radius_px));
    f.roi = cv::Rect(static_cast<int>(d.centroid_px.x()) - 2 * r, static_cast<int>(d.centroid_px.y()) - 2 * r, 4 * r, 4 * r) &
            cv::Rect(0, 0, f.bgr.cols, f.bgr.rows);
    return f;
  }();
  return frame;
}

const qs::HsvThresholds kRed{};  // 170..10 wraps

cv::Moments OpenCvPipeline(const cv::Mat& bgr, cv::Mat* mask) {
  cv::Mat hsv, a, b;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(kRed.h_lo, kRed.s_lo, kRed.v_lo), cv::Scalar(179, kRed.s_hi, kRed.v_hi), a);
  cv::inRange(hsv, cv::Scalar(0, kRed.s_lo, kRed.v_lo), cv::Scalar(kRed.h_hi, kRed.s_hi, kRed.v_hi), b);
  cv::bitwise_or(a, b, *mask);
  return cv::moments(*mask, true);
}

bool MasksAgree(const qs::HsvSegmenter& seg, const cv::Mat& bgr) {
  cv::Mat ours, ref;
  seg.Segment(bgr, &ours);
  OpenCvPipeline(bgr, &ref);
  return cv::countNonZero(ours != ref) == 0 && cv::countNonZero(ref) > 0;
}

void RunOurs(benchmark::State& state, bool use_roi) {
  cv::setNumThreads(1);
  const Frame& f = BenchFrame();
  const qs::HsvSegmenter seg(kRed);
  if (!MasksAgree(seg, f.bgr)) {
    state.SkipWithError("masks differ from OpenCV's");
    return;
  }
  cv::Mat mask;
  qs::MaskMoments m;
  for (auto _ : state) {
    seg.Segment(f.bgr, &mask, &m, use_roi ? f.roi : cv::Rect());
    benchmark::DoNotOptimize(m.m00);
  }
  state.counters["mask_px"] = static_cast<double>(m.m00);
}

void RunOpenCv(benchmark::State& state, bool use_roi) {
  cv::setNumThreads(1);
  const Frame& f = BenchFrame();
  cv::Mat mask;
  double m00 = 0;
  for (auto _ : state) {
    m00 = OpenCvPipeline(use_roi ? f.bgr(f.roi) : f.bgr, &mask).m00;
    benchmark::DoNotOptimize(m00);
  }
  state.counters["mask_px"] = m00;
}

void BM_FullOurs(benchmark::State& s) { RunOurs(s, false); }
void BM_FullOpenCv(benchmark::State& s) { RunOpenCv(s, false); }
void BM_RoiOurs(benchmark::State& s) { RunOurs(s, true); }
void BM_RoiOpenCv(benchmark::State& s) { RunOpenCv(s, true); }

}  // namespace

BENCHMARK(BM_FullOurs)->Name("segment_moments_640x480/ours");
BENCHMARK(BM_FullOpenCv)->Name("segment_moments_640x480/opencv");
// Tracked ROI against OpenCV on the whole frame (what tracking saves), and on the same ROI.
BENCHMARK(BM_RoiOurs)->Name("segment_tracked_roi_vs_opencv_full_frame/ours");
BENCHMARK(BM_FullOpenCv)->Name("segment_tracked_roi_vs_opencv_full_frame/opencv");
BENCHMARK(BM_RoiOurs)->Name("segment_roi_both/ours");
BENCHMARK(BM_RoiOpenCv)->Name("segment_roi_both/opencv");

QS_BENCH_MAIN()
