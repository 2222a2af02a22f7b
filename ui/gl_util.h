// Small OpenGL helpers for the ground station's image panels: a texture that takes a cv::Mat, a
// render target (framebuffer + colour texture), a fragment-shader pass loaded from shaders/, and
// where the app finds its shaders and assets at run time.
//
// Handles are plain unsigned ints (GLuint): no GL header here. Every call needs the app's GL
// context current on the calling thread (the UI thread). Textures hold images top row first, so
// ImGui::Image shows them upright with the default UVs.
//
// Run-time files (ResourceDir): the first of $QUADSIGHT_DATA_DIR/<sub>, <exe dir>/<sub> (the build
// copies shaders/ and assets/ beside the binary), <exe dir>/../share/quadsight/<sub> (install),
// and the source tree's <sub> (QS_SOURCE_DIR, compiled in) that holds `probe`.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "core/pipeline/pipeline.h"

namespace qs::ui {

// Directory of run-time files `sub` ("shaders", "assets") that contains `probe`; "" if none.
std::string ResourceDir(const std::string& sub, const std::string& probe);

class Texture {
 public:
  Texture() = default;
  ~Texture();
  Texture(const Texture&) = delete;
  Texture& operator=(const Texture&) = delete;

  // CV_8UC3 (BGR), CV_8UC1 or CV_32FC1 (sampled NEAREST, for values such as disparities).
  void Upload(const cv::Mat& image);
  unsigned id() const { return id_; }
  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return id_ == 0 || width_ == 0; }
  // For ImGui::Image.
  void* imgui_id() const { return reinterpret_cast<void*>(static_cast<std::uintptr_t>(id_)); }

 private:
  unsigned id_ = 0;
  int width_ = 0, height_ = 0, type_ = -1;
};

class RenderTarget {
 public:
  RenderTarget() = default;
  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  // (Re)allocates when the size changes; with_depth adds a depth buffer (the 3D view).
  void Resize(int width, int height, bool with_depth = false);
  void Bind() const;        // as the draw and read framebuffer, viewport = the target
  static void BindDefault(int width, int height);
  unsigned texture() const { return texture_; }
  int width() const { return width_; }
  int height() const { return height_; }
  void* imgui_id() const { return reinterpret_cast<void*>(static_cast<std::uintptr_t>(texture_)); }

 private:
  unsigned fbo_ = 0, texture_ = 0, depth_ = 0;
  int width_ = 0, height_ = 0;
};

// The current pair's images as textures, uploaded once per new snapshot.
struct PairTextures {
  Texture left, right;
  std::int64_t frame_index = -1;
  void Update(const PipelineSnapshot& snapshot);
};

// A full-target pass of shaders/fullscreen.vert and one fragment shader.
class ShaderPass {
 public:
  ShaderPass() = default;
  ~ShaderPass();
  ShaderPass(const ShaderPass&) = delete;
  ShaderPass& operator=(const ShaderPass&) = delete;

  // Loads <shader_dir>/fullscreen.vert and <shader_dir>/<fragment_file>; false with *error set
  // (file and compiler log) when either cannot be read or built.
  bool Load(const std::string& shader_dir, const std::string& fragment_file, std::string* error);
  bool ready() const { return program_ != 0; }

  // Draws into target with `input` bound to texture unit 0 (the sampler uniform `sampler`).
  // Call SetFloat/SetVec3 between Begin and Draw.
  void Begin(const RenderTarget& target, unsigned input, const char* sampler) const;
  void SetFloat(const char* name, float v) const;
  void SetVec3(const char* name, float x, float y, float z) const;
  void Draw() const;

 private:
  unsigned program_ = 0, vao_ = 0;
};

}  // namespace qs::ui
