# interpslam: the two commands a new user types are `make demo` and `make test`.
# Both install missing Debian packages first (scripts/install-deps.sh), then build with CMake+Ninja.
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
GENERATOR := $(shell command -v ninja >/dev/null 2>&1 && echo Ninja || echo "Unix Makefiles")
CTEST_ARGS ?=

.PHONY: all deps configure build demo test test-unit test-e2e test-realdata bench suite clean \
        build-asan build-tsan test-asan test-tsan build-fuzz fuzz

all: build

deps:
	@bash scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=Release

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# Renders the embedded synthetic rotating sequence, runs it, prints the result.
demo: build
	$(BUILD)/interpslam demo --out $(BUILD)/demo

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) $(CTEST_ARGS)

test-unit: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L unit

test-e2e: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L e2e

test-realdata: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L realdata

bench: build
	@for b in $(BUILD)/bench/*_bench; do [ -x "$$b" ] && "$$b"; done

# The standing results (bench/suite.sh): every policy on the renders at fixed seeds and the real
# sequences in ../shared/data, written to docs/results.md (about 25 minutes on 2 cores).
suite: build
	bash bench/suite.sh --out $(BUILD)/suite -j $(JOBS)

# --- sanitizers (docs/testing.md): each in its own folder, Release (-O2) plus -g, only the targets
# its test subset needs, no benchmarks. .ci/run runs `make test-tsan` and `make test-asan ASAN_E2E=`
# (the unit tests only: the e2e programs' ASan build would add minutes to CI).
ASAN_BUILD ?= build-asan
TSAN_BUILD ?= build-tsan
SAN_CMAKE = -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=Release -DINTERPSLAM_BENCH=OFF
UNIT_TARGETS := $(patsubst tests/unit/%_test.cpp,unit_%,$(wildcard tests/unit/*_test.cpp))
# ASan+UBSan: every unit test, and the e2e tests that are short (the CLI's eval and error
# handling, the readers, snapshot/restore, a corrupt image midway); `make test-asan ASAN_E2E=.`
# runs every e2e test built here (all pass; about 12 more minutes on 2 cores).
# ASAN_E2E empty: the unit tests only, and the e2e programs are not built.
ASAN_E2E ?= ^(EvalCli\..*|SynthReaders\..*|SlamE2E\.(RestoringASnapshotTakesOutTheKeyFramesMadeSince|ADeferredKeyFrameIsMadeOnlyWhenCommitted)|RunCli\.(CorruptImageMidwayFailsCleanly|FallbackOrbSlam2IsRecorded))$$
ASAN_TARGETS := interpslam_cli $(UNIT_TARGETS) sanitizer_check_address sanitizer_check_undefined \
                $(if $(ASAN_E2E),e2e_slam e2e_run_cli e2e_eval_cli e2e_synth_readers)
export ASAN_OPTIONS ?= halt_on_error=1:detect_leaks=1
export UBSAN_OPTIONS ?= halt_on_error=1:print_stacktrace=1
# TSan: the tests that run tracking and local mapping on two threads. Pinned to one CPU: oneTBB
# sizes its pool from the affinity mask, so TBB (ours and OpenCV's parallel_for) starts no worker
# threads; its task handoff happens inside the uninstrumented libtbb, invisible to TSan, and would
# make every parallel_for a false report. Tracking and local mapping keep their two threads (TSan
# finds races by happens-before, not by timing). (CHOLMOD's OpenMP threads, which do not follow
# the mask: tests/sanitizers/tsan.supp.) The threaded loop-closing test (SlamE2E.ThreadedLoopClosingCorrectsAnRgbdRoomLap, about
# 5 minutes under TSan) is left out of the default list for CI time; add it with TSAN_TESTS=...
TSAN_TARGETS := interpslam_cli e2e_slam e2e_run_cli sanitizer_check_thread
TSAN_TESTS ?= ^(SlamE2E\.ThreadedLocalMappingTracksToo|RunCli\.RealtimeFeedsFramesAtTheirTimestamps)$$
TSAN_CPU = $(shell taskset -cp $$$$ 2>/dev/null | sed -E 's/.*: *([0-9]+).*/\1/')
TSAN_PIN ?= $(if $(TSAN_CPU),taskset -c $(TSAN_CPU))
export TSAN_OPTIONS ?= halt_on_error=1:second_deadlock_stack=1:history_size=7:suppressions=$(CURDIR)/tests/sanitizers/tsan.supp

$(ASAN_BUILD)/CMakeCache.txt:
	cmake -S . -B $(ASAN_BUILD) $(SAN_CMAKE) -DINTERPSLAM_SANITIZE=address,undefined

$(TSAN_BUILD)/CMakeCache.txt:
	cmake -S . -B $(TSAN_BUILD) $(SAN_CMAKE) -DINTERPSLAM_SANITIZE=thread

build-asan: deps $(ASAN_BUILD)/CMakeCache.txt
	cmake --build $(ASAN_BUILD) -j $(JOBS) --target $(ASAN_TARGETS)

