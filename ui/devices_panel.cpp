#include "ui/devices_panel.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace qs::ui {
namespace {

const ImVec4 kGood(0.45f, 0.95f, 0.45f, 1.0f);
const ImVec4 kBad(1.0f, 0.38f, 0.3f, 1.0f);
const ImVec4 kWarn(1.0f, 0.72f, 0.35f, 1.0f);
const ImVec4 kSim(0.95f, 0.85f, 0.25f, 1.0f);

constexpr double kRadToDeg = 57.29577951308232;

struct SizeChoice {
  const char* label;
  int w, h;
};
// 0x0, "": not written into the spec, the camera source's default.
constexpr SizeChoice kSizes[] = {{"default size", 0, 0},   {"320x240", 320, 240},   {"640x480", 640, 480},
                                 {"800x600", 800, 600},    {"1280x720", 1280, 720}, {"1920x1080", 1920, 1080}};
const char* const kFourccs[] = {"MJPG", "YUYV", ""};
const char* const kFourccLabels[] = {"MJPG", "YUYV", "default"};

void Label(const char* text, float width) {
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted(text);
  ImGui::SameLine(width);
}

}  // namespace

DevicesPanel::DevicesPanel(EnumerateDevices enumerate) : enumerate_(std::move(enumerate)) { Scan(); }

DevicesPanel::~DevicesPanel() {
  if (scan_.valid()) scan_.wait();
}

void DevicesPanel::Scan() {
  if (scan_.valid()) return;
  EnumerateDevices enumerate = enumerate_;
  scan_ = std::async(std::launch::async, [enumerate] {
    DeviceLists lists;
    if (!enumerate) return lists;
    try {
      lists = enumerate();
    } catch (const std::exception& e) {
      lists = DeviceLists{};
      lists.error = std::string("enumeration failed: ") + e.what();
    }
    return lists;
  });
}

void DevicesPanel::PollScan() {
  if (!scan_.valid() || scan_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  lists_ = scan_.get();
  ++scans_;
  // The first scan fills empty camera fields with the first two capture devices.
  if (choices_.left.empty() && choices_.right.empty() && choices_.input == PairInput::kCameras) {
    std::vector<std::string> capture;
    for (const CameraInfo& c : lists_.cameras) {
      if (c.capture && c.error.empty()) capture.push_back(c.path);
    }
    if (capture.size() >= 2) {
      choices_.left = capture[0];
      choices_.right = capture[1];
    }
  }
}

DevicesCommand DevicesPanel::Draw(const RunnerStatus& runner) {
  PollScan();
  DevicesCommand cmd;
  if (ImGui::CollapsingHeader("Found on this machine", ImGuiTreeNodeFlags_DefaultOpen)) DrawFound();
  if (ImGui::CollapsingHeader("Source", ImGuiTreeNodeFlags_DefaultOpen)) DrawChoices(&cmd, runner);
  if (ImGui::CollapsingHeader("Status", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::TextWrapped("running: %s", runner.source_name.empty() ? "none" : runner.source_name.c_str());
    if (!runner.error.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, kBad);
      ImGui::TextWrapped("%s", runner.error.c_str());
      ImGui::PopStyleColor();
    }
    if (!runner.waiting.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, kWarn);
      ImGui::TextWrapped("waiting: %s", runner.waiting.c_str());
      ImGui::PopStyleColor();
    }
    if (!runner.control_result.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, kWarn);
      ImGui::TextWrapped("control: %s", runner.control_result.c_str());
      ImGui::PopStyleColor();
    }
    if (runner.devices.empty()) ImGui::TextDisabled("no live devices: this source reports none (simulated or recorded)");
    for (const DeviceStatus& d : runner.devices) DrawDevice(d, &cmd);
  }
  return cmd;
}

