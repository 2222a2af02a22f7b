#include "ui/calibration_wizard.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace qs::ui {
namespace {

using Clock = std::chrono::steady_clock;

const ImVec4 kGood(0.45f, 0.95f, 0.45f, 1.0f);
const ImVec4 kBad(1.0f, 0.38f, 0.3f, 1.0f);
const ImVec4 kInfo(0.7f, 0.85f, 1.0f, 1.0f);

// A live pair is detected at most this often: the detection shares the CPU with the pipeline.
constexpr double kLiveDetectPeriodS = 0.2;
constexpr int kLiveDetectWidthPx = 480;
constexpr float kCoverageCellPx = 22.0f;

}  // namespace

void CalibrationWizard::Open() {
  open_ = true;
  folder_mode_ = false;
  auto_run_ = auto_calibrate_ = false;
  current_.reset();
  previous_.reset();
}

void CalibrationWizard::OpenFolder(const std::string& dir, bool auto_run) {
  open_ = true;
  folder_mode_ = true;
  folder_field_ = dir;
  folder_.clear();
  folder_index_ = 0;
  current_.reset();
  previous_.reset();
  auto_run_ = auto_calibrate_ = false;
  try {
    folder_ = ListPairFolder(dir);
    folder_pending_ = true;
    message_ = std::to_string(folder_.size()) + " pairs in " + dir;
    message_is_error_ = false;
    if (auto_run) {
      session_.ClearCaptures();
      auto_run_ = auto_calibrate_ = true;
    }
  } catch (const std::invalid_argument& e) {
    message_ = e.what();
    message_is_error_ = true;
  }
}

void CalibrationWizard::SetBoard(const BoardSpec& board) {
  session_.SetBoard(board);
  board_cols_ = board.inner_corners.width;
  board_rows_ = board.inner_corners.height;
  square_mm_ = static_cast<float>(board.square_m * 1000.0);
}

void CalibrationWizard::Capture(const PairView& view, const char* how) {
  const std::string why = session_.Capture(view);
  if (why.empty()) {
    message_ = std::string("captured ") + view.label + how;
    message_is_error_ = false;
  } else {
    message_ = view.label + ": " + why;
    message_is_error_ = true;
  }
}

void CalibrationWizard::BeginCalibration() {
  const std::string why = session_.StartCalibration();
  if (why.empty()) {
    calibrate_started_ = Clock::now();
  } else {
    message_ = why;
    message_is_error_ = true;
  }
}

void CalibrationWizard::SubmitFolderPair() {
  while (folder_pending_ && folder_index_ < static_cast<int>(folder_.size())) {
    try {
      PairView v = LoadFolderPair(folder_[static_cast<std::size_t>(folder_index_)]);
      detector_.Submit(v.left, v.right, v.label, session_.board().inner_corners, 0);
      folder_pending_ = false;
    } catch (const std::invalid_argument& e) {
      message_ = e.what();
      message_is_error_ = true;
      if (!auto_run_) {
        folder_pending_ = false;
        return;
      }
      ++folder_index_;  // an automatic run goes on with the next pair
    }
  }
  if (folder_pending_ && auto_run_) {  // ran past the end reading bad files
    folder_pending_ = false;
    auto_run_ = false;
  }
}

void CalibrationWizard::OnDetection(PairView view) {
  previous_ = std::move(current_);
  current_ = std::move(view);
  if (folder_mode_ && auto_run_) {
    Capture(*current_, " (capture all)");
    if (folder_index_ + 1 < static_cast<int>(folder_.size())) {
      ++folder_index_;
      folder_pending_ = true;
    } else {
      auto_run_ = false;
    }
  } else if (!folder_mode_ && auto_capture_ &&
             ShouldAutoCapture(*current_, previous_ ? &*previous_ : nullptr, session_.last_capture())) {
    Capture(*current_, " (auto)");
  }
}

