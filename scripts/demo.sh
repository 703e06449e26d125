#!/usr/bin/env bash
# make demo: the whole pipeline on the embedded sample data. Filled in as stages land.
set -euo pipefail
build=${1:-build}
echo "demo: the pipeline stages are not all built yet"
"$build"/cli/emofap --help
