// SceneView (panel d): the 3D view, rendered by VTK through a vtkGenericOpenGLRenderWindow that
// shares the app's GL context and blits into a framebuffer texture shown as an ImGui image.
// Shows the floor with a 0.5 m grid, the landmark disk, the world axes, the quadrotor mesh
// (assets/meshes/quadrotor.obj) at the true body pose, the true and estimated trajectories of the
// rig, both cameras' frusta down to the floor, and the rays from each camera through its tracked
// landmark centroid (the vergence rays on the vergence rig; the stereo rays otherwise).
// A replayed session also shows its whole recorded trajectory (true and estimated, dimmer and
// thinner, from the timeline's overview) with a marker at the frame shown.
//
// Mouse: left drag orbits, right drag or wheel zooms, middle drag pans, only while ImGui does
// not want the mouse (io.WantCaptureMouse false: the view's window takes no mouse input, and its
// small toolbar is a separate window). VTK types stay in the .cpp (pimpl). Call everything on the
// UI thread with the GL context current.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.h"
#include "core/config/config.h"
#include "core/pipeline/station_runner.h"
#include "core/record/session_tools.h"

namespace qs::ui {

class SceneView {
 public:
  // mesh_path: an OBJ file (v and f lines, g groups); a missing mesh draws a plain box.
  SceneView(const Config& config, const std::string& mesh_path);
  ~SceneView();
  SceneView(const SceneView&) = delete;
  SceneView& operator=(const SceneView&) = delete;

  void Add(const std::vector<HistorySample>& samples);
  void SetConfig(const Config& config);  // landmark position and size
  void Clear();                          // drops the trajectories drawn so far (a seek, a new source)
  // The whole recorded trajectory of the session replayed (nullptr: none).
  void SetRecorded(std::shared_ptr<const SessionOverview> overview);
  // Renders (when something changed) and draws into the current ImGui window; the toolbar is a
  // second window placed over the view's bottom-right corner.
  void Draw(const PipelineSnapshot* snapshot);

  const std::string& mesh_error() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace qs::ui
