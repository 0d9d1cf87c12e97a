#!/usr/bin/env bash
# Trains the shipped bag-of-words vocabulary (models/orb-vocabulary-k10l5.isvoc):
#   scripts/train-vocabulary.sh [OUT] [DATA]
# OUT defaults to models/orb-vocabulary-k10l5.isvoc, DATA to ../shared/data (the real sequences;
# skipped when absent). No general photo collection is reachable offline, so the training images are
# the project's own renders (every scenario, both room textures, seeds 1-4: the widest texture
# variety there is) plus the real sequences' images. Place recognition is then measured on renders
# of other seeds (101+), which are not in the training set (docs/usage.md, "The shipped vocabulary").
# Deterministic for the same build: the renders and the k-means seeding are seeded.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-models/orb-vocabulary-k10l5.isvoc}
DATA=${2:-../shared/data}
BIN=${INTERPSLAM:-build/interpslam}
[ -x "$BIN" ] || { echo "train-vocabulary.sh: $BIN not built (run make build)" >&2; exit 2; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/interpslam-vocab.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
folders=()
for seed in 1 2 3 4; do
  for sc in spin slow-pan pioneer rpy; do
    for tex in colourful plain; do
      d="$WORK/$sc-$tex-$seed"
      "$BIN" synth "$sc" --out "$d" --frames 90 --seed "$seed" --texture "$tex" --noise 2 --quiet >/dev/null
      rm -rf "$d/depth"
      folders+=("$d")
    done
  done
  d="$WORK/street-turns-$seed"
  "$BIN" synth street-turns --out "$d" --frames 150 --seed "$seed" --noise 2 --quiet >/dev/null
  folders+=("$d")
  echo "rendered seed $seed" >&2
done
real=()
for s in tum-fr1-rpy-a 7scenes-a kitti-snippet-straight; do
  [ -d "$DATA/$s" ] && real+=("$DATA/$s")
done
args=()
for f in "${folders[@]}"; do args+=(--images "$f"); done
rargs=()
for f in "${real[@]}"; do rargs+=(--images "$f"); done
# every 6th image: 15 of each 90-frame room render, 25 of each street render, 60 / 84 / 9 of the
# real sequences
"$BIN" vocab train "${args[@]}" "${rargs[@]}" --every 6 --k 10 --levels 5 --seed 1 --out "$OUT"
