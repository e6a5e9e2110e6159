# Thin wrapper over the CMake presets. `make run` and `make test` each install what is missing first.
JOBS ?= $(shell nproc)
.PHONY: run test test-release test-asan build deps bench clean

deps:
	./.ci/install-deps.sh

build: deps
	cmake --preset release >/dev/null
	cmake --build --preset release -j $(JOBS)

run: build
	./build/release/cagewarp

test-release: build
	ctest --preset release -j $(JOBS)

test-asan: deps
	cmake --preset asan >/dev/null
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS)

test: test-release test-asan

bench: build
	for b in build/release/bench_*; do $$b --benchmark_repetitions=5 --benchmark_report_aggregates_only=true; done

clean:
	rm -rf build
