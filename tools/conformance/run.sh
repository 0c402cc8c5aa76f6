#!/usr/bin/env bash
# Conformance run of `shri dynamics eval` against a Pinocchio reference.
#
#   tools/conformance/run.sh [ROBOT_DIR] [OUT_DIR]
#
# (`cargo xtask conformance` does more: a folder searched recursively, shri's
# load/refuse verdict and warnings, both mimic modes, OUT/summary.md|json.)
#
# ROBOT_DIR  folder of *.urdf (default: ../shared/robots relative to the repo root)
# OUT_DIR    where inputs, references and outputs go (default: /tmp/shri-conformance)
#
# Environment:
#   SHRI=path      shri binary (default: <repo>/target/release/shri); if missing,
#                  inputs and references are still written and the comparison is skipped
#   PYTHON=python3 interpreter with `pip install pin numpy`
#   SAMPLES=20 SEED=0   sampling of make_inputs.py
#   VERIFY=1       also self-check the Pinocchio reference (finite differences)
#   ROBOTS="panda ur5"  only these robots (file stems)
#   MIMIC=coupled  schema 2 with coupled <mimic> joints (default: independent, schema 1)
#   COMPARE_ARGS="--skip C"  extra arguments for compare.py
set -u
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
robots_dir=${1:-$root/../shared/robots}
out=${2:-/tmp/shri-conformance}
SHRI=${SHRI:-$root/target/release/shri}
PYTHON=${PYTHON:-python3}
SAMPLES=${SAMPLES:-20}
SEED=${SEED:-0}
VERIFY=${VERIFY:-0}
COMPARE_ARGS=${COMPARE_ARGS:-}
MIMIC=${MIMIC:-independent}
case "$MIMIC" in
    independent) suffix="" ;;
    coupled) suffix=".coupled" ;;
    *) echo "run.sh: MIMIC must be independent or coupled, not $MIMIC" >&2; exit 2 ;;
esac

if ! "$PYTHON" -c 'import pinocchio, numpy' 2>/dev/null; then
    echo "run.sh: $PYTHON cannot import pinocchio and numpy; install them with: pip install pin numpy" >&2
    exit 2
fi
if [ ! -d "$robots_dir" ]; then
    echo "run.sh: no robot folder $robots_dir" >&2
    exit 2
fi
mkdir -p "$out"
have_shri=1
if [ ! -x "$SHRI" ]; then
    have_shri=0
    echo "run.sh: $SHRI not found (build with: cargo build --release), comparison skipped;" \
         "inputs and references are written to $out"
fi

pass=0 fail=0 skip=0 summary=()
for urdf in "$robots_dir"/*.urdf; do
    [ -e "$urdf" ] || { echo "run.sh: no *.urdf in $robots_dir" >&2; exit 2; }
    r=$(basename "$urdf" .urdf)
    if [ -n "${ROBOTS:-}" ] && [[ " $ROBOTS " != *" $r "* ]]; then continue; fi
    in="$out/$r$suffix.in.json" ref="$out/$r$suffix.ref.json" cand="$out/$r$suffix.out.json"
    echo "=== $r"
    verify_flag=()
    [ "$VERIFY" = 1 ] && verify_flag=(--verify)
    "$PYTHON" "$here/make_inputs.py" "$urdf" "$in" --samples "$SAMPLES" --seed "$SEED" --mimic "$MIMIC" &&
        "$PYTHON" "$here/pinocchio_ref.py" --urdf "$urdf" --inputs "$in" --out "$ref" "${verify_flag[@]}"
    rc=$?
    if [ "$rc" = 3 ]; then  # the URDF cannot be modelled by the reference (reason on stderr)
        skip=$((skip + 1)); summary+=("skip $r (reference refused the URDF)"); continue
    elif [ "$rc" != 0 ]; then
        echo "$r: reference generation FAILED"
        fail=$((fail + 1)); summary+=("FAIL $r (reference)"); continue
    fi
    if [ "$have_shri" = 0 ]; then
        skip=$((skip + 1)); summary+=("skip $r (no shri)"); continue
    fi
    if ! "$SHRI" dynamics eval --urdf "$urdf" --inputs "$in" --out "$cand"; then
        echo "$r: shri dynamics eval FAILED"
        fail=$((fail + 1)); summary+=("FAIL $r (shri exited non-zero)"); continue
    fi
    # shellcheck disable=SC2086
    if "$PYTHON" "$here/compare.py" "$cand" "$ref" $COMPARE_ARGS > "$out/$r$suffix.compare.txt"; then
        pass=$((pass + 1)); summary+=("ok   $r: $(tail -n 1 "$out/$r$suffix.compare.txt")")
    else
        fail=$((fail + 1)); summary+=("FAIL $r: $(tail -n 1 "$out/$r$suffix.compare.txt")")
    fi
    grep -v '^ok' "$out/$r$suffix.compare.txt" | sed 's/^/  /'
done

echo "=== summary (files in $out)"
for s in "${summary[@]}"; do echo "  $s"; done
echo "conformance: $pass passed, $fail failed, $skip skipped"
[ "$fail" = 0 ]
