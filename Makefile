# The two quick-start commands: `make demo` (set up + run the main job) and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export SDL_VIDEODRIVER ?= dummy
export PYGAME_HIDE_SUPPORT_PROMPT := 1

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[all]"
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(VENV)/bin/relopush run --env ReloPush-m3-v0 --seed 0 --plot out/demo_m3.png --video out/demo_m3.mp4

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

test: $(STAMP) lint
	$(PY) -m pytest -q -n 2 -m "not realtime" --durations=15
	$(PY) -m pytest -q -m realtime --durations=5

clean:
	rm -rf $(VENV) out .mypy_cache .ruff_cache .pytest_cache
