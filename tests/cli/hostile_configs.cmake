# Hostile inputs, configs, calibrations, PFM maps, Middlebury calib.txt, image lists and
# `calibrate` (issue 19): one case per class, each a clean one-line error naming the file or
# option and what was expected, exit 2 (never "internal error" or a library's own text).
include("${CMAKE_CURRENT_LIST_DIR}/hostile_common.cmake")
set(W "${WORK_DIR}")

# --- config: strict YAML ----------------------------------------------------------------------
file(WRITE "${W}/complex_key.yaml" "? [camera, stereo]\n: 1\n")
hostile(EXPECT 2 CONTAINS "complex_key.yaml:1:;complex key" ARGS config check "${W}/complex_key.yaml")
hostile_gui(EXPECT 2 CONTAINS "complex_key.yaml;complex key" ARGS --config "${W}/complex_key.yaml" --frames 1)
file(WRITE "${W}/duplicate.yaml" "camera:\n  width_px: 640\n  width_px: 320\n")
hostile(EXPECT 2 CONTAINS "duplicate.yaml:3;camera.width_px;duplicate key (first at line 2" ARGS config check "${W}/duplicate.yaml")
file(WRITE "${W}/octal.yaml" "camera:\n  width_px: 0640\n")
hostile(EXPECT 2 CONTAINS "octal.yaml:2;camera.width_px;no leading zeros;got '0640'" ARGS config check "${W}/octal.yaml")
file(WRITE "${W}/alias.yaml" "camera: &c {width_px: 640}\nstereo: *c\n")
hostile(EXPECT 2 CONTAINS "alias.yaml:1;anchors" ARGS config check "${W}/alias.yaml")
string(REPEAT "[" 100 open)
string(REPEAT "]" 100 close)
file(WRITE "${W}/deep.yaml" "${open}${close}\n")
hostile(EXPECT 2 CONTAINS "deep.yaml;at most 32 levels of nested" ARGS config check "${W}/deep.yaml")
string(REPEAT "[" 100000 deep)  # unterminated: overflowed the stack inside yaml-cpp's parser
file(WRITE "${W}/deep_open.yaml" "${deep}")
hostile(EXPECT 2 CONTAINS "deep_open.yaml:1:" ARGS config check "${W}/deep_open.yaml")

# --- simulation.realism: the loader takes any string, the simulator names the effects ---------
file(WRITE "${W}/realism.yaml" "simulation:\n  realism: calibration,sunspots\n")
hostile(EXPECT 2 CONTAINS "realism.yaml;simulation.realism;got 'sunspots';calibration, unsync, rolling_shutter;flicker"
        ARGS config check "${W}/realism.yaml")
hostile(EXPECT 2 CONTAINS "realism.yaml;simulation.realism;got 'sunspots'"
        ARGS fly --scenario hover --duration 0.1 --out "${W}/realism_fly" --config "${W}/realism.yaml")
hostile_gui(EXPECT 2 CONTAINS "realism.yaml;simulation.realism;got 'sunspots'" ARGS --config "${W}/realism.yaml" --frames 1)
file(WRITE "${W}/realism_twice.yaml" "simulation:\n  realism: mjpg, mjpg\n")
hostile(EXPECT 2 CONTAINS "realism_twice.yaml;simulation.realism;'mjpg' twice" ARGS config check "${W}/realism_twice.yaml")
file(WRITE "${W}/realism_list.yaml" "simulation:\n  realism: [calibration, unsync]\n")
hostile(EXPECT 2 CONTAINS "realism_list.yaml:2:;simulation.realism" ARGS config check "${W}/realism_list.yaml")
hostile(EXPECT 2 CONTAINS "--realism;expected ideal, realistic or;got 'perfect'"
        ARGS fly --scenario hover --duration 0.1 --out "${W}/realism_fly" --realism perfect)
hostile(EXPECT 2 CONTAINS "--realism;empty name"
        ARGS fly --scenario hover --duration 0.1 --out "${W}/realism_fly" --realism "calibration,")

# --- calibration files ------------------------------------------------------------------------
set(K "!!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n")
set(D "!!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n")
set(R "!!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n")
function(write_calib name tx ty)
  file(WRITE "${W}/${name}" "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\nK1: ${K}D1: ${D}K2: ${K}D2: ${D}R: ${R}"
       "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ ${tx}, ${ty}, 0. ]\n")
endfunction()
write_calib(flipped.yml 0.15 0.)
write_calib(vertical.yml 0. -0.15)
hostile(EXPECT 2 CONTAINS "flipped.yml;T: expected the right camera on the right;swap"
        ARGS height --calib "${W}/flipped.yml" "${W}/none_l.png" "${W}/none_r.png")
hostile(EXPECT 2 CONTAINS "vertical.yml;T: expected a horizontal rig;side by side"
        ARGS height --calib "${W}/vertical.yml" "${W}/none_l.png" "${W}/none_r.png")
file(WRITE "${W}/broken.yml" "%YAML:1.0\nK1: !!opencv-matrix\n   rows: -3\n   cols: 3\n   dt: d\n   data: [ 1 ]\n")
hostile(EXPECT 2 CONTAINS "broken.yml;K1" ARGS height --calib "${W}/broken.yml" "${W}/none_l.png" "${W}/none_r.png")
hostile(EXPECT 2 CONTAINS "/dev/zero;expected a regular file" TIMEOUT 20
        ARGS height --calib /dev/zero "${W}/none_l.png" "${W}/none_r.png")
