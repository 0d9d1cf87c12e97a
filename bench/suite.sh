#!/bin/bash
# The standing results: every interpolation policy on the synthetic scenarios at fixed seeds and on
# the real sequences under ../shared/data, through `interpslam compare`, written as one Markdown
# page with the date, the commit and the machine (docs/results.md keeps the latest).
#
#   bench/suite.sh [--out DIR] [--data DIR] [-j N] [--results FILE] [--quick]
#
#   --out DIR      work folder: renders in DIR/data, compare outputs (tables, report.html, the runs)
#                  in DIR/rgbd-and-renders and DIR/mono-real (default build/suite); re-running
#                  resumes (finished runs are skipped, as compare does)
#   --data DIR     the real sequences (default ../shared/data beside the checkout; absent: renders only)
#   -j N           runs at a time (default 2)
#   --results FILE the page to write (default docs/results.md)
#   --quick        the first 60 frames of every sequence (a check of the script, not results)
#
# `make suite` runs it with the defaults.
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
out="$here/build/suite"
data="$here/../shared/data"
jobs=2
results="$here/docs/results.md"
quick=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=${2:?--out: missing folder}; shift 2 ;;
    --data) data=${2:?--data: missing folder}; shift 2 ;;
    -j) jobs=${2:?-j: missing count}; shift 2 ;;
    --results) results=${2:?--results: missing file}; shift 2 ;;
    --quick) quick=1; shift ;;
    *) echo "suite.sh: unknown option $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
cli=${INTERPSLAM:-$here/build/interpslam}
[ -x "$cli" ] || { echo "suite.sh: $cli: not built (make build)" >&2; exit 2; }
mkdir -p "$out/data"
out=$(cd "$out" && pwd)

# name | synth arguments (fixed seeds; each a scenario docs/measurements.md refers to; pioneer-demo is
# make demo's render)
renders=(
  "spin-s1|spin --seed 1"
  "spin-plain-s2|spin --seed 2 --texture plain"
  "spin-sustained-s1|spin --seed 1 --burst-frames 40 --blur 3 --exposure 0.333 --noise 2"
  "pioneer-demo-s1|pioneer --seed 1 --blur 3 --noise 1"
  "rpy-jpeg-s1|rpy --seed 1 --blur 3 --noise 1 --jpeg 80"
  "street-turns-s1|street-turns --seed 1 --size 620x188 --noise 1"
)
frames=()
[ "$quick" -eq 1 ] && frames=(--frames 60)
rgbd=() mono=() rendered=()
for r in "${renders[@]}"; do
  name=${r%%|*}
  args=${r#*|}
  dir="$out/data/$name"
  stamp="$dir/.suite-args"
  want="$args ${frames[*]}"
  if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    # shellcheck disable=SC2086
    "$cli" synth $args ${frames[@]+"${frames[@]}"} --out "$dir" --quiet
    echo "$want" >"$stamp"
    # runs of an older render of this name are not results of this one (compare would resume them)
    rm -rf "$out/rgbd-and-renders/runs/$name"
  fi
  rgbd+=(--dataset "$dir")
  rendered+=("| $name | \`interpslam synth $args${frames[*]:+ ${frames[*]}}\` |")
done
real=()
for s in tum-fr1-rpy-a 7scenes-a kitti-snippet-straight; do
  [ -d "$data/$s" ] && real+=("$s")
done
for s in "${real[@]}"; do rgbd+=(--dataset "$data/$s"); done
for s in tum-fr1-rpy-a 7scenes-a; do [ -d "$data/$s" ] && mono+=(--dataset "$data/$s"); done

runargs=()
[ "$quick" -eq 1 ] && runargs=(-- --max-frames 60)
started=$(date -u +%s)
# the commit of the binary's sources: taken before the runs, so later edits do not count
commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
git -C "$here" diff --quiet HEAD -- src apps CMakeLists.txt 2>/dev/null || commit="$commit (with uncommitted changes to src/ or apps/)"
echo "suite: ${#renders[@]} renders + ${#real[@]} real sequences, 4 policies, -j $jobs; outputs in $out" >&2
status=0
"$cli" compare "${rgbd[@]}" --configs off,paper,always,adaptive -j "$jobs" --out "$out/rgbd-and-renders" \
  ${runargs[@]+"${runargs[@]}"} >/dev/null || status=$?
if [ ${#mono[@]} -gt 0 ]; then
  if [ "$quick" -eq 1 ]; then margs=(-- --max-frames 60 --mode mono); else margs=(-- --mode mono); fi
  # monocular runs depend on the RANSAC seed (the two-view initialization): three seeds, median and spread
  "$cli" compare "${mono[@]}" --configs off,adaptive --repeat 3 -j "$jobs" --out "$out/mono-real" "${margs[@]}" >/dev/null ||
    status=$?
fi
[ "$status" -eq 0 ] || [ "$status" -eq 3 ] || { echo "suite.sh: compare failed (exit $status)" >&2; exit "$status"; }
minutes=$((($(date -u +%s) - started + 59) / 60))

cpu=$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: //' || echo unknown)
mem=$(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo 2>/dev/null || echo unknown)
tmp="$results.tmp.$$"
{
  echo "# Standing results"
  echo
  echo "Written by \`bench/suite.sh\`$([ "$quick" -eq 1 ] && echo ' --quick (60 frames: a check of the script, not results)') on $(date -u +%Y-%m-%d), commit $commit,"
  echo "on $(nproc) cores of $cpu, $mem; this invocation ran for $minutes min with -j $jobs (runs finished before it are kept, not run again). Every run is \`interpslam run --sequential\`"
  echo "(bit-for-bit repeatable); ATE is \`eval\`'s (SE3 for RGB-D, Sim3 for monocular). Re-run: \`make suite\`;"
  echo "the per-sequence plots are in each compare folder's report.html. Older results, with their dates"
  echo "and commits: [history.md](history.md)."
  echo
  echo "The renders (fixed seeds; \`interpslam synth\` makes them again bit for bit):"
  echo
  echo "| name | command |"
  echo "|---|---|"
  printf '%s\n' "${rendered[@]}"
  echo
  if [ ${#real[@]} -gt 0 ]; then
    echo "The real sequences (in \`../shared/data\`, not in the repository): ${real[*]}."
  else
    echo "No real sequences were found under $data: renders only."
  fi
  echo
  echo "## Every policy on every sequence"
  echo
  echo "RGB-D for the room renders, tum-fr1-rpy-a and 7scenes-a; monocular for street-turns and the KITTI"
  echo "snippet (each sequence's settings.yaml says which). \`paper\` and \`adaptive\` at the default beta."
  echo
  sed 's/^## /### /' "$out/rgbd-and-renders/table.md"
  if [ ${#mono[@]} -gt 0 ]; then
    echo
    echo "## Monocular on the real handheld sequences (\`--mode mono\`, RANSAC seeds 0, 1, 2)"
    echo
    sed 's/^## /### /' "$out/mono-real/table.md"
  fi
} >"$tmp"
mv "$tmp" "$results"
echo "suite: wrote $results ($minutes min)" >&2
