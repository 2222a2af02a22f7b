# quadsight: the two commands of the README, and the rest.
#   make run        install dependencies, build Release, start the ground station
#   make test       install dependencies, build, run every test (ctest)
#   make test-asan  the tests under AddressSanitizer + UndefinedBehaviorSanitizer (headless build)
#   make bench      the benchmarks under tests/bench (each against OpenCV, in the same run)
#   make soak       one simulated hour through the station runner, recording (SOAK_ARGS="--minutes 5")
#   make smoke      the ground station under Xvfb for 300 frames, with --stats and a screenshot
BUILD_DIR ?= build
ASAN_DIR  ?= build-asan
JOBS      ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?=
GENERATOR := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")
CONFIGURE = cmake -S . -B $(1) $(if $(wildcard $(1)/CMakeCache.txt),,$(GENERATOR)) --log-level=NOTICE

.PHONY: all deps build run test test-asan fuzz bench soak smoke clean format

all: build

deps:
	@scripts/install-deps.sh

build: deps
	@$(call CONFIGURE,$(BUILD_DIR)) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	@cmake --build $(BUILD_DIR) -j $(JOBS)

run: build
	@$(BUILD_DIR)/app/quadsight

test: build
	@ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

test-asan: deps
	@$(call CONFIGURE,$(ASAN_DIR)) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQS_SANITIZE=ON \
	  -DQS_BUILD_UI=OFF -DQS_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	@cmake --build $(ASAN_DIR) -j $(JOBS)
	@ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --test-dir $(ASAN_DIR) --output-on-failure -j $(JOBS)

fuzz: deps
	@tests/fuzz/run_fuzzers.sh $(or $(FUZZ_SECONDS),60) build-fuzz

bench: build
	@cmake --build $(BUILD_DIR) --target run_benchmarks

soak: build
	@cmake --build $(BUILD_DIR) --target soak_bench
	@$(BUILD_DIR)/tests/bench/soak_bench $(SOAK_ARGS)

smoke: build
	@xvfb-run -a -s "-screen 0 1280x800x24" $(BUILD_DIR)/app/quadsight --frames 300 --stats \
	  --screenshot $(BUILD_DIR)/smoke.png
	@echo "screenshot: $(BUILD_DIR)/smoke.png"

format:
	@git ls-files '*.h' '*.cpp' | xargs clang-format -i

clean:
	@rm -rf $(BUILD_DIR) $(ASAN_DIR) build-fuzz
