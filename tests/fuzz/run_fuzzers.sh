#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UBSan) and runs each
# for a set time, seeded from the examples, the bundled models and the
# bad-input corpus. Usage: tests/fuzz/run_fuzzers.sh [SECONDS_PER_TARGET] [BUILD_DIR]
# Writes BUILD_DIR/fuzz/<target>/{seeds,corpus,findings,log.txt} and prints a
# table: executions, corpus size, findings. Exit 1 when a target found a crash
# (its input is in findings/; turn it into a case of tests/bad_inputs).
set -euo pipefail
seconds=${1:-60}
src=$(cd "$(dirname "$0")/../.." && pwd)
build=${2:-$src/build-fuzz}
command -v clang++ > /dev/null || { echo "run_fuzzers: clang++ not found (apt-get install clang libclang-rt-14-dev)"; exit 2; }
mkdir -p "$build"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
      -DCALIB_FUZZ=ON -DCALIB_SANITIZE=address,undefined -DBUILD_TESTING=OFF > "$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; exit 2; }
cmake --build "$build" -j2 --target fuzz_job fuzz_robot fuzz_dataset fuzz_urdf fuzz_options

work=$build/fuzz
mkdir -p "$work"
seed() {  # seed TARGET FILE [PREFIX_BYTE]
  local dir=$work/$1/seeds name
  mkdir -p "$dir"
  name=$(echo "$2" | sed "s|$src/||; s|/|_|g")
  if [ $# -ge 3 ]; then { printf "\\x$(printf %02x "$3")"; cat "$2"; } > "$dir/$name.$3"; else cp "$2" "$dir/$name"; fi
}
# Jobs: the examples and the corpus's; robots: the bundled models and the
# corpus's; URDF: the bundled ones and the corpus's; datasets: every kind's valid
# metadata and CSV, and the corpus's.
for f in "$src"/examples/*/*.json "$src"/tests/bad_inputs/*/job.json "$src"/tests/bad_inputs/common/job.json; do
  [ -f "$f" ] && grep -q '"datasets"' "$f" 2> /dev/null && seed fuzz_job "$f"
done
for f in "$src"/models/robots/*.json "$src"/tests/bad_inputs/*/robot.json "$src"/tests/bad_inputs/common/robot.json; do
  [ -f "$f" ] && seed fuzz_robot "$f"
done
for f in "$src"/models/robots/*.urdf "$src"/tests/bad_inputs/*/robot.urdf; do
  [ -f "$f" ] && seed fuzz_urdf "$f"
done
kinds=(position skin closed planar camera)
for i in "${!kinds[@]}"; do
  k=${kinds[$i]}
  seed fuzz_dataset "$src/tests/bad_inputs/common/$k.json" $((2 * i + 1))
  seed fuzz_dataset "$src/tests/bad_inputs/common/$k.csv" $((2 * i))
done
for f in "$src"/tests/bad_inputs/csv_*/samples.csv; do [ -f "$f" ] && seed fuzz_dataset "$f" 0; done
# A URDF nested 9,000 elements deep (45,000 once overflowed the XML parser's
# stack; 9,000 fits -max_len).
mkdir -p "$work/fuzz_urdf/seeds"
python3 -c "import sys; u=open(sys.argv[1]).read(); sys.stdout.write(u.replace('<link name=\"tool0\"/>', '<link name=\"tool0\"/>' + '<x>' * 9000 + '</x>' * 9000))" \
  "$src/models/robots/ur5.urdf" > "$work/fuzz_urdf/seeds/deep_xml.urdf"
# Options: 0 tracker scenario, 1 planar scenario, 2 a plan file's "plan"
# block, 3 bench settings (the examples' and the corpus's).
opt=$work/fuzz_options/seeds
mkdir -p "$opt"
n=0
for f in "$src"/examples/*/*scenario*.json "$src"/tests/bad_inputs/simulate_*/o.json; do
  [ -f "$f" ] && seed fuzz_options "$f" 0
done
for f in "$src"/tests/bad_inputs/simulate_planar_*/p.json; do [ -f "$f" ] && seed fuzz_options "$f" 1; done
# seed_block BYTE NAME EXPR FILE...: EXPR of each JSON file j (a part of it)
# as a seed of option kind BYTE.
seed_block() {
  local byte=$1 name=$2 expr=$3 f
  shift 3
  for f in "$@"; do
    [ -f "$f" ] || continue
    n=$((n + 1))
    { printf "\\x$(printf %02x "$byte")"
      python3 -c "import json, sys; j=json.load(open(sys.argv[1])); sys.stdout.write(json.dumps($expr))" "$f" 2> /dev/null || true
    } > "$opt/${name}_$n.$byte"
  done
}
seed_block 2 plan_block "j.get('plan', {})" "$src"/examples/tracker/plan_*.json "$src"/tests/bad_inputs/plan_*/plan.json
seed_block 3 bench "j.get('bench', j)" "$src"/tests/bad_inputs/bench_*/*.json "$src"/examples/tracker/ur5_tracker.json

status=0
printf "%-14s %12s %10s %8s %9s\n" target executions exec/s corpus findings
for t in fuzz_job fuzz_robot fuzz_dataset fuzz_urdf fuzz_options; do
  dir=$work/$t
  mkdir -p "$dir/corpus" "$dir/findings"
  touch "$dir/.started"  # findings of earlier runs are not this run's
  set +e
  (cd "$dir" && ASAN_OPTIONS=detect_leaks=0 "$build/bin/$t" -max_total_time="$seconds" -print_final_stats=1 \
      -max_len=65536 -timeout=20 -rss_limit_mb=4096 -artifact_prefix="$dir/findings/" \
      "$dir/corpus" "$dir/seeds" > "$dir/log.txt" 2>&1)
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$dir/log.txt" | grep -o '[0-9]*$' || echo 0)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$dir/log.txt" | grep -o '[0-9]*$' || echo 0)
  findings=$(find "$dir/findings" -type f -newer "$dir/.started" | wc -l)
  printf "%-14s %12s %10s %8s %9s\n" "$t" "$execs" "$rate" "$(ls "$dir/corpus" | wc -l)" "$findings"
  if [ "$rc" -ne 0 ] || [ "$findings" -ne 0 ]; then
    status=1
    grep -m5 -E "ERROR|SUMMARY|terminate|Assertion" "$dir/log.txt" || true
  fi
done
exit $status
