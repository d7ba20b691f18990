# Two commands do all the set-up on a fresh clone: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
# the runtime install (what the package and `make demo` need) and the test install (the runtime and the `[test]`
# extra: example-robot-data, Dask, OMPL, html5lib, PyQt6-WebEngine, pypdf, for `make test` and `make bench`)
RUNTIME := $(VENV)/.installed-runtime
STAMP   := $(VENV)/.installed

.PHONY: demo test bench clean

$(RUNTIME): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --no-compile -e .
	touch $(RUNTIME)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --no-compile -e '.[test]'
	touch $(STAMP) $(RUNTIME)

demo: $(RUNTIME)
	$(PY) examples/paper_reproduction.py demo-output

test: $(STAMP)
	$(PY) -m pytest -q

# Rewrites benchmarks/results/ (cycle_time.md/.json/.png, speed.md/.json, ssm.md/.json/.png, damping.md/.json, batch.md, path_tolerance.md/.json, every_instant.md/.json,
# every_point.md/.json, jerk_controllers.md/.json, retime_floor.md); about an hour on 2 cores (cycle_time.py, damping.py and every_point.py take most of it). speed.py runs vsensor_speed.py's and planner_speed.py's measurements (each still runs alone).
bench: $(STAMP)
	$(PY) benchmarks/cycle_time.py
	$(PY) benchmarks/speed.py
	$(PY) benchmarks/ssm.py
	$(PY) benchmarks/damping.py
	$(PY) benchmarks/batch.py
	$(PY) benchmarks/path_tolerance.py
	$(PY) benchmarks/every_instant.py
	$(PY) benchmarks/every_point.py
	$(PY) benchmarks/jerk_controllers.py
	$(PY) benchmarks/posture.py
	$(PY) benchmarks/robots_kinematics.py
	$(PY) benchmarks/retime_floor.py --rounds 15 --out benchmarks/results/retime_floor.md

clean:
	rm -rf $(VENV) build *.egg-info
