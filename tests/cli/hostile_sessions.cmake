# Hostile inputs, session files (issue 19): info, replay and export refuse what is not a session
# in one line naming the file, exit 2, never an abort or SQLite's own text on stderr.
include("${CMAKE_CURRENT_LIST_DIR}/hostile_common.cmake")

file(WRITE "${WORK_DIR}/empty.qsdb" "")
file(WRITE "${WORK_DIR}/text.qsdb" "a text file, not a session\n")
file(REMOVE "${WORK_DIR}/fifo.qsdb")
execute_process(COMMAND mkfifo "${WORK_DIR}/fifo.qsdb" RESULT_VARIABLE fifo_rc)
# A real session, cut in half.
execute_process(COMMAND "${CLI}" record "${WORK_DIR}/s.qsdb" --duration 0.5 --frames jpeg --overwrite
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "record failed (${rc})")
endif()
file(SIZE "${WORK_DIR}/s.qsdb" size)
math(EXPR half "${size} / 2")
execute_process(COMMAND head -c ${half} "${WORK_DIR}/s.qsdb" OUTPUT_FILE "${WORK_DIR}/cut.qsdb")

foreach(cmd info replay export)
  set(extra "")
  if(cmd STREQUAL "export")
    set(extra --csv "${WORK_DIR}/csv_out")
  endif()
  hostile(EXPECT 2 CONTAINS "${WORK_DIR};not a regular file" ARGS ${cmd} "${WORK_DIR}" ${extra})
  hostile(EXPECT 2 CONTAINS "/dev/zero;not a regular file" TIMEOUT 20 ARGS ${cmd} /dev/zero ${extra})
  if(fifo_rc EQUAL 0)
    hostile(EXPECT 2 CONTAINS "fifo.qsdb;not a regular file" TIMEOUT 20 ARGS ${cmd} "${WORK_DIR}/fifo.qsdb" ${extra})
  endif()
  hostile(EXPECT 2 CONTAINS "empty.qsdb;not a session file" ARGS ${cmd} "${WORK_DIR}/empty.qsdb" ${extra})
  hostile(EXPECT 2 CONTAINS "text.qsdb;not a session file" ARGS ${cmd} "${WORK_DIR}/text.qsdb" ${extra})
  hostile(EXPECT 2 CONTAINS "cut.qsdb;damaged" ARGS ${cmd} "${WORK_DIR}/cut.qsdb" ${extra})
endforeach()
file(REMOVE "${WORK_DIR}/fifo.qsdb")
