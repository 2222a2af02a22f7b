# libFuzzer targets and the replay of their corpora (REFERENCE.md: libFuzzer with Debian 12).
#
# Two ways in:
# - From tests/CMakeLists.txt (the whole project, any compiler): every build gets one executable
#   fuzz_replay_<target> (tests/fuzz/replay_main.cpp + the target + the core sources it needs,
#   with the project's flags, so also under QS_SANITIZE) and a ctest fuzz_replay_<target> that
#   feeds each seed of tests/fuzz/corpus/<corpus>/ to the target once. With QS_FUZZ=ON (Clang
#   only) the libFuzzer executables fuzz_<target> are built too.
# - As a project of its own, `cmake -S tests/fuzz -DQS_FUZZ=ON` with clang++ (what
#   tests/fuzz/run_fuzzers.sh does): only the libFuzzer executables and no find_package at all.
#   A target compiles the few core sources it needs (none of them includes Eigen or OpenCV), so
#   the fuzz build configures and builds in seconds instead of compiling the core with clang.
#
# Either way the build writes fuzz_targets.txt beside it: one line per libFuzzer executable,
# "name|binary|seed corpus|dictionary" (run_fuzzers.sh reads it).
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.22)
  project(quadsight_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  set(QS_FUZZ_STANDALONE ON)
  get_filename_component(QS_FUZZ_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
  option(QS_WERROR "Treat warnings as errors" ON)
else()
  set(QS_FUZZ_STANDALONE OFF)
  set(QS_FUZZ_ROOT "${PROJECT_SOURCE_DIR}")
endif()

option(QS_FUZZ "Build the libFuzzer targets fuzz_<target> (needs Clang and libclang-rt-14-dev)" OFF)
if(QS_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "QS_FUZZ=ON needs Clang (libFuzzer), but the C++ compiler is "
                      "${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}): configure a separate build with "
                      "-DCMAKE_CXX_COMPILER=clang++-14, or run tests/fuzz/run_fuzzers.sh SECONDS")
endif()
if(QS_FUZZ_STANDALONE AND NOT QS_FUZZ)
  message(FATAL_ERROR "tests/fuzz on its own builds only the libFuzzer targets: configure it with "
                      "-DQS_FUZZ=ON and -DCMAKE_CXX_COMPILER=clang++-14")
endif()

# The project's warnings (quadsight_warnings is not there in the standalone build).
set(_qs_fuzz_warnings -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast)
if(QS_WERROR)
  list(APPEND _qs_fuzz_warnings -Werror)
endif()
# assert() stays on in the fuzzed and replayed core code whatever the build type.
set(_qs_fuzz_sanitize -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set_property(GLOBAL PROPERTY QS_FUZZ_MANIFEST "")

# The libraries a target may name in LIBS: found in the standalone project only when a target
# needs them (qs_fuzz_require); in the whole project those not visible here are found again.
#   yaml-cpp  OpenCV (core imgproc imgcodecs calib3d)  Eigen  SQLite3  zstd  lz4  JPEG  PNG  ZLIB
macro(qs_fuzz_require lib)
  # Also in the whole project: imported targets found in core/ (JPEG::JPEG, PNG::PNG) are not
  # visible from this directory.
  if(TRUE)
    if(lib STREQUAL "yaml-cpp" AND NOT TARGET yaml-cpp)
      find_package(yaml-cpp REQUIRED)
    elseif(lib STREQUAL "OpenCV" AND NOT OpenCV_FOUND)
      find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
    elseif(lib STREQUAL "Eigen" AND NOT TARGET Eigen3::Eigen)
      find_package(Eigen3 REQUIRED NO_MODULE)
    elseif(lib STREQUAL "SQLite3" AND NOT TARGET SQLite::SQLite3)
      find_package(SQLite3 REQUIRED)
    elseif(lib STREQUAL "JPEG" AND NOT TARGET JPEG::JPEG)
      find_package(JPEG REQUIRED)
    elseif(lib STREQUAL "PNG" AND NOT TARGET PNG::PNG)
      find_package(PNG REQUIRED)
    elseif(lib STREQUAL "ZLIB" AND NOT TARGET ZLIB::ZLIB)
      find_package(ZLIB REQUIRED)
    elseif((lib STREQUAL "zstd" AND NOT TARGET PkgConfig::ZSTD) OR (lib STREQUAL "lz4" AND NOT TARGET PkgConfig::LZ4))
      find_package(PkgConfig REQUIRED)
      if(lib STREQUAL "zstd")
        pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
      else()
        pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
      endif()
    endif()
  endif()
endmacro()

function(qs_fuzz_link target)
  foreach(lib IN LISTS ARGN)
    if(lib STREQUAL "yaml-cpp")
      target_link_libraries(${target} PRIVATE yaml-cpp)
    elseif(lib STREQUAL "OpenCV")
      target_include_directories(${target} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
      target_link_libraries(${target} PRIVATE ${OpenCV_LIBS})
    elseif(lib STREQUAL "Eigen")
      target_link_libraries(${target} PRIVATE Eigen3::Eigen)
    elseif(lib STREQUAL "SQLite3")
      target_link_libraries(${target} PRIVATE SQLite::SQLite3)
    elseif(lib STREQUAL "JPEG")
      target_link_libraries(${target} PRIVATE JPEG::JPEG)
    elseif(lib STREQUAL "PNG")
      target_link_libraries(${target} PRIVATE PNG::PNG)
    elseif(lib STREQUAL "ZLIB")
      target_link_libraries(${target} PRIVATE ZLIB::ZLIB)
    elseif(lib STREQUAL "zstd")
      target_link_libraries(${target} PRIVATE PkgConfig::ZSTD)
    elseif(lib STREQUAL "lz4")
      target_link_libraries(${target} PRIVATE PkgConfig::LZ4)
    else()
      message(FATAL_ERROR "qs_fuzz_target: unknown library '${lib}'")
    endif()
  endforeach()
endfunction()

# qs_fuzz_target(NAME n SOURCE file.cpp CORE core/relative.cpp... CORPUS folder [DICT file]
#                [LIBS yaml-cpp OpenCV Eigen ...])
# Adds nothing (and says so) when a source file is missing: another helper's target may land
# after this file does.
function(qs_fuzz_target)
  cmake_parse_arguments(F "" "NAME;SOURCE;CORPUS;DICT" "CORE;LIBS;CORE_TARGETS" ${ARGN})
  # CORE_TARGETS: whole core layers (quadsight_record, ...) instead of a list of sources. Such a
  # target is replayed in the project's builds only: the standalone clang build compiles no layer.
  if(F_CORE_TARGETS AND QS_FUZZ_STANDALONE)
    message(NOTICE "fuzz target ${F_NAME} left out of the standalone build: it links ${F_CORE_TARGETS}")
    return()
  endif()
  set(sources "${CMAKE_CURRENT_SOURCE_DIR}/${F_SOURCE}")
  foreach(core_source IN LISTS F_CORE)
    list(APPEND sources "${QS_FUZZ_ROOT}/core/${core_source}")
  endforeach()
  foreach(source IN LISTS sources)
    if(NOT EXISTS "${source}")
      message(NOTICE "fuzz target ${F_NAME} left out: ${source} does not exist")
      return()
    endif()
  endforeach()
  set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${F_CORPUS}")
  set(dict "")
  if(F_DICT)
    set(dict "${CMAKE_CURRENT_SOURCE_DIR}/${F_DICT}")
  endif()

  foreach(lib IN LISTS F_LIBS)
    qs_fuzz_require(${lib})
  endforeach()

  if(NOT QS_FUZZ_STANDALONE)
    add_executable(fuzz_replay_${F_NAME} replay_main.cpp ${sources})
    qs_fuzz_link(fuzz_replay_${F_NAME} ${F_LIBS})
    target_link_libraries(fuzz_replay_${F_NAME} PRIVATE ${F_CORE_TARGETS})
    target_include_directories(fuzz_replay_${F_NAME} PRIVATE "${QS_FUZZ_ROOT}")
    target_compile_options(fuzz_replay_${F_NAME} PRIVATE -UNDEBUG)
    target_link_libraries(fuzz_replay_${F_NAME} PRIVATE quadsight_warnings)
    add_test(NAME fuzz_replay_${F_NAME} COMMAND fuzz_replay_${F_NAME} "${corpus}")
  endif()

  if(QS_FUZZ)
    # Each core source is compiled once for all targets (an object library per source): the
    # readers share base/, geometry/ and the calibration files, and the clang build stays small.
    set(objects "")
    foreach(core_source IN LISTS F_CORE)
      string(MAKE_C_IDENTIFIER "qs_fuzz_obj_${core_source}" obj)
      if(NOT TARGET ${obj})
        add_library(${obj} OBJECT "${QS_FUZZ_ROOT}/core/${core_source}")
        target_include_directories(${obj} PRIVATE "${QS_FUZZ_ROOT}")
        qs_fuzz_link(${obj} ${F_LIBS})
        target_compile_options(${obj} PRIVATE ${_qs_fuzz_warnings} ${_qs_fuzz_sanitize} -g -O1 -UNDEBUG)
      endif()
      list(APPEND objects $<TARGET_OBJECTS:${obj}>)
    endforeach()
    add_executable(fuzz_${F_NAME} "${CMAKE_CURRENT_SOURCE_DIR}/${F_SOURCE}" ${objects})
    target_include_directories(fuzz_${F_NAME} PRIVATE "${QS_FUZZ_ROOT}")
    qs_fuzz_link(fuzz_${F_NAME} ${F_LIBS})
    target_link_libraries(fuzz_${F_NAME} PRIVATE ${F_CORE_TARGETS})
    target_compile_options(fuzz_${F_NAME} PRIVATE ${_qs_fuzz_warnings} ${_qs_fuzz_sanitize} -g -O1 -UNDEBUG)
    target_link_options(fuzz_${F_NAME} PRIVATE ${_qs_fuzz_sanitize})
    set_property(GLOBAL APPEND PROPERTY QS_FUZZ_MANIFEST "${F_NAME}|$<TARGET_FILE:fuzz_${F_NAME}>|${corpus}|${dict}")
  endif()
endfunction()

# The live source argument parser: random text, ToString round trip.
qs_fuzz_target(NAME spec_options SOURCE spec_options_fuzz.cpp CORE hw/spec_options.cpp
               CORPUS spec_options DICT spec_options.dict)
# The pan-tilt HID codec (helper A: tests/fuzz/pantilt_codec_fuzz.cpp, core/hw/pantilt_protocol.cpp,
# seeds in tests/fuzz/corpus/pantilt/).
qs_fuzz_target(NAME pantilt_codec SOURCE pantilt_codec_fuzz.cpp CORE hw/pantilt_protocol.cpp
               CORPUS pantilt)
# The image header parser (issue 19, helper wt-img): seeds are small real images, truncated and
# corrupted variants (tests/fuzz/corpus/image_header/). The JPEG quality estimator (issue 18)
# rides along: it walks the same markers.
qs_fuzz_target(NAME image_header SOURCE image_header_fuzz.cpp CORE io/image_header.cpp
               io/jpeg_quality.cpp CORPUS image_header)

# Issue 19: the readers of user files. Each target compiles only the core sources it needs.
set(_qs_base base/file_read.cpp base/atomic_file.cpp base/number_format.cpp base/strict_number.cpp)
set(_qs_geometry geometry/rotation.cpp geometry/rigid_transform.cpp geometry/camera.cpp)
# The config loader: strict YAML, every section, the round trip through ConfigToYaml.
qs_fuzz_target(NAME config SOURCE config_fuzz.cpp
               CORE config/config.cpp config/yaml_strict.cpp base/field_spec.cpp ${_qs_base}
                    ${_qs_geometry} geometry/rigs.cpp vision/hsv_thresholds.cpp
               CORPUS config DICT yaml.dict LIBS yaml-cpp OpenCV Eigen)
# The two calibration readers and the sanity gate they share (StereoCalibration::Validate).
qs_fuzz_target(NAME calibration_opencv SOURCE calibration_opencv_fuzz.cpp
               CORE io/calibration_opencv.cpp io/calibration.cpp io/calibration_detail.cpp
                    config/yaml_strict.cpp ${_qs_base} ${_qs_geometry}
               CORPUS calibration_opencv DICT yaml.dict LIBS yaml-cpp OpenCV Eigen)
qs_fuzz_target(NAME calibration_ros SOURCE calibration_ros_fuzz.cpp
               CORE io/calibration_ros.cpp io/calibration.cpp io/calibration_detail.cpp
                    config/yaml_strict.cpp ${_qs_base} ${_qs_geometry}
               CORPUS calibration_ros DICT yaml.dict LIBS yaml-cpp OpenCV Eigen)
qs_fuzz_target(NAME pfm SOURCE pfm_fuzz.cpp CORE io/pfm.cpp ${_qs_base}
               CORPUS pfm DICT pfm.dict LIBS OpenCV)
qs_fuzz_target(NAME middlebury_calib SOURCE middlebury_calib_fuzz.cpp
               CORE io/middlebury.cpp io/pfm.cpp io/image_file.cpp io/image_header.cpp io/jpeg_quality.cpp ${_qs_base}
               CORPUS middlebury_calib DICT middlebury.dict LIBS OpenCV JPEG PNG)
qs_fuzz_target(NAME image_list SOURCE image_list_fuzz.cpp
               CORE io/image_list.cpp io/pair_files.cpp ${_qs_base}
               CORPUS image_list)

# The session file (core/record): its reader needs the pipeline, config and codec layers, too many
# sources for the small clang build, so its corpus is replayed in every project build (and fuzzed
# with -DQS_FUZZ=ON in a clang build of the whole project).
qs_fuzz_target(NAME session_reader SOURCE session_reader_fuzz.cpp CORPUS session
               CORE_TARGETS quadsight_record)

get_property(_qs_fuzz_manifest GLOBAL PROPERTY QS_FUZZ_MANIFEST)
if(QS_FUZZ)
  list(JOIN _qs_fuzz_manifest "\n" _qs_fuzz_lines)
  file(GENERATE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/fuzz_targets.txt" CONTENT "${_qs_fuzz_lines}\n")
endif()
