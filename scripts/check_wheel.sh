#!/usr/bin/env bash
# Builds the release artefacts locally and checks them as a user without Rust would meet them:
#   1. the abi3 (CPython 3.10+) manylinux2014 x86_64 wheel, with maturin and zig (no Docker),
#      and the sdist, into a temporary dist directory;
#   2. checks the wheel's tag and contents (the compiled bindings _core.abi3.so, every .py file
#      of the package, _core.pyi, py.typed), its manylinux policy (auditwheel) and the sdist's
#      contents;
#   3. installs the wheel into a fresh virtual environment with no cargo or rustc on the PATH
#      (binary packages only) and runs scripts/smoke_wheel.py there, from outside the source
#      tree (scripts/smoke_wheel.sh).
# Exits non-zero on any failure. .ci/run runs it after README.md's test command.
#
# Environment:
#   CARGO_TARGET_DIR       cargo's target directory, as for cargo (default: target/ of the repo)
#   CHECK_WHEEL_DIST       keep the wheel and the sdist in this directory (default: a temporary one)
#   CHECK_WHEEL_PYTHONS    interpreters to smoke-test the wheel with (default: python3), e.g.
#                          "python3.10 python3.13"
set -euo pipefail

# The build tools, pinned: the versions this check was last run with.
MATURIN="maturin==1.16.0"
ZIGLANG="ziglang==0.17.1"
AUDITWHEEL="auditwheel==6.8.2"

repo=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/check_wheel.XXXXXX")
trap 'rm -rf "$work"' EXIT
dist=${CHECK_WHEEL_DIST:-$work/dist}
mkdir -p "$dist"
dist=$(cd "$dist" && pwd)
rm -f "$dist"/drone_buildings-*.whl "$dist"/drone_buildings-*.tar.gz

step() { printf '\n=== check_wheel: %s (%ds)\n' "$1" "$SECONDS"; }
fail() { echo "check_wheel: FAILED: $*" >&2; exit 1; }

# The build venv lives in cargo's target directory, at a fixed path: maturin's zig linker
# wrapper names it, cargo fingerprints the linker, and a venv at a new path each run would
# rebuild every crate.
target_dir=$(cd "$repo" && cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
bvenv="$target_dir/check-wheel/build-venv"
step "build tools ($MATURIN, $ZIGLANG, $AUDITWHEEL) in $bvenv"
[[ -x $bvenv/bin/python ]] || python3 -m venv "$bvenv"
"$bvenv/bin/python" -m pip install -q --disable-pip-version-check "$MATURIN" "$ZIGLANG" "$AUDITWHEEL"
build_path="$bvenv/bin:$PATH"

step "maturin build: abi3 wheel, manylinux2014, zig as the linker"
# The features (the bindings, abi3) come from pyproject.toml's [tool.maturin]: no -F here,
# which would replace that list and build a wheel without the bindings.
(cd "$repo" && PATH="$build_path" maturin build --release --locked --zig --compatibility manylinux2014 pypi --out "$dist")

step "maturin sdist"
(cd "$repo" && PATH="$build_path" maturin sdist --out "$dist")

shopt -s nullglob
wheels=("$dist"/drone_buildings-*.whl)
sdists=("$dist"/drone_buildings-*.tar.gz)
shopt -u nullglob
[[ ${#wheels[@]} -eq 1 ]] || fail "expected one wheel in $dist, found ${#wheels[@]}"
[[ ${#sdists[@]} -eq 1 ]] || fail "expected one sdist in $dist, found ${#sdists[@]}"
wheel=${wheels[0]}
sdist=${sdists[0]}

step "wheel and sdist contents: $(basename "$wheel"), $(basename "$sdist")"
"$bvenv/bin/python" - "$wheel" "$sdist" "$repo" <<'EOF'
import os
import sys
import tarfile
import zipfile

wheel, sdist, repo = sys.argv[1:]
errors = []
name = os.path.basename(wheel)
# drone_buildings-<version>-cp310-abi3-manylinux2014_x86_64.manylinux_2_17_x86_64.whl
parts = name[: -len(".whl")].split("-")
if len(parts) != 5 or parts[2:4] != ["cp310", "abi3"] or "manylinux_2_17_x86_64" not in parts[4].split("."):
    errors.append(f"wheel tag is not cp310-abi3-manylinux_2_17_x86_64: {name}")
with zipfile.ZipFile(wheel) as z:
    names = set(z.namelist())
    pkg = os.path.join(repo, "python", "drone_buildings")
    wanted = {"drone_buildings/_core.abi3.so", "drone_buildings/_core.pyi", "drone_buildings/py.typed"}
    wanted |= {f"drone_buildings/{f}" for f in os.listdir(pkg) if f.endswith(".py")}
    errors += [f"wheel lacks {w}" for w in sorted(wanted - names)]
    errors += [f"wheel holds a second extension module {n}" for n in sorted(names)
               if n.endswith(".so") and n != "drone_buildings/_core.abi3.so"]
    if "drone_buildings/_core.abi3.so" in names:
        so = z.read("drone_buildings/_core.abi3.so")
        if so[:4] != b"\x7fELF" or b"PyInit__core" not in so:
            errors.append("_core.abi3.so is not an ELF extension module exporting PyInit__core")
        print(f"  _core.abi3.so: {len(so) / 2**20:.1f} MiB")
    meta = next(n for n in names if n.endswith(".dist-info/WHEEL"))
    tags = [l.split(":", 1)[1].strip() for l in z.read(meta).decode().splitlines() if l.startswith("Tag:")]
    if "cp310-abi3-manylinux_2_17_x86_64" not in tags:
        errors.append(f"WHEEL tags {tags} lack cp310-abi3-manylinux_2_17_x86_64")
    print(f"  {len(names)} files, tags {', '.join(tags)}")
with tarfile.open(sdist) as t:
    top = os.path.basename(sdist)[: -len(".tar.gz")]
    members = {m.name.removeprefix(top + "/") for m in t.getmembers()}
    for f in ["pyproject.toml", "Cargo.toml", "Cargo.lock", "README.md", "src/lib.rs", "src/python/mod.rs",
              "python/drone_buildings/__init__.py", "python/drone_buildings/_core.pyi", "python/drone_buildings/py.typed"]:
        if f not in members:
            errors.append(f"sdist lacks {f}")
    print(f"  sdist: {len(members)} files")
for e in errors:
    print("  " + e, file=sys.stderr)
sys.exit(1 if errors else 0)
EOF

step "auditwheel show"
audit=$("$bvenv/bin/auditwheel" show "$wheel")
echo "$audit"
grep -q '"manylinux_2_17_x86_64"' <<<"$audit" || fail "auditwheel does not find the wheel consistent with manylinux_2_17_x86_64"

step "fresh venv, wheel installed without Rust, smoke test"
# shellcheck disable=SC2086  # the interpreters are a word list
"$repo/scripts/smoke_wheel.sh" "$wheel" ${CHECK_WHEEL_PYTHONS:-python3}

step "passed: $(basename "$wheel") and $(basename "$sdist")"
