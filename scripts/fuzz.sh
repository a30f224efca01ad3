#!/usr/bin/env bash
# make fuzz: builds each fuzz harness of test/fuzz with clang-14, libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer, and runs each for FUZZ_SECONDS of CPU time (docs/reliability.md,
# "Fuzzing"). The project's own sources that a harness reaches are compiled into it, instrumented
# (src/core, src/links, src/adapters, src/config, src/stack); the system libraries (LCM's generated headers
# are header-only; yaml-cpp, rostime) are not.
#
#   scripts/fuzz.sh [HARNESS...]        (default: lcm_links ros_adapters system_config)
#   env: FUZZ_SECONDS (per harness, default 120), FUZZ_JOBS (parallel harnesses, default 2)
#
# Needs make build first (the generated LCM and ROS message headers) and scripts/deps.sh --fuzz.
# Each harness starts from test/fuzz/corpus/<harness> (read only) and writes what it finds new
# to out/fuzz/<harness>/corpus; a crash, leak or sanitizer report leaves its input as
# out/fuzz/<harness>/crash-* (or leak-*, timeout-*). Add a finding to the repository corpus
# once it is fixed, so that make test replays it for ever. Prints per harness: executions, CPU
# seconds, new corpus entries and findings; exit 1 when any harness found something.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$PWD
prog=fuzz
seconds=${FUZZ_SECONDS:-120}
jobs=${FUZZ_JOBS:-2}
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=(lcm_links ros_adapters system_config)
CXX=clang++-14
command -v $CXX >/dev/null 2>&1 || { echo "$prog: $CXX not found: run 'bash scripts/deps.sh --fuzz'" >&2; exit 2; }
gen_lcm=build/swarm_teleop/lcm_gen
gen_msg=build/swarm_teleop/devel/include
[ -d "$gen_lcm" ] && [ -d "$gen_msg" ] || { echo "$prog: generated headers missing: run 'make build' first" >&2; exit 2; }
out=$root/out/fuzz
mkdir -p "$out"
flags=(-std=c++17 -O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -DSWARM_FUZZ_ENTRY -Iinclude -Itest/fuzz -I"$gen_lcm" -I"$gen_msg" -I/usr/include/eigen3)
core_src=(src/core/*.cpp)
declare -A extra=(
  [lcm_links]="src/links/lcm_conversions.cpp"
  [ros_adapters]="src/adapters/ros_conversions.cpp"
  [system_config]="src/config/*.cpp src/stack/*.cpp"
)
declare -A libs=([lcm_links]="" [ros_adapters]="-lrostime -lcpp_common" [system_config]="-lyaml-cpp")
build() {
  local h=$1 bin=$out/$1/fuzz_$1
  mkdir -p "$out/$h/corpus"
  # shellcheck disable=SC2086
  $CXX "${flags[@]}" test/fuzz/fuzz_$h.cpp ${extra[$h]} "${core_src[@]}" ${libs[$h]} -o "$bin" > "$out/$h/build.log" 2>&1 ||
    { echo "$prog: $h: build failed, see $out/$h/build.log" >&2; tail -20 "$out/$h/build.log" >&2; return 1; }
}
run() {
  local h=$1 d=$out/$1
  rm -f "$d"/crash-* "$d"/leak-* "$d"/timeout-* "$d"/oom-*
  local TIMEFORMAT='%U %S'
  { time ( cd "$d" && ./fuzz_$h -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      corpus "$root/test/fuzz/corpus/$h" > run.log 2>&1 ) ; } 2> "$d/cpu.txt"
  local execs found newc
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$d/run.log" | grep -o '[0-9]*$' || echo "?")
  found=$(find "$d" -maxdepth 1 \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  newc=$(find "$d/corpus" -type f | wc -l)
  printf '%s %s %s %s %s\n' "$h" "$execs" "$(awk '{printf "%.0f", $1 + $2}' "$d/cpu.txt")" "$newc" "$found" > "$d/result.txt"
}
echo "$prog: building ${harnesses[*]} with $CXX (libFuzzer + ASan + UBSan)"
for h in "${harnesses[@]}"; do
  [ -f test/fuzz/fuzz_$h.cpp ] || { echo "$prog: no harness test/fuzz/fuzz_$h.cpp" >&2; exit 2; }
  build "$h" || exit 1
done
echo "$prog: fuzzing each for $seconds s, $jobs at a time; logs in $out/<harness>/run.log"
running=0
for h in "${harnesses[@]}"; do
  run "$h" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n; running=$((running - 1)); fi
done
wait
rc=0
printf '%-15s %12s %10s %12s %9s\n' harness executions "CPU [s]" "corpus" findings
for h in "${harnesses[@]}"; do
  read -r name execs cpu newc found < "$out/$h/result.txt"
  printf '%-15s %12s %10s %12s %9s\n' "$name" "$execs" "$cpu" "$newc" "$found"
  if [ "$found" != 0 ]; then
    rc=1
    for f in "$out/$h"/crash-* "$out/$h"/leak-* "$out/$h"/timeout-* "$out/$h"/oom-*; do
      [ -e "$f" ] && echo "$prog: FINDING $h: $f (reproduce: $out/$h/fuzz_$h $f)"
    done
    grep -m3 -E "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error" "$out/$h/run.log" | sed "s/^/$prog: $h: /"
  fi
done
exit $rc
