# Google Benchmark programs. Each runs the OpenCV equivalent in the same process and prints the
# speed ratio (bench_ratio.h). `make bench` runs them all; none of them is a test.
find_package(benchmark REQUIRED)

function(qs_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE quadsight_core benchmark::benchmark quadsight_warnings)
  target_compile_definitions(${name} PRIVATE QS_DATA_DIR="${QS_DATA_DIR}")
  set_property(GLOBAL APPEND PROPERTY QS_BENCH_TARGETS ${name})
endfunction()

qs_add_bench(geometry_bench geometry_bench.cpp)
qs_add_bench(renderer_bench renderer_bench.cpp)
qs_add_bench(vision_bench vision_bench.cpp)
qs_add_bench(poc_eval poc_eval.cpp)
qs_add_bench(stereo_eval stereo_eval.cpp)
qs_add_bench(disparity_eval disparity_eval.cpp)
# dynamics and flight control (issue 7)
qs_add_bench(dynamics_bench dynamics_bench.cpp)
qs_add_bench(rotors_crosscheck rotors_crosscheck.cpp)
target_compile_definitions(dynamics_bench PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_definitions(rotors_crosscheck PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
qs_add_bench(fly_bench fly_bench.cpp)
target_compile_definitions(fly_bench PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# vergence, monocular, fusion (issue 6)
qs_add_bench(height_eval height_eval.cpp)
# the whole `quadsight-cli fly` process, with the floor texture cache cold and warm
qs_add_bench(fly_process_bench fly_process_bench.cpp)
target_compile_definitions(fly_process_bench PRIVATE QS_CLI_PATH="$<TARGET_FILE:quadsight-cli>")
target_link_libraries(fly_process_bench PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(fly_process_bench quadsight-cli)

# recording, seeking, replay (issue 16)
qs_add_bench(session_bench session_bench.cpp)
target_compile_definitions(session_bench PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# the frame codec of the session file (issue 16): lossless candidates, JPEG, against OpenCV
qs_add_bench(frame_codec_bench frame_codec_bench.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # its own: imported targets are per directory
target_link_libraries(frame_codec_bench PRIVATE PkgConfig::ZSTD)  # the fresh-context comparison
# the live camera path's added latency, two videos read live vs the simulation (issue 17)
qs_add_bench(live_latency_bench live_latency_bench.cpp)
target_compile_definitions(live_latency_bench PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# the tracker on randomised floors against OpenCV's binary moments (issue 18)
qs_add_bench(tracker_floors_bench tracker_floors_bench.cpp ../vision/test_floors.cpp)
# a simulated hour through the station runner with recording (issue 19): memory, latency, counters.
# Not in run_benchmarks (an hour); `make soak` runs it.
add_executable(soak_bench soak_bench.cpp)
target_link_libraries(soak_bench PRIVATE quadsight_core quadsight_warnings)
target_compile_definitions(soak_bench PRIVATE QS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

get_property(_benches GLOBAL PROPERTY QS_BENCH_TARGETS)
set(_run_cmds)
foreach(b IN LISTS _benches)
  list(APPEND _run_cmds COMMAND $<TARGET_FILE:${b}>)
endforeach()
add_custom_target(run_benchmarks ${_run_cmds} DEPENDS ${_benches} USES_TERMINAL
                  COMMENT "Running quadsight benchmarks (one thread each)")
# the rim error of MJPG compression in the monocular height, per JPEG quality (issue 18)
qs_add_bench(mjpg_edge_eval mjpg_edge_eval.cpp ../vision/test_floors.cpp)
