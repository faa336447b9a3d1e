#!/usr/bin/env bash
# Re-measure the records in docs/benchmarks/ that the README quotes (all, or --only NAME,...),
# niced, resumable: see mvbayes_ros/mvbayes_ros/tools/regenerate_records.py or --help.
#   bash scripts/regenerate_records.sh --list
#   bash scripts/regenerate_records.sh --only shelf,ablations
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
exec nice -n 10 python -m mvbayes_ros.tools.regenerate_records "$@"
