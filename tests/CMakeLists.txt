# GoogleTest suite for quadsight_core (one executable, sources mirror core/), the CLI contract
# checks and the headless boundary check. Tests that need ../shared/data are added only when
# QS_DATA_DIR exists; configure says which were left out.
if(QS_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(SQLite3 REQUIRED)  # the session tests damage files with SQL
  include(GoogleTest)

  set(QS_TEST_SOURCES
    geometry/rotation_test.cpp
    geometry/rigid_transform_test.cpp
    geometry/camera_test.cpp
    geometry/rigs_test.cpp
    base/number_format_test.cpp
    base/number_option_test.cpp
    base/file_read_test.cpp
    base/atomic_file_test.cpp
    config/config_test.cpp
    config/yaml_strict_test.cpp
    io/hostile_input_test.cpp
    io/calibration_test.cpp
    vision/hsv_thresholds_test.cpp
    vision/threshold_suggestion_test.cpp
    vision/hsv_test.cpp
    vision/segmenter_test.cpp
    vision/blobs_test.cpp
    vision/tracker_test.cpp
    vision/test_floors.cpp  # the randomised floors of issue 18 (photograph kinds skipped without the data)
    vision/floors_test.cpp
    vision/phase_correlation_test.cpp
    vision/disparity_test.cpp
    estimation/stereo_height_test.cpp
    sim/servo_test.cpp
    sim/ahrs_test.cpp
    geometry/disk_image_test.cpp
    sim/renderer_test.cpp
    sim/scene_test.cpp
    sim/pair_simulator_test.cpp
    sim/realism_test.cpp
    sim/realism_sigma_test.cpp
    sim/rig_loop_test.cpp
    sim/rig_loop_memory_test.cpp  # the soak's leak (issue 19)
    # dynamics and flight control (issue 7)
    dynamics/quad_params_test.cpp
    dynamics/quad_model_test.cpp
    control/mixer_test.cpp
    control/cascade_controller_test.cpp
    control/visual_hover_test.cpp
    # ground-station pipeline and frame sources (issue 9)
    sim/scenario_test.cpp
    sim/simulated_source_test.cpp
    pipeline/pipeline_test.cpp
    pipeline/exposure_sync_test.cpp
    pipeline/source_registry_test.cpp
    pipeline/station_runner_test.cpp
    # mutation checks (issue 19): what the tests above did not pin down (docs/mutation_checks.md)
    pipeline/pipeline_mutation_test.cpp
    frames/frame_pair_mutation_test.cpp
    record/session_writer_mutation_test.cpp
    # vergence, monocular, fusion, pan-tilt tracking (issue 6)
    geometry/ray_triangulation_test.cpp
    estimation/vergence_test.cpp
    estimation/vergence_calibration_test.cpp
    estimation/monocular_test.cpp
    estimation/fusion_test.cpp
    estimation/calibration_uncertainty_test.cpp  # issue 18: calibration uncertainty into sigma
    estimation/height_estimate_test.cpp
    control/pantilt_tracking_test.cpp
    # height from the user's images (issue 10)
    io/image_height_test.cpp
    # images as hostile input (issue 19)
    io/image_header_test.cpp
    io/jpeg_quality_test.cpp
    io/image_file_test.cpp
    # sweep and plots (issue 8)
    sim/hover_sweep_test.cpp
    io/plot_test.cpp
    # world stepping (issue 7)
    sim/world_test.cpp
    sim/fault_scenarios_test.cpp
    # recording, replay, exports (issue 16)
    record/frame_codec_test.cpp
    record/mcap_writer_test.cpp
    record/session_test.cpp
    # live devices (issue 17): the source-argument grammar, the pan-tilt HID controller, the heads source
    hw/spec_options_test.cpp
    hw/pantilt_protocol_test.cpp
    hw/pantilt_device_test.cpp
    hw/pantilt_probe_test.cpp
    hw/video_export_test.cpp
    sim/heads_loop_test.cpp
    # camera-pair sources (issue 17)
    hw/pair_matcher_test.cpp
    hw/pair_matcher_mutation_test.cpp  # issue 19
    hw/camera_pair_test.cpp
  )
  # Tests that read third-party data from QS_DATA_DIR.
  set(QS_DATA_TEST_SOURCES
    geometry/camera_calibration_data_test.cpp
    vision/smarties_data_test.cpp
    vision/phase_correlation_data_test.cpp
    vision/disparity_data_test.cpp
    vision/threshold_suggestion_data_test.cpp
    io/calibration_data_test.cpp
    io/calibration_bootstrap_test.cpp  # issue 18: the calibration's bootstrap uncertainty
    io/image_height_data_test.cpp
    io/jpeg_quality_data_test.cpp
    # dynamics data tests (issue 7)
    dynamics/quad_params_data_test.cpp
    # frame codecs on photographs (issue 16)
    record/frame_codec_data_test.cpp
    # camera-pair sources on the chessboard pairs (issue 17)
    hw/camera_pair_data_test.cpp
  )
  if(EXISTS "${QS_DATA_DIR}/MANIFEST.md")
    list(APPEND QS_TEST_SOURCES ${QS_DATA_TEST_SOURCES})
    message(NOTICE "Test data: ${QS_DATA_DIR}")
  else()
    message(NOTICE "Test data not found at QS_DATA_DIR=${QS_DATA_DIR}; left out: ${QS_DATA_TEST_SOURCES}")
  endif()

  add_executable(quadsight_tests test_environment.cpp ${QS_TEST_SOURCES})
  target_include_directories(quadsight_tests PRIVATE ${PROJECT_SOURCE_DIR}/cmake/headless_guard)
  target_link_libraries(quadsight_tests PRIVATE quadsight_core GTest::gtest_main GTest::gmock quadsight_warnings)
  target_compile_definitions(quadsight_tests PRIVATE
    QS_DATA_DIR="${QS_DATA_DIR}"
    QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    # The floor texture cache of the tests is the build's own, never the user's (test_environment.cpp).
    QS_TEST_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/texture_cache")
  # image_height_test runs the CLI on the files it checks in process.
  target_compile_definitions(quadsight_tests PRIVATE QS_CLI="$<TARGET_FILE:quadsight-cli>")
  target_link_libraries(quadsight_tests PRIVATE nlohmann_json::nlohmann_json SQLite::SQLite3)
  # jpeg_quality_test encodes with libjpeg itself (chroma subsampling, 16-bit tables).
  find_package(JPEG REQUIRED)
  target_link_libraries(quadsight_tests PRIVATE JPEG::JPEG)
  # The MCAP interop test reads our files with Foxglove's reader, @mcap/core under Node
  # (tests/record/mcap_check.h). Without node or its npm packages that test fails and says to run
  # scripts/install-deps.sh: it is part of `make test` on purpose.
  find_program(NODE node)
  if(NOT NODE)
    message(NOTICE "node not found: the McapInterop tests will fail; run scripts/install-deps.sh")
  endif()
  target_compile_definitions(quadsight_tests PRIVATE
    QS_NODE_EXECUTABLE="${NODE}"
    QS_MCAP_CHECK_DIR="${PROJECT_SOURCE_DIR}/tests/interop/mcap_check")
  add_dependencies(quadsight_tests quadsight-cli)
  gtest_discover_tests(quadsight_tests DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT "QS_DATA_DIR=${QS_DATA_DIR}")

  # `export --vtp`, read back with VTK (the UI build has VTK).
  if(QS_BUILD_UI)
    add_executable(vtp_export_test export/vtp_export_test.cpp)
    target_link_libraries(vtp_export_test PRIVATE quadsight_vtp GTest::gtest_main
                          quadsight_warnings)
    target_compile_definitions(vtp_export_test PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(vtp_export_test DISCOVERY_MODE PRE_TEST
                         PROPERTIES ENVIRONMENT "QS_CACHE_DIR=${CMAKE_CURRENT_BINARY_DIR}/texture_cache")
  endif()

  # The calibration wizard's and the Devices panel's logic (ui/, no window: quadsight_ui_logic,
  # built headless too, so the sanitizer build runs these).
  set(QS_UI_TEST_SOURCES ui/device_choices_test.cpp)
  if(EXISTS "${QS_DATA_DIR}/MANIFEST.md")
    list(APPEND QS_UI_TEST_SOURCES ui/calibration_session_test.cpp)
  endif()
  add_executable(quadsight_ui_tests ${QS_UI_TEST_SOURCES})
  target_link_libraries(quadsight_ui_tests PRIVATE quadsight_ui_logic GTest::gtest_main quadsight_warnings)
  target_compile_definitions(quadsight_ui_tests PRIVATE QS_DATA_DIR="${QS_DATA_DIR}")
  gtest_discover_tests(quadsight_ui_tests DISCOVERY_MODE PRE_TEST)

  # The hidapi and V4L2 transports outside core (hw/), on this machine's devices or none (issue 17).
  add_executable(quadsight_hw_transport_tests
    hw_transport/hidapi_transport_test.cpp
    hw_transport/hidapi_fake_device_test.cpp
    hw_transport/v4l2_devices_test.cpp
    hw_transport/udev_rule_test.cpp)
  target_link_libraries(quadsight_hw_transport_tests PRIVATE quadsight_hidapi quadsight_v4l2 GTest::gtest_main
                        quadsight_warnings)
  target_compile_definitions(quadsight_hw_transport_tests PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(quadsight_hw_transport_tests DISCOVERY_MODE PRE_TEST)

  # Fuzz targets (QS_FUZZ, Clang) and, in every build, the replay of their corpora (tests/fuzz).
  add_subdirectory(fuzz)

  # The headless boundary: core/ includes nothing with a window, and cannot (see core/CMakeLists.txt).
  add_test(NAME core_headless_boundary
           COMMAND ${CMAKE_COMMAND}
                   -DCXX=${CMAKE_CXX_COMPILER}
                   "-DINCLUDE_PATH=${QS_CORE_INCLUDE_PATH}"
                   "-DLAYERS=${QS_LAYER_TABLE}"
                   -DCORE_DIR=${PROJECT_SOURCE_DIR}/core
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/boundary
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/core_boundary.cmake)

  # The CLI contract (DESIGN.md): exit codes and one-line errors.
  add_test(NAME cli_contract
           COMMAND ${CMAKE_COMMAND}
                   -DCLI=$<TARGET_FILE:quadsight-cli>
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DDATA_DIR=${QS_DATA_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_contract.cmake)
  set_tests_properties(cli_contract PROPERTIES ENVIRONMENT "QS_CACHE_DIR=${CMAKE_CURRENT_BINARY_DIR}/texture_cache")

  # The realistic rig's error budget from the command line (issue 18).
  add_test(NAME cli_sweep_budget
           COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:quadsight-cli> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli_budget
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep_budget.cmake)
  set_tests_properties(cli_sweep_budget PROPERTIES ENVIRONMENT "QS_CACHE_DIR=${CMAKE_CURRENT_BINARY_DIR}/texture_cache")

  # Hostile inputs (issue 19): one script per area, tests/cli/hostile_<area>.cmake, each a ctest
  # cli_hostile_<area> with the helpers of tests/cli/hostile_common.cmake.
  file(GLOB hostile_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_*.cmake)
  list(REMOVE_ITEM hostile_scripts ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_common.cmake)
  set(hostile_gui "")
  if(TARGET quadsight)
    set(hostile_gui "-DGUI=$<TARGET_FILE:quadsight>")
  endif()
  foreach(script IN LISTS hostile_scripts)
    get_filename_component(area "${script}" NAME_WE)
    string(REPLACE "hostile_" "" area "${area}")
    add_test(NAME cli_hostile_${area}
             COMMAND ${CMAKE_COMMAND}
                     -DCLI=$<TARGET_FILE:quadsight-cli>
                     ${hostile_gui}
                     -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                     -DDATA_DIR=${QS_DATA_DIR}
                     -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/hostile_${area}
                     -P ${script})
    set_tests_properties(cli_hostile_${area} PROPERTIES
                         ENVIRONMENT "QS_CACHE_DIR=${CMAKE_CURRENT_BINARY_DIR}/texture_cache")
  endforeach()
endif()

if(QS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
