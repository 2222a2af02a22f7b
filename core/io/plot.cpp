#include "core/io/plot.h"

#include "core/base/atomic_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace qs {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double T(double v) const { return log ? std::log10(v) : v; }
  bool Usable(double v) const { return std::isfinite(v) && (!log || v > 0); }
};

std::string TickText(double v) {
  char buf[32];
  if (v != 0 && (std::abs(v) < 1e-3 || std::abs(v) >= 1e5)) {
    std::snprintf(buf, sizeof buf, "%.0e", v);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

// Tick values: decades on a log axis, 1-2-5 steps on a linear one.
std::vector<double> Ticks(const Axis& a) {
  std::vector<double> t;
  if (a.log) {
    for (int e = static_cast<int>(std::floor(a.T(a.lo))); e <= static_cast<int>(std::ceil(a.T(a.hi))); ++e) {
      const double v = std::pow(10.0, e);
      if (v >= a.lo * 0.999 && v <= a.hi * 1.001) t.push_back(v);
    }
    return t;
  }
  const double span = a.hi - a.lo;
  if (!(span > 0)) return {a.lo};
  const double raw = span / 6, mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * mag) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(a.lo / step) * step; v <= a.hi + 1e-9 * span; v += step) t.push_back(std::abs(v) < 1e-12 * span ? 0 : v);
  return t;
}

Axis MakeAxis(const std::vector<PlotSeries>& series, bool x, bool log, const std::optional<std::pair<double, double>>& range) {
  Axis a;
  a.log = log;
  if (range) {
    a.lo = range->first;
    a.hi = range->second;
    return a;
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const PlotSeries& s : series) {
    const auto& v = x ? s.x : s.y;
    for (double d : v)
      if (a.Usable(d)) lo = std::min(lo, d), hi = std::max(hi, d);
    if (!x)
      for (const auto* b : {&s.band_lo, &s.band_hi})
        for (double d : *b)
          if (a.Usable(d)) lo = std::min(lo, d), hi = std::max(hi, d);
  }
  if (!std::isfinite(lo)) lo = log ? 0.1 : 0, hi = log ? 1 : 1;
  if (log) {
    a.lo = std::pow(10.0, std::floor(std::log10(lo)));
    a.hi = std::pow(10.0, std::ceil(std::log10(hi)));
    if (a.hi <= a.lo) a.hi = a.lo * 10;
  } else {
    const double pad = hi > lo ? 0.05 * (hi - lo) : std::max(1.0, std::abs(lo)) * 0.1;
    a.lo = lo - pad;
    a.hi = hi + pad;
  }
  return a;
}

void DrawMarker(cv::Mat& img, cv::Point p, PlotMarker m, const cv::Scalar& c) {
  const int r = 5;
  switch (m) {
    case PlotMarker::kNone: break;
    case PlotMarker::kCircle: cv::circle(img, p, r, c, cv::FILLED, cv::LINE_AA); break;
    case PlotMarker::kSquare: cv::rectangle(img, p - cv::Point(r, r), p + cv::Point(r, r), c, cv::FILLED); break;
    case PlotMarker::kTriangle: {
      const std::vector<cv::Point> t{p + cv::Point(0, -r - 1), p + cv::Point(r + 1, r), p + cv::Point(-r - 1, r)};
      cv::fillConvexPoly(img, t, c, cv::LINE_AA);
      break;
    }
    case PlotMarker::kDiamond: {
      const std::vector<cv::Point> d{p + cv::Point(0, -r - 1), p + cv::Point(r + 1, 0), p + cv::Point(0, r + 1), p + cv::Point(-r - 1, 0)};
      cv::fillConvexPoly(img, d, c, cv::LINE_AA);
      break;
    }
  }
}

}  // namespace

