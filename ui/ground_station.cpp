#include "ui/ground_station.h"

// GLEW (VTK's header) before GLFW, which is built with GLFW_INCLUDE_NONE.
#include <vtk_glew.h>

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <vector>

#include "core/pipeline/station_runner.h"
#include "core/record/recorder.h"
#include "core/record/replay_source.h"
#include "core/sim/realism.h"
#include "core/sim/sim_sources.h"
#include "ui/calibration_wizard.h"
#include "ui/camera_panel.h"
#include "ui/config_panel.h"
#include "ui/devices_panel.h"
#include "ui/disparity_panel.h"
#include "ui/frame_stats.h"
#include "ui/gl_util.h"
#include "ui/height_plot.h"
#include "ui/hsv_panel.h"
#include "ui/scene_view.h"
#include "ui/session_panel.h"
#include "ui/status_panel.h"
#include "ui/timeline.h"

namespace qs::ui {
namespace {

// The last GLFW error text, for the one-line failure message. GLFW's error callback takes no
// user pointer, so this one piece of process state is a file-local.
std::string g_glfw_error;

void OnGlfwError(int code, const char* description) {
  g_glfw_error = std::string(description) + " (GLFW error " + std::to_string(code) + ")";
}

bool HaveDisplay() {
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  return (x11 && *x11) || (wayland && *wayland);
}

// Reads the back buffer and writes it as PNG (OpenGL's rows run bottom to top).
bool WriteScreenshot(GLFWwindow* window, const std::string& path, std::string* error) {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window, &w, &h);
  cv::Mat bgr(h, w, CV_8UC3);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_BGR, GL_UNSIGNED_BYTE, bgr.data);
  cv::flip(bgr, bgr, 0);
  try {
    if (cv::imwrite(path, bgr)) return true;
    *error = "cannot write " + path;
  } catch (const cv::Exception& e) {
    *error = "cannot write " + path + ": " + e.what();
  }
  return false;
}

// Tiled, resizable layout without the docking branch: three columns, each split into rows, all
// as fractions of the display. Each tile is an ImGui window placed on its cell every frame; when
// the operator drags a tile's edge, End() moves the shared split, and the neighbours follow.
class TileLayout {
 public:
  TileLayout() {
    rows_[0] = {0.0f, 0.40f, 0.69f, 1.0f};  // camera pair, HSV, plots
    rows_[1] = {0.0f, 0.52f, 1.0f};         // 3D view, disparity
    rows_[2] = {0.0f, 0.56f, 1.0f};         // status, configuration
  }

  bool Begin(const char* name, int col, int row, ImGuiWindowFlags extra = 0) {
    const ImVec2 d = ImGui::GetIO().DisplaySize;
    set_pos_ = ImVec2(x_[col] * d.x, rows_[col][row] * d.y);
    set_size_ = ImVec2((x_[col + 1] - x_[col]) * d.x, (rows_[col][row + 1] - rows_[col][row]) * d.y);
    ImGui::SetNextWindowPos(set_pos_, ImGuiCond_Always);
    ImGui::SetNextWindowSize(set_size_, ImGuiCond_Always);
    // The tiles stay behind the floating windows (Devices, Calibration wizard) when clicked.
    return ImGui::Begin(name, nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings |
                                           ImGuiWindowFlags_NoBringToFrontOnFocus | extra);
  }

