# Thin wrapper over the CMake presets. `make run` and `make test` each install what is missing first.
# Every stage prints how long it took; compiler results are cached (ccache) under build/ccache.
JOBS ?= $(shell nproc)
export CCACHE_DIR ?= $(CURDIR)/build/ccache
# precompiled headers are cacheable only with these relaxations (ccache's manual, "Precompiled headers")
export CCACHE_SLOPPINESS ?= pch_defines,time_macros,include_file_mtime,include_file_ctime
TIMED = @start=$$(date +%s); $(1); status=$$?; echo "[make] $(2): $$(( $$(date +%s) - start )) s"; exit $$status
.PHONY: run test test-release test-asan build sanitizer-build deps bench clean fuzz-build fuzz test-fuzz

deps:
	$(call TIMED,./.ci/install-deps.sh,packages)

build: deps
	$(call TIMED,cmake --preset release >/dev/null && cmake --build --preset release -j $(JOBS),release build)

run: build
	./build/release/cagewarp

test-release: build
	$(call TIMED,ctest --preset release -j $(JOBS),release tests)

sanitizer-build: deps
	$(call TIMED,cmake --preset asan >/dev/null && cmake --build --preset asan -j $(JOBS),sanitizer build)

test-asan: sanitizer-build
	$(call TIMED,ctest --preset asan -j $(JOBS),sanitizer tests)

# The legs share nothing, so they run side by side: the serial stretches of one (configure, precompiled
# headers, links, its longest tests) use the cores the other leaves idle. Each stage's output is printed
# whole when it ends.
test:
	$(call TIMED,$(MAKE) --no-print-directory -j3 --output-sync=target test-release test-asan test-fuzz,whole test suite)

# libFuzzer targets (tests/fuzz): built in the sanitizer tree (clang, ASan + UBSan, libFuzzer coverage on the
# code that reads input), so the sanitizer tests and the fuzzers share one build. `make fuzz TARGET=obj SECONDS=600` runs one by hand;
# `make test-fuzz` runs every target for FUZZ_SECONDS on its corpus, JOBS at a time, and fails on any finding.
FUZZ_TARGETS = obj gltf glb scene stack script cli
FUZZ_SECONDS ?= 30
SECONDS ?= 600
fuzz-build: deps
	$(call TIMED,cmake --preset asan >/dev/null && cmake --build --preset asan -j $(JOBS) --target fuzz_targets,fuzz build)

fuzz: fuzz-build
	@test -n "$(TARGET)" || { echo "usage: make fuzz TARGET=<$(FUZZ_TARGETS)> [SECONDS=600]"; exit 2; }
	./tests/fuzz/run.sh $(SECONDS) $(TARGET)

test-fuzz: sanitizer-build
	$(call TIMED,printf '%s\n' $(FUZZ_TARGETS) | xargs -P $(JOBS) -I{} ./tests/fuzz/run.sh $(FUZZ_SECONDS) {},fuzz tests)

bench: build
	for b in build/release/bench_*; do $$b --benchmark_repetitions=5 --benchmark_report_aggregates_only=true; done

clean:
	rm -rf build
