#include "ui/camera_panel.h"

#include <imgui.h>

#include <algorithm>
#include <cstdio>

namespace qs::ui {

std::optional<ImageClick> DrawTrackedImage(const char* id, void* texture, int image_w, int image_h, float width,
                                           float height, const CameraTrack* track, const DiskImage* truth,
                                           bool show_roi, int camera) {
  if (image_w <= 0 || image_h <= 0 || width < 8 || height < 8) return std::nullopt;
  const float scale = std::min(width / static_cast<float>(image_w), height / static_cast<float>(image_h));
  const ImVec2 size(static_cast<float>(image_w) * scale, static_cast<float>(image_h) * scale);
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::Image(texture, size);
  const bool clicked = ImGui::IsItemClicked(ImGuiMouseButton_Left);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(p0, ImVec2(p0.x + size.x, p0.y + size.y), true);
  // Pixel centre (x, y) -> screen: pixel x covers [x - 0.5, x + 0.5].
  auto to_screen = [&](double x, double y) {
    return ImVec2(p0.x + static_cast<float>((x + 0.5) * scale), p0.y + static_cast<float>((y + 0.5) * scale));
  };
  if (track) {
    const TrackResult& r = track->result;
    if (show_roi && r.roi.area() > 0) {
      dl->AddRect(ImVec2(p0.x + r.roi.x * scale, p0.y + r.roi.y * scale),
                  ImVec2(p0.x + (r.roi.x + r.roi.width) * scale, p0.y + (r.roi.y + r.roi.height) * scale),
                  IM_COL32(80, 200, 255, 220), 0.0f, 0, 1.5f);
    }
    if (r.found) {
      const ImVec2 c = to_screen(r.landmark.centroid_px.x(), r.landmark.centroid_px.y());
      dl->AddCircle(c, static_cast<float>(r.landmark.radius_px) * scale, IM_COL32(255, 230, 40, 255), 48, 2.0f);
      const float k = 7.0f;
      dl->AddLine(ImVec2(c.x - k, c.y), ImVec2(c.x + k, c.y), IM_COL32(255, 230, 40, 255), 2.0f);
      dl->AddLine(ImVec2(c.x, c.y - k), ImVec2(c.x, c.y + k), IM_COL32(255, 230, 40, 255), 2.0f);
    }
  }
  if (truth && truth->valid) {
    const ImVec2 c = to_screen(truth->center_px.x(), truth->center_px.y());
    dl->AddCircleFilled(c, 2.5f, IM_COL32(60, 255, 90, 255));
  }
  char label[160];
  if (track) {
    const TrackResult& r = track->result;
    if (r.found) {
      std::snprintf(label, sizeof(label), "%s  (%.2f, %.2f) px  r %.1f px%s", TrackStateName(r.state),
                    r.landmark.centroid_px.x(), r.landmark.centroid_px.y(), r.landmark.radius_px,
                    r.used_full_frame ? "  full frame" : "");
    } else {
      std::snprintf(label, sizeof(label), "%s (misses %d)", TrackStateName(r.state), track->state.misses);
    }
    dl->AddRectFilled(ImVec2(p0.x, p0.y), ImVec2(p0.x + size.x, p0.y + 18), IM_COL32(0, 0, 0, 150));
    dl->AddText(ImVec2(p0.x + 4, p0.y + 2), IM_COL32(255, 255, 255, 255), label);
  }
  dl->PopClipRect();
  if (!clicked) return std::nullopt;
  const ImVec2 m = ImGui::GetIO().MousePos;
  ImageClick click;
  click.camera = camera;
  click.x_px = (m.x - p0.x) / scale - 0.5;
  click.y_px = (m.y - p0.y) / scale - 0.5;
  (void)id;
  return click;
}

std::optional<ImageClick> CameraPanel::Draw(const PipelineSnapshot* s, const PairTextures& textures) {
  if (!s || textures.left.empty()) {
    ImGui::TextDisabled("waiting for the first frame...");
    return std::nullopt;
  }
  const bool vergence = s->rig == RigKind::kVergence;
  // The toggles first: a long source name ("..., rig realistic") is clipped at the panel's
  // edge instead of pushing them out of it.
  ImGui::Checkbox("ROI", &show_roi);
  ImGui::SameLine();
  ImGui::Checkbox("truth", &show_truth);
  ImGui::SameLine();
  ImGui::Text("t = %.2f s   frame %lld   %s", static_cast<double>(s->t_ns) * 1e-9, static_cast<long long>(s->frame_index),
              s->source.c_str());
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float spacing = ImGui::GetStyle().ItemSpacing.x;
  const float w = (avail.x - spacing) * 0.5f, h = avail.y - ImGui::GetTextLineHeightWithSpacing() - 4;
  std::optional<ImageClick> click;
  const DiskImage* tl = show_truth && s->truth ? &s->truth->landmark_left : nullptr;
  const DiskImage* tr = show_truth && s->truth ? &s->truth->landmark_right : nullptr;
  ImGui::BeginGroup();
  ImGui::TextUnformatted(vergence ? "head 1" : "left");
  if (auto c = DrawTrackedImage("left", textures.left.imgui_id(), textures.left.width(), textures.left.height(), w, h,
                                &s->track_left, tl, show_roi, 0)) {
    click = c;
  }
  ImGui::EndGroup();
  ImGui::SameLine();
  ImGui::BeginGroup();
  ImGui::TextUnformatted(vergence ? "head 2" : "right");
  if (auto c = DrawTrackedImage("right", textures.right.imgui_id(), textures.right.width(), textures.right.height(), w,
                                h, &s->track_right, tr, show_roi, 1)) {
    click = c;
  }
  ImGui::EndGroup();
  return click;
}

}  // namespace qs::ui
