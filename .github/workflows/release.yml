name: Release
# A version tag (v0.1.0) builds the wheel and the sdist, checks them, and publishes them to PyPI
# with trusted publishing (no token: the PyPI project trusts this workflow of this repository).
on:
  push:
    tags: ["v*"]
jobs:
  build:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: The tag is the package's version
        run: |
          version=$(python -c "import tomllib; print(tomllib.load(open('pyproject.toml','rb'))['project']['version'])")
          test "v$version" = "${GITHUB_REF_NAME}" || { echo "tag ${GITHUB_REF_NAME} != version $version"; exit 1; }
      - name: Build and check
        run: |
          pip install build twine
          python -m build
          twine check --strict dist/*
      - name: The wheel alone, from an empty folder, runs the demo
        run: |
          python -m venv /tmp/user
          /tmp/user/bin/pip install torch --index-url https://download.pytorch.org/whl/cpu
          /tmp/user/bin/pip install dist/*.whl
          mkdir /tmp/empty && cd /tmp/empty && /tmp/user/bin/cospeech demo
      - uses: actions/upload-artifact@v4
        with:
          name: dist
          path: dist/
  publish:
    needs: build
    runs-on: ubuntu-latest
    environment: pypi
    permissions:
      id-token: write  # trusted publishing
    steps:
      - uses: actions/download-artifact@v4
        with:
          name: dist
          path: dist/
      - uses: pypa/gh-action-pypi-publish@release/v1
