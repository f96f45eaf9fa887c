#!/usr/bin/env bash
# Mutation testing of the core: cargo-mutants over the Rust sources, mutmut over
# the core Python modules, then one summary. Too slow for CI; run it by hand and
# put the score it prints in the README's "Development" section.
set -euo pipefail

CARGO_MUTANTS_VERSION=27.1.0
MUTMUT_VERSION=3.8.1

DEFAULT_RUST_FILES="rust/src/controller/adaptive.rs,rust/src/controller/state_space.rs,rust/src/rk4.rs,rust/src/closed_loop.rs,rust/src/plant/linear.rs,rust/src/plant/mod.rs,rust/src/simulate.rs,rust/src/sweep/mod.rs,rust/src/sweep/indices/mod.rs"
DEFAULT_PY_FILES="python/bomac/metrics.py,python/bomac/_checks.py,python/bomac/_design.py"
# Unit tests in src, the core's behaviour, the NumPy-reference fixtures and
# the loop's edges. Not the sweep's (simd, sweep): at opt-level 1 each of those
# test crates compiles the lane kernel's three builds again for every mutant
# (over 18 min per mutant on one core, seen 2026-12-17); add them with
# --cargo-tests for rust/src/sweep/ (mod.rs, indices/, lanes/).
# Every selection is built with --features testing (the tests' fixtures).
DEFAULT_CARGO_TESTS="--lib --test core --test reference --test loop_edges"
# The pytest files that exercise metrics, validation and design.
DEFAULT_PY_TESTS="tests/test_metrics.py,tests/test_verdicts.py,tests/test_validation.py,tests/test_immutability.py,tests/test_baselines_design_cache.py,tests/test_design.py,tests/test_validation_units.py,tests/test_against_numpy.py"

usage() {
    cat <<EOF
Usage: scripts/mutation.sh [options]

Runs cargo-mutants $CARGO_MUTANTS_VERSION over Rust files and mutmut $MUTMUT_VERSION over
Python modules of bomac, then prints caught / missed / timeout / unviable per
tool and the score caught / (caught + missed). Installs either tool if absent
(cargo install --locked; pip into the Python given by \$PYTHON, default the
'python' on PATH, i.e. the active venv). Runs one mutant at a time.

Options:
  --files LIST       Rust files to mutate, comma-separated, relative to the
                     repository (default: $DEFAULT_RUST_FILES)
  --py-files LIST    Python files to mutate, comma-separated
                     (default: $DEFAULT_PY_FILES)
  --cargo-tests ARGS cargo test arguments for each Rust mutant
                     (default: "$DEFAULT_CARGO_TESTS")
  --py-tests LIST    pytest files for the Python mutants, comma-separated
                     (default: $DEFAULT_PY_TESTS)
  --rust-only        skip mutmut
  --python-only      skip cargo-mutants
  --timeout SECS     cargo-mutants' test timeout per mutant (default: its own,
                     a multiple of the baseline test time)
  --re REGEX         only the Rust mutants whose name matches (cargo-mutants'
                     --re; repeatable); for a targeted re-run
  --iterate          resume a Rust run: skip the mutants mutants.out/ already
                     lists as caught or unviable (cargo-mutants' --iterate)
  -h, --help         this text

Environment: PYTHON (the interpreter for mutmut), MUTANTS_TARGET_DIR (cargo's
target directory for the mutants, default mutants.out-target/).

Output (gitignored): mutants.out/ (cargo-mutants: caught.txt, missed.txt,
timeout.txt, unviable.txt, outcomes.json, a diff per mutant) and
mutants.out-py/ (a staging copy for mutmut with python/ laid out as src/,
since mutmut names modules by their path; results in mutants.out-py/mutants/,
see 'cd mutants.out-py && mutmut results' and 'mutmut show NAME').
The compiled module python/bomac/_core*.so must be built first
(maturin develop --release, or the wheel's build).
EOF
}

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
rust_files="$DEFAULT_RUST_FILES"
py_files="$DEFAULT_PY_FILES"
cargo_tests="$DEFAULT_CARGO_TESTS"
py_tests="$DEFAULT_PY_TESTS"
do_rust=1
do_py=1
timeout=""
iterate=0
res=()

while [[ $# -gt 0 ]]; do
    case "$1" in
        --files) rust_files="$2"; shift 2 ;;
        --py-files) py_files="$2"; shift 2 ;;
        --cargo-tests) cargo_tests="$2"; shift 2 ;;
        --py-tests) py_tests="$2"; shift 2 ;;
        --rust-only) do_py=0; shift ;;
        --python-only) do_rust=0; shift ;;
        --timeout) timeout="$2"; shift 2 ;;
        --re) res+=("$2"); shift 2 ;;
        --iterate) iterate=1; shift ;;
        -h|--help) usage; exit 0 ;;
        *) echo "mutation.sh: unknown option $1 (see --help)" >&2; exit 64 ;;
    esac
