// One 640x480 frame of the default webcam over the carpet at 1.65 m (landmark edge supersampling,
// vignetting, shot and read noise): ours against cv::warpPerspective of the same floor texture
// by the same homography (bilinear, no landmark, no noise), the cheapest OpenCV way to make
// such a view. The budget is 2 ms per frame on one core.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry/rigs.h"
#include "core/geometry/rotation.h"
#include "core/sim/renderer.h"
#include "tests/bench/bench_ratio.h"

namespace {

const qs::Scene& BenchScene() {
  static const qs::Scene scene = [] {
    qs::Scene s;
    s.floor = qs::FloorTexture::Generate(qs::FloorPattern::kCarpet, 1);
    s.lighting = qs::Lighting::Indoor();
    return s;
  }();
  return scene;
}

qs::RigidTransform BenchPose() {
  const qs::RigidTransform X_WB(qs::RotationFromEulerZyx({0.03, -0.02, 0.3}), Eigen::Vector3d(0.05, -0.03, 1.65));
  return X_WB * qs::DownLookingMount();
}

void BM_Render_ours(benchmark::State& state) {
  cv::setNumThreads(1);
  const qs::CameraRenderer renderer{qs::CameraIntrinsics{}};
  const qs::SensorModel sensor;  // defaults: noise and vignetting on, no JPEG
  const qs::Scene& scene = BenchScene();  // built outside the timed loop
  cv::Mat image;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    renderer.Render(scene, BenchPose(), sensor, seed++, &image);
    benchmark::DoNotOptimize(image.data);
  }
}

// The geometry and texture alone (no noise, no vignetting): where the time goes.
void BM_RenderExact(benchmark::State& state) {
  const qs::CameraRenderer renderer{qs::CameraIntrinsics{}};
  const qs::SensorModel sensor = qs::SensorModel::Ideal();
  const qs::Scene& scene = BenchScene();
  cv::Mat image;
  for (auto _ : state) {
    renderer.Render(scene, BenchPose(), sensor, 1, &image);
    benchmark::DoNotOptimize(image.data);
  }
}

void BM_Render_opencv(benchmark::State& state) {
  cv::setNumThreads(1);
  // Homography from texel coordinates of the level-0 texture to pixels: pixel ~ K [r1 r2 t] S,
  // S scaling texels to metres (the floor tiles; warpPerspective samples one period, which is
  // enough to cover this view).
  const qs::CameraIntrinsics k;
  const qs::RigidTransform X_CW = BenchPose().inverse();
  Eigen::Matrix3d H;
  H.col(0) = X_CW.rotation().col(0);
  H.col(1) = X_CW.rotation().col(1);
  H.col(2) = X_CW.translation();
  const double texel = BenchScene().floor.texel_m(), half = 0.5 * BenchScene().floor.period_m();
  Eigen::Matrix3d S;
  S << texel, 0, -half, 0, texel, -half, 0, 0, 1;
  const Eigen::Matrix3d M = k.K() * H * S;
  cv::Matx33d Mcv;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Mcv(r, c) = M(r, c);
  cv::Mat texture, image;
  cv::cvtColor(BenchScene().floor.level(0), texture, cv::COLOR_BGRA2BGR);
  for (auto _ : state) {
    cv::warpPerspective(texture, image, Mcv, cv::Size(640, 480), cv::INTER_LINEAR);
    benchmark::DoNotOptimize(image.data);
  }
}

}  // namespace

BENCHMARK(BM_Render_ours)->Name("render_640x480/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderExact)->Name("render_640x480_no_sensor_noise")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Render_opencv)->Name("render_640x480/opencv")->Unit(benchmark::kMillisecond);

QS_BENCH_MAIN()
