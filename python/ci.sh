#!/usr/bin/env bash
# CI step of the Python package (run by .ci/run after `cargo test --workspace`): a venv from
# PyPI, lints of the PyO3 bindings, the wheel, then the pytest suite against the CLI.
#
# One target directory, shared with `cargo test --workspace`. The wheel is maturin's debug
# build (the `dev` profile): PyO3 turns on features of shared crates (libc, syn, serde, ...),
# so the lower crates compile once more for the extension whatever the profile, and opt-level
# 0 compiles them fastest. `pip install ./python` builds the optimised wheel. Set
# PHOTONAV_CI_VENV to reuse a venv elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
target=${CARGO_TARGET_DIR:-$root/target}
work=$target/python-ci
venv=${PHOTONAV_CI_VENV:-$work/venv}
python=${PYTHON:-python3}

start=$(date +%s)
[ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin==1.16.0" "gymnasium==1.4.0" "numpy==2.4.6" "pytest==9.2.0"

# The bindings are behind the `python` feature, which the README's workspace lint does not
# enable (.ci/run lints them in its one clippy pass and sets PHOTONAV_CI_SKIP_CLIPPY).
if [ -z "${PHOTONAV_CI_SKIP_CLIPPY:-}" ]; then
    PYO3_PYTHON="$venv/bin/python" cargo clippy -p photonav-py --features python --all-targets --locked -- -D warnings
fi

rm -rf "$work/wheels"
"$venv/bin/maturin" build --quiet --locked -m python/Cargo.toml \
    --interpreter "$venv/bin/python" --out "$work/wheels"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall \
    --no-deps "$work"/wheels/photonav-*.whl

# The CLI the tests compare against: the binary `cargo test --workspace` just built (building
# it again with `-p photonav` alone would unify features differently and recompile).
[ -x "$target/debug/photonav" ] || cargo build --locked --workspace --profile test
# Run from outside the repository so `import photonav` is the installed wheel, not python/photonav.
cd "$work"
PHOTONAV_BIN="$target/debug/photonav" PHOTONAV_ROOT="$root" \
    "$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/python/tests"
echo "python/ci.sh: $(($(date +%s) - start)) s"
