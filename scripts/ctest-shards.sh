#!/usr/bin/env bash
# Runs ctest in as many shards as this process may use CPUs, each shard pinned to its own CPU
# (taskset) and running its tests one at a time: what `ctest -j` gives, for test runs that must be
# pinned (make test-asan: LeakSanitizer's tracer and oneTBB's worker threads, see the Makefile).
# Shard i of n takes every n-th test from the i-th (ctest -I i,,n). The first shard's output is
# shown as it runs, the others' after it; the exit status is the first failing shard's (0 when all
# pass).
#
#   scripts/ctest-shards.sh BUILD_DIR [ctest arguments...]
set -uo pipefail
dir=${1:?usage: ctest-shards.sh BUILD_DIR [ctest arguments...]}
shift
cd "$dir" || exit 2
cpus=()
if command -v taskset >/dev/null 2>&1; then
  list=$(taskset -cp $$ 2>/dev/null | sed -E 's/.*: *//')
  IFS=',' read -r -a parts <<<"$list"
  for p in "${parts[@]}"; do
    if [[ $p =~ ^([0-9]+)-([0-9]+)$ ]]; then
      for ((c = BASH_REMATCH[1]; c <= BASH_REMATCH[2]; c++)); do cpus+=("$c"); done
    elif [[ $p =~ ^[0-9]+$ ]]; then
      cpus+=("$p")
    fi
  done
fi
if [ "${#cpus[@]}" -le 1 ]; then
  # one CPU (or no taskset): a single pinned run, as before
  exec ${cpus:+taskset -c "${cpus[0]}"} ctest "$@"
fi
n=${#cpus[@]}
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
for ((i = 1; i < n; i++)); do
  (taskset -c "${cpus[i]}" ctest -I "$((i + 1)),,$n" "$@" >"$logs/$i.log" 2>&1; echo $? >"$logs/$i.rc") &
done
echo "--- shard 1 of $n (CPU ${cpus[0]}; the other shards' output follows it)"
taskset -c "${cpus[0]}" ctest -I "1,,$n" "$@"
status=$?
wait
for ((i = 1; i < n; i++)); do
  echo "--- shard $((i + 1)) of $n (CPU ${cpus[i]})"
  cat "$logs/$i.log"
  rc=$(cat "$logs/$i.rc" 2>/dev/null || echo 1)
  [ "$status" -eq 0 ] && [ "$rc" -ne 0 ] && status=$rc
done
exit "$status"
