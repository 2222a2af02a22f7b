// Randomised test floors for the landmark tracker (tests and tests/bench only; issue 18, part 5).
//
// Each image is a red disk of known sub-pixel centre and radius on a floor of one kind, made
// without the project's renderer: the disk covers each pixel by its exact area fraction (pixels
// the edge crosses are supersampled 16 x 16; pixel (x, y) covers [x - 0.5, x + 0.5] x [y - 0.5,
// y + 0.5]), colours mix linearly with that fraction, then the camera's effects are applied in
// this order: defocus (Gaussian blur, sigma 0.5-1.5 px, half the images), sensor noise (Gaussian,
// 0-8 DN), rounding to 8 bits, JPEG (quality 60-95, half the images, OpenCV's encoder with its
// default 4:2:0 chroma subsampling). The magnitudes are the ranges issue 18 asks for; the blur
// range is a webcam slightly out of focus, the JPEG range the MJPG qualities of USB webcams.
//
// Deterministic for a seed (std::mt19937 and explicit draws; no OpenCV RNG).
// Photograph floors read /work/shared/data through data_dir (QS_DATA_DIR); PhotoFloorsAvailable
// says whether they can be made. A photograph crop is chosen so that no pixel near the disk is
// inside the landmark's HSV window on its own (otherwise the "landmark" would not be the disk).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/vision/hsv_thresholds.h"

namespace qs::test_floors {

enum class FloorKind {
  kUniformGrey,
  kFineNoise,         // per-pixel grey texture, scale 1 px
  kMediumNoise,       // grey texture, scale 3-5 px
  kCoarseNoise,       // grey texture, scale 8-16 px
  kStripes,           // anti-aliased stripes, period 4-20 px, any angle
  kCheckers,          // anti-aliased checkerboard, square 3-12 px, any angle
  kWoodGrain,         // brown rings warped by noise
  kQuadraticColour,   // each channel a quadratic in x, y (not a plane)
  kRadialColour,      // colour a smooth function of the distance to a point off the disk
  kSinusoidalColour,  // each channel a sinusoid of its own period and direction
  kEdgeTexture,  // uniform floor with per-pixel colour noise only within 5 px of the disk's edge
  kPhotoMiddlebury,  // a crop of a Middlebury image (colour)
  kPhotoCamera,      // a crop of skimage's camera (grey)
  kPhotoSmarties,    // a crop of OpenCV's smarties (white with coloured sweets)
};

const std::vector<FloorKind>& AllFloorKinds();
const char* FloorKindName(FloorKind kind);
bool IsPhotoFloor(FloorKind kind);
bool PhotoFloorsAvailable(const std::string& data_dir);

struct FloorImage {
  cv::Mat bgr;                                          // CV_8UC3
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // the disk's true centre
  double radius_px = 0;                                 // its true radius
  double area_px2() const { return 3.14159265358979323846 * radius_px * radius_px; }
  double noise_dn = 0;
  double blur_sigma_px = 0;  // 0: no defocus
  int jpeg_quality = 0;      // 0: not compressed
};

// One image of the disk (radius_px, sub-pixel centre drawn near the middle) on a floor of `kind`,
// drawn from `seed`. Throws std::runtime_error when a photograph floor's file cannot be read.
FloorImage MakeFloorImage(FloorKind kind, double radius_px, std::uint32_t seed,
                          const std::string& data_dir);

// OpenCV's answer to the same question: cv::cvtColor(BGR2HSV) + cv::inRange with `hsv` (two
// ranges OR-ed for a wrapping hue), the largest 8-connected component, cv::moments of it as a
// binary image. found false when the mask is empty.
struct MomentsMeasurement {
  bool found = false;
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  double area_px2 = 0;
  double radius_px = 0;
};
MomentsMeasurement OpenCvBinaryMoments(const cv::Mat& bgr, const HsvThresholds& hsv);

// Our tracker (LandmarkTracker with default parameters and thresholds, one Step from searching)
// against OpenCvBinaryMoments on `seeds` images of one kind and radius (seeds first_seed...).
// Errors: centroid |measured - true| in px, radius |measured / true - 1|. A miss (nothing found,
// or a blob more than a radius from the truth) counts as an error of one radius and 100 %.
struct ErrorStats {
  double mean_centroid_px = 0, max_centroid_px = 0;
  double mean_radius_rel = 0, max_radius_rel = 0;
  int misses = 0;
};
struct FloorComparison {
  FloorKind kind = FloorKind::kUniformGrey;
  double radius_px = 0;
  int n = 0;
  ErrorStats ours, moments;
  int fallbacks = 0;  // images where our measurement fell back from the unmixing
};
FloorComparison CompareOnFloors(FloorKind kind, double radius_px, int seeds,
                                std::uint32_t first_seed, const std::string& data_dir);

}  // namespace qs::test_floors
