#!/usr/bin/env bash
# Usage: scripts/smoke_wheel.sh WHEEL [PYTHON ...]
# For each interpreter (default: python3): a fresh virtual environment, the wheel installed
# into it with no cargo, rustc or rustup on the PATH (binary packages only, so nothing can be
# compiled), then scripts/smoke_wheel.py run there from a directory outside the source tree.
# Exits non-zero on any failure. scripts/check_wheel.sh and the release workflow run it.
set -euo pipefail

[[ $# -ge 1 ]] || { echo "usage: $0 WHEEL [PYTHON ...]" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
wheel=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
[[ -f $wheel ]] || { echo "smoke_wheel: no wheel $1" >&2; exit 1; }
shift
pythons=("$@")
[[ ${#pythons[@]} -gt 0 ]] || pythons=(python3)

work=$(mktemp -d "${TMPDIR:-/tmp}/smoke_wheel.XXXXXX")
trap 'rm -rf "$work"' EXIT
cp "$here/smoke_wheel.py" "$work/"

# The PATH without Rust: every directory holding cargo, rustc or rustup is left out.
norust_path=""
IFS=: read -ra dirs <<<"$PATH"
for d in "${dirs[@]}"; do
    [[ -n $d ]] || continue
    skip=0
    for tool in cargo rustc rustup; do
        [[ -e $d/$tool || -e $d/$tool.exe ]] && skip=1
    done
    [[ $skip == 1 ]] || norust_path+="${norust_path:+:}$d"
done

n=0
for py in "${pythons[@]}"; do
    n=$((n + 1))
    py_abs=$(command -v "$py") || { echo "smoke_wheel: no interpreter $py" >&2; exit 1; }
    venv="$work/venv-$n"
    echo "--- smoke_wheel: $(basename "$wheel") on $py_abs"
    "$py_abs" -m venv "$venv"
    bin="$venv/bin"
    [[ -d $bin ]] || bin="$venv/Scripts"  # Windows
    (
        cd "$work"
        export PATH="$bin:$norust_path"
        unset CARGO_HOME RUSTUP_HOME RUSTUP_TOOLCHAIN CARGO_TARGET_DIR PYTHONPATH PYTHONHOME VIRTUAL_ENV
        if command -v cargo || command -v rustc || command -v rustup; then
            echo "smoke_wheel: FAILED: a Rust tool is still on the PATH" >&2
            exit 1
        fi
        echo "no cargo, rustc or rustup on the PATH; python is $(command -v python)"
        t0=$SECONDS
        python -m pip install -q --disable-pip-version-check --only-binary=:all: "$wheel"
        echo "installed with its dependencies in $((SECONDS - t0)) s"
        python -I smoke_wheel.py
    )
done
