# Tempera's whole set-up and workflow. Every target builds what it needs first,
# and a second run reuses the venv and the incremental native build.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
SCENE  ?= scenes/cornell_area.blend
OUT    ?= out/default

# Python 3.13 builds the cp313 wheel (Blender 5.1+) and runs the optional bpy 5.3 smoke test.
PYTHON313 ?= $(firstword $(wildcard $(shell pyenv root 2>/dev/null)/versions/3.13*/bin/python3.13) python3.13)
VENV313   := .venv313
VENV42    := .venv42
EXTENSION := dist/tempera-$(shell sed -n 's/^version = "\(.*\)"/\1/p' addon/blender_manifest.toml)-linux-x64.zip
EXTENSION_SOURCES := $(shell find addon native pyproject.toml -type f -not -path '*/__pycache__/*')

.PHONY: setup native render test scenes references bench clean extension venv313 venv42 test-bpy53
.PHONY: bench-quality bench-quality-docs test-tsan test-asan bench-mitsuba bench-peers

$(VENV)/.installed: requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	touch $@

setup: $(VENV)/.installed native

# Rebuilt incrementally in build/ (see pyproject.toml); pip reinstalls the wheel.
native: $(VENV)/.installed
	$(PY) -m pip install --quiet --no-build-isolation --no-deps .

render: setup
	mkdir -p $(dir $(OUT))
	$(PY) render.py $(SCENE) --spp 256 --output $(OUT).exr --output $(OUT).png

test: setup extension
	$(PY) -m pytest -q

# The Blender extension: the add-on with the tempera-render and embreex wheels for cp311
# and cp313, zipped and validated by Blender's own extension build tool.
$(EXTENSION): $(VENV)/.installed $(EXTENSION_SOURCES)
	$(PY) tools/build_extension.py --python313 $(PYTHON313) --output $@

extension: $(EXTENSION)

# bpy 5.3 on Python 3.13, nothing else: the extension zip must bring the rest.
$(VENV313)/.installed:
	$(PYTHON313) -m venv $(VENV313)
	$(VENV313)/bin/python -m pip install --quiet --upgrade pip
	$(VENV313)/bin/python -m pip install --quiet bpy==5.3.0
	touch $@

venv313: $(VENV313)/.installed

# bpy 4.2 LTS, the oldest Blender the manifest accepts (optional, like .venv313).
$(VENV42)/.installed:
	$(PYTHON) -m venv $(VENV42)
	$(VENV42)/bin/python -m pip install --quiet --upgrade pip
	$(VENV42)/bin/python -m pip install --quiet bpy==4.2.23
	touch $@

venv42: $(VENV42)/.installed

# The zip installed into fresh bpy 5.0 and 5.3 (and 4.2, if .venv42 exists) user
# configurations, then a render.
test-bpy53: setup extension venv313
	$(PY) -m pytest -q blender_tests/test_extension.py

scenes: setup
	$(PY) scenes/build_scenes.py

references: setup
	$(PY) scenes/render_references.py

# The foundation benchmark: the Throughput section of docs/BENCHMARKS.md. `make bench BENCH_ARGS=--quick`: a short run, printed only.
bench: setup
	$(PY) bench/bench_foundation.py $(BENCH_ARGS)

# Speed against accuracy (issue 5): equal-time error curves and REMLT's parameter studies,
# results in bench/results/quality.json, plots in docs/img/, a section of docs/BENCHMARKS.md.
# About 35 minutes on 2 cores; `make bench-quality BENCH_QUALITY_ARGS=--quick`: a few minutes
# (report under out/); BENCH_QUALITY_ARGS=--full: budgets 1-60 s. bench-quality-docs: the
# plots and the section again from the stored results, rendering nothing.
bench-quality: setup
	$(PY) bench/error_vs_time.py $(BENCH_QUALITY_ARGS)

# Mitsuba 3 for the benchmark only: its own venv under bench/mitsuba/, Debian's libllvm19
# unpacked beside it (bench/mitsuba/README.md). bench-peers: Mitsuba 3 beside Tempera and
# Cycles on three scenes (about 20 minutes), results in bench/results/quality_peers.json and
# docs/BENCHMARKS_PEERS.md.
bench-mitsuba:
	sh bench/mitsuba/setup.sh

bench-peers: setup bench-mitsuba
	$(PY) bench/error_vs_time.py --peers $(BENCH_QUALITY_ARGS)

bench-quality-docs: $(VENV)/.installed
	$(PY) bench/error_vs_time.py --report-only $(BENCH_QUALITY_ARGS)

# Sanitizer builds of the core, beside the normal one: build/<name>/pkg holds a tempera
# package whose Python files link to native/tempera and whose _core is the sanitized build.
# $(1): build name, $(2): -fsanitize list.
define sanitized_core
	cmake -S native -B build/$(1) -DTEMPERA_SANITIZE=$(2) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DPython_EXECUTABLE=$(abspath $(PY)) -Dnanobind_DIR=$$($(PY) -c "import nanobind; print(nanobind.cmake_dir())") >/dev/null
	cmake --build build/$(1) -j2
	mkdir -p build/$(1)/pkg/tempera
	for f in native/tempera/*.py; do ln -sf $(abspath .)/$$f build/$(1)/pkg/tempera/; done
	ln -sf $(abspath build/$(1))/$$(cd build/$(1) && ls _core*.so) build/$(1)/pkg/tempera/
endef

# ThreadSanitizer over the tests that read renders while they run (the race of issue 9).
# setarch -R: TSan needs the address layout it expects. Reports fail the run (exitcode=66).
test-tsan: $(VENV)/.installed
	$(call sanitized_core,tsan,thread)
	setarch -R env PYTHONPATH=build/tsan/pkg LD_PRELOAD=$$(gcc -print-file-name=libtsan.so) \
	  TSAN_OPTIONS="suppressions=$(abspath native/tests/tsan.supp) exitcode=66 report_signal_unsafe=0" \
	  $(PY) -m pytest -q -p no:cacheprovider native/tests/test_concurrent_reads.py

# AddressSanitizer + UndefinedBehaviorSanitizer over the native tests. libstdc++ is
# preloaded with libasan so that C++ exceptions thrown in the core unwind through ASan's
# interceptors; Python's own allocations are not leaks of ours (detect_leaks=0).
test-asan: $(VENV)/.installed
	$(call sanitized_core,asan,address$(comma)undefined)
	env PYTHONPATH=build/asan/pkg \
	  LD_PRELOAD="$$(gcc -print-file-name=libasan.so) $$(gcc -print-file-name=libstdc++.so)" \
	  ASAN_OPTIONS="detect_leaks=0 abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1 halt_on_error=1" \
	  $(PY) -m pytest -q -p no:cacheprovider native/tests

comma := ,

clean:
	rm -rf build dist $(VENV) $(VENV313) $(VENV42) out
