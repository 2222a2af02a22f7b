cmake_minimum_required(VERSION 3.22)
project(quadsight VERSION 0.1.0 DESCRIPTION "Camera-only height estimation ground station" LANGUAGES CXX)

# ---------------------------------------------------------------------------------------------
# Options
option(QS_BUILD_UI "Build the GLFW + Dear ImGui + VTK ground station (quadsight_ui, quadsight)" ON)
option(QS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QS_BUILD_BENCH "Build the Google Benchmark programs under tests/bench" ON)
option(QS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(DEFINED ENV{CI} AND NOT "$ENV{CI}" STREQUAL "" AND NOT "$ENV{CI}" STREQUAL "false")
  set(_qs_werror_default ON)
else()
  set(_qs_werror_default OFF)
endif()
option(QS_WERROR "Treat warnings as errors (ON by default when the environment sets CI)" ${_qs_werror_default})
set(QS_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Third-party test data (Middlebury, calibrations, quadrotor logs); never committed")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ---------------------------------------------------------------------------------------------
# Warnings and sanitizers live on an interface target that every project target links, so that
# third-party targets are never built with our flags.
add_library(quadsight_warnings INTERFACE)
target_compile_options(quadsight_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                   -Wnon-virtual-dtor -Wold-style-cast)
if(QS_WERROR)
  target_compile_options(quadsight_warnings INTERFACE -Werror)
endif()
if(QS_SANITIZE)
  target_compile_options(quadsight_warnings INTERFACE -fsanitize=address,undefined
                                                     -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(quadsight_warnings INTERFACE -fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------------------------------------
# Dependencies of the headless core (Debian packages, see scripts/install-deps.sh)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d imgcodecs videoio)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(core)
add_subdirectory(hw)  # hidapi and V4L2 transports, outside core (hw/CMakeLists.txt)
add_subdirectory(ui)  # without QS_BUILD_UI only its headless part (quadsight_ui_logic)
add_subdirectory(app)

if(QS_BUILD_TESTS OR QS_BUILD_BENCH)
  enable_testing()
  add_subdirectory(tests)
endif()

message(NOTICE "quadsight ${PROJECT_VERSION}: UI=${QS_BUILD_UI} tests=${QS_BUILD_TESTS} "
               "bench=${QS_BUILD_BENCH} sanitize=${QS_SANITIZE} werror=${QS_WERROR}")
