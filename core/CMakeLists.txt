# quadsight_core: the headless library. It links Eigen, OpenCV and small libraries only; nothing
# with a window. Its include path holds cmake/headless_guard first, whose GL/, GLFW/, imgui/ and
# hidapi/ headers stop the build with #error, because GL and GLFW would otherwise be reachable
# through /usr/include. VTK and ImGui are simply not on its path. tests/cli/core_boundary.cmake
# checks both facts at test time.
find_package(Threads REQUIRED)
add_library(quadsight_core STATIC
  geometry/rotation.cpp
  geometry/rigid_transform.cpp
  geometry/camera.cpp
  geometry/rigs.cpp
  io/config.cpp
  io/number_format.cpp
  io/truth_json.cpp
  io/calibration.cpp
  vision/hsv_thresholds.cpp
  vision/threshold_suggestion.cpp
  vision/hsv.cpp
  vision/segmenter.cpp
  vision/blobs.cpp
  vision/tracker.cpp
  vision/phase_correlation.cpp
  vision/disparity.cpp
  io/pfm.cpp
  io/middlebury.cpp
  estimation/stereo_height.cpp
  sim/scene.cpp
  sim/renderer.cpp
  sim/truth.cpp
  sim/pair_simulator.cpp
  sim/region_tracking.cpp
  sim/servo.cpp
  # dynamics and flight control (issue 7)
  dynamics/quad_params.cpp
  dynamics/quad_model.cpp
  dynamics/paper_model.cpp
  control/mixer.cpp
  control/cascade_controller.cpp
  control/visual_hover.cpp
  # ground-station pipeline and frame sources (issue 9)
  sim/frame_source.cpp
  estimation/pipeline.cpp
  # vergence, monocular, fusion, pan-tilt tracking (issue 6)
  geometry/ray_triangulation.cpp
  estimation/vergence.cpp
  estimation/vergence_calibration.cpp
  estimation/monocular.cpp
  estimation/fusion.cpp
  sim/servo_heads.cpp
  control/pantilt_tracking.cpp
  # height from the user's images (issue 10)
  estimation/image_height.cpp
  io/height_report.cpp
  # sweep and plots (issue 8)
  sim/hover_sweep.cpp
  io/plot.cpp
  # world stepping (issue 7)
  sim/world.cpp
)
add_library(quadsight::core ALIAS quadsight_core)

target_include_directories(quadsight_core
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/cmake/headless_guard)
target_compile_definitions(quadsight_core PUBLIC QS_VERSION="${PROJECT_VERSION}")
target_link_libraries(quadsight_core
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json quadsight_warnings)
target_include_directories(quadsight_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
set_target_properties(quadsight_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Exported for the boundary test: the exact include path quadsight_core compiles with.
set(QS_CORE_INCLUDE_PATH
    "${PROJECT_SOURCE_DIR}/cmake/headless_guard;${PROJECT_SOURCE_DIR};${OpenCV_INCLUDE_DIRS};${EIGEN3_INCLUDE_DIRS}"
    CACHE INTERNAL "include path of quadsight_core")
