# The headless core, one static library per directory ("layer"), each linking only the layers
# below it (README: Layers). qs_layer() records every layer's direct dependencies in the global
# property QS_LAYER_TABLE; tests/cli/core_boundary.cmake reads that table and fails when a file
# includes a header of a layer its own layer does not depend on, directly or through others.
#
# Every layer compiles with cmake/headless_guard first on its include path, whose GL/, GLFW/,
# imgui/ and hidapi/ headers stop the build with #error (GL and GLFW would otherwise be reachable
# through /usr/include); VTK and ImGui are simply not on the path. quadsight_core is the whole
# core as one interface target, for ui/, app/ and the tests.
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 for the floor texture cache (sim/scene.cpp) and the session file
find_package(SQLite3 REQUIRED)  # the session file (record/)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # lossless frames (record/frame_codec.cpp)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(JPEG REQUIRED)  # strict JPEG decoding of images and recorded frames (io/image_file.cpp)
find_package(PNG REQUIRED)  # strict PNG decoding of images (io/image_file.cpp)

function(qs_layer name)
  cmake_parse_arguments(L "" "" "DEPS;SOURCES;PRIVATE_LIBS" ${ARGN})
  set(target quadsight_${name})
  add_library(${target} STATIC ${L_SOURCES})
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/cmake/headless_guard)
  target_include_directories(${target} SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(${target}
    PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
    PRIVATE quadsight_warnings ${L_PRIVATE_LIBS})
  foreach(dep IN LISTS L_DEPS)
    if(NOT TARGET quadsight_${dep})
      message(FATAL_ERROR "layer ${name}: depends on '${dep}', which is not declared before it")
    endif()
    target_link_libraries(${target} PUBLIC quadsight_${dep})
  endforeach()
  target_compile_definitions(${target} PUBLIC QS_VERSION="${PROJECT_VERSION}")
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  string(REPLACE ";" "," deps "${L_DEPS}")
  set_property(GLOBAL APPEND PROPERTY QS_LAYER_TABLE "${name}:${deps}")
  set_property(GLOBAL APPEND PROPERTY QS_LAYER_TARGETS ${target})
endfunction()

# Lowest first. A layer lists only what it includes directly; the check allows the closure.
qs_layer(base SOURCES
  base/field_spec.cpp
  base/number_format.cpp
  base/number_option.cpp
  base/strict_number.cpp
  base/file_read.cpp
  base/atomic_file.cpp)
qs_layer(geometry DEPS base SOURCES
  geometry/rotation.cpp
  geometry/rigid_transform.cpp
  geometry/camera.cpp
  geometry/rigs.cpp
  geometry/ray_triangulation.cpp
  geometry/disk_image.cpp)
qs_layer(vision DEPS geometry base SOURCES
  vision/hsv_thresholds.cpp
  vision/threshold_suggestion.cpp
  vision/hsv.cpp
  vision/segmenter.cpp
  vision/blobs.cpp
  vision/tracker.cpp
  vision/phase_correlation.cpp
  vision/disparity.cpp)
qs_layer(config DEPS vision geometry base PRIVATE_LIBS yaml-cpp SOURCES
  config/yaml_strict.cpp
  config/config.cpp)
qs_layer(estimation DEPS vision geometry SOURCES
  estimation/encoder_spec.cpp
  estimation/stereo_height.cpp
  estimation/vergence.cpp
  estimation/vergence_calibration.cpp
  estimation/monocular.cpp
  estimation/fusion.cpp)
qs_layer(frames DEPS geometry SOURCES
  frames/frame_pair.cpp)
qs_layer(pipeline DEPS estimation frames config vision geometry SOURCES
  pipeline/pipeline.cpp
  pipeline/exposure_sync.cpp
  pipeline/source_registry.cpp
  pipeline/station_runner.cpp)
qs_layer(dynamics PRIVATE_LIBS yaml-cpp SOURCES
  dynamics/quad_params.cpp
  dynamics/quad_model.cpp
  dynamics/paper_model.cpp)
qs_layer(control DEPS dynamics estimation vision geometry SOURCES
  control/mixer.cpp
  control/cascade_controller.cpp
  control/visual_hover.cpp
  control/pantilt_tracking.cpp)
qs_layer(io DEPS pipeline config frames estimation vision geometry base
  PRIVATE_LIBS yaml-cpp nlohmann_json::nlohmann_json JPEG::JPEG PNG::PNG SOURCES
  io/image_header.cpp
  io/jpeg_quality.cpp
  io/image_file.cpp
  io/video_file.cpp
  io/calibration.cpp
  io/calibration_detail.cpp
  io/calibration_opencv.cpp
  io/calibration_ros.cpp
  io/chessboard_calibration.cpp
  io/rectification.cpp
  io/pfm.cpp
  io/middlebury.cpp
  io/truth_json.cpp
  io/image_height.cpp
  io/height_report.cpp
  io/plot.cpp
  io/pair_files.cpp
  io/image_list.cpp)
# Live devices (issue 17): the pan-tilt HID protocol (a pure codec), camera-pair and heads
# sources. The hidapi and V4L2 transports are targets of their own outside core (hw/).
qs_layer(hw DEPS pipeline io control config frames estimation vision geometry base SOURCES
  hw/device_info.cpp
  hw/spec_options.cpp
  hw/pantilt_probe.cpp
  hw/pantilt_protocol.cpp
  hw/pantilt_device.cpp
  hw/heads_source.cpp
  hw/pair_matcher.cpp
  hw/camera_v4l2.cpp
  hw/video_camera.cpp
  hw/camera_reader.cpp
  hw/camera_calibration.cpp
  hw/camera_pair_source.cpp
  hw/image_folder_source.cpp
  hw/hw_sources.cpp)
qs_layer(sim DEPS hw pipeline control dynamics config frames estimation vision geometry base
  PRIVATE_LIBS ZLIB::ZLIB SOURCES
  sim/scene.cpp
  sim/renderer.cpp
  sim/pair_simulator.cpp
  sim/realism.cpp
  sim/rig_loop.cpp
  sim/servo.cpp
  sim/servo_heads.cpp
  sim/scenario.cpp
  sim/ahrs.cpp
  sim/simulated_source.cpp
  sim/hover_sweep.cpp
  sim/world.cpp
  sim/faults.cpp
  sim/sim_sources.cpp
  sim/simulated_pantilt.cpp
  sim/simulated_heads.cpp)
# Recording, replay and exports (issue 16): the session file, the replay source, MCAP and CSV.
qs_layer(record DEPS pipeline io config frames estimation vision geometry base
  PRIVATE_LIBS SQLite::SQLite3 ZLIB::ZLIB PkgConfig::ZSTD PkgConfig::LZ4 JPEG::JPEG nlohmann_json::nlohmann_json SOURCES
  record/frame_codec.cpp
  record/session.cpp
  record/session_writer.cpp
  record/session_reader.cpp
  record/recorder.cpp
  record/replay_source.cpp
  record/session_tools.cpp
  record/mcap_export.cpp
  record/mcap_writer.cpp
  record/foxglove.cpp)

add_library(quadsight_core INTERFACE)
get_property(_qs_layers GLOBAL PROPERTY QS_LAYER_TARGETS)
target_link_libraries(quadsight_core INTERFACE ${_qs_layers})
add_library(quadsight::core ALIAS quadsight_core)

# Exported for the boundary test: the exact include path the layers compile with, and the table.
set(QS_CORE_INCLUDE_PATH
    "${PROJECT_SOURCE_DIR}/cmake/headless_guard;${PROJECT_SOURCE_DIR};${OpenCV_INCLUDE_DIRS};${EIGEN3_INCLUDE_DIRS}"
    CACHE INTERNAL "include path of the core layers")
get_property(_qs_table GLOBAL PROPERTY QS_LAYER_TABLE)
set(QS_LAYER_TABLE "${_qs_table}" CACHE INTERNAL "core layers and their direct dependencies")
