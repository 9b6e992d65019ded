#!/usr/bin/env bash
# Compares imunav_bench builds on a machine whose speed drifts (VMs): runs each binary in turn,
# ROUNDS times, and prints per benchmark the fastest run of each binary (the minimum is what
# the code costs when the machine is not slowed down; alternating puts both builds in the same
# minutes).
#
#   bench/ab.sh 'BM_(Predict|PropagateCovariance)<double>' old/bench/imunav_bench build/bench/imunav_bench
#
# ROUNDS (default 5) and MIN_TIME (seconds per benchmark and run, default 0.3) from the
# environment. Output: binary, benchmark, nanoseconds (or the unit Google Benchmark printed).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 FILTER BINARY [BINARY ...]" >&2
  exit 2
fi
filter=$1
shift
for b in "$@"; do
  [ -x "$b" ] || { echo "$0: $b: not an executable" >&2; exit 2; }
done
rounds=${ROUNDS:-5}
for ((r = 0; r < rounds; ++r)); do
  for b in "$@"; do
    "$b" --benchmark_filter="$filter" --benchmark_min_time="${MIN_TIME:-0.3}" 2>/dev/null |
      awk -v b="$b" '/^BM_/ { print b, $1, $2, $3 }'
  done
done | awk '{ k = $1 " " $2; if (!(k in m) || $3 < m[k]) { m[k] = $3; u[k] = $4 } }
            END { for (k in m) print k, m[k], u[k] }' | sort -k2,2 -k1,1