done

cd "$repo"
PYTHON="${PYTHON:-python}"
summary=()

# Count of non-empty lines of a file, 0 if it is absent.
count() { if [[ -f "$1" ]]; then grep -c . "$1" || true; else echo 0; fi; }

score() {  # caught missed
    if (( $1 + $2 == 0 )); then echo "n/a"; else
        awk -v c="$1" -v m="$2" 'BEGIN { printf "%.1f %%", 100 * c / (c + m) }'; fi
}

run_rust() {
    if ! cargo mutants --version 2>/dev/null | grep -q "$CARGO_MUTANTS_VERSION"; then
        echo "== installing cargo-mutants $CARGO_MUTANTS_VERSION"
        cargo install --locked "cargo-mutants@$CARGO_MUTANTS_VERSION"
    fi
    local args=()
    IFS=',' read -ra files <<<"$rust_files"
    for f in "${files[@]}"; do
        [[ -f "$f" ]] || { echo "mutation.sh: no such Rust file: $f" >&2; exit 66; }
        args+=(--file "$f")
    done
    [[ -n "$timeout" ]] && args+=(--timeout "$timeout")
    local x
    for x in "${res[@]}"; do args+=(--re "$x"); done
    (( iterate )) && args+=(--iterate)
    echo "== cargo mutants over ${files[*]}"
    # A debug build per mutant is the cost; without debug info it links faster
    # (the first run rebuilds the dependencies once). Override by setting these.
    export CARGO_PROFILE_DEV_DEBUG="${CARGO_PROFILE_DEV_DEBUG:-0}"
    export CARGO_PROFILE_TEST_DEBUG="${CARGO_PROFILE_TEST_DEBUG:-0}"
    # opt-level 1: a mutant builds a little slower, and its tests run in about
    # a second instead of about a minute at opt-level 0.
    export CARGO_PROFILE_DEV_OPT_LEVEL="${CARGO_PROFILE_DEV_OPT_LEVEL:-1}"
    export CARGO_PROFILE_TEST_OPT_LEVEL="${CARGO_PROFILE_TEST_OPT_LEVEL:-1}"
    # A target directory of its own, kept between runs (the dependencies build
    # once). Never the tree's usual one: cargo-mutants builds mutated copies
    # with the original timestamps, and a target shared with the real tree can
    # afterwards pass a mutated build off as up to date (seen here: a plain
    # cargo test ran a mutant until the source was touched).
    export CARGO_TARGET_DIR="${MUTANTS_TARGET_DIR:-$repo/mutants.out-target}"
    # As --cargo-arg, the test selection applies to the build of each mutant
    # too (after --, only to the test run: every test target would be built).
    local a
    args+=("--cargo-arg=--features=testing")
    for a in $cargo_tests; do args+=("--cargo-arg=$a"); done
    local rc=0
    cargo mutants --dir "$repo" --output "$repo" --jobs 1 --no-shuffle "${args[@]}" || rc=$?
    # 0: all caught; 2: some missed; 3: some timed out. Anything else is a failure
    # of the run itself (e.g. the baseline tests fail).
    if (( rc != 0 && rc != 2 && rc != 3 )); then
        echo "mutation.sh: cargo mutants failed (exit $rc)" >&2
        exit "$rc"
    fi
    local o="$repo/mutants.out" c m t u
    c=$(count "$o/caught.txt"); m=$(count "$o/missed.txt")
    t=$(count "$o/timeout.txt"); u=$(count "$o/unviable.txt")
    summary+=("cargo-mutants: caught $c, missed $m, timeout $t, unviable $u; score $(score "$c" "$m")")
    if (( m > 0 )); then summary+=("  missed: $o/missed.txt"); fi
}

