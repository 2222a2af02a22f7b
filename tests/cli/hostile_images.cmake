# Hostile inputs, images and videos (issue 19): every command that reads an image or a video goes
# through io/image_file.h or io/video_file.h, so each class below ends in one line naming the
# file and what was expected, exit 2, with no libpng, libjpeg, OpenCV, FFmpeg or GStreamer text.
# The fixtures are tiny files in tests/data/hostile/ (made by hand: see their names).
include("${CMAKE_CURRENT_LIST_DIR}/hostile_common.cmake")
set(H "${SOURCE_DIR}/tests/data/hostile")

# The issue's case: a PNG that decodes to 20000x20000 px, refused from its header at once.
hostile(EXPECT 2 CONTAINS "huge_20000x20000.png;20000x20000 px exceeds the budget" TIMEOUT 20
        ARGS shift "${H}/huge_20000x20000.png" "${H}/huge_20000x20000.png")
# Zero and negative (beyond 2^31-1) sizes in the header: were "internal error".
hostile(EXPECT 2 CONTAINS "zero_width.png;zero width" ARGS shift "${H}/zero_width.png" "${H}/zero_width.png")
hostile(EXPECT 2 CONTAINS "negative_height.png;negative" ARGS disparity "${H}/negative_height.png"
        "${H}/negative_height.png" --out "${WORK_DIR}/d.pfm")
# A truncated JPEG: was measured as whole.
hostile(EXPECT 2 CONTAINS "truncated.jpg;truncated" ARGS shift "${H}/truncated.jpg" "${H}/truncated.jpg")
hostile(EXPECT 2 CONTAINS "truncated.jpg;truncated" ARGS track "${H}/truncated.jpg")
hostile(EXPECT 2 CONTAINS "truncated.jpg;truncated" ARGS height "${H}/truncated.jpg" "${H}/truncated.jpg")
# A decode that warns is an error: corrupt JPEG data with intact markers, a PNG whose IDAT is
# garbage under a correct CRC (libpng used to print its own line first).
hostile(EXPECT 2 CONTAINS "corrupt_data.jpg;corrupt JPEG" ARGS shift "${H}/corrupt_data.jpg" "${H}/corrupt_data.jpg")
hostile(EXPECT 2 CONTAINS "corrupt_idat.png;corrupt PNG" ARGS shift "${H}/corrupt_idat.png" "${H}/corrupt_idat.png")
hostile(EXPECT 2 CONTAINS "corrupt_idat.png;corrupt PNG" ARGS height "${H}/corrupt_idat.png" "${H}/corrupt_idat.png")
# Not an image at all, a directory, a device.
hostile(EXPECT 2 CONTAINS "not_an_image.png;not an image; expected PNG" ARGS track "${H}/not_an_image.png")
hostile(EXPECT 2 CONTAINS "${H};expected a regular file" ARGS shift "${H}" "${H}")
hostile(EXPECT 2 CONTAINS "/dev/zero;expected a regular file" TIMEOUT 20 ARGS shift /dev/zero /dev/zero)

# calibrate reads every pair of its folder through the same reader.
file(REMOVE_RECURSE "${WORK_DIR}/pairs")
file(MAKE_DIRECTORY "${WORK_DIR}/pairs")
file(COPY_FILE "${H}/corrupt_idat.png" "${WORK_DIR}/pairs/left01.png")
file(COPY_FILE "${H}/corrupt_idat.png" "${WORK_DIR}/pairs/right01.png")
hostile(EXPECT 2 CONTAINS "left01.png;corrupt PNG" ARGS calibrate --pairs "${WORK_DIR}/pairs" --board 9x6
        --square 0.025 --out "${WORK_DIR}/c.yml")
# ... and so does the images: source.
file(COPY_FILE "${H}/huge_20000x20000.png" "${WORK_DIR}/pairs/left01.png")
hostile(EXPECT 2 CONTAINS "left01.png;exceeds the budget" TIMEOUT 20 ARGS height --source "images:${WORK_DIR}/pairs" --frames 1)

# A file that is not a video: one line, FFmpeg only (was 7-12 lines of GStreamer/FFmpeg text).
file(WRITE "${WORK_DIR}/notes.avi" "these are notes, not a video\n")
hostile(EXPECT 2 CONTAINS "notes.avi;expected a video FFmpeg can decode" ARGS track "${WORK_DIR}/notes.avi")
hostile(EXPECT 2 CONTAINS "notes.avi;expected a video FFmpeg can decode"
        ARGS height --source "videos:${WORK_DIR}/notes.avi,${WORK_DIR}/notes.avi" --frames 1)
hostile(EXPECT 2 CONTAINS "/dev/zero;expected a regular file" TIMEOUT 20 ARGS track /dev/zero)
# The GUI reads images and videos through the same two functions (its sources are the ones above),
# but it reports a source that fails in its window, not on stderr, and needs a display for that;
# only its command line is checked here (tests/cli/hostile_files.cmake).
