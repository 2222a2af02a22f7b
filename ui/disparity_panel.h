// DisparityPanel (panel c): the dense disparity map of the stereo pair in the Turbo colour map
// (shaders/disparity_colormap.frag), the method selector (poc, bm, sgbm) and rate, a colour bar
// labelled in pixels and in metres of depth (Z = fx b / d), the landmark's disparity marked on
// the bar, and the POC function of the landmark window (the peak surface) as a small image with
// its profile through the peak. Reads a const snapshot; emits new PipelineOptions when edited.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.h"
#include "ui/gl_util.h"

namespace qs::ui {

class DisparityPanel {
 public:
  DisparityPanel(const PipelineOptions& options, const std::string& shader_dir);

  // Renders the colour-mapped images (GL, before ImGui renders) when the snapshot brought a new
  // map or POC surface, and draws the panel. Returns the options to apply when the operator changed them.
  std::optional<PipelineOptions> Draw(const PipelineSnapshot* snapshot);

  const std::string& shader_error() const { return shader_error_; }

 private:
  void Colorize(const Texture& input, float lo, float hi, RenderTarget* target, int w, int h);

  PipelineOptions options_;
  bool auto_range_ = true;
  float range_lo_px_ = 0, range_hi_px_ = 64;
  std::int64_t shown_map_frame_ = -1;
  const void* shown_surface_ = nullptr;
  ShaderPass colormap_;
  std::string shader_error_;
  Texture map_, surface_, ramp_;
  RenderTarget map_rgb_, surface_rgb_, ramp_rgb_;
  std::vector<float> profile_;
  float surface_lo_ = 0, surface_hi_ = 1;
};

}  // namespace qs::ui
