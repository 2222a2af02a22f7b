// The rim error MJPG compression puts in the monocular height (issue 18): the realistic
// profile's sweep with only the `mjpg` effect on, at several JPEG qualities, against the same
// sweep with nothing on. The monocular height goes as A^(-1/2), so a rim displaced by e px all
// round moves it by sigma_h / h = e / r_px: from the RMSE at each height, the edge error implied
// (in quadrature over the uncompressed run's) and, beside it, what the estimator now reports
// (sigma / RMSE). Prints one row per quality and height.
//
//   mjpg_edge_eval [--frames N] [--with EFFECTS] | --floors
//   --floors: the check on images made another way, the randomised test floors of
//   tests/vision/test_floors.h (textures, non-planar colour, noise, defocus; half of them JPEG
//   at quality 60-95): the area-equivalent rim error of our tracker, RMS over JPEG images in two
//   quality bands against the uncompressed ones (in quadrature), beside JpegEdgeSigmaPx.
//   (default 40 scored frames per height: 10 flights x 4; --with: effects on in both runs, e.g.
//   "motion_blur,defocus" for MJPG on a blurred rim, RealismProfile::Parse's grammar)
//
// Not a Google Benchmark: it measures accuracy, not speed.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/estimation/monocular.h"
#include "core/sim/hover_sweep.h"
#include "core/sim/scene.h"
#include "core/vision/tracker.h"
#include "tests/vision/test_floors.h"

namespace {

int FloorsCheck() {
  using namespace qs::test_floors;
  const qs::LandmarkTracker tracker{qs::HsvThresholds{}};
  std::printf("%-18s %5s | %8s %8s | %8s %8s %8s | %8s %8s %8s\n", "floor", "r_px", "n_raw", "rms_raw",
              "n_60-77", "excess", "model", "n_78-95", "excess", "model");
  for (FloorKind kind : AllFloorKinds()) {
    if (IsPhotoFloor(kind) && !PhotoFloorsAvailable(QS_DATA_DIR)) continue;
    for (double r : {12.0, 20.0, 40.0}) {
      double s2[3] = {0, 0, 0}, q_sum[3] = {0, 0, 0};
      int n[3] = {0, 0, 0};
      for (std::uint32_t seed = 1; seed <= 300; ++seed) {
        const FloorImage img = MakeFloorImage(kind, r, seed, QS_DATA_DIR);
        qs::TrackerState state;
        const qs::TrackResult t = tracker.Step(img.bgr, 0, &state);
        if (!t.found || (t.landmark.centroid_px - img.centre_px).norm() > r) continue;
        const double e = std::sqrt(t.landmark.area_px2 / M_PI) - r;
        const int band = img.jpeg_quality == 0 ? 0 : img.jpeg_quality < 78 ? 1 : 2;
        s2[band] += e * e;
        q_sum[band] += img.jpeg_quality;
        ++n[band];
      }
      auto rms = [&](int b) { return n[b] ? std::sqrt(s2[b] / n[b]) : 0.0; };
      auto excess = [&](int b) { return std::sqrt(std::max(0.0, rms(b) * rms(b) - rms(0) * rms(0))); };
      auto model = [&](int b) { return n[b] ? qs::JpegEdgeSigmaPx(static_cast<int>(q_sum[b] / n[b] + 0.5)) : 0.0; };
      std::printf("%-18s %5.0f | %8d %8.4f | %8d %8.4f %8.4f | %8d %8.4f %8.4f\n", FloorKindName(kind), r, n[0], rms(0),
                  n[1], excess(1), model(1), n[2], excess(2), model(2));
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 40;
  std::string with = "ideal";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--floors")) return FloorsCheck();
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--with") && i + 1 < argc) {
      with = argv[++i];
    } else {
      std::fprintf(stderr, "usage: mjpg_edge_eval [--frames N] [--with EFFECTS] | --floors\n");
      return 2;
    }
  }
  qs::RealismProfile base;
  try {
    base = qs::RealismProfile::Parse(with);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "--with: %s\n", e.what());
    return 2;
  }
  if (base.mjpg.on) {
    std::fprintf(stderr, "--with: expected effects other than mjpg (it is what is measured)\n");
    return 2;
  }
  if (frames < 10) {
    std::fprintf(stderr, "--frames: expected an integer >= 10\n");
    return 2;
  }
  const qs::Config config;
  const qs::Scene scene = qs::Scene::FromConfig(config);
  qs::SweepOptions options;
  options.frames = frames;
  options.systems = {qs::HeightSource::kMonocular};
  const std::vector<double> heights = {1.0, 2.0, 3.0, 4.5};
  const double f = config.camera.ToIntrinsics().fx_px, r_m = config.landmark.radius_m;
  auto run = [&](int quality, double h) {
    qs::SweepProfile p = qs::SweepProfile::Named("realistic", config);
    p.realism = base;
    p.realism.mjpg.on = quality > 0;
    if (quality > 0) p.realism.mjpg.quality = quality;
    return qs::RunSweepHeight(config, scene, p, h, options).at(0);
  };
  std::vector<qs::SweepRow> ideal;
  for (double h : heights) ideal.push_back(run(0, h));
  std::printf("effects on in both runs: %s\n", with.c_str());
  std::printf("%4s %5s %6s | %9s %9s %9s | %8s %8s | %6s\n", "q", "h_m", "r_px", "rmse_mm", "bias_mm",
              "sigma_mm", "edge_px", "model_px", "sig/rm");
  for (int q : {50, 60, 70, 80, 90, 95}) {
    for (std::size_t i = 0; i < heights.size(); ++i) {
      const qs::SweepRow row = run(q, heights[i]);
      const double r_px = f * r_m / heights[i];
      const double excess = std::sqrt(std::max(0.0, row.rmse_m * row.rmse_m - ideal[i].rmse_m * ideal[i].rmse_m));
      std::printf("%4d %5.2f %6.1f | %9.3f %9.3f %9.3f | %8.4f %8.4f | %6.2f\n", q, heights[i], r_px,
                  1e3 * row.rmse_m, 1e3 * row.bias_m, 1e3 * row.sigma_reported_m, excess / heights[i] * r_px,
                  qs::JpegEdgeSigmaPx(q), row.rmse_m > 0 ? row.sigma_reported_m / row.rmse_m : 0.0);
    }
  }
  return 0;
}