  void End(int col, int row) {
    const ImVec2 d = ImGui::GetIO().DisplaySize;
    const ImVec2 pos = ImGui::GetWindowPos(), size = ImGui::GetWindowSize();
    auto moved = [](float a, float b) { return std::abs(a - b) > 0.5f; };
    if (moved(pos.x, set_pos_.x)) Move(&x_[col], pos.x / d.x, x_[col - 1 < 0 ? 0 : col - 1], x_[col + 1], col > 0, d.x);
    if (moved(pos.x + size.x, set_pos_.x + set_size_.x)) Move(&x_[col + 1], (pos.x + size.x) / d.x, x_[col], x_[std::min(col + 2, 3)], col + 1 < 3, d.x);
    std::vector<float>& r = rows_[col];
    const int last = static_cast<int>(r.size()) - 1;
    if (moved(pos.y, set_pos_.y)) Move(&r[row], pos.y / d.y, r[std::max(row - 1, 0)], r[row + 1], row > 0, d.y);
    if (moved(pos.y + size.y, set_pos_.y + set_size_.y)) Move(&r[row + 1], (pos.y + size.y) / d.y, r[row], r[std::min(row + 2, last)], row + 1 < last, d.y);
    ImGui::End();
  }

 private:
  // Moves an inner split to v, keeping 80 px to its neighbours lo and hi; outer edges stay.
  static void Move(float* split, float v, float lo, float hi, bool inner, float extent) {
    if (!inner) return;
    const float margin = 80.0f / std::max(extent, 1.0f);
    *split = std::clamp(v, lo + margin, hi - margin);
  }

  float x_[4] = {0.0f, 0.45f, 0.78f, 1.0f};
  std::vector<float> rows_[3];
  ImVec2 set_pos_, set_size_;
};

}  // namespace