void DevicesPanel::DrawFound() {
  ImGui::BeginDisabled(scanning());
  if (ImGui::Button("Scan")) Scan();
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (scanning()) {
    ImGui::TextDisabled("scanning...");
  } else if (!enumerate_) {
    ImGui::TextDisabled("no device enumeration in this build");
  } else {
    ImGui::Text("%zu cameras, %zu HID devices", lists_.cameras.size(), lists_.hid.size());
  }
  if (!lists_.error.empty()) ImGui::TextColored(kBad, "%s", lists_.error.c_str());
  ImGui::TextDisabled("cameras");
  ImGui::Indent();
  if (lists_.cameras.empty()) ImGui::TextDisabled("none found");
  for (const CameraInfo& c : lists_.cameras) {
    const std::string line = DescribeCamera(c);
    if (!c.error.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, kWarn);
      ImGui::TextWrapped("%s", line.c_str());
      ImGui::PopStyleColor();
    } else if (!c.capture) {
      ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
      ImGui::TextWrapped("%s", line.c_str());
      ImGui::PopStyleColor();
    } else {
      ImGui::TextWrapped("%s", line.c_str());
    }
  }
  ImGui::Unindent();
  ImGui::TextDisabled("pan-tilt controllers (HID)");
  ImGui::Indent();
  ImGui::TextColored(kSim, "sim  simulated controller (always available)");
  for (const HidDeviceInfo& h : lists_.hid) {
    const std::string line = DescribeHid(h);
    ImGui::PushStyleColor(ImGuiCol_Text, !h.error.empty() ? kWarn : h.ours ? kGood : ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
    ImGui::TextWrapped("%s", line.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::Unindent();
}

void DevicesPanel::CameraField(const char* label, std::string* value) {
  ImGui::PushID(label);
  ImGui::SetNextItemWidth(std::max(80.0f, ImGui::GetContentRegionAvail().x - 34.0f));
  ImGui::InputTextWithHint("##path", "/dev/video0 or an index", value);
  ImGui::SameLine();
  if (ImGui::BeginCombo("##found", "", ImGuiComboFlags_NoPreview)) {
    bool any = false;
    for (const CameraInfo& c : lists_.cameras) {
      if (!c.capture) continue;
      any = true;
      const std::string item = c.path + "  " + c.name;
      if (ImGui::Selectable(item.c_str(), *value == c.path)) *value = c.path;
    }
    if (!any) ImGui::TextDisabled("no capture device found");
    ImGui::EndCombo();
  }
  ImGui::PopID();
}

void DevicesPanel::DrawChoices(DevicesCommand* cmd, const RunnerStatus& runner) {
  const float col = 110.0f;
  DeviceChoices& c = choices_;
  Label("rig", col);
  int rig = c.rig == LiveRig::kHeads ? 1 : 0;
  if (ImGui::RadioButton("stereo pair", &rig, 0)) c.rig = LiveRig::kStereoPair;
  ImGui::SameLine();
  if (ImGui::RadioButton("heads (pan-tilt controller)", &rig, 1)) c.rig = LiveRig::kHeads;

  Label("images from", col);
  ImGui::SetNextItemWidth(180);
  if (ImGui::BeginCombo("##input", PairInputName(c.input))) {
    for (PairInput in : {PairInput::kCameras, PairInput::kVideos, PairInput::kSideBySide, PairInput::kImages}) {
      if (ImGui::Selectable(PairInputName(in), c.input == in)) c.input = in;
    }
    ImGui::EndCombo();
  }
  if (c.rig == LiveRig::kHeads && c.input == PairInput::kCameras) {
    ImGui::SameLine();
    ImGui::TextDisabled("(none: the simulated heads' own)");
  }
  switch (c.input) {
    case PairInput::kCameras:
      Label("left camera", col);
      CameraField("left", &c.left);
      Label("right camera", col);
      CameraField("right", &c.right);
      if (c.rig == LiveRig::kStereoPair) {
        Label("size", col);
        int size_index = -1;
        for (int i = 0; i < static_cast<int>(std::size(kSizes)); ++i) {
          if (kSizes[i].w == c.width_px && kSizes[i].h == c.height_px) size_index = i;
        }
        ImGui::SetNextItemWidth(120);
        if (ImGui::Combo("##size", &size_index, [](void*, int i, const char** out) { *out = kSizes[i].label; return true; },
                         nullptr, static_cast<int>(std::size(kSizes)))) {
          c.width_px = kSizes[size_index].w;
          c.height_px = kSizes[size_index].h;
        }
        ImGui::SameLine();
        float fps = static_cast<float>(c.fps);
        ImGui::SetNextItemWidth(70);
        if (ImGui::InputFloat("fps", &fps, 0, 0, fps > 0.0f ? "%.0f" : "default")) c.fps = std::max(0.0f, fps);
        ImGui::SameLine();
        int fourcc = c.fourcc == "MJPG" ? 0 : c.fourcc == "YUYV" ? 1 : 2;
        ImGui::SetNextItemWidth(90);
        if (ImGui::Combo("##fourcc", &fourcc, kFourccLabels, 3)) c.fourcc = kFourccs[fourcc];
      }
      break;
    case PairInput::kVideos:
      Label("left video", col);
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##lv", "left.avi", &c.left);
      Label("right video", col);
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##rv", "right.avi", &c.right);
      break;
    case PairInput::kSideBySide:
      Label("video", col);
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##sbs", "side_by_side.mp4 (left half, right half)", &c.path);
      break;
    case PairInput::kImages:
      Label("folder", col);
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##dir", "a folder of leftNN/rightNN images", &c.path);
      break;
  }
  if (c.rig == LiveRig::kStereoPair) {
    if (c.input == PairInput::kCameras || c.input == PairInput::kVideos) {
      Label("max skew", col);
      float skew = static_cast<float>(c.max_skew_ms);
      ImGui::SetNextItemWidth(110);
      if (ImGui::InputFloat("ms (0: half a frame period)", &skew, 0, 0, "%.1f")) c.max_skew_ms = std::max(0.0f, skew);
    }
    Label("calibration", col);
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint("##calib", "stereo.yml (OpenCV or ROS); empty: unrectified", &c.calib_path);
  } else {
    Label("controller", col);
    ImGui::SetNextItemWidth(std::max(80.0f, ImGui::GetContentRegionAvail().x - 34.0f));
    ImGui::InputTextWithHint("##hid", "sim or /dev/hidrawN", &c.hid);
    ImGui::SameLine();
    if (ImGui::BeginCombo("##hidfound", "", ImGuiComboFlags_NoPreview)) {
      if (ImGui::Selectable("sim  simulated controller", c.hid == "sim")) c.hid = "sim";
      for (const HidDeviceInfo& h : lists_.hid) {
        const std::string item = h.path + "  " + h.product + (h.ours ? "  (pan-tilt)" : "");
        if (ImGui::Selectable(item.c_str(), c.hid == h.path)) c.hid = h.path;
      }
      ImGui::EndCombo();
    }
  }

  // What Connect will set, or why it cannot.
  std::optional<SourceSpec> spec;
  try {
    spec = ComposeSourceSpec(c);
    compose_error_.clear();
  } catch (const std::invalid_argument& e) {
    compose_error_ = e.what();
  }
  if (spec) {
    ImGui::TextDisabled("spec");
    ImGui::SameLine();
    ImGui::TextWrapped("%s", spec->ToString().c_str());
  } else {
    ImGui::TextColored(kWarn, "%s", compose_error_.c_str());
  }
  ImGui::BeginDisabled(!spec);
  if (ImGui::Button("Connect")) cmd->connect = spec;
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(runner.source_name.rfind("sim", 0) == 0 && runner.devices.empty() && runner.error.empty());
  if (ImGui::Button("Disconnect")) cmd->disconnect = true;
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (ImGui::Button("Calibration wizard...")) cmd->open_wizard = true;
}

void DevicesPanel::DrawDevice(const DeviceStatus& d, DevicesCommand* cmd) {
  ImGui::PushID(d.name.c_str());
  ImGui::Separator();
  ImGui::TextUnformatted(d.name.c_str());
  ImGui::SameLine();
  ImGui::TextColored(d.connected ? kGood : kBad, d.connected ? "CONNECTED" : "LOST");
  if (d.simulated) {
    ImGui::SameLine();
    ImGui::TextColored(kSim, "SIMULATED");
  }
  ImGui::SameLine();
  ImGui::TextDisabled("(%s)", d.kind.c_str());
  ImGui::Text("%.1f /s  %lld frames  %lld dropped", d.frames_per_s, static_cast<long long>(d.frames),
              static_cast<long long>(d.dropped));
  if (d.kind == "pair" || d.rejected > 0 || d.max_skew_ms > 0.0) {
    ImGui::Text("skew %.2f ms (max %.2f)  %lld rejected", d.skew_ms, d.max_skew_ms, static_cast<long long>(d.rejected));
  }
  if (d.reconnects > 0) {
    ImGui::SameLine();
    ImGui::Text(" %lld reconnects", static_cast<long long>(d.reconnects));
  }
  if (!d.last_error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, kBad);
    ImGui::TextWrapped("last error: %s", d.last_error.c_str());
    ImGui::PopStyleColor();
  }
  if (d.angles || d.targets) {
    if (ImGui::BeginTable("joints", 3, ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV)) {
      ImGui::TableSetupColumn("joint");
      ImGui::TableSetupColumn("angle (deg)");
      ImGui::TableSetupColumn("target (deg)");
      ImGui::TableHeadersRow();
      const char* names[4] = {"head 1 pan", "head 1 tilt", "head 2 pan", "head 2 tilt"};
      auto joint = [](const HeadAngles& a, int i) {
        const JointAngles& j = i < 2 ? a.head1 : a.head2;
        return (i % 2 == 0 ? j.pan_rad : j.tilt_rad) * kRadToDeg;
      };
      for (int i = 0; i < 4; ++i) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(names[i]);
        ImGui::TableNextColumn();
        if (d.angles) ImGui::Text("%8.2f", joint(*d.angles, i)); else ImGui::TextDisabled("-");
        ImGui::TableNextColumn();
        if (d.targets) ImGui::Text("%8.2f", joint(*d.targets, i)); else ImGui::TextDisabled("-");
      }
      ImGui::EndTable();
    }
    if (d.encoder_gap_ms != 0.0) ImGui::TextDisabled("encoder gap %.1f ms", d.encoder_gap_ms);
  }
  for (const std::string& f : d.faults) ImGui::TextColored(kWarn, "fault: %s", f.c_str());
  if (!d.details.empty()) {
    std::string line;
    for (const auto& [k, v] : d.details) line += (line.empty() ? "" : "   ") + k + " " + v;
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
    ImGui::TextWrapped("%s", line.c_str());
    ImGui::PopStyleColor();
  }
  // Controls: sent when a slider is let go, not on every frame of a drag.
  if (d.kind == "camera") {
    // The sliders start at what the camera reports in its details, if it does.
    auto reported = [&d](const char* key, float fallback) {
      for (const auto& [k, v] : d.details) {
        if (k != key) continue;
        char* end = nullptr;
        const float x = std::strtof(v.c_str(), &end);
        if (end != v.c_str() && std::isfinite(x)) return x;
      }
      return fallback;
    };
    float& exposure = exposure_.try_emplace(d.name, reported("exposure", 100.0f)).first->second;
    float& gain = gain_.try_emplace(d.name, reported("gain", 0.0f)).first->second;
    const float w = std::max(60.0f, (ImGui::GetContentRegionAvail().x - 130.0f) / 2.0f);
    ImGui::SetNextItemWidth(w);
    ImGui::SliderFloat("exposure", &exposure, 1.0f, 5000.0f, "%.0f", ImGuiSliderFlags_Logarithmic);
    if (ImGui::IsItemDeactivatedAfterEdit()) cmd->control = DeviceControl{d.name, "exposure", exposure};
    ImGui::SameLine();
    ImGui::SetNextItemWidth(w);
    ImGui::SliderFloat("gain", &gain, 0.0f, 255.0f, "%.0f");
    if (ImGui::IsItemDeactivatedAfterEdit()) cmd->control = DeviceControl{d.name, "gain", gain};
  } else if (d.kind == "pantilt") {
    if (ImGui::Button("torque on")) cmd->control = DeviceControl{d.name, "torque", 1.0};
    ImGui::SameLine();
    if (ImGui::Button("torque off")) cmd->control = DeviceControl{d.name, "torque", 0.0};
  }
  ImGui::PopID();
}

}  // namespace qs::ui
