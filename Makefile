# facefit: `make demo` and `make test` work on a fresh Debian 12 machine (they install what is missing).
BUILD_DIR ?= build
SANITIZE_DIR ?= build-sanitize
# -O1 and line tables only: ASan's recommended level, with file:line in every report, at half
# the compile time of -O2 -g (the sanitizer build is CI's longest step).
SANITIZE_OPT ?= -O1 -g1 -DNDEBUG
JOBS ?= $(shell nproc)
DEMO_DIR ?= demo_out

.PHONY: deps test-deps configure build test demo bench test-sanitize clean

deps:
	@bash scripts/install_deps.sh

# The tests also need a browser (chromium) for the 3D view.
test-deps:
	@FACEFIT_WITH_BROWSER=1 bash scripts/install_deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release > /dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: test-deps build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

demo: build
	@./$(BUILD_DIR)/facefit demo --out_dir=$(DEMO_DIR)

bench: build
	@bash scripts/bench.sh $(BUILD_DIR)

test-sanitize: test-deps
	@cmake -S . -B $(SANITIZE_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$(SANITIZE_OPT)" -DFACEFIT_SANITIZE=ON > /dev/null
	@cmake --build $(SANITIZE_DIR) -j $(JOBS)
	@cd $(SANITIZE_DIR) && ctest --output-on-failure -j $(JOBS)

# libFuzzer targets (clang; tests/fuzz/run_fuzzers.sh): each parser for FUZZ_RUNS executions, or
# FUZZ_SMOKE_SECONDS seconds each for the smoke run. Crashing inputs: $(FUZZ_DIR)/fuzz/artifacts/.
FUZZ_DIR ?= build-fuzz
FUZZ_RUNS ?= 1000000
FUZZ_SMOKE_SECONDS ?= 5
.PHONY: fuzz fuzz-smoke
fuzz:
	@FACEFIT_WITH_CLANG=1 bash scripts/install_deps.sh
	@JOBS=$(JOBS) bash tests/fuzz/run_fuzzers.sh $(FUZZ_DIR) runs $(FUZZ_RUNS)

fuzz-smoke:
	@FACEFIT_WITH_CLANG=1 bash scripts/install_deps.sh
	@JOBS=$(JOBS) bash tests/fuzz/run_fuzzers.sh $(FUZZ_DIR) seconds $(FUZZ_SMOKE_SECONDS)

clean:
	rm -rf $(BUILD_DIR) $(SANITIZE_DIR)
