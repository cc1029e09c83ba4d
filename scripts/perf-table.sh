#!/usr/bin/env bash
# Prints the README's performance tables: whole `stormsea render` process (PNG written),
# median / min / max of RUNS runs, for N and for frame size, and 1 vs 2 threads.
# Usage: scripts/perf-table.sh [RUNS]   (builds the release binary first)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
cargo build --release -q
bin=target/release/stormsea
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
measure() { # args...: prints "median min max peakMB"
  local ts=() ms=()
  for _ in $(seq "$runs"); do
    read -r t m < <( { /usr/bin/time -f "%e %M" "$bin" render "$@" -o "$out/x.png" 2>&1 >/dev/null; } | tail -1)
    ts+=("$t"); ms+=("$m")
  done
  printf '%s\n' "${ts[@]}" | sort -n | awk -v m="$(printf '%s\n' "${ms[@]}" | sort -n | tail -1)" \
    '{a[NR]=$1} END{printf "%.2f s | %.2f s | %.2f s | %.0f MiB", a[int((NR+1)/2)], a[1], a[NR], m/1024}'
}
echo "| command (N = 2048, 1920x1080) | median | min | max | peak RSS |"
echo "|---|---|---|---|---|"
echo "| \`stormsea render -o storm.png\` (storm, 4 samples) | $(measure) |"
echo "| \`stormsea render --preset original --samples 4 -o o.png\` | $(measure --preset original --samples 4) |"
echo "| \`stormsea render --preset original -o o.png\` | $(measure --preset original) |"
echo
echo "| N (original, 1920x1080) | median | min | max | peak RSS |"
echo "|---|---|---|---|---|"
for n in 256 512 1024 2048 4096; do
  echo "| $n | $(measure --preset original --set ocean.n=$n) |"
done
echo
echo "| size (original, N = 2048) | median | min | max | peak RSS |"
echo "|---|---|---|---|---|"
for s in 480x270 960x540 1920x1080 3840x2160; do
  echo "| $s | $(measure --preset original --width ${s%x*} --height ${s#*x}) |"
done
echo
echo "| threads (original, N = 2048, 1920x1080; runs interleaved) | median | min | max | peak RSS |"
echo "|---|---|---|---|---|"
# Interleaved, so that the machine's drift hits both alike.
declare -A t_runs m_runs
for _ in $(seq "$runs"); do
  for t in 1 2; do
    read -r tt mm < <( { /usr/bin/time -f "%e %M" "$bin" render --preset original --threads $t -o "$out/x.png" 2>&1 >/dev/null; } | tail -1)
    t_runs[$t]+="$tt "; m_runs[$t]+="$mm "
  done
done
for t in 1 2; do
  printf '%s\n' ${t_runs[$t]} | sort -n | awk -v t=$t -v m="$(printf '%s\n' ${m_runs[$t]} | sort -n | tail -1)" \
    '{a[NR]=$1} END{printf "| %s | %.2f s | %.2f s | %.2f s | %.0f MiB |\n", t, a[int((NR+1)/2)], a[1], a[NR], m/1024}'
done
med() { printf '%s\n' $1 | sort -n | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}'; }
echo
echo "2 threads vs 1: $(awk -v a="$(med "${t_runs[1]}")" -v b="$(med "${t_runs[2]}")" 'BEGIN{printf "%.2fx", a/b}') (ratio of medians)"
