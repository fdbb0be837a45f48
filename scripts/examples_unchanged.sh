#!/usr/bin/env bash
# Runs every example job (examples/**/*.json that `calib run` accepts) with
# one calib binary into OUT/<folder>_<job>, so that two builds can be
# compared output by output:
#
#   scripts/examples_unchanged.sh CALIB_BINARY OUT_DIR
#   scripts/examples_unchanged.sh --compare BEFORE_DIR AFTER_DIR [--rtol R]
#
# The second form compares result.json and identifiability.json of every run
# present in both folders with scripts/compare_results.py (timings and paths
# aside) and exits 1 when any differ. OUT_DIR must not exist yet.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
if [[ "${1:-}" == "--compare" ]]; then
  before="$2"; after="$3"; shift 3
  status=0; n=0
  for d in "$before"/*/; do
    name="$(basename "$d")"
    [[ -f "$d/result.json" ]] || continue
    if [[ ! -f "$after/$name/result.json" ]]; then echo "$name: missing in $after"; status=1; continue; fi
    n=$((n + 1))
    if ! python3 "$here/compare_results.py" "$d" "$after/$name" "$@" > "/tmp/examples_unchanged_$$.txt"; then
      echo "$name: differs"; cat "/tmp/examples_unchanged_$$.txt"; status=1
    else
      echo "$name: unchanged"
    fi
  done
  rm -f "/tmp/examples_unchanged_$$.txt"
  echo "$n run(s) compared"
  exit $status
fi
calib="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; out="$2"
if [[ -e "$out" ]]; then echo "error: $out exists; give a new folder" >&2; exit 2; fi
mkdir -p "$out"
cd "$root"
for job in examples/*/*.json; do
  grep -q '"datasets"' "$job" || continue   # scenarios and plans are not jobs
  name="$(basename "$(dirname "$job")")_$(basename "$job" .json)"
  echo "== $job"
  rc=0
  "$calib" run "$job" --out "$out/$name" --quiet > "$out/$name.log" 2>&1 || rc=$?
  [[ $rc == 0 ]] || echo "   exit $rc (see $out/$name.log)"
done
