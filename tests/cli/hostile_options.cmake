# Hostile inputs, numeric options (issue 19): every number a command or the GUI takes goes
# through one parser (core/base/number_option.h, app/number_options.h): finite only, in a range
# with its unit, integers that are integers; one line naming the option and what was expected,
# exit 2. Never "internal error", never the default value as if nothing had been given, never
# DBL_MAX digits (hostile_common.cmake forbids them).
include("${CMAKE_CURRENT_LIST_DIR}/hostile_common.cmake")

# Non-finite and out-of-range values of a real option (height --fx gave "internal error" on inf,
# the default-parameter height on nan; --baseline 0 was "not given").
hostile(EXPECT 2 CONTAINS "--fx: expected a finite number from 1 to 1e+06 (px), got 'inf'" ARGS height a.png b.png --fx inf)
hostile(EXPECT 2 CONTAINS "--fx: expected a finite number;got 'nan'" ARGS height a.png b.png --fx nan)
hostile(EXPECT 2 CONTAINS "--fx;got '1e999'" ARGS height a.png b.png --fx 1e999)
hostile(EXPECT 2 CONTAINS "--fx;got '-554'" ARGS height a.png b.png --fx -554)
hostile(EXPECT 2 CONTAINS "--baseline: expected a finite number;(m), got '0'" ARGS height a.png b.png --baseline 0)
hostile(EXPECT 2 CONTAINS "--duration;(s)" ARGS height --source sim --duration inf)
# Integers that are not integers, and text that is not a number.
hostile(EXPECT 2 CONTAINS "--window: expected an integer from 16;got '2.5'" ARGS shift a.png b.png --window 2.5)
hostile(EXPECT 2 CONTAINS "--frames: expected an integer from 1 to 100000, got '2.5'" ARGS sweep --frames 2.5 --out "${WORK_DIR}/s")
hostile(EXPECT 2 CONTAINS "--threads;got '-1'" ARGS sweep --threads -1 --out "${WORK_DIR}/s")
hostile(EXPECT 2 CONTAINS "--flights: expected --profile realistic" ARGS sweep --flights 4 --out "${WORK_DIR}/s")
hostile(EXPECT 2 CONTAINS "--flights 60: expected at most --frames (50)" ARGS sweep --profile realistic --flights 60 --out "${WORK_DIR}/s")
hostile(EXPECT 2 CONTAINS "--flights: expected an integer from 1 to 10000, got '0'" ARGS sweep --profile realistic --flights 0 --out "${WORK_DIR}/s")
hostile(EXPECT 2 CONTAINS "--seed: expected an integer >= 0, got '1.5'" ARGS fly --scenario hover --duration 1 --seed 1.5 --out "${WORK_DIR}/f")
hostile(EXPECT 2 CONTAINS "--duration: expected a finite number > 0 and <= 86400 (s), got 'nan'" ARGS fly --scenario hover --duration nan --out "${WORK_DIR}/f")
hostile(EXPECT 2 CONTAINS "--height;(m), got 'nan'" ARGS render --height nan --out "${WORK_DIR}/r")
hostile(EXPECT 2 CONTAINS "--roll;(rad), got 'inf'" ARGS render --height 1 --roll inf --out "${WORK_DIR}/r")
hostile(EXPECT 2 CONTAINS "--fps: expected a finite number > 0;got '0'" ARGS track a.png --fps 0)
hostile(EXPECT 2 CONTAINS "--max-disp: expected an integer from 1 to 1024 (px), got '1e999'" ARGS disparity a.png b.png --out d.pfm --max-disp 1e999)
hostile(EXPECT 2 CONTAINS "--square: expected a finite number > 0 and <= 1 (m), got 'inf'" ARGS calibrate --pairs "${WORK_DIR}" --board 9x6 --square inf --out c.yml)
hostile(EXPECT 2 CONTAINS "--duration;got 'inf'" ARGS record --source sim --duration inf "${WORK_DIR}/x.qsdb")
hostile(EXPECT 2 CONTAINS "--speed;got 'nan'" ARGS replay "${WORK_DIR}/x.qsdb" --speed nan)
hostile(EXPECT 2 CONTAINS "--from;got '-1'" ARGS replay "${WORK_DIR}/x.qsdb" --from -1)

# A range that the input narrows says why: the image is smaller than the window allows.
# A binary P5 image 1 px wide and 16 px high (the reader takes P5/P6, not ASCII P2).
file(WRITE "${WORK_DIR}/thin.pgm" "P5\n1 16\n255\n0123456789ABCDEF")
hostile(EXPECT 2 CONTAINS "--window 16: the image is 1 px wide, smaller than the 16 px minimum"
        ARGS shift "${WORK_DIR}/thin.pgm" "${WORK_DIR}/thin.pgm" --window 16)
# --window 8 is refused by the parser: under 16 px no phase correlation is confident (a 50 px
# shift came back valid and a few px long from an 8 px window).
hostile(EXPECT 2 CONTAINS "--window: expected an integer from 16 to 65536 (px), got '8'" ARGS shift a.png b.png --window 8)

# The GUI's command line, the same parser.
hostile_gui(EXPECT 2 CONTAINS "--max-fps;got 'nan'" ARGS --max-fps nan)
hostile_gui(EXPECT 2 CONTAINS "--seek: expected a finite number >= 0 (s), got 'inf'" ARGS --seek inf)
hostile_gui(EXPECT 2 CONTAINS "--frames: expected an integer;got '2.5'" ARGS --frames 2.5)
hostile_gui(EXPECT 2 CONTAINS "--square;got '0'" ARGS --square 0)
