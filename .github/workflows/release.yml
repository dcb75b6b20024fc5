# Release: the abi3 wheels (one per platform, CPython 3.10+) and the sdist, each wheel
# smoke-tested installed without Rust, published to PyPI on a version tag by trusted
# publishing. docs/release.md says how to cut a release and how to build the same wheel locally.
#
# Laid out as `maturin generate-ci github` (maturin 1.16) lays it out, with these changes:
# only the five platforms below, no free-threaded wheels (the abi3 wheel does not load on
# 3.14t; such interpreters build the sdist), a pinned maturin and manylinux2014, the smoke
# test of scripts/smoke_wheel.sh instead of pytest, and pypa/gh-action-pypi-publish with an
# OIDC token instead of an API token.
name: release

on:
  push:
    tags:
      - "v*"
  # A dry run from the Actions tab: every build and smoke test, no upload.
  workflow_dispatch:

permissions:
  contents: read

env:
  # The maturin the wheels are built with; scripts/check_wheel.sh pins the same.
  MATURIN_VERSION: v1.16.0

jobs:
  linux:
    runs-on: ${{ matrix.platform.runner }}
    strategy:
      fail-fast: false
      matrix:
        platform:
          - runner: ubuntu-24.04
            target: x86_64
          # A native arm64 runner: maturin-action builds in quay.io/pypa/manylinux2014_aarch64
          # and the smoke test runs on the machine itself.
          - runner: ubuntu-24.04-arm
            target: aarch64
    steps:
      - uses: actions/checkout@v6
      - uses: actions/setup-python@v6
        id: py310
        with:
          python-version: "3.10"
      - name: Build the wheel (manylinux2014, in the manylinux container)
        uses: PyO3/maturin-action@v1
        with:
          maturin-version: ${{ env.MATURIN_VERSION }}
          target: ${{ matrix.platform.target }}
          manylinux: "2014"
          args: --release --locked --out dist --compatibility pypi
      - name: One abi3 wheel with the bindings
        shell: bash
        run: |
          ls -l dist
          test "$(ls dist/*-cp310-abi3-manylinux*_${{ matrix.platform.target }}*.whl | wc -l)" = 1
          python -m zipfile -l dist/*.whl | grep -q "drone_buildings/_core.abi3.so"
      - uses: actions/upload-artifact@v6
        with:
          name: wheels-linux-${{ matrix.platform.target }}
          path: dist
      - uses: actions/setup-python@v6
        id: py313
        with:
          python-version: "3.13"
      - name: Smoke test, installed without Rust (Python 3.10 and 3.13)
        shell: bash
        run: scripts/smoke_wheel.sh dist/*.whl "${{ steps.py310.outputs.python-path }}" "${{ steps.py313.outputs.python-path }}"

  macos:
    runs-on: ${{ matrix.platform.runner }}
    strategy:
      fail-fast: false
      matrix:
        platform:
          - runner: macos-15-intel
            target: x86_64
          - runner: macos-latest
            target: aarch64
    steps:
      - uses: actions/checkout@v6
      - uses: actions/setup-python@v6
        id: py310
        with:
          python-version: "3.10"
      - name: Build the wheel
        uses: PyO3/maturin-action@v1
        with:
          maturin-version: ${{ env.MATURIN_VERSION }}
          target: ${{ matrix.platform.target }}
          args: --release --locked --out dist --compatibility pypi
      - name: One abi3 wheel with the bindings
        shell: bash
        run: |
          ls -l dist
          test "$(ls dist/*-cp310-abi3-macosx_*.whl | wc -l)" = 1
          python -m zipfile -l dist/*.whl | grep -q "drone_buildings/_core.abi3.so"
      - uses: actions/upload-artifact@v6
        with:
          name: wheels-macos-${{ matrix.platform.target }}
          path: dist
      - uses: actions/setup-python@v6
        id: py313
        with:
          python-version: "3.13"
      - name: Smoke test, installed without Rust (Python 3.10 and 3.13)
        shell: bash
        run: scripts/smoke_wheel.sh dist/*.whl "${{ steps.py310.outputs.python-path }}" "${{ steps.py313.outputs.python-path }}"

  windows:
    runs-on: windows-latest
    steps:
      - uses: actions/checkout@v6
      - uses: actions/setup-python@v6
        id: py310
        with:
          python-version: "3.10"
          architecture: x64
      - name: Build the wheel
        uses: PyO3/maturin-action@v1
        with:
          maturin-version: ${{ env.MATURIN_VERSION }}
          target: x64
          args: --release --locked --out dist --compatibility pypi
      - name: One abi3 wheel with the bindings
        shell: bash
        run: |
          ls -l dist
          test "$(ls dist/*-cp310-abi3-win_amd64.whl | wc -l)" = 1
          python -m zipfile -l dist/*.whl | grep -q "drone_buildings/_core.pyd"
      - uses: actions/upload-artifact@v6
        with:
          name: wheels-windows-x64
          path: dist
      - uses: actions/setup-python@v6
        id: py313
        with:
          python-version: "3.13"
          architecture: x64
      - name: Smoke test, installed without Rust (Python 3.10 and 3.13)
        shell: bash
        run: >-
          scripts/smoke_wheel.sh dist/*.whl
          "$(cygpath -u '${{ steps.py310.outputs.python-path }}')"
          "$(cygpath -u '${{ steps.py313.outputs.python-path }}')"

  sdist:
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v6
      - name: The tag is the version of pyproject.toml and Cargo.toml
        if: ${{ startsWith(github.ref, 'refs/tags/') }}
        shell: bash
        run: |
          v=$(python3 -c 'import tomllib; print(tomllib.load(open("pyproject.toml", "rb"))["project"]["version"])')
          c=$(python3 -c 'import tomllib; print(tomllib.load(open("Cargo.toml", "rb"))["package"]["version"])')
          echo "tag ${GITHUB_REF_NAME}, pyproject.toml ${v}, Cargo.toml ${c}"
          test "${GITHUB_REF_NAME}" = "v${v}" && test "${v}" = "${c}"
      - name: Build the sdist
        uses: PyO3/maturin-action@v1
        with:
          maturin-version: ${{ env.MATURIN_VERSION }}
          command: sdist
          args: --out dist
      - uses: actions/upload-artifact@v6
        with:
          name: wheels-sdist
          path: dist
      # The fallback for every other platform: the sdist builds with Rust and the result passes
      # the same smoke test (this runner has a Rust toolchain).
      - uses: actions/setup-python@v6
        with:
          python-version: "3.12"
      - name: Build a wheel from the sdist and smoke-test it
        shell: bash
        run: |
          python -m pip wheel --no-deps --wheel-dir "$RUNNER_TEMP/from-sdist" dist/*.tar.gz
          scripts/smoke_wheel.sh "$RUNNER_TEMP"/from-sdist/drone_buildings-*.whl python

  publish:
    name: Publish to PyPI
    runs-on: ubuntu-24.04
    if: ${{ startsWith(github.ref, 'refs/tags/v') }}
    needs: [linux, macos, windows, sdist]
    # Trusted publishing: PyPI trusts this repository's workflow `release.yml` in the
    # environment `pypi` (set up once on PyPI, docs/release.md); no token is stored.
    environment:
      name: pypi
      url: https://pypi.org/p/drone-buildings
    permissions:
      id-token: write
    steps:
      - uses: actions/download-artifact@v7
        with:
          pattern: wheels-*
          path: dist
          merge-multiple: true
      - name: Six files (five wheels and the sdist)
        run: |
          ls -l dist
          test "$(ls dist/*.whl | wc -l)" = 5 && test "$(ls dist/*.tar.gz | wc -l)" = 1
      - uses: pypa/gh-action-pypi-publish@release/v1
        with:
          packages-dir: dist
