name: CI
on:
  push:
    branches: [main]
  pull_request:
jobs:
  test:
    name: Python ${{ matrix.python-version }}
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        python-version: ["3.10", "3.11", "3.12", "3.13"]
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python-version }}
      - name: Install
        run: |
          pip install torch --index-url https://download.pytorch.org/whl/cpu
          pip install -e ".[dev,docs]"
      - name: Lint
        run: |
          ruff check .
          ruff format --check .
      - name: Types
        run: mypy
      - name: Docs
        run: mkdocs build --strict
        env:
          NO_MKDOCS_2_WARNING: "1"
      - name: Tests
        run: python -m pytest -q -m "not slow"

  lowest:
    # Every declared lower bound is a version the code works with: resolve the lowest direct
    # dependencies (torch from the CPU index) and run the fast tests on them.
    name: lowest versions (Python 3.10)
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.10"
      - uses: astral-sh/setup-uv@v6
      - name: Install the lowest versions
        run: |
          uv venv .venv --python 3.10
          uv pip install --python .venv --resolution lowest-direct \
            --extra-index-url https://download.pytorch.org/whl/cpu --index-strategy unsafe-best-match \
            -e ".[dev]"
          uv pip list --python .venv
      - name: Tests
        run: .venv/bin/python -m pytest -q -m "not slow"