run_python() {
    local py
    py="$(command -v "$PYTHON")" || { echo "mutation.sh: no $PYTHON on PATH" >&2; exit 69; }
    if ! "$py" -c "import importlib.metadata as m, sys; sys.exit(m.version('mutmut') != '$MUTMUT_VERSION')" 2>/dev/null; then
        echo "== installing mutmut $MUTMUT_VERSION into $("$py" -c 'import sys; print(sys.prefix)')"
        "$py" -m pip install "mutmut==$MUTMUT_VERSION"
    fi
    local mutmut
    mutmut="$("$py" -c 'import os, sys; print(os.path.join(os.path.dirname(sys.executable), "mutmut"))')"
    compgen -G "python/bomac/_core*.so" >/dev/null || compgen -G "python/bomac/_core*.pyd" >/dev/null || {
        echo "mutation.sh: python/bomac/_core is not built (maturin develop --release)" >&2; exit 69; }

    # mutmut derives module names from file paths and strips only a leading
    # src/, so it runs in a copy with python/ as src/ (the compiled _core is
    # copied with the package). A fresh copy each time: cached verdicts of an
    # older source are not reused.
    local stage="$repo/mutants.out-py"
    rm -rf "$stage"
    mkdir -p "$stage/src"
    cp -a python/bomac "$stage/src/bomac"
    find "$stage/src" -name __pycache__ -prune -exec rm -rf {} +
    cp -a tests "$stage/tests"
    local only=() sel=() f
    IFS=',' read -ra files <<<"$py_files"
    for f in "${files[@]}"; do
        [[ -f "$f" && "$f" == python/* ]] || {
            echo "mutation.sh: not a Python file under python/: $f" >&2; exit 66; }
        only+=("\"src/${f#python/}\"")
    done
    IFS=',' read -ra files <<<"$py_tests"
    for f in "${files[@]}"; do
        # a file, or one test of it (file::name)
        [[ -f "${f%%::*}" ]] || { echo "mutation.sh: no such test file: ${f%%::*}" >&2; exit 66; }
        sel+=("\"$f\"")
    done
    # The project's pytest settings, plus the mutmut section.
    {
        cat pyproject.toml
        echo
        echo "[tool.mutmut]"
        echo "source_paths = [\"src/bomac\"]"
        echo "only_mutate = [$(IFS=,; echo "${only[*]}")]"
        echo "pytest_add_cli_args_test_selection = [$(IFS=,; echo "${sel[*]}")]"
        echo "pytest_add_cli_args = [\"-p\", \"no:cacheprovider\", \"-x\"]"
    } >"$stage/pyproject.toml"
    echo "== mutmut over ${py_files//,/ }"
    local rc=0
    # The staged package is the one under test: nothing else on PYTHONPATH.
    (cd "$stage" && env -u PYTHONPATH "$mutmut" run --max-children 1) || rc=$?
    (cd "$stage" && env -u PYTHONPATH "$mutmut" export-cicd-stats >/dev/null)
    (cd "$stage" && env -u PYTHONPATH "$mutmut" results >"$stage/survivors.txt") || true
    if [[ ! -f "$stage/mutants/mutmut-cicd-stats.json" ]]; then
        echo "mutation.sh: mutmut failed (exit $rc)" >&2
        exit 1
    fi
    local c m t u
    read -r c m t u < <("$py" - "$stage/mutants/mutmut-cicd-stats.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
# survived and "no tests" (no selected test reaches the line) are both misses;
# a crash of the test process (segfault) catches the mutant; "skipped" is
# mutmut's not-run, reported as unviable.
print(s["killed"] + s["segfault"], s["survived"] + s["no_tests"],
      s["timeout"] + s["suspicious"], s["skipped"])
EOF
)
    summary+=("mutmut: caught $c, missed $m, timeout $t, unviable $u; score $(score "$c" "$m")")
    if (( m > 0 )); then summary+=("  not caught: $stage/survivors.txt"); fi
}

start=$(date +%s)
(( do_rust )) && run_rust
(( do_py )) && run_python
echo
echo "== mutation summary ($(date -u +%Y-%m-%d), $(( $(date +%s) - start )) s)"
printf '%s\n' "${summary[@]}"
