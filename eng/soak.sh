#!/usr/bin/env bash
# Soak run (issue 6; not in CI): loops the default mission in real time for SOAK_SECONDS (default
# 600) with one busy process loading the other core, then reports every run's exit code, stops,
# overruns and worst tick lateness. Usage: eng/soak.sh [seconds] [out-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-${SOAK_SECONDS:-600}}
out=${2:-out/soak}
mkdir -p "$out"
dotnet build src/Clumsy.Cli -c Release -v q -nologo >/dev/null
( while :; do :; done ) & load=$!
trap 'kill $load 2>/dev/null || true' EXIT
end=$(( $(date +%s) + seconds ))
run=0
while [ "$(date +%s)" -lt "$end" ]; do
  run=$((run + 1))
  rc=0
  dotnet run -c Release --no-build --project src/Clumsy.Cli -- --out "$out/run$run" > "$out/run$run.txt" 2>&1 || rc=$?
  stats=$(grep -m1 -E '^  all [0-9]+ DriveTasks' "$out/run$run.txt" || echo "  (no statistics)")
  stops=$(grep -c 'obstacle stop #' "$out/run$run.txt" || true)
  echo "run $run: exit $rc, obstacle stops $stops,$stats" | tee -a "$out/summary.txt"
done
echo "soak: $run runs in ${seconds} s with the other core loaded; non-zero exits: $(grep -c 'exit [1-9]' "$out/summary.txt" || true)" | tee -a "$out/summary.txt"