build-tsan: deps $(TSAN_BUILD)/CMakeCache.txt
	cmake --build $(TSAN_BUILD) -j $(JOBS) --target $(TSAN_TARGETS)

# Each test pinned to one CPU: LeakSanitizer's own tracer (the thread that stops the others to
# scan for leaks at exit) crashes now and then while oneTBB's worker threads are alive ("Tracer
# caught signal 11 ... LeakSanitizer has encountered a fatal error" after
# SynthRender.TexturesAreRichForOrb had passed: 3 of 7 runs on a loaded machine unpinned, 0 of 5
# pinned, where TBB starts no worker). scripts/ctest-shards.sh runs one shard of the tests per
# CPU, each pinned to its CPU, so the CPUs are all used as with ctest -j. And a second try per
# test (--repeat until-pass:2) in case it still happens: a real ASan / UBSan / leak report is
# deterministic here and fails both tries.
test-asan: build-asan
	bash scripts/ctest-shards.sh $(ASAN_BUILD) --output-on-failure --repeat until-pass:2 -L '^(unit|sanitizer)$$'
	$(if $(ASAN_E2E),bash scripts/ctest-shards.sh $(ASAN_BUILD) --output-on-failure --repeat until-pass:2 -L '^e2e$$' -R '$(ASAN_E2E)')

test-tsan: build-tsan
	cd $(TSAN_BUILD) && $(TSAN_PIN) ctest --output-on-failure -j $(JOBS) -L '^sanitizer$$'
	cd $(TSAN_BUILD) && $(TSAN_PIN) ctest --output-on-failure -j $(JOBS) -L '^e2e$$' -R '$(TSAN_TESTS)'

clean:
	rm -rf $(BUILD)

# --- fuzzing (docs/testing.md "Fuzzing"): libFuzzer targets built with clang, ASan and UBSan into
# build-fuzz/, each run for FUZZ_SECONDS from its seed corpus (tests/fuzz/corpus/<target>/, plus
# what earlier runs found, kept in build-fuzz/corpus/<target>/). A crash stops the run and leaves
# its input in build-fuzz/crashes/<target>/: add it to tests/fuzz/regressions/<target>/ (the unit
# test FuzzCorpus replays those) and fix the parser. `.ci/run` runs `make fuzz FUZZ_RUNS=20000`.
# Inputs are cut at 4096 bytes (the model target's at 300000: its seed is a 264 KB ONNX file).
# FUZZ_RUNS=N instead runs a fixed number of inputs from a fixed seed (FUZZ_SEED; the model target
# a 20th of them: each of its inputs is an ONNX load). `.ci/run` does that: nearly the same inputs
# on every run of one build (libFuzzer's scheduling still varies a little), so CI checks that what
# was found stays fixed instead of failing at random on new finds; exploring for new bugs is `make
# fuzz` with a time budget (and another FUZZ_SEED with FUZZ_RUNS).
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_RUNS ?=
FUZZ_SEED ?= 1
FUZZ_TARGETS := settings trajectory dataset vocabulary model
FUZZ_CMAKE = -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=Release -DINTERPSLAM_BENCH=OFF -DINTERPSLAM_TESTS=OFF \
             -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DINTERPSLAM_FUZZ=ON \
             -DINTERPSLAM_SANITIZE=address,undefined

$(FUZZ_BUILD)/CMakeCache.txt:
	cmake -S . -B $(FUZZ_BUILD) $(FUZZ_CMAKE)

build-fuzz: deps $(FUZZ_BUILD)/CMakeCache.txt
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target $(addprefix fuzz_,$(FUZZ_TARGETS))

fuzz: build-fuzz
	@set -e; for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t $(FUZZ_BUILD)/crashes/$$t; \
	  log=$(FUZZ_BUILD)/fuzz-$$t.log; maxlen=4096; [ $$t = model ] && maxlen=300000; \
	  limit="-max_total_time=$(FUZZ_SECONDS)"; what="$(FUZZ_SECONDS) s"; \
	  if [ -n "$(FUZZ_RUNS)" ]; then runs=$(FUZZ_RUNS); [ $$t = model ] && runs=$$(( runs / 20 )); \
	    limit="-runs=$$runs -seed=$(FUZZ_SEED)"; what="seed $(FUZZ_SEED)"; fi; \
	  if ASAN_OPTIONS=halt_on_error=1:detect_leaks=0 $(FUZZ_BUILD)/fuzz_$$t $$limit \
	       -max_len=$$maxlen -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
	       -artifact_prefix=$(FUZZ_BUILD)/crashes/$$t/ $(FUZZ_BUILD)/corpus/$$t tests/fuzz/corpus/$$t >$$log 2>&1; then \
	    echo "fuzz $$t: $$what, $$(sed -n 's/^stat::number_of_executed_units: *//p' $$log) inputs, corpus $$(ls $(FUZZ_BUILD)/corpus/$$t | wc -l) files, no crash"; \
	  else \
	    tail -40 $$log; echo "fuzz $$t: FAILED, input in $(FUZZ_BUILD)/crashes/$$t/ (log $$log)"; exit 1; \
	  fi; \
	done
