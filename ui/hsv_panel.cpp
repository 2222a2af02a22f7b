#include "ui/hsv_panel.h"

#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <exception>

#include "core/vision/threshold_suggestion.h"

namespace qs::ui {
namespace {

bool Same(const HsvThresholds& a, const HsvThresholds& b) {
  return a.h_lo == b.h_lo && a.h_hi == b.h_hi && a.s_lo == b.s_lo && a.s_hi == b.s_hi && a.v_lo == b.v_lo &&
         a.v_hi == b.v_hi;
}

// The hue circle (OpenCV 0..179) as a strip with the accepted arc outlined (two pieces when it wraps).
void HueStrip(const HsvThresholds& t, float width) {
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float h = 10.0f, step = width / 180.0f;
  for (int i = 0; i < 180; ++i) {
    float r, g, b;
    ImGui::ColorConvertHSVtoRGB(static_cast<float>(i) / 180.0f, 1.0f, 1.0f, r, g, b);
    const bool in = t.WrapsHue() ? (i >= t.h_lo || i <= t.h_hi) : (i >= t.h_lo && i <= t.h_hi);
    const float k = in ? 1.0f : 0.25f;
    dl->AddRectFilled(ImVec2(p0.x + i * step, p0.y), ImVec2(p0.x + (i + 1) * step + 0.5f, p0.y + h),
                      ImGui::ColorConvertFloat4ToU32(ImVec4(r * k, g * k, b * k, 1.0f)));
  }
  auto outline = [&](int lo, int hi) {
    dl->AddRect(ImVec2(p0.x + lo * step, p0.y - 1), ImVec2(p0.x + (hi + 1) * step, p0.y + h + 1), IM_COL32_WHITE);
  };
  if (t.WrapsHue()) {
    outline(t.h_lo, 179);
    outline(0, t.h_hi);
  } else {
    outline(t.h_lo, t.h_hi);
  }
  ImGui::Dummy(ImVec2(width, h + 2));
}

}  // namespace

HsvPanel::HsvPanel(const HsvThresholds& initial, std::string config_path, const std::string& shader_dir)
    : edited_(initial), last_applied_(initial) {
  std::snprintf(path_, sizeof(path_), "%s", config_path.empty() ? "quadsight.yaml" : config_path.c_str());
  if (!mask_pass_.Load(shader_dir, "hsv_mask.frag", &shader_error_)) {
    shader_error_ = "HSV mask preview off: " + shader_error_;
  }
}

void HsvPanel::RenderMasks(const PairTextures& textures) {
  if (!mask_pass_.ready() || textures.left.empty()) return;
  RenderTarget* targets[2] = {&mask_left_, &mask_right_};
  const Texture* inputs[2] = {&textures.left, &textures.right};
  for (int i = 0; i < 2; ++i) {
    // Half the camera's size: the previews are shown smaller than that, and a software
    // rasteriser pays for every fragment.
    targets[i]->Resize((inputs[i]->width() + 1) / 2, (inputs[i]->height() + 1) / 2);
    mask_pass_.Begin(*targets[i], inputs[i]->id(), "u_image");
    mask_pass_.SetFloat("u_h_lo", static_cast<float>(edited_.h_lo));
    mask_pass_.SetFloat("u_h_hi", static_cast<float>(edited_.h_hi));
    mask_pass_.SetFloat("u_s_lo", static_cast<float>(edited_.s_lo));
    mask_pass_.SetFloat("u_s_hi", static_cast<float>(edited_.s_hi));
    mask_pass_.SetFloat("u_v_lo", static_cast<float>(edited_.v_lo));
    mask_pass_.SetFloat("u_v_hi", static_cast<float>(edited_.v_hi));
    mask_pass_.SetFloat("u_overlay", overlay_ ? 1.0f : 0.0f);
    mask_pass_.Draw();
  }
  rendered_ = edited_;
  rendered_frame_ = textures.frame_index;
}

void HsvPanel::SuggestFrom(const PipelineSnapshot& s, const ImageClick& click) {
  const cv::Mat& image = click.camera == 0 ? s.left : s.right;
  const CameraTrack& track = click.camera == 0 ? s.track_left : s.track_right;
  if (image.empty()) return;
  // Click radius: 0.7 of the tracked landmark's when the click is on it, else a small disk.
  double radius = 10.0;
  if (track.result.found) {
    const double dx = click.x_px - track.result.landmark.centroid_px.x(), dy = click.y_px - track.result.landmark.centroid_px.y();
    if (std::hypot(dx, dy) < track.result.landmark.radius_px) radius = std::max(3.0, 0.7 * track.result.landmark.radius_px);
  }
  try {
    const ThresholdSuggestion sg = SuggestThresholds(image, cv::Point2d(click.x_px, click.y_px), radius);
    edited_ = sg.thresholds;
    char text[200];
    std::snprintf(text, sizeof(text), "suggested from (%.0f, %.0f) r %.0f px: inside %.1f%%, background rejected %.1f%%",
                  click.x_px, click.y_px, radius, 100 * sg.inside_fraction, 100 * sg.outside_fraction);
    message_ = text;
    message_is_error_ = false;
    if (auto_apply_) pending_apply_ = true;
  } catch (const std::exception& e) {
    message_ = e.what();
    message_is_error_ = true;
  }
}

std::optional<Config> HsvPanel::Draw(const Config& applied, const PipelineSnapshot* s, const PairTextures& textures,
                                     bool new_frame) {
  if ((new_frame || !Same(rendered_, edited_) || rendered_frame_ != textures.frame_index) && !textures.left.empty()) {
    RenderMasks(textures);
  }
  // Thresholds applied from elsewhere replace the edited ones unless the operator is editing.
  if (!Same(applied.hsv, last_applied_)) {
    if (Same(edited_, last_applied_)) edited_ = applied.hsv;
    last_applied_ = applied.hsv;
  }
  std::optional<Config> out;
  const float full = ImGui::GetContentRegionAvail().x;
  const float controls_w = std::min(250.0f, full * 0.42f);

  // Left: the controls.
  ImGui::BeginChild("hsv controls", ImVec2(controls_w, 0), false);
  bool released = false;
  // One row per channel: low and high bound side by side.
  const float slider_w = (controls_w - 24) * 0.5f - ImGui::GetStyle().ItemSpacing.x;
  auto row = [&](const char* name, int* lo, int* hi, int max) {
    ImGui::PushID(name);
    ImGui::TextUnformatted(name);
    ImGui::SameLine(18);
    ImGui::SetNextItemWidth(slider_w);
    ImGui::SliderInt("##lo", lo, 0, max, "lo %d");
    released = released || ImGui::IsItemDeactivatedAfterEdit();
    ImGui::SameLine();
    ImGui::SetNextItemWidth(slider_w);
    ImGui::SliderInt("##hi", hi, 0, max, "hi %d");
    released = released || ImGui::IsItemDeactivatedAfterEdit();
    ImGui::PopID();
  };
  row("H", &edited_.h_lo, &edited_.h_hi, 179);
  ImGui::SetCursorPosX(18);
  HueStrip(edited_, controls_w - 24);
  row("S", &edited_.s_lo, &edited_.s_hi, 255);
  row("V", &edited_.v_lo, &edited_.v_hi, 255);
  // S and V windows do not wrap; keep them ordered.
  if (edited_.s_lo > edited_.s_hi) edited_.s_hi = edited_.s_lo;
  if (edited_.v_lo > edited_.v_hi) edited_.v_hi = edited_.v_lo;
  ImGui::TextDisabled(edited_.WrapsHue() ? "hue wraps: %d..179 + 0..%d" : "hue %d..%d", edited_.h_lo, edited_.h_hi);
  const bool differs = !Same(edited_, applied.hsv);
  ImGui::Checkbox("auto", &auto_apply_);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("apply to the trackers when a slider is released");
  ImGui::SameLine();
  ImGui::Checkbox("tint", &overlay_);
  ImGui::SameLine();
  ImGui::BeginDisabled(!differs);
  const bool apply = ImGui::Button("Apply");
  ImGui::SameLine();
  if (ImGui::Button("Revert")) edited_ = applied.hsv;
  ImGui::EndDisabled();
  ImGui::SetNextItemWidth(controls_w - 90);
  ImGui::InputText("##path", path_, sizeof(path_));
  ImGui::SameLine();
  if (ImGui::Button("Save")) {
    try {
      Config c = applied;
      c.hsv = edited_;
      SaveConfig(c, path_);
      message_ = std::string("saved ") + path_;
      message_is_error_ = false;
      if (differs) out = c;
    } catch (const std::exception& e) {
      message_ = e.what();
      message_is_error_ = true;
    }
  }
  ImGui::SameLine();
  if (ImGui::Button("Load")) {
    try {
      edited_ = LoadConfig(path_).hsv;
      message_ = std::string("loaded the thresholds of ") + path_;
      message_is_error_ = false;
      pending_apply_ = true;
    } catch (const std::exception& e) {
      message_ = e.what();
      message_is_error_ = true;
    }
  }
  if (!message_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, message_is_error_ ? ImVec4(1.0f, 0.45f, 0.35f, 1.0f) : ImVec4(0.6f, 0.9f, 0.6f, 1.0f));
    ImGui::TextWrapped("%s", message_.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::EndChild();

  if ((apply || (auto_apply_ && released) || pending_apply_) && !Same(edited_, applied.hsv) && !out) {
    Config c = applied;
    c.hsv = edited_;
    out = c;
  }
  pending_apply_ = false;

  // Right: the two previews, clickable.
  ImGui::SameLine();
  ImGui::BeginGroup();
  if (!mask_pass_.ready()) {
    ImGui::TextWrapped("%s", shader_error_.c_str());
  } else if (textures.left.empty()) {
    ImGui::TextDisabled("no frame yet");
  } else {
    ImGui::TextDisabled("mask preview (shader), click the landmark to suggest");
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    const float w = (avail.x - ImGui::GetStyle().ItemSpacing.x) * 0.5f;
    const RenderTarget* targets[2] = {&mask_left_, &mask_right_};
    for (int i = 0; i < 2; ++i) {
      if (i == 1) ImGui::SameLine();
      // No track overlay: the mask itself is what is being judged.
      if (auto click = DrawTrackedImage(i == 0 ? "mask l" : "mask r", targets[i]->imgui_id(), targets[i]->width(),
                                        targets[i]->height(), w, avail.y, nullptr, nullptr, false, i)) {
        if (s) SuggestFrom(*s, *click);
      }
    }
  }
  ImGui::EndGroup();
  return out;
}

}  // namespace qs::ui