file(WRITE "${W}/ros_left.yaml" "image_width: 0640\nimage_height: 480\n")
hostile(EXPECT 2 CONTAINS "ros_left.yaml;image_width;got '0640'"
        ARGS height --calib "${W}/ros_left.yaml,${W}/ros_left.yaml" "${W}/none_l.png" "${W}/none_r.png")

# --- PFM and Middlebury calib.txt --------------------------------------------------------------
# No quadsight-cli command reads them (only tests/bench/disparity_eval does): their classes are
# tests/io/hostile_input_test.cpp (HostilePfm, HostileMiddlebury) and the fuzz targets.

# --- image lists ------------------------------------------------------------------------------
file(WRITE "${W}/list_fields.csv" "left,right\na.png,b.png,c.png\n")
hostile(EXPECT 2 CONTAINS "list_fields.csv:2;expected 2 fields" ARGS height --list "${W}/list_fields.csv")
file(WRITE "${W}/list_angles.csv" "left,right,a1,a2,a3\na.png,b.png,0.1,0x1,0\n")
hostile(EXPECT 2 CONTAINS "list_angles.csv:2;a2;joint angle" ARGS height --rig vergence --list "${W}/list_angles.csv")
hostile(EXPECT 2 CONTAINS "${W};expected a regular file" ARGS height --list "${W}")

# --- calibrate --------------------------------------------------------------------------------
if(DATA_DIR AND EXISTS "${DATA_DIR}/stereo/opencv_chessboard_pairs/left01.jpg")
  set(P "${DATA_DIR}/stereo/opencv_chessboard_pairs")
  hostile(EXPECT 2 CONTAINS "--board;from 3 to 1000" ARGS calibrate --pairs "${P}" --board 2x2 --square 0.025 --out "${W}/c.yml")
  hostile(EXPECT 2 CONTAINS "--board" ARGS calibrate --pairs "${P}" --board 1x9 --square 0.025 --out "${W}/c.yml")
  # Five copies of one pair: one distinct view.
  file(MAKE_DIRECTORY "${W}/copies")
  foreach(i 1 2 3 4 5)
    file(COPY_FILE "${P}/left01.jpg" "${W}/copies/left0${i}.jpg")
    file(COPY_FILE "${P}/right01.jpg" "${W}/copies/right0${i}.jpg")
  endforeach()
  hostile(EXPECT 2 CONTAINS "distinct pairs;got 1 of 5;4 more repeat an earlier view"
          ARGS calibrate --pairs "${W}/copies" --board 9x6 --square 0.025 --out "${W}/copies.yml")
  if(EXISTS "${W}/copies.yml")
    message(FATAL_ERROR "calibrate wrote copies.yml from one repeated view")
  endif()
  # Left and right images of different moments: a large epipolar error, refused, nothing written.
  file(MAKE_DIRECTORY "${W}/mixed")
  set(rights 03 04 05 06 07 08 09 11 12 13 14 01 02)
  set(i 0)
  foreach(l 01 02 03 04 05 06 07 08 09 11 12 13 14)
    list(GET rights ${i} r)
    file(COPY_FILE "${P}/left${l}.jpg" "${W}/mixed/left${l}.jpg")
    file(COPY_FILE "${P}/right${r}.jpg" "${W}/mixed/right${l}.jpg")
    math(EXPR i "${i} + 1")
  endforeach()
  file(REMOVE "${W}/mixed.yml")
  hostile(EXPECT 2 CONTAINS "one moment each;rms reprojection error of" TIMEOUT 300
          ARGS calibrate --pairs "${W}/mixed" --board 9x6 --square 0.025 --out "${W}/mixed.yml")
  if(EXISTS "${W}/mixed.yml")
    message(FATAL_ERROR "calibrate wrote mixed.yml although it refused it")
  endif()
  # What calibrate writes, height reads (it gave "internal error").
  hostile(EXPECT 0 TIMEOUT 300 ARGS calibrate --pairs "${P}" --board 9x6 --square 0.025 --out "${W}/good.yml")
  hostile(EXPECT 0 ARGS height --calib "${W}/good.yml" "${P}/left01.jpg" "${P}/right01.jpg")
endif()

# calibrate on pairs with left and right swapped: refused with what to do (the file it wrote gave
# `height` an "internal error").
if(DATA_DIR AND EXISTS "${DATA_DIR}/stereo/opencv_chessboard_pairs/left01.jpg")
  file(MAKE_DIRECTORY "${W}/swapped")
  foreach(i 01 02 03 04 05 06)
    file(COPY_FILE "${P}/left${i}.jpg" "${W}/swapped/right${i}.jpg")
    file(COPY_FILE "${P}/right${i}.jpg" "${W}/swapped/left${i}.jpg")
  endforeach()
  hostile(EXPECT 2 CONTAINS "left and right are swapped" TIMEOUT 300
          ARGS calibrate --pairs "${W}/swapped" --board 9x6 --square 0.025 --out "${W}/swapped.yml")
endif()
