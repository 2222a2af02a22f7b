#include "ui/config_panel.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace qs::ui {
namespace {

// Draws one widget per field of a Fields() description, clamped to the field's range.
class ImGuiFieldEditor {
 public:
  bool changed = false;  // any widget edited this frame

  template <class T>
  void Section(const char* key, T& sub) {
    if (ImGui::TreeNodeEx(key, ImGuiTreeNodeFlags_DefaultOpen)) {
      sub.Fields(*this);
      ImGui::TreePop();
    }
  }

  void Field(const char* key, double& x, const FieldSpec& spec) {
    if (ImGui::InputDouble(key, &x, 0.0, 0.0, "%.6g")) {
      Changed();
      Clamp(x, spec);
    }
    Tooltip(spec);
  }
  void Field(const char* key, int& x, const FieldSpec& spec) {
    if (ImGui::InputInt(key, &x)) {
      Changed();
      x = static_cast<int>(ClampedInteger(x, spec));
    }
    Tooltip(spec);
  }
  void Field(const char* key, std::int64_t& x, const FieldSpec& spec) {
    long long v = x;
    if (ImGui::InputScalar(key, ImGuiDataType_S64, &v)) {
      Changed();
      x = ClampedInteger(v, spec);
    }
    Tooltip(spec);
  }
  void Field(const char* key, bool& x, const FieldSpec& spec) {
    if (ImGui::Checkbox(key, &x)) Changed();
    Tooltip(spec);
  }
  void Field(const char* key, std::string& x, const FieldSpec& spec) {
    if (spec.choices.empty()) {
      ImGui::LabelText(key, "%s", x.c_str());
    } else if (ImGui::BeginCombo(key, x.c_str())) {
      for (const auto& c : spec.choices) {
        if (ImGui::Selectable(c.c_str(), c == x) && c != x) {
          Changed();
          x = c;
        }
      }
      ImGui::EndCombo();
    }
    Tooltip(spec);
  }
  // A row of small inputs for a fixed-size list of numbers (positions, angles, colours).
  template <class T, std::size_t N>
  void Field(const char* key, std::array<T, N>& x, const FieldSpec& spec) {
    ImGui::PushID(key);
    ImGui::TextUnformatted(key);
    for (std::size_t i = 0; i < N; ++i) {
      ImGui::PushID(static_cast<int>(i));
      ImGui::SetNextItemWidth(56.0f);
      ImGui::SameLine();
      if (Element(&x[i], spec)) Changed();
      ImGui::PopID();
    }
    ImGui::PopID();
    Tooltip(spec);
  }

 private:
  void Changed() { changed = true; }
  static bool Element(double* v, const FieldSpec& spec) {
    if (!ImGui::InputDouble("", v, 0.0, 0.0, "%.4g")) return false;
    Clamp(*v, spec);
    return true;
  }
  static bool Element(int* v, const FieldSpec& spec) {
    if (!ImGui::InputInt("", v, 0)) return false;
    *v = static_cast<int>(ClampedInteger(*v, spec));
    return true;
  }
  static void Clamp(double& x, const FieldSpec& s) {
    if (!std::isfinite(x)) x = std::isfinite(s.lo) ? s.lo : 0.0;
    x = std::clamp(x, s.lo, s.hi);  // open bounds are caught by Validate() on Apply
  }
  static long long ClampedInteger(long long x, const FieldSpec& s) {
    const double lo = std::isfinite(s.lo) ? s.lo : -9.0e18,
                 hi = std::isfinite(s.hi) ? s.hi : 9.0e18;
    return static_cast<long long>(std::clamp(static_cast<double>(x), lo, hi));
  }
  static void Tooltip(const FieldSpec& spec) {
    if (!spec.doc.empty() && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", spec.doc.c_str());
  }
};

}  // namespace

ConfigPanel::ConfigPanel(Config config, std::string path)
    : applied_(config), edited_(std::move(config)), path_(std::move(path)) {}

void ConfigPanel::SetApplied(const Config& config) {
  if (!dirty_) {
    edited_ = config;
  } else {
    edited_.hsv = config.hsv;
    edited_.simulation.scenario = config.simulation.scenario;
  }
  applied_ = config;
}

bool ConfigPanel::Draw() {
  bool applied_now = false;
  ImGui::TextDisabled("%s", path_.empty() ? "built-in defaults" : path_.c_str());
  ImGui::BeginDisabled(!dirty_);
  if (ImGui::Button("Apply")) {
    try {
      edited_.Validate();
      applied_ = edited_;
      applied_now = true;
      dirty_ = false;
      message_ = "applied";
      message_is_error_ = false;
    } catch (const ConfigError& e) {
      message_ = e.what();
      message_is_error_ = true;
    }
  }
  ImGui::SameLine();
  if (ImGui::Button("Revert")) {
    edited_ = applied_;
    dirty_ = false;
    message_.clear();
  }
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(path_.empty());
  if (ImGui::Button("Save")) {
    try {
      SaveConfig(applied_, path_);
      message_ = "saved " + path_;
      message_is_error_ = false;
    } catch (const ConfigError& e) {
      message_ = e.what();
      message_is_error_ = true;
    }
  }
  ImGui::EndDisabled();
  if (!message_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, message_is_error_ ? ImVec4(1.0f, 0.4f, 0.3f, 1.0f)
                                                           : ImVec4(0.5f, 0.9f, 0.5f, 1.0f));
    ImGui::TextWrapped("%s", message_.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::Separator();
  ImGui::PushItemWidth(-160.0f);
  ImGuiFieldEditor editor;
  edited_.Fields(editor);
  dirty_ = dirty_ || editor.changed;
  ImGui::PopItemWidth();
  return applied_now;
}

}  // namespace qs::ui
