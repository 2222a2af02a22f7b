# Hostile inputs, outputs on disk (issue 19): every file a command writes goes through
# core/base/atomic_file.h; a command that fails leaves an earlier file as it was, a group of
# files (render's left/right/truth, fly's tables and summary) is replaced whole or not at all,
# and no temporary is left behind.
include("${CMAKE_CURRENT_LIST_DIR}/hostile_common.cmake")

# render: right.png cannot be written (a folder of that name); left.png and truth.json of an
# earlier run stay as they were (render used to replace left.png and then fail).
set(r "${WORK_DIR}/render")
file(REMOVE_RECURSE "${r}")
file(MAKE_DIRECTORY "${r}/right.png")
file(WRITE "${r}/left.png" "earlier left")
file(WRITE "${r}/truth.json" "earlier truth")
hostile(EXPECT 2 CONTAINS "right.png;directory" ARGS render --height 1.5 --out "${r}")
expect_file_unchanged("${r}/left.png" "earlier left")
expect_file_unchanged("${r}/truth.json" "earlier truth")
expect_no_temporaries("${r}")

# A good render for the cases below.
set(good "${WORK_DIR}/good")
hostile(EXPECT 0 ARGS render --height 1.5 --out "${good}")

# track --csv: a bad frame after a good one leaves the earlier CSV whole (it used to be
# overwritten with a partial one).
set(t "${WORK_DIR}/track")
file(REMOVE_RECURSE "${t}")
file(MAKE_DIRECTORY "${t}")
file(WRITE "${t}/bad.png" "not a png at all")
file(WRITE "${t}/out.csv" "earlier csv\n")
hostile(EXPECT 2 CONTAINS "bad.png" ARGS track "${good}/left.png" "${t}/bad.png" --csv "${t}/out.csv")
expect_file_unchanged("${t}/out.csv" "earlier csv\n")
expect_no_temporaries("${t}")
# ... and a complete run replaces it whole.
hostile(EXPECT 0 ARGS track "${good}/left.png" "${good}/right.png" --csv "${t}/out.csv")
file(STRINGS "${t}/out.csv" rows)
list(LENGTH rows n)
if(NOT n EQUAL 3)
  message(FATAL_ERROR "track --csv: expected a header and 2 rows, got ${n}")
endif()

# fly: summary.json cannot be written; the earlier run's tables stay (no flight is started).
set(f "${WORK_DIR}/fly")
file(REMOVE_RECURSE "${f}")
file(MAKE_DIRECTORY "${f}/summary.json")
file(WRITE "${f}/trajectory.csv" "earlier trajectory\n")
hostile(EXPECT 2 CONTAINS "summary.json;directory" ARGS fly --scenario hover --duration 0.5 --out "${f}")
expect_file_unchanged("${f}/trajectory.csv" "earlier trajectory\n")
expect_no_temporaries("${f}")

# height --list --out, disparity --out: a folder named as the output file, refused in one line.
file(WRITE "${WORK_DIR}/list.csv" "left,right\n${good}/left.png,${good}/right.png\n")
hostile(EXPECT 2 CONTAINS "--out;${WORK_DIR};directory" ARGS height --list "${WORK_DIR}/list.csv" --out "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}/d.pfm")
hostile(EXPECT 2 CONTAINS "d.pfm;directory" ARGS disparity "${good}/left.png" "${good}/right.png" --out "${WORK_DIR}/d.pfm")
expect_no_temporaries("${WORK_DIR}")

# A run too short to score prints no "nan" (fly used to print "RMSE nan m"), and its summary
# says null with the counts.
set(s "${WORK_DIR}/short")
hostile(EXPECT 0 ARGS fly --scenario hover --duration 0.05 --out "${s}")
string(FIND "${out}" "nan" pos)
if(NOT pos EQUAL -1)
  message(FATAL_ERROR "fly --duration 0.05 printed nan: ${out}")
endif()
file(READ "${s}/summary.json" summary)
string(FIND "${summary}" "nan" pos)
if(NOT pos EQUAL -1)
  message(FATAL_ERROR "fly --duration 0.05 wrote nan in summary.json: ${summary}")
endif()

# sweep: a height where no estimate is valid (the landmark is under a pixel from 200 m) says
# n/a with n_valid 0, never RMSE 0.
set(w "${WORK_DIR}/sweep")
hostile(EXPECT 0 ARGS sweep --system stereo --heights 200:200:1 --frames 2 --threads 1 --out "${w}")
file(STRINGS "${w}/sweep.csv" rows)
list(GET rows 1 row)
if(NOT row MATCHES "^stereo,default,200,2,0,n/a,n/a,n/a,n/a,n/a$")
  message(FATAL_ERROR "sweep.csv row for no valid estimate: '${row}'")
endif()
