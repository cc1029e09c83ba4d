#!/usr/bin/env bash
# Compares two stormsea binaries by alternating whole-process runs (A, B, A, B, ...), so that
# both see the same drift of the machine's speed; prints per binary the median of every
# `--stats` stage, of the wall time and of the peak RSS, and the ratio of B to A.
# Usage: scripts/ab.sh RUNS BIN_A BIN_B [render options...]
#   e.g. scripts/ab.sh 15 /tmp/base/target/release/stormsea target/release/stormsea --preset original
# (a baseline binary: git worktree add /tmp/base <commit> && (cd /tmp/base && cargo build --release))
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 RUNS BIN_A BIN_B [render options...]" >&2
  exit 2
fi
runs=$1 a=$2 b=$3
shift 3
case $runs in '' | *[!0-9]* | 0) echo "RUNS must be a whole number from 1, got '$runs'" >&2; exit 2 ;; esac
for bin in "$a" "$b"; do
  [ -x "$bin" ] || { echo "$bin: not an executable" >&2; exit 2; }
done
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# One run of binary $2 with the render options after it: "key value" lines (the stages of
# --stats, wall_ms, rss_MiB) appended to $out/$1.
run() {
  local k=$1 bin=$2 t0 t1
  shift 2
  t0=$(date +%s%N)
  if ! /usr/bin/time -f "rss_KiB %M" "$bin" render "$@" --stats -o "$out/x.png" >"$out/run.txt" 2>&1; then
    cat "$out/run.txt" >&2
    exit 1
  fi
  t1=$(date +%s%N)
  {
    awk '/^[a-z][a-z:+]* +[0-9.]+$/ { print $1, $2 }' "$out/run.txt"
    awk '/^rss_KiB/ { printf "rss_MiB %.1f\n", $2 / 1024 }' "$out/run.txt"
    echo "wall_ms $(((t1 - t0) / 1000000))"
  } >>"$out/$k"
}
for _ in $(seq "$runs"); do
  run a "$a" "$@"
  run b "$b" "$@"
done
# Median per key, keys in the order they first appear.
medians() {
  awk '{ if (!($1 in n)) order[++keys] = $1; v[$1, ++n[$1]] = $2 }
    END { for (i = 1; i <= keys; i++) { k = order[i]; m = n[k]
            for (x = 1; x <= m; x++) s[x] = v[k, x]
            for (x = 2; x <= m; x++) { t = s[x]; for (y = x - 1; y >= 1 && s[y] > t; y--) s[y + 1] = s[y]; s[y + 1] = t }
            med = (m % 2) ? s[(m + 1) / 2] : (s[m / 2] + s[m / 2 + 1]) / 2
            print k, med } }' "$1"
}
echo "$runs alternating runs each: render $*"
printf '%-16s %10s %10s %8s\n' "median" "A" "B" "B/A"
join -j1 <(medians "$out/a" | nl -ba -w6 -s' ' | awk '{print $2, $1, $3}' | sort -k1,1) \
  <(medians "$out/b" | sort -k1,1) | sort -k2,2n |
  awk '{ r = ($3 > 0) ? sprintf("%.3f", $4 / $3) : "-"; printf "%-16s %10.1f %10.1f %8s\n", $1, $3, $4, r }'
