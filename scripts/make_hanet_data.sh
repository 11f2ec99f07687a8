#!/bin/bash
# HANet's client sites and test sets at the seed's sizes (1,080 training images; the four test sets
# at 240 / 200 / 92 / 77), or, with `large`, four times the training images under another seed.
# Resumable: each command keeps the complete shards of an earlier run. About 6 minutes (large: 17)
# on the 2-core VM.
#   bash scripts/make_hanet_data.sh [large]
set -euo pipefail
H=${HANDOVERKIT:-.venv/bin/handoverkit}
if [ "${1:-}" = large ]; then
  for s in "office 1920" "medbed 1440" "multiview 960"; do
    set -- $s; $H dataset hanet --site "$1" --out "runs/hanet_data_large/$1" --images "$2" --seed 10 --quiet
  done
  exit 0
fi
for s in "office 480" "medbed 360" "multiview 240"; do
  set -- $s; $H dataset hanet --site "$1" --out "runs/hanet_data/$1" --images "$2" --seed 0 --quiet
done
for s in "test-rotated 240" "test-upright 200" "test-table 92" "test-clutter 77"; do
  set -- $s; $H dataset hanet --site "$1" --out "runs/hanet_data/$1" --images "$2" --seed 1 --quiet
done
