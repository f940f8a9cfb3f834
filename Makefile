# Every target builds its own virtual environment first, so a fresh clone needs only Python.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: test test-slow bench paper notebooks lab clean clean-cache

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,dask,notebooks]'
	touch $(STAMP)

# lint and format checks first (seconds), then the default test suite in two processes
# (pytest-xdist; a plain `pytest` runs it in one)
test: $(STAMP)
	$(VENV)/bin/ruff check tfd_fast tests benchmarks
	$(VENV)/bin/ruff format --check tfd_fast tests benchmarks
	$(VENV)/bin/tfd warmup
	$(PY) -m pytest -q -n 2

# the full event-driven reference comparison (minutes)
test-slow: $(STAMP)
	$(VENV)/bin/tfd warmup
	$(PY) -m pytest -q -n 2 -m slow

# every study of the paper -> results/<study>.parquet, results/figures/, results/REPORT.md
# (tfd warmup first: the kernels compile in two processes at once, once per source version)
paper: $(STAMP)
	$(VENV)/bin/tfd warmup
	$(PY) -m tfd_fast.report.paper --studies studies --out results

# the notebooks executed against results/ (make paper first) -> results/notebooks/*.html
notebooks: $(STAMP)
	for s in design_space blade_tip_damper bladed_disk; do \
		test -f results/$$s.parquet || $(VENV)/bin/tfd run studies/$$s.yaml --out results --quiet || exit 1; \
	done
	TFD_RESULTS=$(CURDIR)/results $(VENV)/bin/jupyter nbconvert --to html --execute \
		--output-dir results/notebooks notebooks/*.ipynb

# the notebooks opened interactively in JupyterLab, reading the tables in results/
lab: $(STAMP)
	TFD_RESULTS=$(CURDIR)/results $(VENV)/bin/jupyter lab notebooks/

bench: $(STAMP)
	$(PY) -m benchmarks

# the compiled kernels (kept per source version in tfd_fast/_kernels/__pycache__/tfd-fast-<key>/)
clean-cache:
	find tfd_fast -name '*.nbi' -o -name '*.nbc' | xargs rm -f

clean: clean-cache
	rm -rf $(VENV) results .pytest_cache
