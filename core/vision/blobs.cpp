#include "core/vision/blobs.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace qs {
namespace {
constexpr double kPi = 3.14159265358979323846;

// colour(x, y) = a + b x + c y per channel.
struct ColourPlane {
  Eigen::Matrix3d coef = Eigen::Matrix3d::Zero();  // rows: channel; columns: a, b, c
  Eigen::Vector3d At(double x, double y) const { return coef * Eigen::Vector3d(1.0, x, y); }
};

ColourPlane FitColourPlane(const cv::Mat& bgr, const cv::Mat& mask) {
  // The normal equations' sums, exactly in integers per row (a box of the landmark is at most a
  // few hundred pixels on a side, so they cannot overflow), then in double over the rows.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();  // columns: channel
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* px = bgr.ptr<cv::Vec3b>(y);
    const uchar* m = mask.ptr<uchar>(y);
    std::int64_t n = 0, sx = 0, sxx = 0, sc[3] = {0, 0, 0}, sxc[3] = {0, 0, 0};
    for (int x = 0; x < bgr.cols; ++x) {
      if (!m[x]) continue;
      ++n;
      sx += x;
      sxx += static_cast<std::int64_t>(x) * x;
      for (int k = 0; k < 3; ++k) {
        sc[k] += px[x][k];
        sxc[k] += static_cast<std::int64_t>(x) * px[x][k];
      }
    }
    if (n == 0) continue;
    const double yd = y, nd = static_cast<double>(n), sxd = static_cast<double>(sx);
    // u = (1, x, y): A += sum u u^T, B += sum u c^T.
    A(0, 0) += nd;
    A(0, 1) += sxd;
    A(0, 2) += nd * yd;
    A(1, 1) += static_cast<double>(sxx);
    A(1, 2) += sxd * yd;
    A(2, 2) += nd * yd * yd;
    for (int k = 0; k < 3; ++k) {
      const double c = static_cast<double>(sc[k]);
      B(0, k) += c;
      B(1, k) += static_cast<double>(sxc[k]);
      B(2, k) += c * yd;
    }
  }
  A(1, 0) = A(0, 1);
  A(2, 0) = A(0, 2);
  A(2, 1) = A(1, 2);
  ColourPlane p;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() == Eigen::Success && std::abs(A.determinant()) > 1e-9) {
    p.coef = ldlt.solve(B).transpose();
  } else if (A(0, 0) > 0) {  // degenerate layout: the plain mean
    p.coef.col(0) = B.row(0).transpose() / A(0, 0);
  }
  return p;
}

}  // namespace

const char* LandmarkMethodName(LandmarkMethod m) {
  switch (m) {
    case LandmarkMethod::kMoments: return "moments";
    case LandmarkMethod::kUnmixing: return "unmixing";
  }
  return "unknown";
}

