#include "ui/status_panel.h"

#include <imgui.h>

#include <algorithm>

#include "core/config/config.h"

namespace qs::ui {

SourceCommand StatusPanel::Draw(const PipelineSnapshot* s, const RunnerStatus& runner, const std::string& scenario,
                                RigKind rig, const std::string& flown_rig, double ui_ms, double ui_median_ms, const std::vector<std::string>& notes) {
  SourceCommand cmd;
  // Source controls.
  ImGui::TextWrapped("source: %s", runner.source_name.empty() ? "none" : runner.source_name.c_str());
  if (!flown_rig.empty()) {
    // A realistic rig in amber: its numbers are not the ideal renderer's.
    const bool ideal = flown_rig == "ideal";
    ImGui::PushStyleColor(ImGuiCol_Text, ideal ? ImVec4(0.7f, 0.7f, 0.7f, 1) : ImVec4(1.0f, 0.8f, 0.35f, 1));
    ImGui::TextWrapped("rig: %s", flown_rig.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::SetNextItemWidth(110);
  if (ImGui::BeginCombo("scenario", scenario.c_str())) {
    for (const std::string& name : ScenarioNames()) {
      if (ImGui::Selectable(name.c_str(), name == scenario) && name != scenario) cmd.scenario = name;
    }
    ImGui::EndCombo();
  }
  ImGui::SameLine();
  int rig_index = rig == RigKind::kStereo ? 0 : 1;
  const char* rigs[] = {"stereo", "vergence"};
  ImGui::SetNextItemWidth(90);
  if (ImGui::Combo("rig", &rig_index, rigs, 2)) cmd.rig = rig_index == 0 ? RigKind::kStereo : RigKind::kVergence;
  if (ImGui::Checkbox("pause", &paused)) cmd.paused = paused;
  ImGui::SameLine();
  ImGui::BeginDisabled(!paused);
  if (ImGui::Button("step")) cmd.step = true;
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (ImGui::Button("restart")) cmd.restart = true;
  ImGui::SameLine();
  ImGui::SetNextItemWidth(std::max(50.0f, ImGui::GetContentRegionAvail().x - 48));
  if (ImGui::SliderFloat("speed", &speed, 0.1f, 4.0f, "%.2fx", ImGuiSliderFlags_Logarithmic)) cmd.speed = speed;
  ImGui::Separator();

  if (s && !s->injected_faults.empty()) {
    // The fault banner: what the simulator is doing to the rig now.
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.3f, 0.25f, 1.0f));
    ImGui::TextWrapped("FAULT INJECTED: %s", s->injected_faults.c_str());
    ImGui::PopStyleColor();
  }
  if (!s) ImGui::TextUnformatted("no frame yet");
  ImGui::Text("source t %.2f s, %lld frames%s", runner.source_time_s, static_cast<long long>(runner.frames),
              runner.paused ? " (paused)" : "");
  ImGui::Text("UI %.1f fps (%.2f ms, median %.2f)", ui_ms > 0 ? 1000.0 / ui_ms : 0.0, ui_ms, ui_median_ms);
  ImGui::Text("pipeline %.1f fps%s", runner.frames_per_s, runner.behind_real_time ? "  (behind real time)" : "");

  if (s) {
    const char* names[2] = {s->rig == RigKind::kVergence ? "head 1" : "left", s->rig == RigKind::kVergence ? "head 2" : "right"};
    const CameraTrack* tracks[2] = {&s->track_left, &s->track_right};
    for (int i = 0; i < 2; ++i) {
      const TrackResult& r = tracks[i]->result;
      const ImVec4 color = r.state == TrackState::kTracking ? ImVec4(0.5f, 0.95f, 0.5f, 1)
                           : r.state == TrackState::kLost   ? ImVec4(1, 0.4f, 0.3f, 1)
                                                            : ImVec4(1, 0.85f, 0.3f, 1);
      ImGui::TextColored(color, "tracker %s: %s%s", names[i], TrackStateName(r.state), r.used_full_frame ? " (full frame)" : "");
    }
    // Each source: its estimate, or why it has none; and whether the fusion used it.
    auto fusion_note = [&](HeightSource src) -> std::string {
      for (const SourceReport& r : s->fusion_sources) {
        if (r.source != src) continue;
        if (r.used) return "  [fused]";
        if (r.valid) return "  [excluded: " + r.reason + "]";
        return "  [excluded]";
      }
      return "";
    };
    for (const HeightEstimate& e : s->estimates) {
      if (e.valid) {
        const std::string note = e.source == HeightSource::kFused ? std::string() : fusion_note(e.source);
        const ImVec4 color = note.rfind("  [excluded", 0) == 0 ? ImVec4(1, 0.6f, 0.3f, 1) : ImVec4(0.9f, 0.9f, 0.9f, 1);
        ImGui::TextColored(color, "%-9s h %.4f m  sigma %.4f m%s", HeightSourceName(e.source), e.h_m, e.sigma_m, note.c_str());
      } else {
        const std::string note = e.source == HeightSource::kFused ? std::string() : fusion_note(e.source);
        ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.6f, 0.3f, 1));
        ImGui::TextWrapped("%-9s invalid: %s%s", HeightSourceName(e.source), e.reason.c_str(), note.c_str());
        ImGui::PopStyleColor();
      }
    }
    if (!s->controller_status.empty()) {
      const bool ok = s->controller_status == "tracking";
      ImGui::TextColored(ok ? ImVec4(0.5f, 0.95f, 0.5f, 1) : ImVec4(1, 0.4f, 0.3f, 1), "controller: %s%s",
                         s->controller_status.c_str(),
                         ok ? "" : s->controller_status == "descending" ? " (height lost: slow descent)" : " (holding)");
    }
    if (s->truth) ImGui::Text("%-9s h %.4f m", "truth", s->truth->height_m);
    if (s->estimates.empty()) ImGui::TextDisabled("no height source for this rig yet");
    // Stage latencies last: what goes wrong matters more than how long it took.
    if (ImGui::BeginTable("latency", 2, ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_RowBg)) {
      for (const StageLatency& l : s->latencies) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        if (l.carried) {
          ImGui::TextDisabled("%s (last)", l.stage.c_str());
        } else {
          ImGui::TextUnformatted(l.stage.c_str());
        }
        ImGui::TableNextColumn();
        ImGui::Text("%6.2f ms", l.ms);
      }
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextDisabled("total");
      ImGui::TableNextColumn();
      ImGui::TextDisabled("%6.2f ms", s->total_latency_ms());
      ImGui::EndTable();
    }
  }
  // Warnings.
  const bool any = !runner.error.empty() || !notes.empty() || (s && !s->warnings.empty());
  if (any) {
    ImGui::Separator();
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.72f, 0.35f, 1.0f));
    if (!runner.error.empty()) ImGui::TextWrapped("source: %s", runner.error.c_str());
    for (const std::string& n : notes) ImGui::TextWrapped("%s", n.c_str());
    if (s) {
      for (const std::string& w : s->warnings) ImGui::TextWrapped("%s", w.c_str());
    }
    ImGui::PopStyleColor();
  }
  return cmd;
}

}  // namespace qs::ui
