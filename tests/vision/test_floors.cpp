#include "tests/vision/test_floors.h"

#include "core/vision/tracker.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace qs::test_floors {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// Zero-mean, unit-variance grey texture of `size` with features of about `scale` px: Gaussian
// values on a grid of that spacing, interpolated bicubically (scale 1: white noise).
cv::Mat NoiseField(int size, double scale, std::mt19937& rng) {
  const int n = std::max(2, static_cast<int>(std::ceil(size / scale)) + 3);
  cv::Mat grid(n, n, CV_32F);
  std::normal_distribution<float> g(0.f, 1.f);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) grid.at<float>(y, x) = g(rng);
  if (scale <= 1.0) return grid(cv::Rect(0, 0, size, size)).clone();
  cv::Mat big;
  cv::resize(grid, big, cv::Size(), scale, scale, cv::INTER_CUBIC);
  cv::Mat f = big(cv::Rect(0, 0, size, size)).clone();
  cv::Scalar mean, sd;
  cv::meanStdDev(f, mean, sd);
  f = (f - mean[0]) / std::max(1e-6, sd[0]);
  return f;
}

cv::Mat Grey(const cv::Mat& v) {
  cv::Mat out;
  cv::merge(std::vector<cv::Mat>{v, v, v}, out);
  return out;
}

std::string PhotoPath(FloorKind kind, const std::string& dir, std::mt19937& rng) {
  if (kind == FloorKind::kPhotoCamera) return dir + "/phase_correlation/skimage_camera.png";
  if (kind == FloorKind::kPhotoSmarties) return dir + "/red_marker/opencv_smarties.png";
  static const char* const kMiddlebury[] = {"Cones/imL.png",
                                            "Teddy/imL.png",
                                            "Tsukuba/imL.png",
                                            "Venus/imL.png",
                                            "Aloe_thirdsize/view1.png",
                                            "Art_thirdsize/view1.png"};
  const int i = std::uniform_int_distribution<int>(0, 5)(rng);
  return dir + "/stereo/middlebury_v2/" + kMiddlebury[i];
}

