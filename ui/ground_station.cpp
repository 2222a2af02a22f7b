#include "ui/ground_station.h"

#include <GLFW/glfw3.h>
#include <GL/gl.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "ui/config_panel.h"
#include "ui/frame_stats.h"

namespace qs::ui {
namespace {

std::string g_glfw_error;  // last GLFW error text, for the one-line failure message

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

// Tiled layout without the docking branch: panels are placed by fractions of the display.
void PlaceWindow(float x, float y, float w, float h) {
  const ImVec2 size = ImGui::GetIO().DisplaySize;
  ImGui::SetNextWindowPos(ImVec2(x * size.x, y * size.y), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(w * size.x, h * size.y), ImGuiCond_Always);
}

constexpr ImGuiWindowFlags kTileFlags =
    ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse;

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
  // Offscreen runs (--frames) should not wait for vertical sync.
  glfwSwapInterval(options.frames > 0 ? 0 : 1);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // the layout is tiled by code, nothing to remember
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 150");

  ConfigPanel config_panel(options.config, options.config_path);
  FrameStats stats;
  int exit_code = 0;
  auto last = std::chrono::steady_clock::now();

  for (int frame = 1; !glfwWindowShouldClose(window); ++frame) {
    glfwPollEvents();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();

    PlaceWindow(0.0f, 0.0f, 0.66f, 0.7f);
    ImGui::Begin("Camera pair", nullptr, kTileFlags);
    ImGui::TextWrapped(
        "No frame source is wired to the window yet. The core renders the simulated pairs, tracks the "
        "landmark and estimates the stereo height headless: try quadsight-cli render, track and shift. "
        "The effective configuration is on the right; edits apply to a copy.");
    ImGui::End();

    PlaceWindow(0.0f, 0.7f, 0.66f, 0.3f);
    ImGui::Begin("Status", nullptr, kTileFlags);
    ImGui::Text("quadsight %s", QS_VERSION);
    ImGui::Text("source: none");
    ImGui::Text("frame %d, %.2f ms (median %.2f ms, p95 %.2f ms)", frame, stats.last_ms(),
                stats.median_ms(), stats.p95_ms());
    const Config& cfg = config_panel.applied();
    ImGui::Text("camera %dx%d, %.1f deg; stereo baseline %.3f m; vergence D %.3f m", cfg.camera.width_px,
                cfg.camera.height_px, cfg.camera.fov_x_deg, cfg.stereo.baseline_m, cfg.vergence.separation_m);
    ImGui::End();

    PlaceWindow(0.66f, 0.0f, 0.34f, 1.0f);
    ImGui::Begin("Configuration", nullptr, kTileFlags);
    config_panel.Draw();
    ImGui::End();

    ImGui::Render();
    int fb_w = 0, fb_h = 0;
    glfwGetFramebufferSize(window, &fb_w, &fb_h);
    glViewport(0, 0, fb_w, fb_h);
    glClearColor(0.08f, 0.09f, 0.10f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());

    const bool last_frame = options.frames > 0 && frame >= options.frames;
    if (last_frame && !options.screenshot_path.empty()) {
      std::string error;
      if (!WriteScreenshot(window, options.screenshot_path, &error)) {
        std::fprintf(stderr, "quadsight: %s\n", error.c_str());
        exit_code = 2;
      }
    }
    glfwSwapBuffers(window);
    const auto now = std::chrono::steady_clock::now();
    stats.Add(std::chrono::duration<double, std::milli>(now - last).count());
    last = now;
    if (last_frame) break;
  }

  if (options.stats) {
    std::printf("frames %zu, frame time median %.2f ms, p95 %.2f ms\n", stats.count(),
                stats.median_ms(), stats.p95_ms());
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}

}  // namespace qs::ui
