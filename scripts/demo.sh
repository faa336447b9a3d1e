#!/usr/bin/env bash
# README command 1: set up (fast when nothing changed), then replay the bundled Shelf session
# through the tracker and print what it tracked; writes out/shelf_tracks.jsonl and
# docs/images/shelf_demo.png. Extra arguments go to shelf_benchmark.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
mkdir -p out docs/images
shelf_benchmark --runs 1 --output out/shelf_tracks.jsonl --figure docs/images/shelf_demo.png "$@"
