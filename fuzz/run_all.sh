#!/usr/bin/env bash
# Runs every target for RUNS executions (default 10^6) from the seed corpus; prints libFuzzer's
# summary per target. A crash leaves its input in artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")"
runs=${RUNS:-1000000}
./seed_corpus.sh
for t in world model coil vehicle set_value; do
  echo "== $t"
  RUSTC_BOOTSTRAP=1 cargo fuzz run -s none "$t" -- -runs="$runs" -max_len=16384 2>&1 | grep -E "^Done|crash|panicked|ERROR|#[0-9]+.*DONE" || true
done
