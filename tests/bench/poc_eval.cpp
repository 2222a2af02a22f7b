// Sub-pixel translation accuracy and speed: our PhaseCorrelator against cv::phaseCorrelate on the
// same windows of ../shared/data/phase_correlation/skimage_camera.png moved by known Fourier
// sub-pixel shifts (0.1 to 12.7 px), windows 32, 64 and 128, in the same run. Prints a table
// (RMS error of each, their ratio, time per call of each) and then Google Benchmark timings.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/vision/phase_correlation.h"
#include "tests/bench/bench_ratio.h"
#include "tests/vision/poc_test_util.h"

namespace {

const cv::Mat& Camera() {
  static const cv::Mat img = [] {
    cv::Mat g = cv::imread(std::string(QS_DATA_DIR) + "/phase_correlation/skimage_camera.png", cv::IMREAD_GRAYSCALE), f;
    if (g.empty()) return cv::Mat();
    g.convertTo(f, CV_32F);
    return f;
  }();
  return img;
}

struct Case {
  cv::Mat a, b;
  cv::Point2d truth;
};

std::vector<Case> Cases(int n) {
  std::vector<Case> cases;
  const cv::Mat& img = Camera();
  const double shifts[] = {0.1, 0.35, 0.5, 0.75, 1.3, 2.6, 4.45, 6.9, 9.2, 12.7};
  const cv::Point2d dirs[] = {{1, 0}, {0, 1}, {0.8, -0.6}, {-0.7071, 0.7071}};
  const cv::Rect win((img.cols - n) / 2 + 16, (img.rows - n) / 2 - 24, n, n);
  for (double s : shifts) {
    for (const cv::Point2d& d : dirs) {
      if (s > n / 4.0) continue;  // keep at least half the window overlapping
      const cv::Mat moved = qs::testing_util::FourierShift(img, s * d.x, s * d.y);
      cases.push_back({img(win).clone(), moved(win).clone(), {s * d.x, s * d.y}});
    }
  }
  return cases;
}

void PrintAccuracyTable() {
  if (Camera().empty()) {
    std::printf("skimage_camera.png not found under QS_DATA_DIR; accuracy table skipped\n");
    return;
  }
  cv::setNumThreads(1);
  std::printf("\nsub-pixel shift, camera image, Fourier shifts 0.1..12.7 px (4 directions)\n");
  std::printf("%-8s %6s %12s %12s %8s %10s %10s\n", "window", "cases", "rms ours px", "rms cv px", "ratio", "ours us", "cv us");
  for (int n : {32, 64, 128}) {
    const std::vector<Case> cases = Cases(n);
    const qs::PhaseCorrelator poc(cv::Size(n, n));
    cv::Mat hann;
    cv::createHanningWindow(hann, cv::Size(n, n), CV_32F);
    double se_ours = 0, se_cv = 0, t_ours = 0, t_cv = 0;
    int reps = 0;
    for (int rep = 0; rep < 5; ++rep, ++reps) {
      for (const Case& c : cases) {
        auto t0 = std::chrono::steady_clock::now();
        const qs::PocResult r = poc.Correlate(c.a, c.b);
        auto t1 = std::chrono::steady_clock::now();
        const cv::Point2d p = cv::phaseCorrelate(c.a, c.b, hann);
        auto t2 = std::chrono::steady_clock::now();
        t_ours += std::chrono::duration<double, std::micro>(t1 - t0).count();
        t_cv += std::chrono::duration<double, std::micro>(t2 - t1).count();
        if (rep == 0) {
          se_ours += std::pow(r.shift_px.x() - c.truth.x, 2) + std::pow(r.shift_px.y() - c.truth.y, 2);
          se_cv += std::pow(p.x - c.truth.x, 2) + std::pow(p.y - c.truth.y, 2);
        }
      }
    }
    const double calls = static_cast<double>(cases.size()) * reps;
    const double rms_ours = std::sqrt(se_ours / (2.0 * cases.size())), rms_cv = std::sqrt(se_cv / (2.0 * cases.size()));
    std::printf("%-8d %6zu %12.4f %12.4f %7.1fx %10.1f %10.1f\n", n, cases.size(), rms_ours, rms_cv, rms_cv / rms_ours,
                t_ours / calls, t_cv / calls);
  }
  std::printf("\n");
}

void BM_Poc64_ours(benchmark::State& state) {
  cv::setNumThreads(1);
  const std::vector<Case> cases = Cases(64);
  const qs::PhaseCorrelator poc(cv::Size(64, 64));
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    benchmark::DoNotOptimize(poc.Correlate(c.a, c.b).shift_px.x());
  }
}

void BM_Poc64_opencv(benchmark::State& state) {
  cv::setNumThreads(1);
  const std::vector<Case> cases = Cases(64);
  cv::Mat hann;
  cv::createHanningWindow(hann, cv::Size(64, 64), CV_32F);
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    benchmark::DoNotOptimize(cv::phaseCorrelate(c.a, c.b, hann).x);
  }
}

}  // namespace

BENCHMARK(BM_Poc64_ours)->Name("phase_correlate_64x64/ours");
BENCHMARK(BM_Poc64_opencv)->Name("phase_correlate_64x64/opencv");

int main(int argc, char** argv) {
  PrintAccuracyTable();
  if (Camera().empty()) return 0;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  qs::bench::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
