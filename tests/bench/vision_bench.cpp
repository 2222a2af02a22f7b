// Landmark segmentation plus moments of a rendered 640x480 frame (default scene, 1.65 m):
// ours (HsvSegmenter: one pass, table lookup) against OpenCV's cvtColor + two inRange (red wraps)
// + bitwise_or + moments, in the same run; the masks are checked equal before timing. Then the
// same with a tracked region of interest around the landmark (the tracker's usual ROI: the
// landmark's box grown by its radius on each side). And the blob statistics the tracker takes
// from the mask, against connectedComponentsWithStats.
#include <opencv2/imgproc.hpp>

#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/vision/blobs.h"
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

// Blob statistics (area, box, centroid) of the landmark mask: FindBlobs (OpenCV's labels, our
// one-pass statistics, plus the shape it adds) against connectedComponentsWithStats, on the
// tracker's ROI and on the whole frame. The statistics are checked equal before timing.
cv::Mat LandmarkMask(bool use_roi) {
  const Frame& f = BenchFrame();
  cv::Mat mask;
  qs::HsvSegmenter(kRed).Segment(f.bgr, &mask, nullptr, use_roi ? f.roi : cv::Rect());
  return mask;
}

bool BlobsAgree(const cv::Mat& mask) {
  const std::vector<qs::Blob> ours = qs::FindBlobs(mask, cv::Point(0, 0), 1);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  if (static_cast<int>(ours.size()) != n - 1 || ours.empty()) return false;
  for (int i = 1; i < n; ++i) {
    const qs::Blob& b = ours[static_cast<std::size_t>(i - 1)];
    const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    if (b.area_px != stats.at<int>(i, cv::CC_STAT_AREA) || b.bbox != box ||
        std::abs(b.centroid_px.x() - centroids.at<double>(i, 0)) > 1e-9 ||
        std::abs(b.centroid_px.y() - centroids.at<double>(i, 1)) > 1e-9) {
      return false;
    }
  }
  return true;
}

void RunBlobsOurs(benchmark::State& state, bool use_roi) {
  cv::setNumThreads(1);
  const cv::Mat mask = LandmarkMask(use_roi);
  if (!BlobsAgree(mask)) {
    state.SkipWithError("blob statistics differ from OpenCV's");
    return;
  }
  for (auto _ : state) {
    const std::vector<qs::Blob> blobs = qs::FindBlobs(mask, cv::Point(0, 0), 1);
    benchmark::DoNotOptimize(blobs.data());
  }
  state.counters["mask_px"] = mask.total();
}

void RunBlobsOpenCv(benchmark::State& state, bool use_roi) {
  cv::setNumThreads(1);
  const cv::Mat mask = LandmarkMask(use_roi);
  cv::Mat labels, stats, centroids;
  for (auto _ : state) {
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    benchmark::DoNotOptimize(n);
  }
  state.counters["mask_px"] = mask.total();
}

void BM_BlobsRoiOurs(benchmark::State& s) { RunBlobsOurs(s, true); }
void BM_BlobsRoiOpenCv(benchmark::State& s) { RunBlobsOpenCv(s, true); }
void BM_BlobsFullOurs(benchmark::State& s) { RunBlobsOurs(s, false); }
void BM_BlobsFullOpenCv(benchmark::State& s) { RunBlobsOpenCv(s, false); }

}  // namespace

BENCHMARK(BM_BlobsRoiOurs)->Name("blob_stats_roi/ours");
BENCHMARK(BM_BlobsRoiOpenCv)->Name("blob_stats_roi/opencv");
BENCHMARK(BM_BlobsFullOurs)->Name("blob_stats_640x480/ours");
BENCHMARK(BM_BlobsFullOpenCv)->Name("blob_stats_640x480/opencv");
BENCHMARK(BM_FullOurs)->Name("segment_moments_640x480/ours");
BENCHMARK(BM_FullOpenCv)->Name("segment_moments_640x480/opencv");
// Tracked ROI against OpenCV on the whole frame (what tracking saves), and on the same ROI.
BENCHMARK(BM_RoiOurs)->Name("segment_tracked_roi_vs_opencv_full_frame/ours");
BENCHMARK(BM_FullOpenCv)->Name("segment_tracked_roi_vs_opencv_full_frame/opencv");
BENCHMARK(BM_RoiOurs)->Name("segment_roi_both/ours");
BENCHMARK(BM_RoiOpenCv)->Name("segment_roi_both/opencv");

QS_BENCH_MAIN()
