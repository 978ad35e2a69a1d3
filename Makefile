# rangenav: the two commands a new user needs are `make demo` and `make test`.
# Each installs missing Debian packages (scripts/install-deps.sh), configures and builds first.
BUILD      ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
FUZZ_COV_BUILD ?= build-fuzz-cov
FUZZ_SECONDS ?= 30
JOBS       ?= $(shell nproc)
CMAKE_ARGS ?=
# ccache: hash paths relative to the checkout, so another clone reuses the cache.
export CCACHE_BASEDIR ?= $(CURDIR)
export CCACHE_NOHASHDIR ?= 1

.PHONY: all deps configure build demo test sanitize-test bench package clean fuzz-deps fuzz-build fuzz fuzz-seeds fuzz-coverage

all: build

deps:
	@bash scripts/install-deps.sh

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_ARGS)

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# Main demo: simulate the built-in calibration room, convert with the mirror model, fit planes,
# print the summary and write out/room.range, out/room.pcd, out/summary.json.
demo: build
	$(BUILD)/apps/rangenav demo --out out

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# Everything again under AddressSanitizer + UndefinedBehaviorSanitizer, in its own build dir.
sanitize-test: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRANGENAV_SANITIZE=ON -DRANGENAV_BUILD_BENCH=OFF $(CMAKE_ARGS)
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS)

# libFuzzer targets (fuzz/, docs/fuzzing.md): clang with -fsanitize=fuzzer,address,undefined in
# its own build dir (the normal build stays gcc). `make fuzz FUZZ_SECONDS=N` runs every target
# N seconds, one after the other, from the committed seeds in fuzz/corpus/.
fuzz-deps:
	@bash scripts/install-deps.sh --fuzz

fuzz-build: fuzz-deps
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DRANGENAV_FUZZ=ON $(CMAKE_ARGS)
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzzers

fuzz: fuzz-build
	bash scripts/run-fuzzers.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

# Line coverage of each parser's own files reached by its target's corpus (seeds + the inputs
# earlier `make fuzz` runs found): clang source-based coverage in build-fuzz-cov/, where only the
# parser files are compiled anew (the rest is the same as build-fuzz/, from ccache).
fuzz-coverage: fuzz-deps
	cmake -S . -B $(FUZZ_COV_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DRANGENAV_FUZZ=ON -DRANGENAV_FUZZ_COVERAGE=ON $(CMAKE_ARGS)
	cmake --build $(FUZZ_COV_BUILD) -j $(JOBS) --target fuzzers
	FUZZ_WORK=$(FUZZ_BUILD)/fuzz-work bash scripts/fuzz-coverage.sh $(FUZZ_COV_BUILD)

# Writes the seed corpus again with our own writers (after a file format changes).
fuzz-seeds: fuzz-build
	$(FUZZ_BUILD)/fuzz/fuzz_make_seeds $(CURDIR) $(CURDIR)/fuzz/corpus

bench: build
	$(BUILD)/bench/rangenav_bench

# A Debian package of the install tree (bin/rangenav, share/rangenav, docs).
package: build
	cd $(BUILD) && cpack -G DEB

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD) out
