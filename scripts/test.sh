#!/usr/bin/env bash
# README command 2 (and CI): set up (fast when nothing changed), then run every test of
# mvbayes_ros with pytest. Extra arguments go to pytest, e.g. `bash scripts/test.sh -k sync`.
# Exits non-zero when setup or any test fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
# A test module that fails to import must not hide the results of all the others.
python -m pytest mvbayes_ros/test -q -p no:cacheprovider --continue-on-collection-errors "$@"
