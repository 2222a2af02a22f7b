# Hostile inputs, faults in flight (issue 19): a malformed `fly --fault` or simulation.faults is
# refused in one line naming the option or field and what was expected, exit 2.
include("${CMAKE_CURRENT_LIST_DIR}/hostile_common.cmake")

hostile(EXPECT 2 CONTAINS "--fault;expected a kind of" ARGS fly --scenario hover --duration 0.1 --out "${WORK_DIR}/f" --fault nope@1)
hostile(EXPECT 2 CONTAINS "--fault;expected a start time" ARGS fly --scenario hover --duration 0.1 --out "${WORK_DIR}/f" --fault frame_drop@nan)
hostile(EXPECT 2 CONTAINS "--fault;expected the target head1 or head2" ARGS fly --scenario hover --duration 0.1 --out "${WORK_DIR}/f" --fault servo_stuck@1:left)
file(WRITE "${WORK_DIR}/faults.yaml" "simulation:\n  faults: \"frame_freeze@1+oops\"\n")
hostile(EXPECT 2 CONTAINS "simulation.faults;expected a duration" ARGS fly --scenario hover --duration 0.1 --out "${WORK_DIR}/f" --config "${WORK_DIR}/faults.yaml")
# config check and the GUI check the faults field too (the config layer cannot parse it).
hostile(EXPECT 2 CONTAINS "faults.yaml;simulation.faults;expected a duration" ARGS config check "${WORK_DIR}/faults.yaml")
hostile_gui(EXPECT 2 CONTAINS "faults.yaml;simulation.faults;expected a duration" ARGS --config "${WORK_DIR}/faults.yaml" --frames 1)