cv::Mat RenderPlot(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  cv::Mat img(o.height_px, o.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  Axis ax = MakeAxis(series, true, o.log_x, o.x_range), ay = MakeAxis(series, false, o.log_y, o.y_range);
  // Legend entries and their box size (placed outside, right of the axes, on request).
  std::vector<const PlotSeries*> named;
  for (const PlotSeries& s : series)
    if (!s.label.empty()) named.push_back(&s);
  int legend_w = 0;
  for (const PlotSeries* s : named) legend_w = std::max(legend_w, cv::getTextSize(s->label, kFont, 0.48, 1, nullptr).width);
  legend_w += 60;
  const bool outside = o.legend_position == "outside right" && !named.empty();
  const int left = 90, right = outside ? legend_w + 25 : 30, top = o.title.empty() ? 20 : 50, bottom = 60;
  cv::Rect area(left, top, o.width_px - left - right, o.height_px - top - bottom);
  if (o.equal_aspect && !ax.log && !ay.log) {
    // Widen the axis whose units are longer so one unit is the same length on both.
    const double sx = (ax.hi - ax.lo) / area.width, sy = (ay.hi - ay.lo) / area.height;
    if (sx > sy) {
      const double mid = 0.5 * (ay.lo + ay.hi), half = 0.5 * sx * area.height;
      ay.lo = mid - half, ay.hi = mid + half;
    } else {
      const double mid = 0.5 * (ax.lo + ax.hi), half = 0.5 * sy * area.width;
      ax.lo = mid - half, ax.hi = mid + half;
    }
  }
  auto px = [&](double x, double y) {
    const double u = (ax.T(x) - ax.T(ax.lo)) / (ax.T(ax.hi) - ax.T(ax.lo));
    const double v = (ay.T(y) - ay.T(ay.lo)) / (ay.T(ay.hi) - ay.T(ay.lo));
    return cv::Point(static_cast<int>(std::lround(area.x + u * area.width)),
                     static_cast<int>(std::lround(area.y + (1 - v) * area.height)));
  };
  // Grid and ticks.
  for (double t : Ticks(ax)) {
    const cv::Point p = px(t, ay.lo);
    cv::line(img, {p.x, area.y}, {p.x, area.y + area.height}, cv::Scalar(225, 225, 225), 1);
    const std::string s = TickText(t);
    const cv::Size ts = cv::getTextSize(s, kFont, 0.45, 1, nullptr);
    cv::putText(img, s, {p.x - ts.width / 2, area.y + area.height + 20}, kFont, 0.45, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  for (double t : Ticks(ay)) {
    const cv::Point p = px(ax.lo, t);
    cv::line(img, {area.x, p.y}, {area.x + area.width, p.y}, cv::Scalar(225, 225, 225), 1);
    const std::string s = TickText(t);
    const cv::Size ts = cv::getTextSize(s, kFont, 0.45, 1, nullptr);
    cv::putText(img, s, {area.x - ts.width - 8, p.y + 5}, kFont, 0.45, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  cv::Mat canvas = img(area);
  // Bands (translucent), then lines and markers, clipped to the plot area.
  for (const PlotSeries& s : series) {
    if (s.band_lo.size() != s.x.size() || s.band_hi.size() != s.x.size() || s.x.empty()) continue;
    std::vector<cv::Point> poly;
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (ax.Usable(s.x[i]) && ay.Usable(s.band_hi[i])) poly.push_back(px(s.x[i], std::min(s.band_hi[i], ay.hi)) - area.tl());
    for (std::size_t i = s.x.size(); i-- > 0;)
      if (ax.Usable(s.x[i]) && ay.Usable(s.band_lo[i])) poly.push_back(px(s.x[i], std::max(s.band_lo[i], ay.lo)) - area.tl());
    if (poly.size() < 3) continue;
    cv::Mat layer = canvas.clone();
    cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{poly}, s.color, cv::LINE_AA);
    cv::addWeighted(layer, 0.18, canvas, 0.82, 0, canvas);
  }
  for (const PlotSeries& s : series) {
    cv::Point prev;
    bool have = false;
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!ax.Usable(s.x[i]) || !ay.Usable(s.y[i])) {
        have = false;
        continue;
      }
      const cv::Point p = px(s.x[i], s.y[i]) - area.tl();
      if (s.line && have) {
        if (s.dashed) {
          const double len = std::hypot(p.x - prev.x, p.y - prev.y);
          for (double d = 0; d < len; d += 12) {
            const double e = std::min(len, d + 7);
            cv::line(canvas, prev + (p - prev) * (d / len), prev + (p - prev) * (e / len), s.color, s.thickness, cv::LINE_AA);
          }
        } else {
          cv::line(canvas, prev, p, s.color, s.thickness, cv::LINE_AA);
        }
      }
      DrawMarker(canvas, p, s.marker, s.color);
      prev = p;
      have = true;
    }
  }
  cv::rectangle(img, area, cv::Scalar(80, 80, 80), 1);
  // Labels and title.
  if (!o.title.empty()) {
    const cv::Size ts = cv::getTextSize(o.title, kFont, 0.65, 2, nullptr);
    cv::putText(img, o.title, {(o.width_px - ts.width) / 2, 32}, kFont, 0.65, cv::Scalar(20, 20, 20), 2, cv::LINE_AA);
  }
  const cv::Size xs = cv::getTextSize(o.x_label, kFont, 0.55, 1, nullptr);
  cv::putText(img, o.x_label, {area.x + (area.width - xs.width) / 2, o.height_px - 15}, kFont, 0.55, cv::Scalar(20, 20, 20), 1,
              cv::LINE_AA);
  if (!o.y_label.empty()) {
    const cv::Size ys = cv::getTextSize(o.y_label, kFont, 0.55, 1, nullptr);
    cv::Mat label(ys.height + 10, ys.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label, o.y_label, {2, ys.height + 2}, kFont, 0.55, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int y0 = std::max(0, area.y + (area.height - rotated.rows) / 2);
    const cv::Rect dst(8, y0, rotated.cols, std::min(rotated.rows, o.height_px - y0));
    rotated(cv::Rect(0, 0, dst.width, dst.height)).copyTo(img(dst));
  }
  // Legend.
  if (!named.empty()) {
    const int row = 22, bw = legend_w, bh = row * static_cast<int>(named.size()) + 10;
    const bool r = o.legend_position.find("right") != std::string::npos;
    const bool low = o.legend_position.find("lower") != std::string::npos;
    const cv::Point tl = outside ? cv::Point(area.x + area.width + 15, area.y)
                                 : cv::Point(r ? area.x + area.width - bw - 10 : area.x + 10,
                                             low ? area.y + area.height - bh - 10 : area.y + 10);
    cv::rectangle(img, cv::Rect(tl, cv::Size(bw, bh)), cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(img, cv::Rect(tl, cv::Size(bw, bh)), cv::Scalar(160, 160, 160), 1);
    for (std::size_t i = 0; i < named.size(); ++i) {
      const PlotSeries& s = *named[i];
      const int y = tl.y + 16 + row * static_cast<int>(i);
      if (s.line && s.dashed) {
        for (int x = tl.x + 8; x < tl.x + 38; x += 12)
          cv::line(img, {x, y - 4}, {std::min(x + 7, tl.x + 38), y - 4}, s.color, s.thickness, cv::LINE_AA);
      } else if (s.line) {
        cv::line(img, {tl.x + 8, y - 4}, {tl.x + 38, y - 4}, s.color, s.thickness, cv::LINE_AA);
      }
      DrawMarker(img, {tl.x + 23, y - 4}, s.marker, s.color);
      cv::putText(img, s.label, {tl.x + (s.line || s.marker != PlotMarker::kNone ? 48 : 8), y}, kFont, 0.48,
                  cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    }
  }
  return img;
}

namespace {

// Whole or not at all: an earlier figure is replaced only by a complete one.
void WritePngAtomically(const std::string& path, const cv::Mat& img) {
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", img, bytes);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw std::runtime_error(path + ": cannot encode the PNG");
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace

void WritePlotPng(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& options) {
  WritePngAtomically(path, RenderPlot(series, options));
}

cv::Mat RenderStackedBars(const BarChart& c) {
  cv::Mat img(c.height_px, c.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::size_t n = c.categories.size();
  auto value = [](const BarLayer& l, std::size_t i) {
    const double v = i < l.values.size() ? l.values[i] : 0.0;
    return std::isfinite(v) && v > 0 ? v : 0.0;
  };
  double top_value = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (const BarLayer& l : c.layers) sum += value(l, i);
    top_value = std::max(top_value, sum);
  }
  if (!(top_value > 0)) top_value = 1;
  Axis ay;
  ay.lo = 0;
  ay.hi = top_value * 1.08;
  int legend_w = 0;
  if (c.legend)
    for (const BarLayer& l : c.layers) legend_w = std::max(legend_w, cv::getTextSize(l.label, kFont, 0.45, 1, nullptr).width);
  const int left = 80, right = c.legend ? legend_w + 50 : 20, top = c.title.empty() ? 20 : 45, bottom = 55;
  const cv::Rect area(left, top, std::max(10, c.width_px - left - right), std::max(10, c.height_px - top - bottom));
  auto Y = [&](double v) { return area.y + area.height - static_cast<int>(std::lround((v - ay.lo) / (ay.hi - ay.lo) * area.height)); };
  for (double t : Ticks(ay)) {
    const int y = Y(t);
    cv::line(img, {area.x, y}, {area.x + area.width, y}, cv::Scalar(225, 225, 225), 1);
    const std::string s = TickText(t);
    const cv::Size ts = cv::getTextSize(s, kFont, 0.45, 1, nullptr);
    cv::putText(img, s, {area.x - ts.width - 6, y + ts.height / 2}, kFont, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::rectangle(img, area, cv::Scalar(0, 0, 0), 1);
  const double slot = n > 0 ? static_cast<double>(area.width) / static_cast<double>(n) : area.width;
  for (std::size_t i = 0; i < n; ++i) {
    const int x0 = area.x + static_cast<int>(std::lround(slot * (static_cast<double>(i) + 0.15)));
    const int x1 = area.x + static_cast<int>(std::lround(slot * (static_cast<double>(i) + 0.85)));
    double base = 0;
    for (const BarLayer& l : c.layers) {
      const double v = value(l, i);
      if (v > 0) cv::rectangle(img, cv::Point(x0, Y(base + v)), cv::Point(x1, Y(base)), l.color, cv::FILLED);
      base += v;
    }
    const cv::Size ts = cv::getTextSize(c.categories[i], kFont, 0.4, 1, nullptr);
    cv::putText(img, c.categories[i], {(x0 + x1 - ts.width) / 2, area.y + area.height + 16}, kFont, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    if (i < c.notes.size() && !c.notes[i].empty()) {
      const cv::Size ns = cv::getTextSize(c.notes[i], kFont, 0.33, 1, nullptr);
      cv::putText(img, c.notes[i], {(x0 + x1 - ns.width) / 2, Y(base) - 4}, kFont, 0.33, cv::Scalar(0, 0, 0), 1,
                  cv::LINE_AA);
    }
  }
  if (!c.title.empty()) cv::putText(img, c.title, {left, 28}, kFont, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!c.x_label.empty()) {
    const cv::Size ts = cv::getTextSize(c.x_label, kFont, 0.5, 1, nullptr);
    cv::putText(img, c.x_label, {area.x + (area.width - ts.width) / 2, c.height_px - 12}, kFont, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  if (!c.y_label.empty()) {
    cv::Mat label(24, std::max(1, area.height), CV_8UC3, cv::Scalar(255, 255, 255));
    const cv::Size ts = cv::getTextSize(c.y_label, kFont, 0.5, 1, nullptr);
    cv::putText(label, c.y_label, {std::max(0, (label.cols - ts.width) / 2), 17}, kFont, 0.5, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    rotated.copyTo(img(cv::Rect(4, area.y, rotated.cols, rotated.rows)));
  }
  if (c.legend) {
    int y = area.y + 8;
    for (auto it = c.layers.rbegin(); it != c.layers.rend(); ++it) {  // top layer first, as stacked
      cv::rectangle(img, cv::Point(area.x + area.width + 12, y), cv::Point(area.x + area.width + 26, y + 12), it->color,
                    cv::FILLED);
      cv::putText(img, it->label, {area.x + area.width + 32, y + 11}, kFont, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      y += 20;
    }
  }
  return img;
}

void WritePanelsPng(const std::string& path, const std::vector<cv::Mat>& panels) {
  int w = 1;
  for (const cv::Mat& p : panels) w = std::max(w, p.cols);
  std::vector<cv::Mat> padded;
  for (const cv::Mat& p : panels) {
    cv::Mat q(p.rows, w, CV_8UC3, cv::Scalar(255, 255, 255));
    p.copyTo(q(cv::Rect(0, 0, p.cols, p.rows)));
    padded.push_back(q);
  }
  cv::Mat img = padded.empty() ? cv::Mat(1, 1, CV_8UC3, cv::Scalar(255, 255, 255)) : cv::Mat();
  if (!padded.empty()) cv::vconcat(padded, img);
  WritePngAtomically(path, img);
}

}  // namespace qs
