# footsim: make derive | demo (both presets' tables) | test | bench | fmu | docs | studio. The first use creates .venv and installs footsim into it.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
export PYTHONHASHSEED := 0

.PHONY: derive demo test bench fmu docs studio clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[derive,test,docs]'
	touch $@

derive: $(VENV)/.installed
	$(PY) -m derive

demo: derive
	$(PY) runners/simulate.py --case all --out out
	$(PY) runners/simulate.py --case all --params footsim/presets/paper_all.toml --out out/paper_all

test: derive
	$(PY) -m pytest

bench: derive
	$(PY) runners/benchmark.py --json out/benchmark.json

fmu: derive
	$(PY) -m footsim.cli fmu --out build/footsim.fmu

studio: derive
	$(PY) -m footsim.cli serve

docs: derive
	$(PY) -m sphinx -W --keep-going -b html docs build/docs

clean:
	rm -rf build out
