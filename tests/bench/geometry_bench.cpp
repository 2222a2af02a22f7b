// Projection of 10,000 points through the distorted pinhole model: ours against
// cv::projectPoints, which does the same job (identity pose, same K and distortion).
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "core/geometry/camera.h"
#include "tests/bench/bench_ratio.h"

namespace {

qs::CameraIntrinsics Webcam() {
  qs::CameraIntrinsics k = qs::CameraIntrinsics::FromFov(640, 480, 60.0);
  k.distortion = {-0.28, 0.09, 0.0012, -0.0007, -0.012};
  return k;
}

std::vector<cv::Point3d> Points() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> xy(-0.5, 0.5), z(1.0, 4.0);
  std::vector<cv::Point3d> p(10000);
  for (auto& q : p) q = {xy(rng), xy(rng), z(rng)};
  return p;
}

void BM_Project_ours(benchmark::State& state) {
  const qs::PinholeCamera cam(Webcam());
  const auto points = Points();
  std::vector<Eigen::Vector2d> out(points.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      out[i] = *cam.Project({points[i].x, points[i].y, points[i].z});
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(points.size()));
}

void BM_Project_opencv(benchmark::State& state) {
  const qs::CameraIntrinsics k = Webcam();
  const auto points = Points();
  const cv::Mat K(k.ToOpenCvK()), D(k.distortion.ToOpenCv());
  std::vector<cv::Point2d> out;
  for (auto _ : state) {
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(points.size()));
}

}  // namespace

BENCHMARK(BM_Project_ours)->Name("project_10k_points/ours");
BENCHMARK(BM_Project_opencv)->Name("project_10k_points/opencv");

QS_BENCH_MAIN()
