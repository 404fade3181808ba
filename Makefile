# Tempera's whole set-up and workflow. Every target builds what it needs first,
# and a second run reuses the venv and the incremental native build.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
SCENE  ?= scenes/cornell_area.blend
OUT    ?= out/default

.PHONY: setup native render test scenes references bench clean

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

test: setup
	$(PY) -m pytest -q

scenes: setup
	$(PY) scenes/build_scenes.py

references: setup
	$(PY) scenes/render_references.py

clean:
	rm -rf build $(VENV) out
