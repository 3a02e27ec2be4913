# Two commands do all the set-up on a fresh Debian 12 machine:
#   make demo   — install what is missing, build, run the main job on the offline default
#   make test   — install what is missing, build, run the C++ tests (ctest), pytest and the examples
# Everything is incremental: a second run only rebuilds what changed.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
BUILD  := build
JOBS   ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: all demo test build bootstrap venv bench clean distclean sanitize docs

all: build

bootstrap:
	@bash scripts/bootstrap.sh

# The virtual environment: build requirements (read from pyproject.toml) and the project's own
# dependencies with the test extra. Redone when pyproject.toml changes.
$(VENV)/.d2f-deps: pyproject.toml scripts/venv.sh
	@bash scripts/venv.sh "$(PYTHON)" "$(VENV)"
	@touch $@

venv: bootstrap $(VENV)/.d2f-deps

# One CMake build tree serves the Python module (editable install through scikit-build-core), the
# C++ tests and the benchmarks.
build: venv
	@CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(PY) -m pip install --quiet --no-build-isolation --no-deps \
	  --config-settings=build-dir=$(BUILD) \
	  --config-settings=cmake.define.D2F_BUILD_TESTS=ON \
	  --config-settings=cmake.define.D2F_BUILD_BENCH=ON \
	  --editable .

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	$(PY) -m pytest -q
	@bash scripts/run_examples.sh "$(PY)" "$(BUILD)"
	@$(MAKE) --no-print-directory docs

# The documentation (Sphinx, reStructuredText; the docs extra, which scripts/venv.sh installs): warnings are
# errors. The CLI reference and the results tables it includes are generated files, checked by pytest.
docs: build
	$(PY) -m sphinx -b html -q -W --keep-going -d $(BUILD)/docs/doctrees docs $(BUILD)/docs/html
	@echo "docs: $(BUILD)/docs/html/index.html"

demo: build
	@echo "d2f demo: Put Bread in Bowl on the offline default (sim dreamer -> flow -> grasp -> plan -> Bullet)"
	$(VENV)/bin/d2f run --task bread_in_bowl --seed 0 --out out/demo

# The long fuzz campaign: >= 10^5 hypothesis inputs over the loaders, the bindings, the C API
# (ctypes) and the CLI, each case in a worker subprocess; prints inputs, crashes, hangs, NaN-with-OK and
# foreign exceptions per target. Its bounded smoke run is part of pytest (tests/python/fuzz).
FUZZ_INPUTS ?= 100000
FUZZ_SEED   ?= 0
.PHONY: fuzz
fuzz: build
	$(PY) tests/python/fuzz/run_fuzz.py --inputs $(FUZZ_INPUTS) --seed $(FUZZ_SEED) --json $(BUILD)/fuzz_report.json

# Typed stubs of d2f._core (python/d2f/_core/*.pyi), checked in; tests/python/test_stubs.py checks they are current.
.PHONY: stubs
stubs: build
	@bash scripts/stubs.sh $(PY) python

# Benchmarks (not tests): print medians, sizes and the machine. Pinocchio is a bench-only dependency.
bench: build
	@$(PY) -c "import pinocchio" 2>/dev/null || $(PY) -m pip install --quiet "pin==4.1.0"
	$(PY) bench/kinematics.py --build-dir $(BUILD)
	$(PY) bench/trajopt.py
	$(BUILD)/bench/bench_control
	$(PY) bench/sim.py
	$(PY) bench/flow.py
	$(PY) bench/push_t.py
	$(PY) bench/run_task.py

# The C++ tests under sanitizers, each in a build tree of its own (CMakePresets.json): ASan + UBSan
# over the whole ctest suite (build-asan), TSan over the multithreaded code — the controller's plan
# slot, the renderer's worker thread and planning on one shared RobotModel (build-tsan). Any report fails the run.
sanitize: bootstrap
	cmake --preset asan > /dev/null
	CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) cmake --build --preset asan
	ctest --preset asan -j $(JOBS)
	cmake --preset tsan > /dev/null
	CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) cmake --build --preset tsan
	ctest --preset tsan -j $(JOBS)

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)
