# Thin wrapper over the CMake presets. `make run` and `make test` each install what is missing first.
# Every stage prints how long it took; compiler results are cached (ccache) under build/ccache.
JOBS ?= $(shell nproc)
export CCACHE_DIR ?= $(CURDIR)/build/ccache
# precompiled headers are cacheable only with these relaxations (ccache's manual, "Precompiled headers")
export CCACHE_SLOPPINESS ?= pch_defines,time_macros,include_file_mtime,include_file_ctime
TIMED = @start=$$(date +%s); $(1); status=$$?; echo "[make] $(2): $$(( $$(date +%s) - start )) s"; exit $$status
.PHONY: run test test-release test-asan build deps bench clean fuzz-build fuzz test-fuzz

deps:
	$(call TIMED,./.ci/install-deps.sh,packages)

build: deps
	$(call TIMED,cmake --preset release >/dev/null && cmake --build --preset release -j $(JOBS),release build)

run: build
	./build/release/cagewarp

test-release: build
	$(call TIMED,ctest --preset release -j $(JOBS),release tests)

test-asan: deps
	$(call TIMED,cmake --preset asan >/dev/null && cmake --build --preset asan -j $(JOBS),sanitizer build)
	$(call TIMED,ctest --preset asan -j $(JOBS),sanitizer tests)

test: test-release test-asan test-fuzz

# libFuzzer targets (tests/fuzz): built in the sanitizer tree (clang, ASan + UBSan + coverage), so the
# sanitizer tests and the fuzzers share one build. `make fuzz TARGET=obj SECONDS=600` runs one by hand;
# `make test-fuzz` runs every target for FUZZ_SECONDS on its corpus, JOBS at a time, and fails on any finding.
FUZZ_TARGETS = obj gltf glb scene stack script cli
FUZZ_SECONDS ?= 30
SECONDS ?= 600
fuzz-build: deps
	$(call TIMED,cmake --preset asan >/dev/null && cmake --build --preset asan -j $(JOBS) --target fuzz_targets,fuzz build)

fuzz: fuzz-build
	@test -n "$(TARGET)" || { echo "usage: make fuzz TARGET=<$(FUZZ_TARGETS)> [SECONDS=600]"; exit 2; }
	./tests/fuzz/run.sh $(SECONDS) $(TARGET)

test-fuzz: fuzz-build
	$(call TIMED,printf '%s\n' $(FUZZ_TARGETS) | xargs -P $(JOBS) -I{} ./tests/fuzz/run.sh $(FUZZ_SECONDS) {},fuzz tests)

bench: build
	for b in build/release/bench_*; do $$b --benchmark_repetitions=5 --benchmark_report_aggregates_only=true; done

clean:
	rm -rf build
