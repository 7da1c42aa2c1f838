#!/usr/bin/env bash
# Replays the first and the last episode of every job of the given kinds
# (sim, demos, train, eval, ...) of a finished run: each must re-simulate bit
# for bit. Fails if a kind has no job with an episode log.
#   replay-each-kind.sh RUNNER RUN_DIR KIND...
set -euo pipefail
runner=$1 run=$2
shift 2
for kind in "$@"; do
  shopt -s nullglob
  logs=("$run"/artifacts/"$kind"/*/episodes.mcap)
  shopt -u nullglob
  if ((${#logs[@]} == 0)); then
    echo "no $kind job with an episodes.mcap in $run" >&2
    exit 1
  fi
  for log in "${logs[@]}"; do
    # An assignment, so that a failing replay (exit 3) stops the script.
    first=$("$runner" replay "$log" --episode 0)
    last=$("$runner" replay "$log" --last)
    echo "$kind $(basename "$(dirname "$log")"): $first; $last"
  done
done
