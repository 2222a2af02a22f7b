#include "ui/timeline.h"

#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/record/session_reader.h"

namespace qs::ui {
namespace {

constexpr const char* kReplayPrefix = "replay:";

bool Ready(const std::future<SessionOverview>& f) {
  return f.valid() && f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

ImU32 MarkerColor(const std::string& kind) {
  if (kind == "config") return IM_COL32(90, 170, 255, 255);
  if (kind == "hsv") return IM_COL32(255, 220, 60, 255);
  if (kind == "lost") return IM_COL32(255, 80, 60, 255);
  if (kind == "dropped") return IM_COL32(160, 160, 160, 255);
  return IM_COL32(220, 220, 220, 255);
}

}  // namespace

Timeline::~Timeline() = default;  // the futures of std::async wait for their reads

bool Timeline::Update(const RunnerStatus& runner) {
  retired_.erase(std::remove_if(retired_.begin(), retired_.end(), [](const auto& f) { return Ready(f); }),
                 retired_.end());
  const std::string& name = runner.source_name;
  if (runner.playback && name.rfind(kReplayPrefix, 0) == 0) {
    const std::string path = name.substr(std::string(kReplayPrefix).size());
    if (path != path_) {
      path_ = path;
      overview_.reset();
      error_.clear();
      if (loading_.valid()) retired_.push_back(std::move(loading_));
      loading_ = std::async(std::launch::async, [path] {
        SessionReader reader(path);
        return ReadOverview(reader);
      });
    }
  }
  if (!Ready(loading_)) return false;
  try {
    overview_ = std::make_shared<const SessionOverview>(loading_.get());
    return true;
  } catch (const std::exception& e) {
    error_ = std::string("timeline: ") + e.what();
    return false;
  }
}

float Timeline::height() const { return 2.0f * ImGui::GetFrameHeightWithSpacing() + 22.0f; }

PlaybackCommand Timeline::Draw(const RunnerStatus& runner) {
  PlaybackCommand cmd;
  if (!runner.playback) return cmd;
  const PlaybackPosition& p = *runner.playback;
  const double begin_s = 1e-9 * static_cast<double>(p.begin_ns), end_s = 1e-9 * static_cast<double>(p.end_ns);
  const double now_s = 1e-9 * static_cast<double>(p.t_ns);
  const double span_s = std::max(end_s - begin_s, 1e-6);

  // Controls.
  const bool ended = !runner.running;
  if (ImGui::Button(ended ? "replay" : runner.paused ? "play" : "pause", ImVec2(52, 0))) {
    if (ended) {
      cmd.restart = true;
    } else {
      cmd.paused = !runner.paused;
    }
  }
  ImGui::SameLine();
  if (ImGui::ArrowButton("##back", ImGuiDir_Left)) cmd.step_frames = -1;
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("one frame back (left arrow; shift: 1 s)");
  ImGui::SameLine();
  if (ImGui::ArrowButton("##forward", ImGuiDir_Right)) cmd.step_frames = 1;
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("one frame forward (right arrow; shift: 1 s)");
  ImGui::SameLine();
  bool loop = runner.loop;
  if (ImGui::Checkbox("loop", &loop)) cmd.loop = loop;
  ImGui::SameLine();
  float speed = static_cast<float>(runner.speed);
  ImGui::SetNextItemWidth(110);
  if (ImGui::SliderFloat("##speed", &speed, 0.1f, 10.0f, "%.2fx", ImGuiSliderFlags_Logarithmic)) cmd.speed = speed;
  ImGui::SameLine();
  // The frame shown is the one before the next (position().frame is the next one).
  const long long shown = std::max<long long>(1, static_cast<long long>(p.frame));
  ImGui::Text("t %.2f s / %.2f s   frame %lld / %lld", now_s - begin_s, span_s, shown, static_cast<long long>(p.frames));
  if (!overview_ && error_.empty()) {
    ImGui::SameLine();
    ImGui::TextDisabled("(reading markers...)");
  }

  // The scrub bar: a custom-drawn track with the markers, seeking while dragged.
  const ImVec2 c = ImGui::GetCursorScreenPos();
  const float w = std::max(40.0f, ImGui::GetContentRegionAvail().x), bar_h = 18.0f;
  ImGui::InvisibleButton("##scrub", ImVec2(w, bar_h));
  auto to_x = [&](double t_s) { return c.x + static_cast<float>((t_s - begin_s) / span_s) * w; };
  auto to_t = [&](float x) { return begin_s + std::clamp(static_cast<double>((x - c.x) / w), 0.0, 1.0) * span_s; };
  const ImGuiIO& io = ImGui::GetIO();
  if (ImGui::IsItemActive()) {
    dragging_ = true;
    drag_t_s_ = to_t(io.MousePos.x);
    // One seek per frame at most, and only when the pointer moved to another time.
    if (!last_seek_s_ || std::abs(*last_seek_s_ - drag_t_s_) > 1e-4) {
      cmd.seek_s = drag_t_s_;
      last_seek_s_ = drag_t_s_;
    }
  } else {
    dragging_ = false;
    last_seek_s_.reset();
  }
  const bool hovered = ImGui::IsItemHovered();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const float y0 = c.y + 3, y1 = c.y + bar_h - 3;
  dl->AddRectFilled(ImVec2(c.x, y0), ImVec2(c.x + w, y1), IM_COL32(40, 44, 52, 255), 3.0f);
  const float x_now = to_x(dragging_ ? drag_t_s_ : now_s);
  dl->AddRectFilled(ImVec2(c.x, y0), ImVec2(x_now, y1), IM_COL32(70, 110, 160, 255), 3.0f);
  const PlaybackMarker* tip = nullptr;
  if (overview_) {
    for (const PlaybackMarker& m : overview_->markers) {
      const float x = to_x(1e-9 * static_cast<double>(m.t_ns));
      dl->AddLine(ImVec2(x, c.y), ImVec2(x, c.y + bar_h), MarkerColor(m.kind), 2.0f);
      if (hovered && std::abs(io.MousePos.x - x) < 3.0f) tip = &m;
    }
  }
  dl->AddRectFilled(ImVec2(x_now - 3, c.y), ImVec2(x_now + 3, c.y + bar_h), IM_COL32(235, 235, 235, 255), 2.0f);
  if (tip) {
    ImGui::SetTooltip("%.2f s  %s%s%s", 1e-9 * static_cast<double>(tip->t_ns) - begin_s, tip->kind.c_str(),
                      tip->detail.empty() ? "" : ": ", tip->detail.c_str());
  } else if (hovered) {
    ImGui::SetTooltip("%.2f s", to_t(io.MousePos.x) - begin_s);
  }
  // The legend of the markers, and a failed overview.
  const char* kinds[] = {"config", "hsv", "lost", "dropped"};
  for (const char* k : kinds) {
    ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(MarkerColor(k)), "| %s", k);
    ImGui::SameLine();
  }
  ImGui::TextDisabled("(%zu)", overview_ ? overview_->markers.size() : std::size_t{0});
  ImGui::SameLine();
  if (!error_.empty()) {
    ImGui::TextColored(ImVec4(1.0f, 0.6f, 0.3f, 1.0f), "%s", error_.c_str());
  } else {
    ImGui::TextDisabled("keys: space, left/right, shift: 1 s");
  }
  // An ended play is gone from the runner: whatever moves it builds it again first.
  if (ended && (cmd.paused || cmd.step_frames || cmd.seek_s)) cmd.restart = true;
  return cmd;
}

PlaybackCommand Timeline::Keys(const RunnerStatus& runner) const {
  PlaybackCommand cmd;
  const ImGuiIO& io = ImGui::GetIO();
  if (!runner.playback || io.WantTextInput) return cmd;
  const double now_s = 1e-9 * static_cast<double>(runner.playback->t_ns);
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false)) cmd.paused = !runner.paused;
  const bool left = ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow));
  const bool right = ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow));
  if (!runner.running && (cmd.paused || left || right)) {
    cmd.restart = true;
    if (cmd.paused) cmd.paused = false;  // space on an ended play: play it again
  }
  if (left != right) {
    if (io.KeyShift) {
      cmd.seek_s = now_s + (right ? 1.0 : -1.0);
    } else {
      cmd.step_frames = right ? 1 : -1;
    }
  }
  return cmd;
}

}  // namespace qs::ui