// The floor alone, CV_32FC3 in DN, size x size.
cv::Mat MakeFloor(FloorKind kind, int size, const Eigen::Vector2d& c, double r, std::mt19937& rng,
                  const std::string& data_dir) {
  const double grey = Uniform(rng, 80, 180);
  cv::Mat f;
  auto field = [&](auto fn) {
    f.create(size, size, CV_32FC3);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const Eigen::Vector3d v = fn(static_cast<double>(x), static_cast<double>(y));
        f.at<cv::Vec3f>(y, x) =
            cv::Vec3f(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
      }
  };
  switch (kind) {
    case FloorKind::kUniformGrey:
      f = cv::Mat(size, size, CV_32FC3, cv::Scalar::all(grey));
      break;
    case FloorKind::kFineNoise:
    case FloorKind::kMediumNoise:
    case FloorKind::kCoarseNoise: {
      const double scale = kind == FloorKind::kFineNoise     ? 1.0
                           : kind == FloorKind::kMediumNoise ? Uniform(rng, 3, 5)
                                                             : Uniform(rng, 8, 16);
      const double amp = kind == FloorKind::kFineNoise ? Uniform(rng, 8, 25) : Uniform(rng, 15, 40);
      cv::Mat n = NoiseField(size, scale, rng);
      f = Grey(n * amp + grey);
      break;
    }
    case FloorKind::kStripes:
    case FloorKind::kCheckers: {
      const double a = Uniform(rng, 0, kPi), lo = Uniform(rng, 50, 110),
                   hi = Uniform(rng, 150, 220);
      const double period =
          kind == FloorKind::kStripes ? Uniform(rng, 4, 20) : 2 * Uniform(rng, 3, 12);
      const double ca = std::cos(a), sa = std::sin(a),
                   k = period / 2.0;  // edge sharpness: about a pixel
      field([&](double x, double y) {
        const double u = ca * x + sa * y, v = -sa * x + ca * y;
        double s = std::sin(2 * kPi * u / period);
        if (kind == FloorKind::kCheckers) s *= std::sin(2 * kPi * v / period);
        const double t = 0.5 + 0.5 * std::clamp(k * s, -1.0, 1.0);
        return Eigen::Vector3d::Constant(lo + (hi - lo) * t);
      });
      break;
    }
    case FloorKind::kWoodGrain: {
      const Eigen::Vector3d base(Uniform(rng, 45, 70), Uniform(rng, 95, 120),
                                 Uniform(rng, 145, 175));
      const double period = Uniform(rng, 4, 12), ang = Uniform(rng, 0, 2 * kPi),
                   far = Uniform(rng, 300, 800);
      const Eigen::Vector2d p0 = c + far * Eigen::Vector2d(std::cos(ang), std::sin(ang));
      const cv::Mat warp = NoiseField(size, 24, rng), grain = NoiseField(size, 1, rng);
      field([&](double x, double y) {
        const double d = (Eigen::Vector2d(x, y) - p0).norm() +
                         4.0 * warp.at<float>(static_cast<int>(y), static_cast<int>(x));
        const double t = 0.8 + 0.2 * std::sin(2 * kPi * d / period) +
                         0.04 * grain.at<float>(static_cast<int>(y), static_cast<int>(x));
        return Eigen::Vector3d(base * t);
      });
      break;
    }
    case FloorKind::kQuadraticColour: {
      Eigen::Matrix<double, 3, 6> q;
      for (int i = 0; i < 3; ++i) {
        q(i, 0) = Uniform(rng, 90, 170);
        for (int j = 1; j < 6; ++j) q(i, j) = Uniform(rng, -1, 1) * (j >= 3 ? 90 : 40);
      }
      field([&](double x, double y) {
        const double u = (x - c.x()) / size * 2, v = (y - c.y()) / size * 2;
        Eigen::Matrix<double, 6, 1> b;
        b << 1, u, v, u * u, u * v, v * v;
        return Eigen::Vector3d(q * b);
      });
      break;
    }
    case FloorKind::kRadialColour: {
      Eigen::Vector3d c0, c1;
      for (int i = 0; i < 3; ++i) c0[i] = Uniform(rng, 70, 190), c1[i] = Uniform(rng, 70, 190);
      const double ang = Uniform(rng, 0, 2 * kPi), dist = r + Uniform(rng, 5, 40),
                   s = Uniform(rng, 0.5, 2.0) * r + 5;
      const Eigen::Vector2d p0 = c + dist * Eigen::Vector2d(std::cos(ang), std::sin(ang));
      field([&](double x, double y) {
        const double d2 = (Eigen::Vector2d(x, y) - p0).squaredNorm();
        return Eigen::Vector3d(c0 + (c1 - c0) * std::exp(-d2 / (2 * s * s)));
      });
      break;
    }
    case FloorKind::kSinusoidalColour: {
      Eigen::Vector3d a, amp, period, phase, dir;
      for (int i = 0; i < 3; ++i) {
        a[i] = Uniform(rng, 100, 160), amp[i] = Uniform(rng, 20, 45),
        period[i] = Uniform(rng, 15, 80);
        phase[i] = Uniform(rng, 0, 2 * kPi), dir[i] = Uniform(rng, 0, kPi);
      }
      field([&](double x, double y) {
        Eigen::Vector3d v;
        for (int i = 0; i < 3; ++i)
          v[i] = a[i] + amp[i] * std::sin(2 * kPi * (std::cos(dir[i]) * x + std::sin(dir[i]) * y) /
                                              period[i] +
                                          phase[i]);
        return v;
      });
      break;
    }
    case FloorKind::kEdgeTexture: {
      Eigen::Vector3d base;
      for (int i = 0; i < 3; ++i) base[i] = grey + Uniform(rng, -15, 15);
      const double amp = Uniform(rng, 20, 40);
      std::normal_distribution<double> g(0, 1);
      field([&](double x, double y) {
        const double d = (Eigen::Vector2d(x, y) - c).norm();
        Eigen::Vector3d v = base;
        if (d > r - 1 && d < r + 5)
          for (int i = 0; i < 3; ++i) v[i] += amp * g(rng);
        return v;
      });
      break;
    }
    case FloorKind::kPhotoMiddlebury:
    case FloorKind::kPhotoCamera:
    case FloorKind::kPhotoSmarties: {
      const std::string path = PhotoPath(kind, data_dir, rng);
      const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
      if (img.empty()) throw std::runtime_error("test floors: cannot read " + path);
      const double scale = Uniform(rng, 1.0, 1.6);  // finer to coarser than the photograph
      cv::Mat big;
      cv::resize(img, big, cv::Size(), scale, scale, cv::INTER_LINEAR);
      if (big.cols < size || big.rows < size)
        cv::resize(big, big, cv::Size(std::max(size, big.cols), std::max(size, big.rows)));
      const int x0 = std::uniform_int_distribution<int>(0, big.cols - size)(rng);
      const int y0 = std::uniform_int_distribution<int>(0, big.rows - size)(rng);
      big(cv::Rect(x0, y0, size, size)).convertTo(f, CV_32FC3);
      break;
    }
  }
  cv::max(f, 5.0, f);
  cv::min(f, 250.0, f);
  return f;
}