std::vector<Blob> FindBlobs(const cv::Mat& mask, const cv::Point& offset, int min_area_px) {
  if (mask.empty()) throw std::invalid_argument("FindBlobs: empty mask");
  if (mask.type() != CV_8UC1) throw std::invalid_argument("FindBlobs: expected an 8-bit, 1-channel mask (CV_8UC1)");
  // Labels from OpenCV, statistics in one pass of our own: Debian's OpenCV 4.6 takes ten times
  // longer for connectedComponentsWithStats than for the labels alone (vision_bench).
  cv::Mat labels;
  const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
  struct Stats {
    std::int64_t area = 0, sx = 0, sy = 0;
    int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max(), x1 = -1, y1 = -1;
  };
  std::vector<Stats> stats(static_cast<std::size_t>(n));
  for (int y = 0; y < labels.rows; ++y) {
    const int* row = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (row[x] == 0) continue;
      Stats& st = stats[static_cast<std::size_t>(row[x])];
      ++st.area;
      st.sx += x;
      st.sy += y;
      st.x0 = std::min(st.x0, x);
      st.x1 = std::max(st.x1, x);
      st.y0 = std::min(st.y0, y);
      st.y1 = std::max(st.y1, y);
    }
  }
  std::vector<Blob> blobs;
  for (int i = 1; i < n; ++i) {
    const Stats& st = stats[static_cast<std::size_t>(i)];
    if (st.area < min_area_px) continue;
    const int area = static_cast<int>(st.area);
    Blob b;
    b.area_px = area;
    const cv::Rect box(st.x0, st.y0, st.x1 - st.x0 + 1, st.y1 - st.y0 + 1);
    b.bbox = box + offset;
    b.centroid_px = {static_cast<double>(st.sx) / area + offset.x, static_cast<double>(st.sy) / area + offset.y};
    b.radius_px = std::sqrt(area / kPi);
    // Shape from this component alone (its box, one pixel of margin for the contour).
    const cv::Rect padded = (box - cv::Point(1, 1) + cv::Size(2, 2)) & cv::Rect(0, 0, mask.cols, mask.rows);
    const cv::Mat component = labels(padded) == i;
    const cv::Moments m = cv::moments(component, true);
    const double mu20 = m.mu20 / m.m00, mu02 = m.mu02 / m.m00, mu11 = m.mu11 / m.m00;
    const double common = std::sqrt(4 * mu11 * mu11 + (mu20 - mu02) * (mu20 - mu02));
    const double l1 = 0.5 * (mu20 + mu02 + common), l2 = 0.5 * (mu20 + mu02 - common);
    b.axis_ratio = l1 > 0 ? std::sqrt(std::max(0.0, l2) / l1) : 1.0;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(component, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    // The perimeter of the convex hull: noise in the mask makes a disk's own contour ragged (a
    // noisy disk of radius 20 scored 0.48 on its contour, tests/vision/floors_test.cpp), while a
    // hull is as long as the disk's edge; a square or an ellipse is its own hull.
    double perimeter = 0.0;
    for (const auto& c : contours) {
      std::vector<cv::Point> hull;
      cv::convexHull(c, hull);
      perimeter += cv::arcLength(hull, true);
    }
    // A digital contour runs through pixel centres, half a pixel inside the true edge: measure
    // circularity against the area the contour encloses so a digitised disk scores near 1.
    double enclosed = 0.0;
    for (const auto& c : contours) enclosed += cv::contourArea(c);
    b.circularity = perimeter > 0 ? std::min(1.0, 4 * kPi * std::max(enclosed, 1.0) / (perimeter * perimeter)) : 0.0;
    blobs.push_back(b);
  }
  return blobs;
}

std::optional<Blob> SelectLandmark(const std::vector<Blob>& blobs, const LandmarkCriteria& c) {
  std::optional<Blob> best;
  double best_score = -1.0;
  for (const Blob& b : blobs) {
    if (b.area_px < c.min_area_px || b.circularity < c.min_circularity || b.axis_ratio < c.min_axis_ratio) continue;
    // Roundness dominates: a square (circularity pi/4) must not beat a smaller disk.
    double score = std::pow(b.circularity, 6) * b.axis_ratio * b.axis_ratio;
    if (c.expected_radius_px > 0) {
      const double rel = std::abs(b.radius_px / c.expected_radius_px - 1.0);
      if (rel > c.radius_tolerance) continue;
      score *= 1.0 - rel / (2.0 * c.radius_tolerance);
    } else {
      score *= std::log1p(b.area_px);
    }
    if (score > best_score) {
      best_score = score;
      best = b;
    }
  }
  return best;
}



