#include "ui/disparity_panel.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace qs::ui {
namespace {

constexpr int kSurfaceCrop = 32;  // px of the POC surface shown, about zero shift

// 2nd and 98th percentiles of the finite values (a robust colour range); false if none.
bool RobustRange(const cv::Mat& m, float* lo, float* hi) {
  std::vector<float> v;
  v.reserve(m.total() / 4 + 1);
  for (int y = 0; y < m.rows; y += 2) {
    const float* row = m.ptr<float>(y);
    for (int x = 0; x < m.cols; x += 2) {
      if (std::isfinite(row[x])) v.push_back(row[x]);
    }
  }
  if (v.size() < 8) return false;
  const auto at = [&](double q) {
    const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
  };
  *lo = at(0.02);
  *hi = at(0.98);
  // At least 8 px of range: a flat floor is one colour, not its matching noise stretched out.
  if (*hi - *lo < 8.0f) {
    const float mid = 0.5f * (*lo + *hi);
    *lo = std::max(0.0f, mid - 4.0f);
    *hi = *lo + 8.0f;
  }
  return true;
}

}  // namespace

DisparityPanel::DisparityPanel(const PipelineOptions& options, const std::string& shader_dir) : options_(options) {
  if (!colormap_.Load(shader_dir, "disparity_colormap.frag", &shader_error_)) {
    shader_error_ = "disparity colour map off: " + shader_error_;
  }
  cv::Mat ramp(1, 256, CV_32FC1);
  for (int i = 0; i < 256; ++i) ramp.at<float>(0, i) = static_cast<float>(i) / 255.0f;
  ramp_.Upload(ramp);
}

void DisparityPanel::Colorize(const Texture& input, float lo, float hi, RenderTarget* target, int w, int h) {
  target->Resize(w, h);
  colormap_.Begin(*target, input.id(), "u_values");
  colormap_.SetFloat("u_min", lo);
  colormap_.SetFloat("u_max", hi);
  colormap_.SetVec3("u_invalid", 0.12f, 0.12f, 0.14f);
  colormap_.Draw();
}

