# Test-time check of the headless boundary of quadsight_core (cmake -P).
# 1. No file under core/ includes a GL, VTK, GLFW, ImGui or hidapi header.
# 2. With quadsight_core's exact include path, none of those headers compiles: VTK and ImGui
#    are not on the path at all, and the GL/GLFW/hidapi names that /usr/include would provide
#    are shadowed by cmake/headless_guard, whose headers #error.
foreach(v CXX INCLUDE_PATH CORE_DIR WORK_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "core_boundary.cmake: -D${v}=... is required")
  endif()
endforeach()

set(forbidden_regex "#[ \t]*include[ \t]*[<\"](vtk|GL/|GLFW/|glad/|imgui|backends/imgui|hidapi|X11/)")
file(GLOB_RECURSE core_files "${CORE_DIR}/*.h" "${CORE_DIR}/*.hpp" "${CORE_DIR}/*.cpp" "${CORE_DIR}/*.cc")
set(violations "")
foreach(f IN LISTS core_files)
  file(STRINGS "${f}" hits REGEX "${forbidden_regex}")
  foreach(h IN LISTS hits)
    string(APPEND violations "  ${f}: ${h}\n")
  endforeach()
endforeach()
if(violations)
  message(FATAL_ERROR "core/ must stay headless, but includes:\n${violations}")
endif()
list(LENGTH core_files n_files)
message(STATUS "scanned ${n_files} files under core/: no window, GL or device includes")

set(inc_flags "")
foreach(d IN LISTS INCLUDE_PATH)
  list(APPEND inc_flags "-I${d}")
endforeach()
file(MAKE_DIRECTORY "${WORK_DIR}")
set(probes GL/gl.h GLFW/glfw3.h imgui.h imgui/imgui.h backends/imgui_impl_glfw.h
           vtkObject.h vtkRenderer.h vtk_glew.h hidapi.h hidapi/hidapi.h)
foreach(h IN LISTS probes)
  string(MAKE_C_IDENTIFIER "${h}" id)
  set(src "${WORK_DIR}/probe_${id}.cpp")
  file(WRITE "${src}" "#include <${h}>\nint main() { return 0; }\n")
  execute_process(COMMAND "${CXX}" -std=c++17 -fsyntax-only ${inc_flags} "${src}"
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc EQUAL 0)
    message(FATAL_ERROR "<${h}> compiles with quadsight_core's include path; the boundary is open")
  endif()
  message(STATUS "<${h}> is not reachable from quadsight_core")
endforeach()

# The probe itself must be able to succeed, or the check above proves nothing.
set(src "${WORK_DIR}/probe_allowed.cpp")
file(WRITE "${src}" "#include <Eigen/Core>\n#include <opencv2/core.hpp>\n#include \"core/geometry/camera.h\"\nint main() { return 0; }\n")
execute_process(COMMAND "${CXX}" -std=c++17 -fsyntax-only ${inc_flags} "${src}"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "control probe (Eigen, OpenCV, core headers) failed to compile:\n${err}")
endif()
message(STATUS "control probe with Eigen, OpenCV and core headers compiles")