void CalibrationWizard::Update(const PipelineSnapshot* snapshot) {
  if (std::optional<PairView> v = detector_.Poll()) OnDetection(std::move(*v));
  if (folder_mode_) {
    if (folder_pending_ && !detector_.busy()) SubmitFolderPair();
  } else if (snapshot && !snapshot->left.empty() && !snapshot->right.empty() &&
             snapshot->frame_index != last_frame_submitted_ && !detector_.busy() &&
             std::chrono::duration<double>(Clock::now() - last_submit_).count() >= kLiveDetectPeriodS) {
    // Copies: the detection and a capture outlive the snapshot.
    detector_.Submit(snapshot->left.clone(), snapshot->right.clone(), "frame " + std::to_string(snapshot->frame_index),
                     session_.board().inner_corners, kLiveDetectWidthPx);
    last_frame_submitted_ = snapshot->frame_index;
    last_submit_ = Clock::now();
  }
  // The automatic run calibrates once every pair was looked at.
  if (auto_calibrate_ && !auto_run_ && !detector_.busy()) {
    auto_calibrate_ = false;
    BeginCalibration();
  }
  if (session_.Poll()) {
    if (session_.error().empty()) {
      const StereoCalibrationResult& r = *session_.result();
      char line[160];
      std::snprintf(line, sizeof line, "calibrated from %d pairs: RMS %.3f px, epipolar error %.3f px", r.pairs_used,
                    r.rms_reprojection_error_px, r.epipolar_error_mean_px);
      message_ = line;
      message_is_error_ = false;
      rectified_dirty_ = true;
      select_result_tab_ = true;
    } else {
      message_ = "calibration failed: " + session_.error();
      message_is_error_ = true;
    }
  }
  if (current_ && current_->sequence != uploaded_sequence_) {
    left_texture_.Upload(current_->left);
    right_texture_.Upload(current_->right);
    uploaded_sequence_ = current_->sequence;
  }
  if (rectified_dirty_ && session_.result()) {
    rectified_dirty_ = false;
    const std::vector<PairView>& caps = session_.captures();
    const PairView* v = !caps.empty() ? &caps[static_cast<std::size_t>(std::clamp(rectified_index_, 0, static_cast<int>(caps.size()) - 1))]
                        : current_ ? &*current_ : nullptr;
    if (v) {
      try {
        rectified_texture_.Upload(session_.RectifiedSideBySide(v->left, v->right, 32));
      } catch (const std::exception& e) {
        message_ = std::string("rectified view: ") + e.what();
        message_is_error_ = true;
      }
    }
  }
}

