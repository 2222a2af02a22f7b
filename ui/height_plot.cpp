#include "ui/height_plot.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace qs::ui {
namespace {

ImU32 SourceColor(HeightSource s, int alpha) {
  switch (s) {
    case HeightSource::kStereo: return IM_COL32(255, 150, 40, alpha);
    case HeightSource::kVergence: return IM_COL32(80, 170, 255, alpha);
    case HeightSource::kMonocular: return IM_COL32(200, 110, 255, alpha);
    case HeightSource::kFused: return IM_COL32(80, 230, 120, alpha);
  }
  return IM_COL32(200, 200, 200, alpha);
}

struct Axes {
  ImVec2 p0, p1;  // plot rectangle
  double t0, t1, y0, y1;
  ImVec2 Map(double t, double y) const {
    return ImVec2(p0.x + static_cast<float>((t - t0) / (t1 - t0)) * (p1.x - p0.x),
                  p1.y - static_cast<float>((y - y0) / (y1 - y0)) * (p1.y - p0.y));
  }
};

// Frame, y ticks and labels; returns the plot area.
Axes Frame(const char* title, ImVec2 size, double t0, double t1, double y0, double y1, const char* unit) {
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 c = ImGui::GetCursorScreenPos();
  const float left = 52.0f, bottom = 14.0f;
  Axes a{ImVec2(c.x + left, c.y + 4), ImVec2(c.x + size.x - 4, c.y + size.y - bottom), t0, t1, y0, y1};
  dl->AddRectFilled(a.p0, a.p1, IM_COL32(18, 20, 24, 255));
  dl->AddRect(a.p0, a.p1, IM_COL32(90, 90, 100, 255));
  const int n = 4;
  for (int i = 0; i <= n; ++i) {
    const double y = y0 + (y1 - y0) * i / n;
    const ImVec2 p = a.Map(t0, y);
    dl->AddLine(ImVec2(a.p0.x, p.y), ImVec2(a.p1.x, p.y), IM_COL32(60, 60, 70, 255));
    char t[32];
    std::snprintf(t, sizeof(t), "%.3f", y);
    dl->AddText(ImVec2(c.x, p.y - 7), IM_COL32(200, 200, 200, 255), t);
  }
  // Time ticks every 5 s.
  for (double t = std::ceil(t0 / 5.0) * 5.0; t <= t1; t += 5.0) {
    const ImVec2 p = a.Map(t, y0);
    dl->AddLine(ImVec2(p.x, a.p0.y), ImVec2(p.x, a.p1.y), IM_COL32(50, 50, 60, 255));
    char s[16];
    std::snprintf(s, sizeof(s), "%.0f s", t);
    dl->AddText(ImVec2(p.x - 10, a.p1.y + 1), IM_COL32(170, 170, 170, 255), s);
  }
  dl->AddText(ImVec2(a.p0.x + 4, a.p0.y + 2), IM_COL32(220, 220, 220, 255), title);
  dl->AddText(ImVec2(c.x, a.p1.y + 1), IM_COL32(150, 150, 150, 255), unit);
  ImGui::Dummy(size);
  return a;
}

}  // namespace

void HeightPlot::Add(const std::vector<HistorySample>& samples) {
  for (const HistorySample& s : samples) {
    if (!samples_.empty() && s.t_s < samples_.back().t_s) samples_.clear();
    samples_.push_back(s);
  }
  // Keep a little more than the longest window.
  while (!samples_.empty() && samples_.back().t_s - samples_.front().t_s > 130.0) samples_.pop_front();
}

