// HsvPanel (panel b): the landmark's HSV thresholds. Six sliders (hue wraps through 0 when
// h_lo > h_hi), a live mask preview of both cameras computed by shaders/hsv_mask.frag from the
// EDITED thresholds (instant, nothing else runs), a click on either preview (or on the camera
// panel) to suggest thresholds from the landmark (core/vision/threshold_suggestion.h), and Save /
// Load of the thresholds to a config file. The trackers get the thresholds only through Draw()'s
// return value: a config copy that the owner hands to the pipeline between frames.
#pragma once

#include <optional>
#include <string>

#include "core/pipeline/pipeline.h"
#include "core/config/config.h"
#include "ui/camera_panel.h"
#include "ui/gl_util.h"

namespace qs::ui {

class HsvPanel {
 public:
  HsvPanel(const HsvThresholds& initial, std::string config_path, const std::string& shader_dir);

  // Renders the previews (GL, before ImGui renders) and draws the panel. `applied` is the config
  // the pipeline runs; the return value, when set, is the copy to apply.
  std::optional<Config> Draw(const Config& applied, const PipelineSnapshot* snapshot, const PairTextures& textures,
                             bool new_frame);
  // A click on a camera image (from the camera panel): suggests thresholds there.
  void SuggestFrom(const PipelineSnapshot& snapshot, const ImageClick& click);

  const std::string& shader_error() const { return shader_error_; }

 private:
  void RenderMasks(const PairTextures& textures);

  HsvThresholds edited_;
  HsvThresholds last_applied_;   // to follow thresholds applied elsewhere (Configuration panel)
  HsvThresholds rendered_;       // thresholds of the masks on display
  std::int64_t rendered_frame_ = -2;
  bool auto_apply_ = true;       // apply to the trackers when a slider is released
  bool overlay_ = true;          // tint the image, or a plain binary mask
  bool pending_apply_ = false;
  char path_[512] = {0};
  std::string message_;
  bool message_is_error_ = false;
  ShaderPass mask_pass_;
  std::string shader_error_;
  RenderTarget mask_left_, mask_right_;
};

}  // namespace qs::ui
