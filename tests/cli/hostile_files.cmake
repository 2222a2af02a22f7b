# Hostile inputs, files (issue 19): what is not a regular file, or too large, never hangs a
# command or grows its memory; it is refused in one line naming the file, exit 2.
include("${CMAKE_CURRENT_LIST_DIR}/hostile_common.cmake")

# A directory, a device that never ends, a FIFO with no writer: refused before any read.
hostile(EXPECT 2 CONTAINS "${WORK_DIR};expected a regular file, got a directory" ARGS config check "${WORK_DIR}")
hostile(EXPECT 2 CONTAINS "/dev/zero;expected a regular file" TIMEOUT 20 ARGS config check /dev/zero)
hostile(EXPECT 2 CONTAINS "/dev/zero;expected a regular file" TIMEOUT 20 ARGS sweep --heights 1:1:1 --frames 1 --out "${WORK_DIR}/s" --config /dev/zero)
hostile(EXPECT 2 CONTAINS "${WORK_DIR};directory" ARGS render --height 1 --out "${WORK_DIR}/r" --config "${WORK_DIR}")
hostile_gui(EXPECT 2 CONTAINS "/dev/zero;expected a regular file" TIMEOUT 20 ARGS --config /dev/zero --frames 1)