namespace {

// The geometry of the measurement (pixels from the support's edge): the band whose fractions
// are measured reaches kBand either side of it (defocus of sigma 1.5 px spreads an edge over
// about +-2 px); the floor is read on a ring kRingIn + 1 .. kRing outside.
constexpr int kBand = 2, kRingIn = 2, kRing = 4;
// A fraction outside [-0.5, 1.5] is no mix of the two colours: an outlier (a speck of another
// colour) is held there; inside it the fractions stay unclamped, so that noise on the floor
// (true fraction 0) and on the disk (1) averages out instead of biasing the area.
constexpr double kFractionLo = -0.5, kFractionHi = 1.5;

// One unmixing of the disk whose support is `inside` (CV_8U, patch-sized): the fractions of the
// band around its edge, their moments, and the fraction of every pixel within the ring (fmap).
struct Unmixing {
  bool ok = false;
  double m00 = 0, m10 = 0, m01 = 0;  // patch coordinates
  double sigma_f = 0;                // the residual test: fraction noise on floor pixels
  double sxx = 0, syy = 0;           // band second moments about the centroid
  int band_n = 0;
  cv::Mat fmap;                      // CV_32F fraction (NaN outside the ring's outer edge)
};

Unmixing Unmix(const cv::Mat& patch, const cv::Mat& inside, const Eigen::Vector2d& c0, double radius_px) {
  Unmixing u;
  auto disc = [](int n) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * n + 1, 2 * n + 1}); };
  cv::Mat core, grown, ring_in, far_out;
  cv::erode(inside, core, disc(kBand));
  cv::dilate(inside, grown, disc(kBand));
  cv::dilate(inside, ring_in, disc(kRingIn));
  cv::dilate(inside, far_out, disc(kRing));
  const cv::Mat ring = far_out & ~ring_in;
  const cv::Mat band = grown & ~core;
  if (cv::countNonZero(core) < 4 || cv::countNonZero(ring) < 8) return u;
  // Disk and floor colours as planes over the patch (per channel, least squares on the core and
  // on the ring): vignetting and lighting gradients would otherwise bias the fractions on one
  // side of the disk and pull the centroid towards the brighter side.
  const ColourPlane fg = FitColourPlane(patch, core), bg = FitColourPlane(patch, ring);
  const Eigen::Vector2d mid(0.5 * patch.cols, 0.5 * patch.rows);
  const Eigen::Vector3d d_mid = fg.At(mid.x(), mid.y()) - bg.At(mid.x(), mid.y());
  if (d_mid.squaredNorm() < 30.0 * 30.0) return u;  // too little colour contrast to unmix

  // The floor is not a plane: the ring's residuals from the plane, averaged in angular sectors
  // around the blob and interpolated in angle, follow a floor colour that varies along the edge.
  const int sectors = std::clamp(static_cast<int>(std::lround(2 * kPi * (radius_px + kRing) / 8.0)), 6, 64);
  std::vector<Eigen::Vector3d> sector_sum(static_cast<std::size_t>(sectors), Eigen::Vector3d::Zero());
  std::vector<int> sector_n(static_cast<std::size_t>(sectors), 0);
  auto angle_of = [&](int x, int y) {
    const double a = std::atan2(y - c0.y(), x - c0.x());
    return (a + kPi) / (2 * kPi) * sectors - 0.5;  // in sector units, sector s centred at s
  };
  auto colour = [&](int x, int y) {
    const cv::Vec3b p = patch.at<cv::Vec3b>(y, x);
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  {
    for (int y = 0; y < patch.rows; ++y) {
      const uchar* in_ring = ring.ptr<uchar>(y);
      for (int x = 0; x < patch.cols; ++x) {
        if (!in_ring[x]) continue;
        const int s = ((static_cast<int>(std::lround(angle_of(x, y))) % sectors) + sectors) % sectors;
        sector_sum[static_cast<std::size_t>(s)] += colour(x, y) - bg.At(x, y);
        ++sector_n[static_cast<std::size_t>(s)];
      }
    }
  }
  std::vector<Eigen::Vector3d> sector_mean(static_cast<std::size_t>(sectors), Eigen::Vector3d::Zero());
  for (int s = 0; s < sectors; ++s) {
    const auto i = static_cast<std::size_t>(s);
    if (sector_n[i] >= 3) sector_mean[i] = sector_sum[i] / sector_n[i];
  }
  auto floor_at = [&](int x, int y) -> Eigen::Vector3d {
    const double a = angle_of(x, y);
    const double fl = std::floor(a), t = a - fl;
    const int s0 = ((static_cast<int>(fl) % sectors) + sectors) % sectors, s1 = (s0 + 1) % sectors;
    return bg.At(x, y) + (1 - t) * sector_mean[static_cast<std::size_t>(s0)] + t * sector_mean[static_cast<std::size_t>(s1)];
  };

  // The projection that the floor's and the disk's colour variations disturb least (the best
  // linear unbiased estimate of f in c = floor + f (disk - floor) + n, n ~ (0, Sigma)):
  // w = Sigma^-1 d. On a grey floor with texture, w is blind to brightness.
  Eigen::Matrix3d cov_floor = Eigen::Matrix3d::Zero(), cov_disk = Eigen::Matrix3d::Zero();
  int n_floor = 0, n_disk = 0;
  for (int y = 0; y < patch.rows; ++y) {
    const uchar* in_ring = ring.ptr<uchar>(y);
    const uchar* in_core = core.ptr<uchar>(y);
    for (int x = 0; x < patch.cols; ++x) {
      if (in_ring[x]) {
        const Eigen::Vector3d e = colour(x, y) - floor_at(x, y);
        cov_floor += e * e.transpose();
        ++n_floor;
      } else if (in_core[x]) {
        const Eigen::Vector3d e = colour(x, y) - fg.At(x, y);
        cov_disk += e * e.transpose();
        ++n_disk;
      }
    }
  }
  cov_floor /= std::max(1, n_floor);
  cov_disk /= std::max(1, n_disk);
  // One DN^2 on the diagonal: the 8-bit rounding (1/12 DN^2) and a sensor's least noise.
  const Eigen::Matrix3d sigma = cov_floor + cov_disk + Eigen::Matrix3d::Identity();
  const Eigen::Vector3d w = sigma.ldlt().solve(d_mid);
  auto fraction = [&](int x, int y) {
    const Eigen::Vector3d b0 = floor_at(x, y);
    const double den = w.dot(fg.At(x, y) - b0);
    if (!(den > 0)) return 0.0;
    return w.dot(colour(x, y) - b0) / den;
  };

  u.fmap = cv::Mat(patch.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  double ring_f2 = 0;
  int ring_n = 0;
  for (int y = 0; y < patch.rows; ++y) {
    const uchar* in_core = core.ptr<uchar>(y);
    const uchar* in_band = band.ptr<uchar>(y);
    const uchar* in_ring = ring.ptr<uchar>(y);
    const uchar* in_far = far_out.ptr<uchar>(y);
    float* fm = u.fmap.ptr<float>(y);
    for (int x = 0; x < patch.cols; ++x) {
      if (!in_far[x]) continue;
      const double f_raw = in_core[x] ? 1.0 : fraction(x, y);
      fm[x] = static_cast<float>(f_raw);
      if (in_ring[x]) {  // floor: the fraction's error is all there is
        ring_f2 += f_raw * f_raw;
        ++ring_n;
      }
      if (!in_core[x] && !in_band[x]) continue;
      const double f = in_core[x] ? 1.0 : std::clamp(f_raw, kFractionLo, kFractionHi);
      u.m00 += f;
      u.m10 += f * x;
      u.m01 += f * y;
    }
  }
  if (!(u.m00 > 0)) return u;
  u.sigma_f = ring_n > 0 ? std::sqrt(ring_f2 / ring_n) : 0.0;
  const double cx = u.m10 / u.m00, cy = u.m01 / u.m00;
  for (int y = 0; y < patch.rows; ++y) {
    const uchar* in_band = band.ptr<uchar>(y);
    for (int x = 0; x < patch.cols; ++x) {
      if (!in_band[x]) continue;
      ++u.band_n;
      u.sxx += (x - cx) * (x - cx);
      u.syy += (y - cy) * (y - cy);
    }
  }
  u.ok = std::isfinite(u.m10) && std::isfinite(u.m01);
  return u;
}

}  // namespace

