# quadsight_ui: the ground station's widgets over GLFW, Dear ImGui (Debian's libimgui-dev, a
# static library with the GLFW and OpenGL3 backends, found through pkg-config) and OpenGL.
# Public headers of this library include none of those: they forward-declare what they need.
find_package(glfw3 3.3 REQUIRED)
find_package(OpenGL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

add_library(quadsight_ui STATIC
  ground_station.cpp
  config_panel.cpp
  frame_stats.cpp
)
target_link_libraries(quadsight_ui
  PUBLIC quadsight_core
  PRIVATE PkgConfig::IMGUI glfw OpenGL::GL ${CMAKE_DL_LIBS} quadsight_warnings)
target_compile_definitions(quadsight_ui PRIVATE GLFW_INCLUDE_NONE)