void CalibrationWizard::Draw(const PipelineSnapshot* snapshot) {
  focused_ = false;
  if (!open_) return;
  Update(snapshot);
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  ImGui::SetNextWindowPos(ImVec2(display.x * 0.5f, display.y * 0.5f), ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSize(ImVec2(std::min(1240.0f, display.x - 20.0f), std::min(770.0f, display.y - 20.0f)), ImGuiCond_Appearing);
  ImGui::SetNextWindowBgAlpha(1.0f);  // the tiles' background is transparent (the clear colour)
  if (!ImGui::Begin("Calibration wizard", &open_, ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings)) {
    ImGui::End();
    return;
  }
  focused_ = ImGui::IsWindowFocused(ImGuiFocusedFlags_RootAndChildWindows);
  const bool keys = focused_ && !ImGui::GetIO().WantTextInput;
  DrawHeader();
  if (ImGui::BeginTabBar("##wizard")) {
    if (ImGui::BeginTabItem("Capture")) {
      DrawCaptureTab(keys);
      ImGui::EndTabItem();
    }
    const ImGuiTabItemFlags result_flags = select_result_tab_ ? ImGuiTabItemFlags_SetSelected : 0;
    select_result_tab_ = false;
    if (ImGui::BeginTabItem("Result", nullptr, result_flags)) {
      DrawResultTab();
      ImGui::EndTabItem();
    }
    ImGui::EndTabBar();
  }
  ImGui::End();
}

void CalibrationWizard::DrawHeader() {
  // Board.
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted("board");
  ImGui::SameLine();
  int cols = board_cols_, rows = board_rows_;
  float square = square_mm_;
  ImGui::SetNextItemWidth(80);
  bool changed = ImGui::InputInt("x##cols", &cols);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(80);
  changed |= ImGui::InputInt("inner corners##rows", &rows);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(70);
  changed |= ImGui::InputFloat("mm squares", &square, 0, 0, "%.2f");
  if (changed) {
    try {
      const bool new_corners = cols != board_cols_ || rows != board_rows_;
      const bool had = !session_.captures().empty();
      session_.SetBoard({cv::Size(cols, rows), static_cast<double>(square) / 1000.0});
      if (new_corners && had) {
        message_ = "new board size: the captured pairs were dropped";
        message_is_error_ = false;
      }
      if (new_corners) current_.reset(), previous_.reset();
    } catch (const std::invalid_argument& e) {
      message_ = e.what();
      message_is_error_ = true;
    }
    const BoardSpec& b = session_.board();
    board_cols_ = b.inner_corners.width;
    board_rows_ = b.inner_corners.height;
    square_mm_ = static_cast<float>(b.square_m * 1000.0);
    if (folder_mode_ && !folder_.empty()) folder_pending_ = true;  // detect the shown pair again
  }
  // Pairs.
  ImGui::SameLine(0, 30);
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted("pairs");
  ImGui::SameLine();
  int mode = folder_mode_ ? 1 : 0;
  if (ImGui::RadioButton("live", &mode, 0) && folder_mode_) Open();
  ImGui::SameLine();
  ImGui::RadioButton("folder", &mode, 1);
  if (mode == 1) {
    ImGui::SameLine();
    ImGui::SetNextItemWidth(std::max(120.0f, ImGui::GetContentRegionAvail().x - 60.0f));
    const bool enter = ImGui::InputTextWithHint("##folder", "folder of leftNN/rightNN images", &folder_field_,
                                                ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    if (ImGui::Button("Load") || enter || (!folder_mode_ && !folder_field_.empty())) {
      OpenFolder(folder_field_, false);
    } else if (!folder_mode_) {  // just switched, nothing to load yet
      folder_mode_ = true;
      folder_.clear();
      current_.reset();
      previous_.reset();
      message_ = "enter a folder of leftNN/rightNN pairs and press Load";
      message_is_error_ = false;
    }
  }
  if (!message_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, message_is_error_ ? kBad : kInfo);
    ImGui::TextWrapped("%s", message_.c_str());
    ImGui::PopStyleColor();
  } else {
    ImGui::TextDisabled(folder_mode_ ? "Capture all, or step with < > and Capture" : "hold the board still in both views; Space captures");
  }
}

void CalibrationWizard::DrawPairImage(const PairView& view, bool left, const Texture& texture, float width, float height) {
  const cv::Size size = view.size();
  if (texture.empty() || size.width <= 0 || width < 8 || height < 8) {
    ImGui::Dummy(ImVec2(width, height));
    return;
  }
  const float scale = std::min(width / static_cast<float>(size.width), height / static_cast<float>(size.height));
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const ImVec2 extent(static_cast<float>(size.width) * scale, static_cast<float>(size.height) * scale);
  ImGui::Image(texture.imgui_id(), extent);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(p0, ImVec2(p0.x + extent.x, p0.y + extent.y), true);
  const BoardView& board = left ? view.board_left : view.board_right;
  const ImU32 colour = view.found_both() ? IM_COL32(60, 235, 90, 255) : IM_COL32(255, 170, 40, 255);
  auto at = [&](const cv::Point2f& p) { return ImVec2(p0.x + (p.x + 0.5f) * scale, p0.y + (p.y + 0.5f) * scale); };
  if (board.found) {
    const int cols = std::max(session_.board().inner_corners.width, 1);
    for (std::size_t i = 0; i + 1 < board.corners_px.size(); ++i) {
      dl->AddLine(at(board.corners_px[i]), at(board.corners_px[i + 1]),
                  (i + 1) % static_cast<std::size_t>(cols) == 0 ? IM_COL32(255, 255, 255, 90) : colour, 1.5f);
    }
    for (const cv::Point2f& p : board.corners_px) dl->AddCircle(at(p), 3.0f, colour, 8, 1.5f);
    // The first corner marks the board's origin (the order the calibration uses).
    dl->AddCircleFilled(at(board.corners_px.front()), 4.5f, IM_COL32(255, 60, 60, 255));
  }
  char label[96];
  std::snprintf(label, sizeof label, "%s  %s", left ? "left" : "right", board.found ? "board found" : "no board");
  dl->AddRectFilled(p0, ImVec2(p0.x + extent.x, p0.y + 18), IM_COL32(0, 0, 0, 150));
  dl->AddText(ImVec2(p0.x + 4, p0.y + 2), board.found ? colour : IM_COL32(255, 255, 255, 255), label);
  dl->PopClipRect();
}

void CalibrationWizard::DrawCoverage(const CoverageMap& map, float width) {
  const float cell = std::floor(std::min(width / static_cast<float>(map.cols()), kCoverageCellPx));
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) {
      const ImVec2 a(p0.x + static_cast<float>(c) * cell, p0.y + static_cast<float>(r) * cell);
      const ImVec2 b(a.x + cell - 1, a.y + cell - 1);
      const int n = map.count(c, r);
      if (n > 0) {
        const float k = std::min(1.0f, 0.35f + static_cast<float>(n) / 30.0f);
        dl->AddRectFilled(a, b, ImGui::GetColorU32(ImVec4(0.25f * k, 0.85f * k, 0.35f * k, 1.0f)));
      } else {
        dl->AddRect(a, b, IM_COL32(150, 70, 60, 200));
      }
    }
  }
  ImGui::Dummy(ImVec2(cell * static_cast<float>(map.cols()), cell * static_cast<float>(map.rows())));
  ImGui::SameLine();
  ImGui::BeginGroup();
  ImGui::TextDisabled("coverage");
  ImGui::Text("%d of %d cells", map.filled_cells(), map.cols() * map.rows());
  ImGui::EndGroup();
}

