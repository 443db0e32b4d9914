# Thin front end over scripts/install-deps.sh, CMake and ctest. `make run` and `make test`
# do the whole set-up on a fresh Debian machine: missing packages, configure, Release build.
BUILD ?= build
JOBS  ?= $(shell nproc 2>/dev/null || echo 2)
SCENE ?= scenes/default.json
OUT   ?= out/default
CMAKE_FLAGS ?=

.PHONY: all deps configure build run test test-all bench clean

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

clean:
	rm -rf $(BUILD) out/default