// Whether any floor pixel within `radius` of c is inside the landmark's HSV window.
bool FloorLooksLikeLandmark(const cv::Mat& floor_f, const Eigen::Vector2d& c, double radius,
                            const HsvThresholds& t) {
  cv::Mat u8, hsv;
  floor_f.convertTo(u8, CV_8UC3);
  cv::cvtColor(u8, hsv, cv::COLOR_BGR2HSV);
  for (int y = 0; y < hsv.rows; ++y)
    for (int x = 0; x < hsv.cols; ++x) {
      if ((Eigen::Vector2d(x, y) - c).norm() > radius) continue;
      const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
      if (t.Contains(p[0], p[1], p[2])) return true;
    }
  return false;
}

}  // namespace

const std::vector<FloorKind>& AllFloorKinds() {
  static const std::vector<FloorKind> kinds = {
      FloorKind::kUniformGrey,      FloorKind::kFineNoise,       FloorKind::kMediumNoise,
      FloorKind::kCoarseNoise,      FloorKind::kStripes,         FloorKind::kCheckers,
      FloorKind::kWoodGrain,        FloorKind::kQuadraticColour, FloorKind::kRadialColour,
      FloorKind::kSinusoidalColour, FloorKind::kEdgeTexture,     FloorKind::kPhotoMiddlebury,
      FloorKind::kPhotoCamera,      FloorKind::kPhotoSmarties};
  return kinds;
}

const char* FloorKindName(FloorKind k) {
  switch (k) {
    case FloorKind::kUniformGrey:
      return "uniform_grey";
    case FloorKind::kFineNoise:
      return "fine_noise";
    case FloorKind::kMediumNoise:
      return "medium_noise";
    case FloorKind::kCoarseNoise:
      return "coarse_noise";
    case FloorKind::kStripes:
      return "stripes";
    case FloorKind::kCheckers:
      return "checkers";
    case FloorKind::kWoodGrain:
      return "wood_grain";
    case FloorKind::kQuadraticColour:
      return "quadratic_colour";
    case FloorKind::kRadialColour:
      return "radial_colour";
    case FloorKind::kSinusoidalColour:
      return "sinusoidal_colour";
    case FloorKind::kEdgeTexture:
      return "edge_texture";
    case FloorKind::kPhotoMiddlebury:
      return "photo_middlebury";
    case FloorKind::kPhotoCamera:
      return "photo_camera";
    case FloorKind::kPhotoSmarties:
      return "photo_smarties";
  }
  return "unknown";
}

bool IsPhotoFloor(FloorKind k) {
  return k == FloorKind::kPhotoMiddlebury || k == FloorKind::kPhotoCamera ||
         k == FloorKind::kPhotoSmarties;
}

bool PhotoFloorsAvailable(const std::string& data_dir) {
  return !cv::imread(data_dir + "/phase_correlation/skimage_camera.png", cv::IMREAD_UNCHANGED)
              .empty();
}

FloorImage MakeFloorImage(FloorKind kind, double r, std::uint32_t seed,
                          const std::string& data_dir) {
  std::mt19937 rng(seed * 2654435761u + static_cast<std::uint32_t>(kind) * 97u +
                   static_cast<std::uint32_t>(r * 16));
  const int size = std::max(96, static_cast<int>(std::ceil(2 * r)) + 72);
  FloorImage out;
  out.radius_px = r;
  out.centre_px =
      Eigen::Vector2d(0.5 * size + Uniform(rng, -3, 3), 0.5 * size + Uniform(rng, -3, 3));
  const Eigen::Vector2d& c = out.centre_px;
  const HsvThresholds hsv;
  cv::Mat floor;
  for (int attempt = 0;; ++attempt) {
    floor = MakeFloor(kind, size, c, r, rng, data_dir);
    if (!FloorLooksLikeLandmark(floor, c, 1e9, hsv))
      break;  // nothing red anywhere: the disk is the only candidate
    if (attempt == 200)
      throw std::runtime_error(std::string("test floors: no clean floor of kind ") +
                               FloorKindName(kind));
  }
  // The disk: red with the blue and green channels close (so its hue stays inside 170..3).
  const double b = Uniform(rng, 20, 50);
  const cv::Vec3f disk(static_cast<float>(b), static_cast<float>(b + Uniform(rng, -4, 4)),
                       static_cast<float>(Uniform(rng, 170, 220)));
  cv::Mat img = floor.clone();
  constexpr int kSub = 16;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double d = (Eigen::Vector2d(x, y) - c).norm();
      double cov;
      if (d < r - 0.75) {
        cov = 1;
      } else if (d > r + 0.75) {
        continue;
      } else {
        int in = 0;
        for (int j = 0; j < kSub; ++j)
          for (int i = 0; i < kSub; ++i) {
            const double sx = x - 0.5 + (i + 0.5) / kSub - c.x(),
                         sy = y - 0.5 + (j + 0.5) / kSub - c.y();
            in += sx * sx + sy * sy < r * r;
          }
        cov = static_cast<double>(in) / (kSub * kSub);
      }
      cv::Vec3f& p = img.at<cv::Vec3f>(y, x);
      p = static_cast<float>(cov) * disk + static_cast<float>(1 - cov) * p;
    }
  if (Uniform(rng, 0, 1) < 0.5) {
    out.blur_sigma_px = Uniform(rng, 0.5, 1.5);
    cv::GaussianBlur(img, img, cv::Size(), out.blur_sigma_px, out.blur_sigma_px,
                     cv::BORDER_REFLECT);
  }
  out.noise_dn = Uniform(rng, 0, 8);
  std::normal_distribution<float> g(0.f, static_cast<float>(out.noise_dn));
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      cv::Vec3f& p = img.at<cv::Vec3f>(y, x);
      for (int k = 0; k < 3; ++k) p[k] += g(rng);
    }
  img.convertTo(out.bgr, CV_8UC3);  // rounds and saturates
  if (Uniform(rng, 0, 1) < 0.5) {
    out.jpeg_quality = std::uniform_int_distribution<int>(60, 95)(rng);
    std::vector<uchar> buf;
    cv::imencode(".jpg", out.bgr, buf, {cv::IMWRITE_JPEG_QUALITY, out.jpeg_quality});
    out.bgr = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
  return out;
}