void CalibrationWizard::DrawCaptureTab(bool keys) {
  const float side_w = 300.0f;
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float image_w = std::max(100.0f, (avail.x - side_w - 2 * ImGui::GetStyle().ItemSpacing.x) / 2.0f);
  const float coverage_h = static_cast<float>(session_.coverage_left().rows()) * kCoverageCellPx + 8.0f;
  const float image_h = std::min(image_w * 0.75f, std::max(60.0f, avail.y - coverage_h - 30.0f));

  ImGui::BeginGroup();
  if (current_) {
    DrawPairImage(*current_, true, left_texture_, image_w, image_h);
    ImGui::SameLine();
    DrawPairImage(*current_, false, right_texture_, image_w, image_h);
    ImGui::TextDisabled("%s", current_->label.c_str());
  } else {
    ImGui::Dummy(ImVec2(2 * image_w, image_h * 0.5f));
    ImGui::TextDisabled(folder_mode_ ? (folder_.empty() ? "no folder loaded" : "detecting...") : "waiting for a pair from the source...");
  }
  ImGui::BeginGroup();
  DrawCoverage(session_.coverage_left(), image_w * 0.6f);
  ImGui::EndGroup();
  ImGui::SameLine(image_w + ImGui::GetStyle().ItemSpacing.x);
  ImGui::BeginGroup();
  DrawCoverage(session_.coverage_right(), image_w * 0.6f);
  ImGui::EndGroup();
  ImGui::EndGroup();

  ImGui::SameLine();
  ImGui::BeginGroup();
  const bool can_capture = current_ && current_->found_both() && !auto_run_;
  ImGui::BeginDisabled(!can_capture);
  if (ImGui::Button("Capture (Space)", ImVec2(140, 0)) || (can_capture && keys && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false)))
    Capture(*current_, "");
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (folder_mode_) {
    ImGui::BeginDisabled(folder_.empty() || auto_run_ || session_.calibrating());
    if (ImGui::Button("Capture all")) {
      session_.ClearCaptures();
      folder_index_ = 0;
      folder_pending_ = true;
      auto_run_ = true;
    }
    ImGui::EndDisabled();
    ImGui::BeginDisabled(folder_.empty() || auto_run_);
    if (ImGui::ArrowButton("##prev", ImGuiDir_Left) && folder_index_ > 0) --folder_index_, folder_pending_ = true;
    ImGui::SameLine();
    if (ImGui::ArrowButton("##next", ImGuiDir_Right) && folder_index_ + 1 < static_cast<int>(folder_.size()))
      ++folder_index_, folder_pending_ = true;
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::Text("pair %d of %zu", folder_.empty() ? 0 : folder_index_ + 1, folder_.size());
  } else {
    ImGui::Checkbox("auto", &auto_capture_);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("capture when the board is still in both views and has moved since the last capture");
  }

  ImGui::Text("captured pairs: %zu", session_.captures().size());
  const float list_h = std::max(60.0f, ImGui::GetContentRegionAvail().y - 70.0f);
  ImGui::BeginChild("##captures", ImVec2(side_w, list_h), true);
  std::optional<std::size_t> remove;
  const std::vector<PairView>& caps = session_.captures();
  for (std::size_t i = 0; i < caps.size(); ++i) {
    ImGui::PushID(static_cast<int>(i));
    if (ImGui::SmallButton("x")) remove = i;
    ImGui::SameLine();
    ImGui::Text("%2zu  %s", i + 1, caps[i].label.c_str());
    ImGui::PopID();
  }
  if (caps.empty()) ImGui::TextDisabled("none yet");
  ImGui::EndChild();
  if (remove) session_.Remove(*remove);

  if (session_.calibrating()) {
    const double t = std::chrono::duration<double>(Clock::now() - calibrate_started_).count();
    const char* spin = "|/-\\";
    ImGui::TextColored(kInfo, "%c calibrating... %.1f s", spin[static_cast<int>(t * 8.0) % 4], t);
  } else {
    ImGui::BeginDisabled(caps.size() < 3 || auto_run_);
    if (ImGui::Button("Calibrate", ImVec2(140, 0))) {
      BeginCalibration();
    }
    ImGui::EndDisabled();
    if (caps.size() < 3) {
      ImGui::SameLine();
      ImGui::TextDisabled("needs 3 pairs");
    }
  }
  ImGui::EndGroup();
}

