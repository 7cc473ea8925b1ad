# Each target sets itself up: it creates .venv when missing and installs
# environment.txt and photolib (editable) into it.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.photolib-installed

.PHONY: tour test lab codegen benchmark clean-venv

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

tour: $(STAMP)      ## the main job: every paper case end to end, figures into figures/
	MPLBACKEND=Agg $(PY) -m photolib tour

test: $(STAMP)      ## unit tests and every notebook under strict nbval
	MPLBACKEND=Agg $(PY) -m pytest tests
	$(PY) -m pytest --nbval --nbval-current-env --nbval-sanitize-with tests/nbval_sanitize.cfg notebooks

lab: $(STAMP)       ## open the book
	$(PY) -m jupyter lab notebooks

codegen: $(STAMP)   ## regenerate photolib/generated from photolib/symbolic
	$(PY) -m photolib codegen

benchmark: $(STAMP)
	$(PY) benchmarks/bundle_scaling.py