int RunGroundStation(const GroundStationOptions& options) {
  if (!HaveDisplay()) {
    std::fprintf(stderr,
                 "quadsight: no display (DISPLAY is not set); run it under X or xvfb-run, or use "
                 "quadsight-cli for headless work\n");
    return 2;
  }
  glfwSetErrorCallback(OnGlfwError);
  if (!glfwInit()) {
    std::fprintf(stderr, "quadsight: cannot open the display: %s; use quadsight-cli for headless work\n",
                 g_glfw_error.c_str());
    return 2;
  }
  // A 3.2 core context that is not forward-compatible, so that wide lines (VTK) still work.
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 2);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(options.width_px, options.height_px, "quadsight ground station",
                                        nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "quadsight: cannot create an OpenGL 3.2 window: %s; use quadsight-cli for headless work\n",
                 g_glfw_error.c_str());
    glfwTerminate();
    return 2;
  }
  glfwMakeContextCurrent(window);
  glewExperimental = GL_TRUE;  // core profile: GLEW must not rely on glGetString(GL_EXTENSIONS)
  if (glewInit() != GLEW_OK) {
    std::fprintf(stderr, "quadsight: cannot load the OpenGL functions (GLEW); use quadsight-cli for headless work\n");
    glfwDestroyWindow(window);
    glfwTerminate();
    return 2;
  }
  while (glGetError() != GL_NO_ERROR) {
  }  // glewInit leaves GL_INVALID_ENUM on core profiles
  // Offscreen runs (--frames) should not wait for vertical sync.
  glfwSwapInterval(options.frames > 0 ? 0 : 1);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // the layout is tiled by code, nothing to remember
  ImGui::StyleColorsDark();
  ImGui::GetStyle().WindowRounding = 0.0f;
  // The tiles cover the window, so their background is the framebuffer clear (a memset for a
  // software rasteriser) rather than a blended full-screen rectangle per tile.
  const ImVec4 window_bg = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];
  ImGui::GetStyle().Colors[ImGuiCol_WindowBg].w = 0.0f;
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 150");

  const std::string shader_dir = ResourceDir("shaders", "hsv_mask.frag");
  const std::string asset_dir = ResourceDir("assets", "meshes/quadrotor.obj");
  std::vector<std::string> notes;
  if (shader_dir.empty()) notes.push_back("shaders/ not found beside the binary or in the source tree (set QUADSIGHT_DATA_DIR)");
  if (asset_dir.empty()) notes.push_back("assets/meshes/quadrotor.obj not found: the 3D view shows a sphere");
  int exit_code = 0;
  {
    Config applied = options.config;
    SourceRegistry sources;
    RegisterSimulatedSources(&sources, asset_dir);
    RegisterReplaySource(&sources);
    if (options.register_sources) options.register_sources(&sources);
    SourceSpec source = SourceSpec::Parse(options.source, options.rig);
    PipelineOptions pipeline_options;
    StationRunner runner(sources, applied, source, pipeline_options);

    ConfigPanel config_panel(applied, options.config_path);
    CameraPanel camera_panel;
    HsvPanel hsv_panel(applied.hsv, options.config_path, shader_dir);
    DisparityPanel disparity_panel(pipeline_options, shader_dir);
    SceneView scene_view(applied, asset_dir + "/meshes/quadrotor.obj");
    HeightPlot height_plot;
    StatusPanel status_panel;
    std::shared_ptr<const PipelineSnapshot> shown;
    SessionPanel session_panel;
    Timeline timeline;
    DevicesPanel devices_panel(options.enumerate_devices);
    if (std::optional<DeviceChoices> c = ChoicesFromSpec(source)) devices_panel.SetChoices(*c);
    bool show_devices = options.devices_panel;
    CalibrationWizard wizard;
    wizard.SetBoard(options.calibration_board);
    if (!options.calibration_wizard_dir.empty()) wizard.OpenFolder(options.calibration_wizard_dir, options.calibration_auto);
    std::shared_ptr<Recorder> recorder;  // the current or last recording (the runner's tap while open)
    bool record_pending = !options.record_path.empty(), seek_pending = options.seek_s.has_value();
    bool showing_recorded = false;
    std::int64_t history_epoch = -1;
    // A recording follows the source that runs now; a file that cannot be created is a message.
    auto start_recording = [&](const std::string& path, const RunnerStatus& st) {
      try {
        SessionInfo info;
        info.source = st.source_name;
        info.rig = shown ? shown->rig : source.rig;
        auto r = std::make_shared<Recorder>(path, info, applied);
        runner.SetTap(r);
        recorder = std::move(r);
        session_panel.AddRecent(path);
      } catch (const std::exception& e) {
        session_panel.SetMessage(e.what());
      }
    };
    auto apply_playback = [&](const PlaybackCommand& c) {
      if (c.restart) runner.Restart();
      if (c.paused) runner.SetPaused(*c.paused);
      if (c.step_frames) runner.StepFrames(*c.step_frames);
      if (c.seek_s) runner.Seek(*c.seek_s);
      if (c.speed) runner.SetSpeed(*c.speed);
      if (c.loop) runner.SetLoop(*c.loop);
    };
    TileLayout layout;
    PairTextures textures;
    for (const std::string* e : {&hsv_panel.shader_error(), &disparity_panel.shader_error(), &scene_view.mesh_error()}) {
      if (!e->empty()) notes.push_back(*e);
    }

    FrameStats stats;
    auto last = std::chrono::steady_clock::now();
    for (int frame = 1; !glfwWindowShouldClose(window); ++frame) {
      glfwPollEvents();
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();

      // The newest snapshot and the records since the last frame.
      std::shared_ptr<const PipelineSnapshot> latest = runner.Latest();
      const bool new_frame = latest && latest != shown;
      if (new_frame) {
        shown = latest;
        textures.Update(*shown);
      }
      const RunnerStatus st = runner.status();
      if (st.history_epoch != history_epoch) {
        // A seek or a new source: the plotted history is of another play.
        history_epoch = st.history_epoch;
        height_plot.Clear();
        scene_view.Clear();
      }
      const bool overview_arrived = timeline.Update(st);
      const bool want_recorded = st.playback && timeline.overview();
      if (want_recorded && (overview_arrived || !showing_recorded)) {
        scene_view.SetRecorded(timeline.overview());
        showing_recorded = true;
      } else if (!want_recorded && showing_recorded) {
        scene_view.SetRecorded(nullptr);
        showing_recorded = false;
      }
      if (record_pending && st.running && !st.source_name.empty() && shown) {
        record_pending = false;
        start_recording(options.record_path, st);
      }
      if (seek_pending && st.playback) {
        seek_pending = false;
        runner.Seek(1e-9 * static_cast<double>(st.playback->begin_ns) + *options.seek_s);
      }
      if (!wizard.has_focus()) apply_playback(timeline.Keys(st));  // Space captures in the wizard
      const std::vector<HistorySample> history = runner.TakeHistory();
      height_plot.Add(history);
      scene_view.Add(history);
      const PipelineSnapshot* s = shown.get();
      std::optional<Config> to_apply;

      if (layout.Begin("Camera pair", 0, 0)) {
        // A recorded source: the timeline under the pair.
        if (st.playback) ImGui::BeginChild("##pair", ImVec2(0, -timeline.height()), false, ImGuiWindowFlags_NoScrollbar);
        if (auto click = camera_panel.Draw(s, textures); click && s) hsv_panel.SuggestFrom(*s, *click);
        if (st.playback) {
          ImGui::EndChild();
          apply_playback(timeline.Draw(st));
        }
      }
      layout.End(0, 0);
      if (layout.Begin("HSV thresholds", 0, 1)) {
        if (auto c = hsv_panel.Draw(applied, s, textures, new_frame)) to_apply = c;
      }
      layout.End(0, 1);
      if (layout.Begin("Height plots", 0, 2)) height_plot.Draw();
      layout.End(0, 2);
      // The 3D view takes no mouse input, so io.WantCaptureMouse stays false over it.
      if (layout.Begin("3D view", 1, 0, ImGuiWindowFlags_NoMouseInputs | ImGuiWindowFlags_NoScrollbar)) scene_view.Draw(s);
      layout.End(1, 0);
      if (layout.Begin("Disparity", 1, 1, ImGuiWindowFlags_NoScrollbar)) {
        if (auto o = disparity_panel.Draw(s)) {
          pipeline_options = *o;
          runner.SetOptions(pipeline_options);
        }
      }
      layout.End(1, 1);
      if (layout.Begin("Status", 2, 0)) {
        if (ImGui::Button(show_devices ? "Devices (open)" : "Devices")) show_devices = !show_devices;
        ImGui::SameLine();
        if (ImGui::Button("Calibration wizard")) wizard.Open();
        if (!st.devices.empty()) {
          int lost = 0;
          for (const DeviceStatus& d : st.devices) lost += d.connected ? 0 : 1;
          ImGui::SameLine();
          if (lost > 0) {
            ImGui::TextColored(ImVec4(1.0f, 0.38f, 0.3f, 1.0f), "%d lost", lost);
          } else {
            ImGui::TextColored(ImVec4(0.45f, 0.95f, 0.45f, 1.0f), "%zu connected", st.devices.size());
          }
        }
        if (ImGui::CollapsingHeader("Recording and sessions", ImGuiTreeNodeFlags_DefaultOpen)) {
          const std::optional<RecorderStatus> rec = recorder ? std::optional<RecorderStatus>(recorder->status()) : std::nullopt;
          const SessionCommand sc = session_panel.Draw(st, rec);
          if (sc.record) start_recording(*sc.record, st);
          if (sc.stop) runner.SetTap(nullptr);  // the runner closes the session ("recording stopped")
          if (sc.open) {
            source = SourceSpec::Parse("replay:" + *sc.open, source.rig);
            runner.SetSource(source);
            session_panel.AddRecent(*sc.open);
          }
          ImGui::Separator();
        }
        // The timeline and the keys move the same pause and speed.
        status_panel.paused = st.paused;
        status_panel.speed = static_cast<float>(st.speed);
        // The rig the closed-loop world flies (the kinematic source has no realistic rig); a
        // config change rebuilds the world, so the applied config's is the one flown. A value
        // that does not parse leaves it blank: the world refused it, and the runner says why.
        std::string flown_rig;
        if (source.kind == "sim" && source.argument != "kinematic") {
          try {
            flown_rig = RealismProfile::Parse(applied.simulation.realism).Describe();
          } catch (const std::invalid_argument&) {
          }
        }
        const SourceCommand cmd = status_panel.Draw(s, st, applied.simulation.scenario, source.rig, flown_rig,
                                                    stats.last_ms(), stats.median_ms(), notes);
        if (cmd.scenario) {
          Config c = applied;
          c.simulation.scenario = *cmd.scenario;
          to_apply = c;
        }
        if (cmd.rig) {
          source.rig = *cmd.rig;
          runner.SetSource(source);
        }
        if (cmd.paused) runner.SetPaused(*cmd.paused);
        if (cmd.step) runner.Step();
        if (cmd.restart) runner.Restart();
        if (cmd.speed) runner.SetSpeed(*cmd.speed);
      }
      layout.End(2, 0);
      if (layout.Begin("Configuration", 2, 1)) {
        if (config_panel.Draw()) to_apply = config_panel.applied();
      }
      layout.End(2, 1);

      // The floating windows, over the tiles.
      if (show_devices) {
        const ImVec2 d = ImGui::GetIO().DisplaySize;
        ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_Appearing);
        ImGui::SetNextWindowSize(ImVec2(std::min(600.0f, d.x - 16), std::min(760.0f, d.y - 16)), ImGuiCond_Appearing);
        ImGui::SetNextWindowBgAlpha(1.0f);  // the tiles' own background is transparent
        if (ImGui::Begin("Devices", &show_devices, ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings)) {
          const DevicesCommand dc = devices_panel.Draw(st);
          if (dc.connect) {
            source = *dc.connect;
            runner.SetSource(source);
          }
          if (dc.disconnect) {
            source = SourceSpec::Parse("sim", RigKind::kStereo);
            runner.SetSource(source);
          }
          if (dc.control) runner.SetDeviceControl(dc.control->device, dc.control->control, dc.control->value);
          if (dc.open_wizard) wizard.Open();
        }
        ImGui::End();
      }
      wizard.Draw(s);

      if (to_apply) {
        // Edited copies reach the pipeline only here, and it takes them between frames.
        applied = *to_apply;
        runner.ApplyConfig(applied);
        config_panel.SetApplied(applied);
        scene_view.SetConfig(applied);
      }

      ImGui::Render();
      int fb_w = 0, fb_h = 0;
      glfwGetFramebufferSize(window, &fb_w, &fb_h);
      RenderTarget::BindDefault(fb_w, fb_h);
      glClearColor(window_bg.x, window_bg.y, window_bg.z, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());

      // An automatic calibration run (--calibration-wizard with --frames) finishes before the last frame.
      const bool last_frame = options.frames > 0 && frame >= options.frames && !wizard.working();
      if (last_frame && !options.screenshot_path.empty()) {
        std::string error;
        if (!WriteScreenshot(window, options.screenshot_path, &error)) {
          std::fprintf(stderr, "quadsight: %s\n", error.c_str());
          exit_code = 2;
        }
      }
      glfwSwapBuffers(window);
      if (options.max_fps > 0) {
        std::this_thread::sleep_until(last + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                 std::chrono::duration<double>(1.0 / options.max_fps)));
      }
      const auto now = std::chrono::steady_clock::now();
      stats.Add(std::chrono::duration<double, std::milli>(now - last).count());
      last = now;
      if (last_frame) break;
    }

    if (options.stats) {
      std::printf("frames %zu, frame time median %.2f ms, p95 %.2f ms\n", stats.count(), stats.median_ms(),
                  stats.p95_ms());
      const RunnerStatus r = runner.status();
      std::printf("pipeline: %lld frames, %.1f frames/s at the end, source time %.2f s%s\n",
                  static_cast<long long>(r.frames), r.frames_per_s, r.source_time_s,
                  r.behind_real_time ? " (behind real time)" : "");
    }
    // The panels' GL and VTK resources go here, while the context is still current.
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}

}  // namespace qs::ui
