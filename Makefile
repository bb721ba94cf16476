# slmsim: the two commands of the README.
#   make run   install dependencies (Debian packages), build, run the default scenario
#   make test  install dependencies, build, run the whole test suite
# Other targets: deps, build, bench, asan, asan-test, fuzz, lint, clean.
#   make asan-test  ASan + UBSan build, unit and verification tests (what .ci/run runs after make test)
#   make fuzz       libFuzzer targets (clang-14), FUZZ_SECONDS (default 60) each; see fuzz/run.sh
#   make lint       clang-tidy and cppcheck on src/ and app/ (tools/lint.sh)

JOBS    ?= $(shell nproc)
PRESET  ?= release
BUILD   := build/$(PRESET)
OUT     ?= out/default
SUDO    := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

DEB_PACKAGES := build-essential cmake ninja-build git pkg-config libtomlplusplus-dev libcli11-dev libfmt-dev \
  libspdlog-dev libeigen3-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev libnanoflann-dev \
  python3 python3-numpy python3-matplotlib python3-meshio petsc-dev openmpi-bin zlib1g-dev \
  python3-vtk9 xvfb pybind11-dev python3-dev
# Only for `make fuzz` and `make lint`.
FUZZ_PACKAGES := clang-14 libfuzzer-14-dev libclang-rt-14-dev libomp-14-dev
LINT_PACKAGES := clang-tidy-14 cppcheck
FUZZ_SECONDS ?= 60
# Tests left out of the sanitizer run (a ctest regex; all of them run in the release suite): the
# longest verification loops, 12-40 s each under ASan, whose code paths the shorter tests of the same
# solvers cover: the l = 2 drop oscillation and the drop coalescence (LaplacePressureOfADrop and
# LiquidCubeRelaxesTowardASphere stay), the unstabilised one-point-per-cell case, the slab time
# convergence (SphereTimeConvergence stays), the radiating sphere (LedgerClosesWithAllFluxesOn
# stays), the deposit-weighting ledger (the other OtmFusionSupport cases stay), the Marangoni stress
# on an isothermal surface (the Couette film stays), the power booked with a point that left (the
# vaporised-point case of the same removal path stays).
ASAN_EXCLUDE ?= OtmSurfaceTension\.(RayleighL2PeriodOfADrop|TwoDropsCoalesceToOneDropAtRest|TwoDropsStartToCoalesceWithVolumeConserved)|OtmThermalVerification\.(UnstabilisedOnePointPerCellDoesNotEquilibrate|SlabTimeConvergence)|OtmSurfaceFluxes\.IsolatedSphereCoolsByRadiationAlongTheLumpedSolution|OtmFusionSupport\.(DepositWeightingKeepsTheThermalLedgerClosed|PowerOnAPointThatHasLeftIsBookedWithIt)|OtmSurfaceBalance\.MarangoniTractionWithAnIsothermalSurfaceEnergyCountsTheStressOnce
# Tests run without LeakSanitizer (still with ASan and UBSan): PETSc and Open MPI keep their
# initialisation-time allocations until exit by design, and their stacks (no frame pointers) are too
# short for a suppression file to match. KindRegistry reads every kind's example, and the readers of
# the OTM kinds check their PETSc options with PETSc itself (which starts Open MPI).
ASAN_NO_LEAK_CHECK ?= OtmLinearSolver\.|KindRegistry\.

# Configures build/$(1) from preset $(1). The presets use Ninja (it compiles the test executables'
# objects while the library's are still building, which Make's per-target order does not); a build
# folder configured earlier with another generator gets its CMake cache renewed (build files only).
define configure
	@if [ -f build/$(1)/CMakeCache.txt ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$$' build/$(1)/CMakeCache.txt; then \
	  echo "build/$(1) was configured for another generator: renewing its CMake cache for Ninja"; \
	  rm -rf build/$(1)/CMakeCache.txt build/$(1)/CMakeFiles; fi
	cmake --preset $(1) >/dev/null
endef

.PHONY: all deps fuzz-deps lint-deps build run test bench asan asan-test fuzz lint clean

all: build

# Installs only what is missing, so a second call costs a second.
define install_missing
	@missing=""; for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then echo "installing:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	else echo "dependencies present"; fi
endef

deps:
	$(call install_missing,$(DEB_PACKAGES))

fuzz-deps: deps
	$(call install_missing,$(FUZZ_PACKAGES))

lint-deps: deps
	$(call install_missing,$(LINT_PACKAGES))

build: deps
	$(call configure,$(PRESET))
	cmake --build $(BUILD) -j $(JOBS)

run: build
	$(BUILD)/slmsim run --out $(OUT) --overwrite

test: build
	ctest --test-dir $(BUILD) -j $(JOBS) --output-on-failure

bench: build
	@echo "benchmarks built in $(BUILD)/bench/: $$(cd $(BUILD)/bench && ls slmsim_bench_* | tr "\n" " ")"; echo "see bench/README.md (e.g. $(BUILD)/bench/slmsim_bench_dem --benchmark_filter=BM_DemStep)"

asan: deps
	$(call configure,asan)
	cmake --build build/asan -j $(JOBS)
	ctest --test-dir build/asan -j $(JOBS) --output-on-failure -L unit

# The sanitizer part of CI: only the test executables are built; label `unit` covers the unit and
# the verification tests (reduced sizes). Any ASan or UBSan report fails the test.
asan-test: deps
	$(call configure,asan)
	cmake --build build/asan -j $(JOBS) --target slmsim_unit_tests slmsim_verification_tests
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --test-dir build/asan -j $(JOBS) --output-on-failure -L unit -E '$(if $(ASAN_EXCLUDE),$(ASAN_EXCLUDE)|)$(ASAN_NO_LEAK_CHECK)'
	ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --test-dir build/asan -j $(JOBS) --output-on-failure -L unit -R '$(ASAN_NO_LEAK_CHECK)'

fuzz: fuzz-deps
	FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_JOBS=$(JOBS) fuzz/run.sh

lint: lint-deps
	$(call configure,release)
	tools/lint.sh

clean:
	rm -rf build out