void CalibrationWizard::DrawResultTab() {
  const std::optional<StereoCalibrationResult>& result = session_.result();
  if (!result) {
    ImGui::TextDisabled(session_.calibrating() ? "calibrating..." : "no calibration yet: capture pairs and press Calibrate");
    return;
  }
  const StereoCalibrationResult& r = *result;
  const StereoCalibration& c = r.calibration;
  const auto ok = [](double px) { return px < 1.0 ? kGood : kBad; };
  auto cell = [](const char* name) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::TextUnformatted(name);
    ImGui::TableNextColumn();
  };
  // The residuals, the rig, then saving; the rectified pair over the whole width below.
  const ImGuiTableFlags flags = ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_RowBg;
  if (ImGui::BeginTable("##residuals", 2, flags, ImVec2(330, 0))) {
    cell("RMS stereo");
    ImGui::TextColored(ok(r.rms_reprojection_error_px), "%.3f px", r.rms_reprojection_error_px);
    cell("RMS left alone");
    ImGui::TextColored(ok(r.left_rms_px), "%.3f px", r.left_rms_px);
    cell("RMS right alone");
    ImGui::TextColored(ok(r.right_rms_px), "%.3f px", r.right_rms_px);
    cell("epipolar error");
    ImGui::TextColored(ok(r.epipolar_error_mean_px), "%.3f px mean, %.3f max", r.epipolar_error_mean_px, r.epipolar_error_max_px);
    ImGui::EndTable();
  }
  ImGui::SameLine(0, 24);
  if (ImGui::BeginTable("##rig", 2, flags, ImVec2(330, 0))) {
    cell("baseline");
    ImGui::Text("%.4f m", c.baseline_m());
    cell("fx left, right");
    ImGui::Text("%.1f, %.1f px", c.left.fx_px, c.right.fx_px);
    cell("image size");
    ImGui::Text("%dx%d px", c.left.width_px, c.left.height_px);
    cell("pairs used");
    ImGui::Text("%d of %zu", r.pairs_used, r.pair_used.size());
    ImGui::EndTable();
  }
  ImGui::SameLine(0, 24);
  ImGui::BeginGroup();
  ImGui::SetNextItemWidth(std::max(120.0f, ImGui::GetContentRegionAvail().x - 60.0f));
  ImGui::InputText("##save", &save_path_);
  ImGui::SameLine();
  if (ImGui::Button("Save")) {
    try {
      session_.Save(save_path_);
      message_ = "saved " + save_path_ + " (OpenCV format: use it as calib=" + save_path_ + ")";
      message_is_error_ = false;
    } catch (const std::exception& e) {
      message_ = std::string("save: ") + e.what();
      message_is_error_ = true;
    }
  }
  const int n = static_cast<int>(session_.captures().size());
  if (n > 0) {
    ImGui::SetNextItemWidth(std::max(120.0f, ImGui::GetContentRegionAvail().x - 100.0f));
    int shown = std::clamp(rectified_index_, 0, n - 1) + 1;
    if (ImGui::SliderInt("pair shown", &shown, 1, n)) {
      rectified_index_ = shown - 1;
      rectified_dirty_ = true;
    }
  }
  for (std::size_t i = 0; i < r.pair_used.size() && i < session_.result_labels().size(); ++i) {
    if (!r.pair_used[i]) ImGui::TextColored(kBad, "not used: %s (no board at full size)", session_.result_labels()[i].c_str());
  }
  ImGui::EndGroup();
  ImGui::TextDisabled("rectified pair, a line every 32 px: a point and its match lie on one line");
  if (!rectified_texture_.empty()) {
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    const float scale = std::min(avail.x / static_cast<float>(rectified_texture_.width()),
                                 (avail.y - 4.0f) / static_cast<float>(rectified_texture_.height()));
    if (scale > 0.0f)
      ImGui::Image(rectified_texture_.imgui_id(), ImVec2(static_cast<float>(rectified_texture_.width()) * scale,
                                                         static_cast<float>(rectified_texture_.height()) * scale));
  }
}

}  // namespace qs::ui
