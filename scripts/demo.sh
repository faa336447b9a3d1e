#!/usr/bin/env bash
# README command 1: set up (fast when nothing changed), then replay the bundled Shelf session
# through the tracker and print what it tracked. Everything it writes goes to out/ (ignored by
# git): the tracks out/demo/shelf_tracks.jsonl and the picture out/demo/shelf_demo.png; the
# README's copy, docs/images/shelf_demo.png, is only rewritten on purpose by
# `scripts/regenerate_records.sh --only shelf_node`. MVBAYES_DEMO_OUT names another output
# folder. Extra arguments go to shelf_benchmark.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
OUT_DIR="${MVBAYES_DEMO_OUT:-$ROOT/out/demo}"
mkdir -p "$OUT_DIR"
shelf_benchmark --runs 1 --output "$OUT_DIR/shelf_tracks.jsonl" \
    --figure "$OUT_DIR/shelf_demo.png" "$@"
echo "demo: picture $OUT_DIR/shelf_demo.png, tracks $OUT_DIR/shelf_tracks.jsonl"
