# slmsim: the two commands of the README.
#   make run   install dependencies (Debian packages), build, run the default scenario
#   make test  install dependencies, build, run the whole test suite
# Other targets: deps, build, bench, asan, clean.

JOBS    ?= $(shell nproc)
PRESET  ?= release
BUILD   := build/$(PRESET)
OUT     ?= out/default
SUDO    := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

DEB_PACKAGES := build-essential cmake git pkg-config libtomlplusplus-dev libcli11-dev libfmt-dev \
  libspdlog-dev libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev libnanoflann-dev \
  python3 python3-numpy python3-matplotlib python3-meshio

.PHONY: all deps build run test bench asan clean

all: build

# Installs only what is missing, so a second call costs a second.
deps:
	@missing=""; for p in $(DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then echo "installing:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	else echo "dependencies present"; fi

build: deps
	cmake --preset $(PRESET) >/dev/null
	cmake --build $(BUILD) -j $(JOBS)

run: build
	$(BUILD)/slmsim run --out $(OUT)

test: build
	ctest --test-dir $(BUILD) -j $(JOBS) --output-on-failure

bench: build
	@echo "see bench/README.md; e.g. $(BUILD)/bench/slmsim_bench_kernels"

asan: deps
	cmake --preset asan >/dev/null
	cmake --build build/asan -j $(JOBS)
	ctest --test-dir build/asan -j $(JOBS) --output-on-failure -L unit

clean:
	rm -rf build out
