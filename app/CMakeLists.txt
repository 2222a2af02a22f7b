# Thin mains: quadsight-cli (headless, always built) and quadsight (the GUI, with QS_BUILD_UI).
add_executable(quadsight-cli
  cli/main.cpp
  cli/command.cpp
  cli/config_command.cpp
  cli/render_command.cpp
  cli/track_command.cpp
  cli/shift_command.cpp
  cli/calibrate_command.cpp
  cli/disparity_command.cpp
  cli/height_command.cpp
  cli/sweep_command.cpp
  cli/fly_command.cpp
  cli/session_commands.cpp
  cli/source_loop.cpp
  cli/interrupt.cpp
  cli/devices_command.cpp
)
target_link_libraries(quadsight-cli PRIVATE quadsight_core quadsight_station_sources CLI11::CLI11 nlohmann_json::nlohmann_json quadsight_warnings)
# --vtp writes with VTK's own XML writer, in a target of its own outside core (export/), when this
# build has VTK (the UI build); a headless build says it has none.
if(QS_BUILD_UI)
  add_subdirectory(export)
  target_link_libraries(quadsight-cli PRIVATE quadsight_vtp)
else()
  target_sources(quadsight-cli PRIVATE cli/session_export_novtk.cpp)
endif()
target_compile_definitions(quadsight-cli PRIVATE QS_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")

if(QS_BUILD_UI)
  add_executable(quadsight gui/main.cpp)
  target_link_libraries(quadsight PRIVATE quadsight_ui quadsight_core quadsight_station_sources CLI11::CLI11 quadsight_warnings)
  # Run-time files beside the binary (<build>/app/shaders, <build>/app/assets), where the app
  # looks first (ui/gl_util.h, ResourceDir); installed under share/quadsight.
  add_custom_command(TARGET quadsight POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/shaders $<TARGET_FILE_DIR:quadsight>/shaders
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/assets $<TARGET_FILE_DIR:quadsight>/assets
    VERBATIM)
  install(TARGETS quadsight RUNTIME DESTINATION bin)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/shaders ${PROJECT_SOURCE_DIR}/assets DESTINATION share/quadsight)
endif()
