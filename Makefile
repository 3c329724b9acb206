# Two commands do everything on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
DEMO_OUT ?= runs/demo

.PHONY: venv demo test clean

venv: $(VENV)/.installed

# Re-installs only when the project metadata changes.
$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test,plot]"
	touch $@

demo: venv
	$(PY) scenes/poiseuille.py --dp 0.02 --t-end 0.2 --beta new --out $(DEMO_OUT)

test: venv
	$(PY) -m pytest -q

clean:
	rm -rf $(VENV) runs .pytest_cache
