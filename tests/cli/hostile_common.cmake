# Helpers for the hostile-input scripts tests/cli/hostile_<area>.cmake (issue 19), run with
# cmake -P and -DCLI= -DSOURCE_DIR= -DDATA_DIR= -DWORK_DIR= [-DGUI= when the GUI is built].
#
#   hostile(EXPECT rc CONTAINS "a;b" ARGS arg...)  runs quadsight-cli ARGS; fails unless the exit
#       code is rc and, for rc 2, stderr is exactly one line that contains every CONTAINS item and
#       none of the raw library texts below. Leaves ${out} and ${err} in the caller's scope.
#   hostile_gui(...)  the same with the GUI's binary (skipped when GUI is not set).
#   expect_file_unchanged(path text)  fails unless path holds exactly text.
#   expect_no_temporaries(dir)  fails when an AtomicFile temporary (*.tmp-*) is left in dir.
foreach(v CLI SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "hostile: -D${v}=... is required")
  endif()
endforeach()
file(MAKE_DIRECTORY "${WORK_DIR}")

# Texts that mean a library spoke to the terminal itself, or an internal error escaped.
set(HOSTILE_FORBIDDEN "libpng" "libjpeg" "Corrupt JPEG" "Premature end" "[ WARN:" "[ERROR:" "GStreamer"
    "gst_" "OpenCV(" "terminate called" "internal error" "Assertion" "ffmpeg" "FFMPEG" "[mjpeg" "what():"
    "1.79769313486231")

function(_hostile_run binary expect_rc)
  cmake_parse_arguments(H "" "TIMEOUT" "CONTAINS;ARGS" ${ARGN})
  if(NOT H_TIMEOUT)
    set(H_TIMEOUT 60)
  endif()
  execute_process(COMMAND "${binary}" ${H_ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                  TIMEOUT ${H_TIMEOUT} WORKING_DIRECTORY "${WORK_DIR}")
  get_filename_component(name "${binary}" NAME)
  if(NOT rc STREQUAL "${expect_rc}")
    message(FATAL_ERROR "${name} ${H_ARGS}: exit '${rc}', expected ${expect_rc}\nstdout: ${out}\nstderr: ${err}")
  endif()
  if(expect_rc EQUAL 2)
    string(STRIP "${err}" e)
    string(FIND "${e}" "\n" nl)
    if(NOT nl EQUAL -1 OR e STREQUAL "")
      message(FATAL_ERROR "${name} ${H_ARGS}: expected one line on stderr, got:\n${err}")
    endif()
    foreach(s IN LISTS H_CONTAINS)
      string(FIND "${e}" "${s}" pos)
      if(pos EQUAL -1)
        message(FATAL_ERROR "${name} ${H_ARGS}: stderr does not mention '${s}':\n${err}")
      endif()
    endforeach()
  endif()
  foreach(s IN LISTS HOSTILE_FORBIDDEN)
    string(FIND "${err}" "${s}" pos)
    if(NOT pos EQUAL -1)
      message(FATAL_ERROR "${name} ${H_ARGS}: stderr has raw library or internal text '${s}':\n${err}")
    endif()
  endforeach()
  set(out "${out}" PARENT_SCOPE)
  set(err "${err}" PARENT_SCOPE)
endfunction()

macro(hostile)
  cmake_parse_arguments(_HM "" "EXPECT" "" ${ARGN})
  _hostile_run("${CLI}" ${_HM_EXPECT} ${_HM_UNPARSED_ARGUMENTS})
endmacro()

macro(hostile_gui)
  if(DEFINED GUI AND NOT GUI STREQUAL "")
    cmake_parse_arguments(_HG "" "EXPECT" "" ${ARGN})
    _hostile_run("${GUI}" ${_HG_EXPECT} ${_HG_UNPARSED_ARGUMENTS})
  endif()
endmacro()

function(expect_file_unchanged path text)
  if(NOT EXISTS "${path}")
    message(FATAL_ERROR "${path} was removed; expected it unchanged")
  endif()
  file(READ "${path}" now)
  if(NOT now STREQUAL text)
    message(FATAL_ERROR "${path} was changed by a failed command")
  endif()
endfunction()

function(expect_no_temporaries dir)
  file(GLOB left_over "${dir}/*.tmp-*")
  if(left_over)
    message(FATAL_ERROR "temporaries left behind: ${left_over}")
  endif()
endfunction()
