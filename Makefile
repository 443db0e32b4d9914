# Thin front end over scripts/install-deps.sh, CMake and ctest. `make run` and `make test`
# do the whole set-up on a fresh Debian machine: missing packages, configure, Release build.
BUILD ?= build
JOBS  ?= $(shell nproc 2>/dev/null || echo 2)
SCENE ?= scenes/default.json
OUT   ?= out/default
CMAKE_FLAGS ?=

.PHONY: all deps configure build run test test-all test-portable cross-check bench sanitize sanitize-unit fuzz ci-extra clean

all: build

deps:
	@bash scripts/install-deps.sh

# Configuring every time costs a second or two and repairs a half-configured build folder.
configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

# `sph run` prints its own one-line summary as its last line of standard output.
run: build
	./$(BUILD)/apps/sph run $(SCENE) --out $(OUT) --force
	@echo "output folder: $(OUT)  (summary.json, stats.csv, frames.pvd, frames/)"

# Tests labelled `long` are left out here; `make test-all` runs every test.
test: build
	ctest --test-dir $(BUILD) --output-on-failure -j2 -LE long

test-all: build
	ctest --test-dir $(BUILD) --output-on-failure -j2

bench: build
	./$(BUILD)/bench/sph_bench

# The same tests in a build for CPUs without AVX2 (SPH_ARCH=x86-64, in build-portable/): the
# scalar twins of the vector passes. The golden records are an x86-64-v3 build's bits, so
# there the records hold within a tolerance, and a torn row only in what the tear amounts
# to (tests/golden/README.md).
test-portable: deps
	cmake -S . -B build-portable -DCMAKE_BUILD_TYPE=Release -DSPH_ARCH=x86-64 -DSPH_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build build-portable -j$(JOBS)
	ctest --test-dir build-portable --output-on-failure -j2 -LE long

# AddressSanitizer and UndefinedBehaviorSanitizer build of everything in build-asan/, then
# the tests `make test` runs (docs/stability.md). Leaks inside Mesa and freeglut are not ours:
# .ci/lsan.supp.
SAN_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
          LSAN_OPTIONS=suppressions=$(CURDIR)/.ci/lsan.supp
sanitize: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DSPH_SANITIZE=ON -DSPH_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build build-asan -j$(JOBS)
	$(SAN_ENV) ctest --test-dir build-asan --output-on-failure -j2 -LE long

# The unit tests of the libraries (common, elastic, fracture, plot; the fluid is tested through
# common and the apps) under the sanitizers, in
# build-asan/: only their executables are built, and the physics validations that step a
# scene thousands of times (SANITIZE_SKIP; seconds each in Release, many minutes under the
# sanitizers) are left to the Release suite. What CI runs after `make test`.
SANITIZE_LABELS ?= common|elastic|fracture|plot
SANITIZE_SKIP ?= Cantilever|Archimedes|DroppedJellyBlock|TearStyle|ABarHeldAtHalfTau|FibrePeel|PenaltyOneWithEqualStrengths|WeakBetweenFibres
sanitize-unit: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DSPH_SANITIZE=ON -DSPH_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build build-asan -j$(JOBS) --target sph_tests_common sph_tests_elastic sph_tests_fracture sph_tests_plot
	$(SAN_ENV) ctest --test-dir build-asan --output-on-failure -j2 -L '$(SANITIZE_LABELS)' -E '$(SANITIZE_SKIP)'

# libFuzzer targets (clang) in build-fuzz/, FUZZ_SECONDS each (scripts/fuzz.sh).
FUZZ_SECONDS ?= 60
fuzz: deps
	bash scripts/fuzz.sh $(FUZZ_SECONDS)

# The solver's libraries compiled (not linked) for 64-bit ARM: no x86-only code outside its
# AVX2 guards (scripts/cross-check.sh).
cross-check: deps
	bash scripts/cross-check.sh

# What .ci/run does after `make test` (issue: sanitizers, fuzzing; the extremes suite is in
# `make test`), the build without AVX2 and the ARM compile check.
ci-extra: sanitize-unit fuzz test-portable cross-check

clean:
	rm -rf $(BUILD) build-asan build-fuzz build-portable out/default
