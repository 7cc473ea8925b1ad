# Each target sets itself up: it creates .venv when missing and installs
# environment.txt and photolib (editable) into it.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.photolib-installed

.PHONY: tour test book book-figures student lab codegen benchmark clean-venv

# `make test` and `make tour` must leave the working tree as they found it: `git status --porcelain`
# after the run must equal the one before (a developer's own local changes are allowed, new ones
# are not).  Outside a git checkout the guard compares two empty listings.
GIT_STATUS  = (git status --porcelain --untracked-files=all 2>/dev/null || true)
guard_start = @mkdir -p build && $(GIT_STATUS) > build/git-status-before-$@.txt
guard_check = @$(GIT_STATUS) | diff build/git-status-before-$@.txt - >&2 || \
	{ echo "make $@ changed the working tree (< before, > after): it must write only into build/ or a temporary folder" >&2; exit 1; }

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

tour: $(STAMP)      ## the main job: every paper case end to end, figures into build/figures/
	$(guard_start)
	MPLBACKEND=Agg $(PY) -m photolib tour --figures build/figures
	$(guard_check)

# The notebooks run with MPLBACKEND=Agg exported, the hostile setting: each selects
# `%matplotlib inline` itself, so the stored outputs do not depend on the backend.
# Their figures go to build/figures/ (photolib.plots.common.book_figures_dir).
test: $(STAMP)      ## unit tests and every notebook under strict nbval; leaves git status unchanged
	$(guard_start)
	MPLBACKEND=Agg $(PY) -m pytest tests
	MPLBACKEND=Agg $(PY) -m pytest --nbval --nbval-current-env --nbval-sanitize-with tests/nbval_sanitize.cfg notebooks
	$(guard_check)

# The only target that rewrites the tracked figures/ (and the notebooks' stored outputs): run it
# when the book is deliberately re-executed, then review and commit figures/ and notebooks/.
book-figures: $(STAMP)  ## re-execute every notebook in place and the tour, figures into figures/
	PHOTOLIB_FIGURES_DIR=$(CURDIR)/figures MPLBACKEND=Agg $(PY) -m jupyter nbconvert --to notebook \
	    --execute --inplace --ExecutePreprocessor.timeout=1200 notebooks/*.ipynb
	MPLBACKEND=Agg $(PY) -m photolib tour --figures figures

# The rendered book: every notebook with its stored outputs as HTML (figures embedded), an index
# with the short and the full track, a glossary with the notation table and the references.
book: $(STAMP)      ## render the book to a static site in build/book/ (index.html), readable offline
	$(PY) -m photolib.book.site build/book

# Student copies: every notebook with the cells tagged `solution` emptied and all outputs cleared
# (photolib/book/student.py); like `make test` it must leave git status as it found it.
student: $(STAMP)   ## student copies of the book in build/student/: solutions emptied, outputs cleared
	$(guard_start)
	$(PY) -m photolib.book.student notebooks build/student
	$(guard_check)

lab: $(STAMP)       ## open the book
	$(PY) -m jupyter lab notebooks

codegen: $(STAMP)   ## regenerate photolib/generated from photolib/symbolic
	$(PY) -m photolib codegen

# The peers (pycolmap, GTSAM, scipy) live in a venv of their own, installed on demand, never by `make test`.
BENCH_PY    := build/bench-venv/bin/python
BENCH_STAMP := build/bench-venv/.peers-installed

$(BENCH_STAMP): benchmarks/requirements.txt pyproject.toml
	test -x $(BENCH_PY) || python3 -m venv build/bench-venv
	$(BENCH_PY) -m pip install --quiet -r benchmarks/requirements.txt
	$(BENCH_PY) -m pip install --quiet --no-deps -e .
	touch $(BENCH_STAMP)

benchmark: $(BENCH_STAMP)  ## photolib next to pycolmap, GTSAM and scipy on the same networks (one table)
	$(BENCH_PY) benchmarks/peers.py
