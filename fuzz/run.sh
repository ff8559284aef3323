#!/usr/bin/env bash
# A bounded fuzz run of every target: `fuzz/run.sh [SECONDS_PER_TARGET]` (default 60).
#
# cargo-fuzz drives libFuzzer and needs nightly `-Z` flags; this machine's toolchain is
# stable, which accepts them with RUSTC_BOOTSTRAP=1. Install the driver once with
# `cargo install cargo-fuzz`. The committed seeds (fuzz/seeds/TARGET, from examples/ and
# tests/golden/) are read; new inputs go to fuzz/corpus/TARGET (not committed), crashes to
# fuzz/artifacts/TARGET. For a longer run pass more seconds, e.g. `fuzz/run.sh 3600`, or run
# one target: `RUSTC_BOOTSTRAP=1 cargo fuzz run world corpus/world seeds/world`.
set -euo pipefail
cd "$(dirname "$0")"
per_target="${1:-60}"
export RUSTC_BOOTSTRAP=1
# Every target runs even if an earlier one crashed; the exit status is 1 if any did.
failed=""
for target in world measurement specs extreme_worlds; do
  mkdir -p "corpus/$target"
  echo "== fuzz $target for ${per_target}s"
  cargo fuzz run --release "$target" "corpus/$target" "seeds/$target" -- \
    -max_total_time="$per_target" -rss_limit_mb=2048 -max_len=65536 -timeout=20 \
    -print_final_stats=1 || failed="$failed $target"
done
if [ -n "$failed" ]; then
  echo "== crashed:$failed (inputs under fuzz/artifacts/)"
  exit 1
fi