MomentsMeasurement OpenCvBinaryMoments(const cv::Mat& bgr, const HsvThresholds& t) {
  cv::Mat hsv, mask;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  if (t.WrapsHue()) {
    cv::Mat a, b;
    cv::inRange(hsv, cv::Scalar(t.h_lo, t.s_lo, t.v_lo), cv::Scalar(179, t.s_hi, t.v_hi), a);
    cv::inRange(hsv, cv::Scalar(0, t.s_lo, t.v_lo), cv::Scalar(t.h_hi, t.s_hi, t.v_hi), b);
    mask = a | b;
  } else {
    cv::inRange(hsv, cv::Scalar(t.h_lo, t.s_lo, t.v_lo), cv::Scalar(t.h_hi, t.s_hi, t.v_hi), mask);
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  MomentsMeasurement out;
  int best = 0, best_area = 0;
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) > best_area)
      best = i, best_area = stats.at<int>(i, cv::CC_STAT_AREA);
  if (best == 0) return out;
  const cv::Moments m = cv::moments(labels == best, true);
  out.found = m.m00 > 0;
  out.centroid_px = {m.m10 / m.m00, m.m01 / m.m00};
  out.area_px2 = m.m00;
  out.radius_px = std::sqrt(m.m00 / kPi);
  return out;
}

namespace {
void Accumulate(ErrorStats* s, const Eigen::Vector2d& c, double radius, bool found,
                const FloorImage& img) {
  double ec = found ? (c - img.centre_px).norm() : img.radius_px;
  double er = found ? std::abs(radius / img.radius_px - 1.0) : 1.0;
  if (found && ec > img.radius_px) ec = img.radius_px, er = 1.0, found = false;
  if (!found) ++s->misses;
  s->mean_centroid_px += ec;
  s->max_centroid_px = std::max(s->max_centroid_px, ec);
  s->mean_radius_rel += er;
  s->max_radius_rel = std::max(s->max_radius_rel, er);
}
}  // namespace

FloorComparison CompareOnFloors(FloorKind kind, double radius_px, int seeds,
                                std::uint32_t first_seed, const std::string& data_dir) {
  FloorComparison out;
  out.kind = kind;
  out.radius_px = radius_px;
  const HsvThresholds hsv;
  // One tracker for every call: building its HSV table takes about 0.1 s, more than the images.
  static const LandmarkTracker tracker{HsvThresholds{}};
  for (int i = 0; i < seeds; ++i) {
    const FloorImage img =
        MakeFloorImage(kind, radius_px, first_seed + static_cast<std::uint32_t>(i), data_dir);
    TrackerState state;
    const TrackResult r = tracker.Step(img.bgr, 0, &state);
    Accumulate(&out.ours, r.landmark.centroid_px, r.landmark.radius_px, r.found, img);
    if (r.found && r.landmark.method != LandmarkMethod::kUnmixing) ++out.fallbacks;
    const MomentsMeasurement m = OpenCvBinaryMoments(img.bgr, hsv);
    Accumulate(&out.moments, m.centroid_px, m.radius_px, m.found, img);
    ++out.n;
  }
  for (ErrorStats* s : {&out.ours, &out.moments}) {
    s->mean_centroid_px /= std::max(1, out.n);
    s->mean_radius_rel /= std::max(1, out.n);
  }
  return out;
}

}  // namespace qs::test_floors
