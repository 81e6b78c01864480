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

  package:
    # What a PyPI user gets: the wheel and the sdist pass `twine check --strict`, the sdist ships
    # no partial test suite, and the wheel alone, in a fresh venv and an empty folder, runs the demo.
    name: wheel and sdist
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: Build and check
        run: |
          pip install build twine
          python -m build
          twine check --strict dist/*
          ! tar tzf dist/*.tar.gz | grep -E '/(tests|examples|benchmarks|docs)/'
      - name: The wheel alone runs the demo
        run: |
          python -m venv /tmp/user
          /tmp/user/bin/pip install torch --index-url https://download.pytorch.org/whl/cpu
          /tmp/user/bin/pip install dist/*.whl
          mkdir /tmp/empty && cd /tmp/empty
          /tmp/user/bin/python -m cospeech list recipes
          /tmp/user/bin/cospeech demo