void HeightPlot::Draw() {
  ImGui::SetNextItemWidth(90);
  ImGui::SliderFloat("window", &window_s_, 5.0f, 120.0f, "%.0f s");
  for (int k = 0; k < 4; ++k) {
    const HeightSource src = static_cast<HeightSource>(k);
    const bool present = std::any_of(samples_.begin(), samples_.end(), [&](const HistorySample& s) {
      return std::any_of(s.estimates.begin(), s.estimates.end(), [&](const HeightEstimate& e) { return e.source == src; });
    });
    if (!present) continue;
    ImGui::SameLine();
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::ColorConvertU32ToFloat4(SourceColor(src, 255)));
    ImGui::Checkbox(HeightSourceName(src), &show_[k]);
    ImGui::PopStyleColor();
  }
  const bool have_recorded = std::any_of(samples_.begin(), samples_.end(), [](const HistorySample& s) { return !s.recorded.empty(); });
  if (have_recorded) {
    ImGui::SameLine();
    ImGui::Checkbox("recorded (dashed)", &show_recorded_);
  }
  ImGui::SameLine();
  ImGui::TextDisabled("white: truth");
  if (samples_.empty()) {
    ImGui::TextDisabled("no samples yet");
    return;
  }
  const double t1 = std::max(static_cast<double>(window_s_), samples_.back().t_s), t0 = t1 - window_s_;
  // Ranges over the window.
  double h_lo = 1e9, h_hi = -1e9, e_abs = 0.005;
  for (const HistorySample& s : samples_) {
    if (s.t_s < t0) continue;
    if (s.has_truth) h_lo = std::min(h_lo, s.h_true_m), h_hi = std::max(h_hi, s.h_true_m);
    for (const HeightEstimate& e : s.estimates) {
      if (!e.valid || !show_[static_cast<int>(e.source)]) continue;
      h_lo = std::min(h_lo, e.h_m - e.sigma_m);
      h_hi = std::max(h_hi, e.h_m + e.sigma_m);
      if (s.has_truth) e_abs = std::max(e_abs, std::abs(e.h_m - s.h_true_m) + e.sigma_m);
    }
    if (!show_recorded_) continue;
    for (const HeightEstimate& e : s.recorded) {
      if (!e.valid || !show_[static_cast<int>(e.source)]) continue;
      h_lo = std::min(h_lo, e.h_m);
      h_hi = std::max(h_hi, e.h_m);
      if (s.has_truth) e_abs = std::max(e_abs, std::abs(e.h_m - s.h_true_m));
    }
  }
  if (h_lo > h_hi) h_lo = 0, h_hi = 1;
  const double pad = std::max(0.02, 0.1 * (h_hi - h_lo));
  h_lo -= pad;
  h_hi += pad;
  e_abs *= 1.15;

  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float h_top = std::max(40.0f, avail.y * 0.58f), h_bottom = std::max(30.0f, avail.y - h_top - 4);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  // At most one sample per pixel column, so the cost follows the plot's width, not the rate.
  const double px_s = (t1 - t0) / std::max(1.0f, avail.x - 56.0f);

  // One source's curve (value(sample) -> optional y with sigma) as bands and polylines, with a gap
  // wherever the source is invalid. The bands are plain quads: no anti-aliased fringe.
  // recorded: the session's own estimates, dashed and dimmer, without a band.
  auto curve = [&](const Axes& a, HeightSource src, bool error, bool recorded = false) {
    std::vector<ImVec2> line;
    ImVec2 prev_hi, prev_lo;
    bool have = false;
    double last_t = -1e300;
    const ImU32 band = SourceColor(src, 70), stroke = SourceColor(src, recorded ? 150 : 255);
    auto flush = [&] {
      if (recorded) {
        // Dashes of ~6 px: every other run of points along the line.
        float run = 0.0f;
        bool on = true;
        for (std::size_t i = 1; i < line.size(); ++i) {
          if (on) dl->AddLine(line[i - 1], line[i], stroke, 1.2f);
          run += std::hypot(line[i].x - line[i - 1].x, line[i].y - line[i - 1].y);
          if (run > 6.0f) run = 0.0f, on = !on;
        }
      } else if (line.size() > 1) {
        dl->AddPolyline(line.data(), static_cast<int>(line.size()), stroke, 0, 1.5f);
      }
      line.clear();
      have = false;
    };
    for (const HistorySample& s : samples_) {
      if (s.t_s < t0 - px_s) continue;
      const HeightEstimate* e = nullptr;
      for (const HeightEstimate& x : recorded ? s.recorded : s.estimates) {
        if (x.source == src && x.valid) e = &x;
      }
      if (!e || (error && !s.has_truth)) {
        flush();
        continue;
      }
      if (have && s.t_s - last_t < px_s) continue;
      const double y = error ? e->h_m - s.h_true_m : e->h_m;
      const ImVec2 hi = a.Map(s.t_s, y + e->sigma_m), lo = a.Map(s.t_s, y - e->sigma_m);
      if (have && !recorded) dl->AddQuadFilled(prev_hi, hi, lo, prev_lo, band);
      line.push_back(a.Map(s.t_s, y));
      prev_hi = hi, prev_lo = lo, have = true, last_t = s.t_s;
    }
    flush();
  };

  const Axes a = Frame("height (m)", ImVec2(avail.x, h_top), t0, t1, h_lo, h_hi, "m");
  const ImDrawListFlags flags = dl->Flags;
  dl->PushClipRect(a.p0, a.p1, true);
  dl->Flags &= ~ImDrawListFlags_AntiAliasedFill;
  for (int k = 0; k < 4; ++k) {
    if (show_[k]) curve(a, static_cast<HeightSource>(k), false);
    if (show_[k] && show_recorded_ && have_recorded) curve(a, static_cast<HeightSource>(k), false, true);
  }
  // Truth on top.
  std::vector<ImVec2> truth;
  double last_t = -1e300;
  for (const HistorySample& s : samples_) {
    if (!s.has_truth || s.t_s < t0 - px_s || s.t_s - last_t < px_s) continue;
    truth.push_back(a.Map(s.t_s, s.h_true_m));
    last_t = s.t_s;
  }
  if (truth.size() > 1) dl->AddPolyline(truth.data(), static_cast<int>(truth.size()), IM_COL32(240, 240, 240, 255), 0, 1.2f);
  dl->Flags = flags;
  dl->PopClipRect();

  const Axes b = Frame("error: estimate - truth (m)", ImVec2(avail.x, h_bottom), t0, t1, -e_abs, e_abs, "m");
  dl->PushClipRect(b.p0, b.p1, true);
  dl->Flags &= ~ImDrawListFlags_AntiAliasedFill;
  dl->AddLine(b.Map(t0, 0), b.Map(t1, 0), IM_COL32(240, 240, 240, 160));
  for (int k = 0; k < 4; ++k) {
    if (show_[k]) curve(b, static_cast<HeightSource>(k), true);
    if (show_[k] && show_recorded_ && have_recorded) curve(b, static_cast<HeightSource>(k), true, true);
  }
  dl->Flags = flags;
  dl->PopClipRect();
}

}  // namespace qs::ui