LandmarkMeasurement MeasureLandmark(const cv::Mat& bgr, const cv::Mat& mask, const cv::Point& offset, const Blob& blob) {
  LandmarkMeasurement out;
  out.centroid_px = blob.centroid_px;
  out.area_px2 = blob.area_px;
  out.radius_px = blob.radius_px;
  // Binary centroid: each edge pixel is in or out, about 2 pi r edge pixels of variance 1/12.
  const double binary_sigma = std::sqrt(2 * kPi * std::max(1.0, blob.radius_px) / 12.0) *
                              std::max(1.0, blob.radius_px) / std::max(1, blob.area_px) / std::sqrt(2.0);
  out.sigma_px = {binary_sigma, binary_sigma};
  out.sigma_area_px2 = std::sqrt(2 * kPi * std::max(1.0, blob.radius_px) / 12.0);
  const int margin = kRing + 3;  // room for the ring and for the support to move in the second pass
  const cv::Rect frame(0, 0, bgr.cols, bgr.rows);
  const cv::Rect box = (blob.bbox - cv::Point(margin, margin) + cv::Size(2 * margin, 2 * margin)) & frame;
  const cv::Rect mask_rect = cv::Rect(offset, mask.size());
  if (blob.area_px < 12 || (box & mask_rect) != box) return out;  // too small, or the band leaves the mask

  // This blob's pixels only (other blobs nearby must not count as disk or as floor).
  const cv::Point seed(static_cast<int>(std::lround(blob.centroid_px.x())) - box.x,
                       static_cast<int>(std::lround(blob.centroid_px.y())) - box.y);
  auto component_at_seed = [&](const cv::Mat& m) -> cv::Mat {
    cv::Mat labels;
    cv::connectedComponents(m, labels, 8, CV_32S);
    int id = 0;
    if (seed.inside(cv::Rect(0, 0, labels.cols, labels.rows))) id = labels.at<int>(seed);
    if (id == 0) return cv::Mat();
    return labels == id;
  };
  const cv::Mat inside = component_at_seed(mask(box - offset) != 0);
  if (inside.empty()) return out;
  const cv::Mat patch = bgr(box);
  Unmixing u = Unmix(patch, inside, Eigen::Vector2d(blob.centroid_px.x() - box.x, blob.centroid_px.y() - box.y), blob.radius_px);
  // The HSV window cuts the colour line from floor to disk somewhere between them, so the mask's
  // edge can lie a pixel or more inside or outside the disk's edge (a brown floor, JPEG's chroma
  // subsampling, defocus), and the band and ring are off centre. The fractions say where the
  // edge is: the second pass takes f > 0.5 as the support, moving the edge within the band only
  // (a floor pixel far out whose colour happens to lie towards the disk's must not grow it).
  if (u.ok) {
    const cv::Mat element = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * kBand + 1, 2 * kBand + 1});
    cv::Mat near_edge, deep;
    cv::dilate(inside, near_edge, element);
    cv::erode(inside, deep, element);
    const cv::Mat next = component_at_seed(((u.fmap > 0.5f) & near_edge) | deep);  // NaN compares false
    if (!next.empty()) {
      Unmixing v = Unmix(patch, next, Eigen::Vector2d(u.m10 / u.m00, u.m01 / u.m00), std::sqrt(u.m00 / kPi));
      if (v.ok) u = std::move(v);
    }
  }
  if (!u.ok) return out;
  out.fraction_residual = u.sigma_f;
  // The residual test. Fraction noise on the floor above kMaxFractionResidual means the colour
  // model does not explain the floor near the disk (its texture lies along the disk's colour):
  // the binary moments are then the better measurement. And an unmixed centroid further from the
  // binary one than kMaxShiftRadii radii is not the disk's: the mask's own edge is within about
  // a pixel of the disk's wherever the HSV window is sound. Both from tracker_floors_bench
  // (fallback to the moments wherever either fails; thresholds chosen on seeds 1000-1029 and held
  // on 5000-5029, docs/tracker_floors.md): with 0.2 and 0.08 no floor kind and radius is worse
  // than the moments; looser bounds let JPEG-damaged small disks on brown wood through.
  constexpr double kMaxFractionResidual = 0.2, kMaxShiftRadii = 0.08;
  const Eigen::Vector2d centroid(u.m10 / u.m00 + box.x, u.m01 / u.m00 + box.y);
  if (!(u.sigma_f <= kMaxFractionResidual) || !((centroid - blob.centroid_px).norm() <= kMaxShiftRadii * blob.radius_px)) {
    return out;
  }
  out.centroid_px = centroid;
  // sigma_c = sigma_f sqrt(sum over the band of (x - c)^2) / area.
  out.sigma_px = {u.sigma_f * std::sqrt(u.sxx) / u.m00, u.sigma_f * std::sqrt(u.syy) / u.m00};
  out.area_px2 = u.m00;
  out.sigma_area_px2 = u.sigma_f * std::sqrt(u.band_n);
  out.radius_px = std::sqrt(u.m00 / kPi);
  out.subpixel = true;
  out.method = LandmarkMethod::kUnmixing;
  return out;
}

}  // namespace qs
