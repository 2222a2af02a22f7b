#include "ui/session_panel.h"

#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <system_error>

namespace qs::ui {
namespace {

void Copy(const std::string& s, char* out, std::size_t size) {
  std::snprintf(out, size, "%s", s.c_str());
}

// The *.qsdb files of the current folder, by name.
std::vector<std::string> FolderSessions() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(".", ec)) {
    if (e.is_regular_file(ec) && e.path().extension() == ".qsdb") out.push_back(e.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

SessionPanel::SessionPanel() { Copy(DefaultFileName(), record_path_, sizeof(record_path_)); }

std::string SessionPanel::DefaultFileName() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char name[64];
  std::strftime(name, sizeof(name), "session-%Y%m%d-%H%M%S.qsdb", &local);
  return name;
}

void SessionPanel::AddRecent(const std::string& path) {
  recent_.erase(std::remove(recent_.begin(), recent_.end(), path), recent_.end());
  recent_.insert(recent_.begin(), path);
  if (recent_.size() > 8) recent_.resize(8);
}

SessionCommand SessionPanel::Draw(const RunnerStatus& runner, const std::optional<RecorderStatus>& recorder) {
  SessionCommand cmd;
  const bool recording = recorder && recorder->open;
  if (was_recording_ && !recording) Copy(DefaultFileName(), record_path_, sizeof(record_path_));
  was_recording_ = recording;
  if (recording && recorder->path != record_path_) Copy(recorder->path, record_path_, sizeof(record_path_));  // --record
  const float field_w = std::max(80.0f, ImGui::GetContentRegionAvail().x - 70.0f);

  // Record.
  ImGui::BeginDisabled(recording);
  ImGui::SetNextItemWidth(field_w);
  ImGui::InputText("##record path", record_path_, sizeof(record_path_));
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (recording) {
    ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.65f, 0.15f, 0.15f, 1.0f));
    if (ImGui::Button("Stop", ImVec2(60, 0))) cmd.stop = true;
    ImGui::PopStyleColor();
  } else {
    ImGui::BeginDisabled(!runner.running || record_path_[0] == '\0');
    if (ImGui::Button("Record", ImVec2(60, 0))) {
      cmd.record = std::string(record_path_);
      message_.clear();
    }
    ImGui::EndDisabled();
  }
  if (recorder) {
    const double mb = static_cast<double>(recorder->writer.file_bytes) / (1024.0 * 1024.0);
    if (recorder->open) {
      ImGui::TextColored(ImVec4(1.0f, 0.35f, 0.3f, 1.0f), "REC");
      ImGui::SameLine();
      ImGui::TextWrapped("%s  %.1f MB  %lld frames  %lld dropped", recorder->path.c_str(), mb,
                         static_cast<long long>(recorder->frames), static_cast<long long>(recorder->writer.frames_dropped));
    } else {
      ImGui::TextDisabled("recorded %s: %.1f MB, %lld frames, %lld dropped; stopped: %s", recorder->path.c_str(), mb,
                          static_cast<long long>(recorder->frames), static_cast<long long>(recorder->writer.frames_dropped),
                          recorder->ended.c_str());
    }
    if (!recorder->writer.error.empty()) {
      ImGui::TextColored(ImVec4(1.0f, 0.6f, 0.3f, 1.0f), "writer: %s", recorder->writer.error.c_str());
    }
  }

  // Open a session.
  ImGui::SetNextItemWidth(field_w - ImGui::GetFrameHeight() - ImGui::GetStyle().ItemInnerSpacing.x);
  ImGui::InputTextWithHint("##open path", "session file to replay", open_path_, sizeof(open_path_));
  ImGui::SameLine(0, ImGui::GetStyle().ItemInnerSpacing.x);
  if (ImGui::BeginCombo("##recent", nullptr, ImGuiComboFlags_NoPreview | ImGuiComboFlags_PopupAlignLeft)) {
    if (!recent_.empty()) ImGui::TextDisabled("recent");
    for (const std::string& r : recent_) {
      if (ImGui::Selectable(r.c_str())) Copy(r, open_path_, sizeof(open_path_));
    }
    const std::vector<std::string> here = FolderSessions();
    ImGui::TextDisabled(here.empty() ? "no *.qsdb in the current folder" : "current folder");
    for (const std::string& f : here) {
      if (ImGui::Selectable(f.c_str())) Copy(f, open_path_, sizeof(open_path_));
    }
    ImGui::EndCombo();
  }
  ImGui::SameLine();
  ImGui::BeginDisabled(open_path_[0] == '\0');
  if (ImGui::Button("Open", ImVec2(60, 0))) {
    cmd.open = std::string(open_path_);
    message_.clear();
  }
  ImGui::EndDisabled();
  if (!message_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.6f, 0.3f, 1.0f));
    ImGui::TextWrapped("%s", message_.c_str());
    ImGui::PopStyleColor();
  }
  return cmd;
}

}  // namespace qs::ui
