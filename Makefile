# Umbra's two entry points: `make demo` and `make test`. Each does the whole set-up on a fresh
# Debian 12 machine: install dependencies (as root, skipped when present), configure, build.
BUILD ?= build
JOBS ?= 2
CMAKE_FLAGS ?=
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60

.PHONY: all deps configure build demo test fuzz test-slurm bench mutation-check mutation-check-farm clean blender-addon

all: build

deps:
	@bash deploy/install-deps.sh

$(BUILD)/build.ninja: CMakeLists.txt | deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

configure: deps $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	@mkdir -p out
	$(BUILD)/cli/umbra render scenes/cornell-smoke/scene.json -o out/cornell-smoke.exr
	@echo
	@echo "EXR:         $(CURDIR)/out/cornell-smoke.exr"
	@echo "PNG preview: $(CURDIR)/out/cornell-smoke.png"
	@echo "Smoke shadow layer preview: $(CURDIR)/out/cornell-smoke.shadow_smoke.png"

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# libFuzzer targets (clang, ASan + UBSan) for the scene parser and the tile decoder, each run
# FUZZ_SECONDS from the committed seed corpus; CI runs this after `make test`.
fuzz: deps
	cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_COMPILER=clang++ -DUMBRA_FUZZ=ON
	cmake --build $(FUZZ_BUILD) -j $(JOBS)
	bash tests/fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

# A one-node Slurm cluster on this machine (root), the worker batch script submitted with
# sbatch, a frame rendered through it (tests/slurm/run_slurm_test.sh).
test-slurm: build
	@dpkg-query -W -f='$${Status}' slurm-wlm 2>/dev/null | grep -q "install ok installed" && \
	  dpkg-query -W -f='$${Status}' munge 2>/dev/null | grep -q "install ok installed" || \
	  (apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
	     --no-install-recommends slurm-wlm munge)
	bash tests/slurm/run_slurm_test.sh $(BUILD)

# Builds known-bias mutations of the estimator in a scratch copy and reports which tests catch
# each (tests/mutation/run.py; ~2 min a mutation on 2 cores). Not part of `make test`.
mutation-check: deps
	CCACHE_BASEDIR=$(CURDIR) python3 tests/mutation/run.py --jobs $(JOBS)

# The same for the farm: each mutation breaks one farm property (docs/reliability.md, "Checking
# the checks") and the test named for it must fail (~35 min on 2 cores). Not part of `make test`.
mutation-check-farm: deps
	CCACHE_BASEDIR=$(CURDIR) python3 tests/mutation/run.py --suite farm --jobs $(JOBS)

bench: build
	$(BUILD)/bench/umbra_bench

# The Blender add-on as an installable zip (Edit > Preferences > Add-ons > Install).
blender-addon: configure
	cmake --build $(BUILD) --target blender_addon
	@echo "wrote $(BUILD)/umbra_blender.zip"

clean:
	rm -rf $(BUILD) $(FUZZ_BUILD) out
