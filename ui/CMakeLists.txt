# quadsight_ui: the ground station's widgets over GLFW, Dear ImGui (Debian's libimgui-dev, a
# static library with the GLFW and OpenGL3 backends, found through pkg-config), OpenGL (GLEW as
# VTK ships it) and VTK for the 3D view. Public headers of this library include none of those:
# they forward-declare what they need or hide it behind a pimpl.
#
# The wizard's and the Devices panel's logic without a window (no ImGui, GL or VTK include path),
# built in every configuration: its tests run in the headless sanitizer build too.
find_package(Threads REQUIRED)
add_library(quadsight_ui_logic STATIC
  calibration_session.cpp
  device_choices.cpp
)
# Only the layers it uses (io: calibration; hw: the source grammar), so the headless builds stay small.
target_link_libraries(quadsight_ui_logic PUBLIC quadsight_io quadsight_hw Threads::Threads PRIVATE quadsight_warnings)
# As core: the guard's GL/GLFW/imgui headers stop the build if one of these files includes them.
target_include_directories(quadsight_ui_logic BEFORE PRIVATE ${PROJECT_SOURCE_DIR}/cmake/headless_guard)

if(NOT QS_BUILD_UI)
  return()
endif()

find_package(glfw3 3.3 REQUIRED)
find_package(OpenGL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
# Debian's VTK 9.1 exports VTK::mpi, whose link interface names MPI::MPI_C: without that target
# generating fails ("MPI::MPI_C ... target was not found"). Nothing here links VTK::mpi, so an
# empty stand-in does when MPI's development files are not installed.
find_package(MPI QUIET COMPONENTS C)
if(NOT TARGET MPI::MPI_C)
  add_library(MPI::MPI_C INTERFACE IMPORTED)
endif()
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel FiltersSources RenderingCore
             RenderingOpenGL2 RenderingAnnotation RenderingFreeType InteractionStyle)

add_library(quadsight_ui STATIC
  ground_station.cpp
  config_panel.cpp
  frame_stats.cpp
  gl_util.cpp
  camera_panel.cpp
  hsv_panel.cpp
  disparity_panel.cpp
  height_plot.cpp
  scene_view.cpp
  status_panel.cpp
  session_panel.cpp
  timeline.cpp
  devices_panel.cpp
  calibration_wizard.cpp
)
target_link_libraries(quadsight_ui
  PUBLIC quadsight_core quadsight_ui_logic Threads::Threads
  PRIVATE PkgConfig::IMGUI glfw OpenGL::GL ${VTK_LIBRARIES} ${CMAKE_DL_LIBS} quadsight_warnings)
# VTK's and ImGui's headers are third-party: no project warnings from them.
target_include_directories(quadsight_ui SYSTEM PRIVATE ${IMGUI_INCLUDE_DIRS})
target_compile_definitions(quadsight_ui PRIVATE GLFW_INCLUDE_NONE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Without autoinit VTK's object factories are empty and the 3D view is silently blank.
vtk_module_autoinit(TARGETS quadsight_ui MODULES ${VTK_LIBRARIES})
