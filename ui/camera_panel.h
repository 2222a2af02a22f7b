// CameraPanel (panel a): the left and right images (or the two head cameras) with the tracked
// landmark, the tracker's ROI and the centroid drawn over them, and the true centre when the
// source is simulated. A click on an image is reported (in image pixels) so that the HSV panel
// can suggest thresholds from it. Reads a const snapshot; owns only display settings.
#pragma once

#include <optional>

#include "core/pipeline/pipeline.h"
#include "ui/gl_util.h"

namespace qs::ui {

struct ImageClick {
  int camera = 0;   // 0 left (head 1), 1 right (head 2)
  double x_px = 0, y_px = 0;  // pixel-centre convention
};

struct CameraPanel {
  bool show_roi = true;
  bool show_truth = true;

  // Draws into the current window. snapshot may be null (no frame yet).
  std::optional<ImageClick> Draw(const PipelineSnapshot* snapshot, const PairTextures& textures);
};

// Draws `texture` fitted into (width, height) keeping the aspect ratio, with the track overlays;
// returns the click on it, if any. Shared by the camera and HSV panels.
std::optional<ImageClick> DrawTrackedImage(const char* id, void* texture, int image_w, int image_h, float width,
                                           float height, const CameraTrack* track, const DiskImage* truth,
                                           bool show_roi, int camera);

}  // namespace qs::ui