std::optional<PipelineOptions> DisparityPanel::Draw(const PipelineSnapshot* s) {
  std::optional<PipelineOptions> out;
  // Controls.
  const char* methods[] = {"poc", "bm", "sgbm"};
  int method = static_cast<int>(options_.disparity_method);
  ImGui::SetNextItemWidth(70);
  if (ImGui::Combo("method", &method, methods, 3)) {
    options_.disparity_method = static_cast<DisparityMethod>(method);
    out = options_;
  }
  ImGui::SameLine();
  ImGui::SetNextItemWidth(70);
  if (ImGui::SliderInt("every n", &options_.dense_every_n_frames, 1, 15)) out = options_;
  ImGui::SameLine();
  if (ImGui::Checkbox("dense", &options_.dense_disparity)) out = options_;
  ImGui::SameLine();
  ImGui::Checkbox("auto range", &auto_range_);

  if (!colormap_.ready()) {
    ImGui::TextWrapped("%s", shader_error_.c_str());
    return out;
  }
  if (!s || s->rig != RigKind::kStereo) {
    ImGui::TextWrapped("Dense disparity needs the rectified stereo pair: choose the stereo rig in Status.");
    return out;
  }

  // Upload and colour-map what is new.
  const bool new_map = s->has_disparity && s->disparity_frame_index != shown_map_frame_;
  if (new_map && !s->disparity.disparity_px.empty()) {
    map_.Upload(s->disparity.disparity_px);
    if (auto_range_) {
      float lo = 0, hi = 0;
      if (RobustRange(s->disparity.disparity_px, &lo, &hi)) range_lo_px_ = lo, range_hi_px_ = hi;
    }
    shown_map_frame_ = s->disparity_frame_index;
  }
  bool new_range = false;
  if (!auto_range_ && (range_lo_px_ != 0.0f || range_hi_px_ != static_cast<float>(s->max_disparity_px))) {
    range_lo_px_ = 0.0f;
    range_hi_px_ = static_cast<float>(s->max_disparity_px);
    new_range = true;
  }
  if (!map_.empty() && (new_map || new_range || !map_rgb_.imgui_id())) {
    Colorize(map_, range_lo_px_, range_hi_px_, &map_rgb_, map_.width(), map_.height());
    Colorize(ramp_, 0.0f, 1.0f, &ramp_rgb_, 256, 1);
  }
  if (!s->poc_surface.empty() && shown_surface_ != s->poc_surface.data) {
    // The peak sits near zero shift (the windows were placed on the coarse disparity): show the
    // centre of the surface, where it is, not the whole window of near-zero sidelobes.
    const int n = std::min({kSurfaceCrop, s->poc_surface.cols, s->poc_surface.rows});
    const cv::Mat crop = s->poc_surface(cv::Rect((s->poc_surface.cols - n) / 2, (s->poc_surface.rows - n) / 2, n, n)).clone();
    surface_.Upload(crop);
    double mn = 0, mx = 1;
    cv::Point peak;
    cv::minMaxLoc(crop, &mn, &mx, nullptr, &peak);
    surface_lo_ = static_cast<float>(mn);
    surface_hi_ = static_cast<float>(mx);
    Colorize(surface_, surface_lo_, surface_hi_, &surface_rgb_, 128, 128);
    profile_.assign(crop.ptr<float>(peak.y), crop.ptr<float>(peak.y) + crop.cols);
    shown_surface_ = s->poc_surface.data;
  }

  // Layout: the map with its colour bar on top; the numbers and the POC surface below.
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float bottom_h = std::min(128.0f, avail.y * 0.42f);
  const float bar_w = 14.0f, label_w = 122.0f;
  const float map_w_max = avail.x - bar_w - label_w - 16, map_h_max = avail.y - bottom_h - 6;
  if (!map_.empty() && map_w_max > 20 && map_h_max > 20) {
    const float scale = std::min(map_w_max / static_cast<float>(map_.width()), map_h_max / static_cast<float>(map_.height()));
    const ImVec2 size(map_.width() * scale, map_.height() * scale);
    ImGui::Image(map_rgb_.imgui_id(), size);
    // The landmark on the map (the map is the left image, scaled).
    if (s->track_left.result.found) {
      const float k = size.x / static_cast<float>(s->left.cols);
      const ImVec2 p0 = ImGui::GetItemRectMin();
      const auto& c = s->track_left.result.landmark.centroid_px;
      ImGui::GetWindowDrawList()->AddCircle(
          ImVec2(p0.x + (static_cast<float>(c.x()) + 0.5f) * k, p0.y + (static_cast<float>(c.y()) + 0.5f) * k),
          static_cast<float>(s->track_left.result.landmark.radius_px) * k, IM_COL32(255, 255, 255, 200), 32, 1.5f);
    }
    ImGui::SameLine(0, 10);
    // Vertical colour bar (the 256x1 ramp through the same shader), high disparity (near) on top.
    const ImVec2 b0 = ImGui::GetCursorScreenPos();
    ImGui::Dummy(ImVec2(bar_w + label_w, size.y));
    ImDrawList* dl = ImGui::GetWindowDrawList();
    dl->AddImageQuad(ramp_rgb_.imgui_id(), b0, ImVec2(b0.x + bar_w, b0.y), ImVec2(b0.x + bar_w, b0.y + size.y),
                     ImVec2(b0.x, b0.y + size.y), ImVec2(1, 0), ImVec2(1, 0), ImVec2(0, 0), ImVec2(0, 0));
    const int ticks = 5;
    for (int i = 0; i <= ticks; ++i) {
      const float f = static_cast<float>(i) / ticks;
      const float d = range_hi_px_ - f * (range_hi_px_ - range_lo_px_);
      const float y = b0.y + f * size.y;
      dl->AddLine(ImVec2(b0.x + bar_w, y), ImVec2(b0.x + bar_w + 4, y), IM_COL32_WHITE);
      char t[48];
      const double z = d > 0 ? s->fx_px * s->baseline_m / d : 0.0;
      if (d > 0) {
        std::snprintf(t, sizeof(t), "%5.1f px %5.2f m", d, z);
      } else {
        std::snprintf(t, sizeof(t), "%5.1f px   inf", d);
      }
      dl->AddText(ImVec2(b0.x + bar_w + 6, std::clamp(y - 7, b0.y, b0.y + size.y - 14)), IM_COL32(230, 230, 230, 255), t);
    }
    if (s->landmark_disparity_px) {
      const float f = (range_hi_px_ - static_cast<float>(*s->landmark_disparity_px)) / (range_hi_px_ - range_lo_px_);
      if (f >= 0 && f <= 1) {
        const float y = b0.y + f * size.y;
        dl->AddTriangleFilled(ImVec2(b0.x - 8, y - 5), ImVec2(b0.x - 8, y + 5), ImVec2(b0.x - 1, y), IM_COL32_WHITE);
      }
    }
  }

  // Bottom row: the POC surface (centre of the landmark window), its profile, the numbers.
  const float surf = std::max(16.0f, bottom_h - 8);
  if (!s->poc_surface.empty() && surface_rgb_.imgui_id()) {
    ImGui::Image(surface_rgb_.imgui_id(), ImVec2(surf, surf));
    ImGui::SameLine();
  }
  ImGui::BeginGroup();
  ImGui::Text("%s, every %d frames; range %.1f..%.1f px", DisparityMethodName(s->disparity_method),
              options_.dense_every_n_frames, range_lo_px_, range_hi_px_);
  if (s->has_disparity && !s->disparity.valid) ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1), "map invalid: %s", s->disparity.reason.c_str());
  if (s->landmark_disparity_px) {
    ImGui::Text("landmark d %.3f px (%.3f m)", *s->landmark_disparity_px,
                *s->landmark_disparity_px > 0 ? s->fx_px * s->baseline_m / *s->landmark_disparity_px : 0.0);
    if (s->truth) ImGui::Text("truth    d %.3f px", s->truth->disparity_px);
  } else {
    ImGui::TextDisabled("landmark d: none");
  }
  if (s->poc_surface.empty()) {
    ImGui::TextDisabled("no POC surface");
  } else {
    ImGui::Text("POC peak %.3f, centre %dx%d of %d px", s->poc_peak, kSurfaceCrop, kSurfaceCrop, s->poc_surface.cols);
    if (!profile_.empty()) {
      ImGui::PlotLines("##profile", profile_.data(), static_cast<int>(profile_.size()), 0, "row through the peak",
                       surface_lo_, surface_hi_, ImVec2(std::max(60.0f, ImGui::GetContentRegionAvail().x), 36));
    }
  }
  ImGui::EndGroup();
  return out;
}

}  // namespace qs::ui
