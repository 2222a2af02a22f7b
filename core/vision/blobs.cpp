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
    double perimeter = 0.0;
    for (const auto& c : contours) perimeter += cv::arcLength(c, true);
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
  const cv::Rect frame(0, 0, bgr.cols, bgr.rows);
  constexpr int kBand = 2, kRing = 4;
  const cv::Rect box = (blob.bbox - cv::Point(kRing + 1, kRing + 1) + cv::Size(2 * kRing + 2, 2 * kRing + 2)) & frame;
  const cv::Rect mask_rect = cv::Rect(offset, mask.size());
  if (blob.area_px < 12 || (box & mask_rect) != box) return out;  // too small, or the band leaves the mask

  // This blob's pixels only (other blobs nearby must not count as disk or as floor).
  cv::Mat inside = mask(box - offset) != 0;
  {
    cv::Mat labels;
    cv::connectedComponents(inside, labels, 8, CV_32S);
    const cv::Point c(static_cast<int>(std::lround(blob.centroid_px.x())) - box.x,
                      static_cast<int>(std::lround(blob.centroid_px.y())) - box.y);
    int id = 0;
    if (c.inside(cv::Rect(0, 0, labels.cols, labels.rows))) id = labels.at<int>(c);
    if (id == 0) return out;
    inside = labels == id;
  }
  const cv::Mat disc3 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * kBand + 1, 2 * kBand + 1});
  const cv::Mat disc_ring = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * kRing + 1, 2 * kRing + 1});
  cv::Mat core, grown, far_out;
  cv::erode(inside, core, disc3);
  cv::dilate(inside, grown, disc3);
  cv::dilate(inside, far_out, disc_ring);
  const cv::Mat ring = far_out & ~grown;
  const cv::Mat band = grown & ~core;
  if (cv::countNonZero(core) < 4 || cv::countNonZero(ring) < 8) return out;
  const cv::Mat patch = bgr(box);
  // Disk and floor colours as planes over the patch (per channel, least squares on the core and
  // on the ring): vignetting and lighting gradients would otherwise bias the fractions on one
  // side of the disk and pull the centroid towards the brighter side.
  const ColourPlane fg = FitColourPlane(patch, core), bg = FitColourPlane(patch, ring);
  const Eigen::Vector2d mid(0.5 * box.width, 0.5 * box.height);
  const Eigen::Vector3d d_mid = fg.At(mid.x(), mid.y()) - bg.At(mid.x(), mid.y());
  if (d_mid.squaredNorm() < 30.0 * 30.0) return out;  // too little colour contrast to unmix

  double m00 = 0, m10 = 0, m01 = 0;
  double ring_f2 = 0;
  int ring_n = 0;
  for (int y = 0; y < box.height; ++y) {
    const cv::Vec3b* px = patch.ptr<cv::Vec3b>(y);
    const uchar* in_core = core.ptr<uchar>(y);
    const uchar* in_band = band.ptr<uchar>(y);
    const uchar* in_ring = ring.ptr<uchar>(y);
    for (int x = 0; x < box.width; ++x) {
      double f;
      if (in_core[x]) {
        f = 1.0;
      } else if (in_band[x]) {
        const Eigen::Vector3d b0 = bg.At(x, y), d = fg.At(x, y) - b0;
        const Eigen::Vector3d c(px[x][0] - b0[0], px[x][1] - b0[1], px[x][2] - b0[2]);
        f = std::clamp(c.dot(d) / d.squaredNorm(), 0.0, 1.0);
      } else {
        if (in_ring[x]) {  // floor: the fraction's error is all there is
          const Eigen::Vector3d b0 = bg.At(x, y), d = fg.At(x, y) - b0;
          const Eigen::Vector3d c(px[x][0] - b0[0], px[x][1] - b0[1], px[x][2] - b0[2]);
          const double e = c.dot(d) / d.squaredNorm();
          ring_f2 += e * e;
          ++ring_n;
        }
        continue;
      }
      m00 += f;
      m10 += f * (x + box.x);
      m01 += f * (y + box.y);
    }
  }
  if (!(m00 > 0)) return out;
  out.centroid_px = {m10 / m00, m01 / m00};
  // sigma_c = sigma_f sqrt(sum over the band of (x - c)^2) / area.
  const double sigma_f = ring_n > 0 ? std::sqrt(ring_f2 / ring_n) : 0.0;
  double sxx = 0, syy = 0;
  int band_n = 0;
  for (int y = 0; y < box.height; ++y) {
    const uchar* in_band = band.ptr<uchar>(y);
    for (int x = 0; x < box.width; ++x) {
      if (!in_band[x]) continue;
      ++band_n;
      const double dx = x + box.x - out.centroid_px.x(), dy = y + box.y - out.centroid_px.y();
      sxx += dx * dx;
      syy += dy * dy;
    }
  }
  out.sigma_px = {sigma_f * std::sqrt(sxx) / m00, sigma_f * std::sqrt(syy) / m00};
  out.area_px2 = m00;
  out.sigma_area_px2 = sigma_f * std::sqrt(band_n);
  out.radius_px = std::sqrt(m00 / kPi);
  out.subpixel = true;
  return out;
}

}  // namespace qs
