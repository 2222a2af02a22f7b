// The tracker on floors it was not tuned to (issue 18, part 5): for every floor kind of
// tests/vision/test_floors.h and radius 6-60 px, our LandmarkTracker's centroid and radius errors
// against OpenCV's binary moments of the same HSV mask (cv::cvtColor + cv::inRange, largest
// component, cv::moments), on the same images, in the same run. Prints one row per kind and
// radius (mean and max errors, ours / moments, the ratio of the means, how often we fell back to
// the moments), then the mean over kinds per radius and over everything.
//
//   tracker_floors_bench [--seeds N] [--first-seed S] [--kind NAME] [--radius R]
//   (defaults: 40 images per cell, seed 1000, every kind and radius)
//
// Not a Google Benchmark: it measures accuracy (the ratio of our error to OpenCV's), not speed.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tests/vision/test_floors.h"

using namespace qs::test_floors;

int main(int argc, char** argv) {
  int seeds = 40;
  unsigned first_seed = 1000;
  std::string only_kind;
  double only_radius = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seeds") && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--first-seed") && i + 1 < argc) {
      first_seed = static_cast<unsigned>(std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--kind") && i + 1 < argc) {
      only_kind = argv[++i];
    } else if (!std::strcmp(argv[i], "--radius") && i + 1 < argc) {
      only_radius = std::atof(argv[++i]);
    } else {
      std::fprintf(
          stderr,
          "usage: tracker_floors_bench [--seeds N] [--first-seed S] [--kind NAME] [--radius R]\n");
      return 2;
    }
  }
  if (seeds < 1) {
    std::fprintf(stderr, "--seeds: expected an integer >= 1\n");
    return 2;
  }
  const std::string data_dir = QS_DATA_DIR;
  const bool photos = PhotoFloorsAvailable(data_dir);
  if (!photos) std::printf("(photograph floors left out: no data at %s)\n", data_dir.c_str());
  const std::vector<double> radii = {6, 8, 12, 20, 40, 60};
  std::printf(
      "%d images per cell, seeds %u.., default HSV window; errors: centroid px, radius %%\n", seeds,
      first_seed);
  std::printf("%-18s %4s | %-15s %-15s %5s | %-15s %-15s %5s | %s\n", "floor", "r_px",
              "ours mean/max", "moments mean/max", "ratio", "ours r% mean/max", "mom. r% mean/max",
              "ratio", "fallback");
  std::vector<double> sum_c_ours(radii.size()), sum_c_mom(radii.size()), sum_r_ours(radii.size()),
      sum_r_mom(radii.size());
  int kinds = 0, worse = 0;
  double total_c_ours = 0, total_c_mom = 0, total_r_ours = 0, total_r_mom = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (FloorKind kind : AllFloorKinds()) {
    if (IsPhotoFloor(kind) && !photos) continue;
    if (!only_kind.empty() && only_kind != FloorKindName(kind)) continue;
    ++kinds;
    for (std::size_t j = 0; j < radii.size(); ++j) {
      if (only_radius > 0 && radii[j] != only_radius) continue;
      const FloorComparison c = CompareOnFloors(kind, radii[j], seeds, first_seed, data_dir);
      const double rc = c.ours.mean_centroid_px / std::max(1e-12, c.moments.mean_centroid_px);
      const double rr = c.ours.mean_radius_rel / std::max(1e-12, c.moments.mean_radius_rel);
      const bool bad = c.ours.mean_centroid_px > c.moments.mean_centroid_px + 0.01 ||
                       c.ours.mean_radius_rel > c.moments.mean_radius_rel + 0.0005;
      worse += bad;
      std::printf(
          "%-18s %4.0f | %6.3f / %6.3f %6.3f / %6.3f %5.2f | %6.2f / %6.2f %6.2f / %6.2f %5.2f | "
          "%3d/%d%s%s\n",
          FloorKindName(kind), radii[j], c.ours.mean_centroid_px, c.ours.max_centroid_px,
          c.moments.mean_centroid_px, c.moments.max_centroid_px, rc, 100 * c.ours.mean_radius_rel,
          100 * c.ours.max_radius_rel, 100 * c.moments.mean_radius_rel,
          100 * c.moments.max_radius_rel, rr, c.fallbacks, c.n,
          c.ours.misses || c.moments.misses ? " MISS" : "", bad ? "  <-- worse" : "");
      sum_c_ours[j] += c.ours.mean_centroid_px;
      sum_c_mom[j] += c.moments.mean_centroid_px;
      sum_r_ours[j] += c.ours.mean_radius_rel;
      sum_r_mom[j] += c.moments.mean_radius_rel;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\nmean over %d kinds:\n", kinds);
  for (std::size_t j = 0; j < radii.size(); ++j) {
    std::printf(
        "  r %4.0f px: centroid ours %.4f moments %.4f px (ratio %.2f); radius ours %.3f moments "
        "%.3f %% (ratio %.2f)\n",
        radii[j], sum_c_ours[j] / kinds, sum_c_mom[j] / kinds, sum_c_ours[j] / sum_c_mom[j],
        100 * sum_r_ours[j] / kinds, 100 * sum_r_mom[j] / kinds, sum_r_ours[j] / sum_r_mom[j]);
    total_c_ours += sum_c_ours[j];
    total_c_mom += sum_c_mom[j];
    total_r_ours += sum_r_ours[j];
    total_r_mom += sum_r_mom[j];
  }
  std::printf(
      "  all radii: centroid ratio %.2f, radius ratio %.2f (goal <= 0.5); cells worse than "
      "moments: %d\n",
      total_c_ours / total_c_mom, total_r_ours / total_r_mom, worse);
  std::printf("(%.1f s for the table)\n", seconds);
  return 0;
}
