#!/usr/bin/env bash
# Mutation testing of src/ClumsyCore with Stryker.NET, one folder at a time (see RELIABILITY.md,
# "Mutation testing"). Works from a clean clone: the tool version is pinned in
# .config/dotnet-tools.json, the settings are in stryker-config.json.
#
#   eng/mutation.sh Movements        # or Scheduling, Pilot, Interface, Configuration
#
# Stryker runs with one test runner (the machine has 2 cores, shared); STRYKER_CONCURRENCY=2
# overrides that on a machine of one's own. Reports go to StrykerOutput/<folder>-<time>/reports/
# (mutation-report.html to read, mutation-report.json for the figures printed at the end).
set -euo pipefail
cd "$(dirname "$0")/.."
export DOTNET_CLI_TELEMETRY_OPTOUT=1 DOTNET_NOLOGO=1 DOTNET_SKIP_FIRST_TIME_EXPERIENCE=1

folders="Scheduling Pilot Movements Interface Configuration"
folder="${1:-}"
folder="${folder%/}"
case " $folders " in
  *" $folder "*) ;;
  *)
    echo "usage: eng/mutation.sh FOLDER   (FOLDER: one of $folders, under src/ClumsyCore)" >&2
    exit 2
    ;;
esac
command -v jq >/dev/null || { echo "eng/mutation.sh: jq is needed to read the report (apt-get install jq)" >&2; exit 2; }

dotnet tool restore
dotnet build tests/ClumsyCore.Tests/ClumsyCore.Tests.csproj   # fail here, readably, if the build is broken

out="StrykerOutput/${folder}-$(date -u +%Y%m%dT%H%M%SZ)"
start=$(date +%s)
# Stryker exits non-zero only below the config's break threshold (0): a low score is still reported.
dotnet tool run dotnet-stryker \
  --config-file stryker-config.json \
  --mutate "**/${folder}/**/*.cs" \
  --concurrency "${STRYKER_CONCURRENCY:-1}" \
  --output "$out" \
  --log-to-file
elapsed=$(( $(date +%s) - start ))

report="$out/reports/mutation-report.json"
[ -f "$report" ] || { echo "eng/mutation.sh: no report at $report" >&2; exit 1; }
# Stryker's score: (killed + timeout) / (killed + timeout + survived + no coverage).
jq -r --arg folder "/src/ClumsyCore/${folder}/" --arg elapsed "$elapsed" '
  [ .files | to_entries[] | select(.key | contains($folder)) | .value.mutants[] | .status ] as $s
  | def n(x): [ $s[] | select(. == x) ] | length;
    (n("Killed")) as $k | (n("Survived")) as $sv | (n("Timeout")) as $t | (n("NoCoverage")) as $nc
  | ($k + $t + $sv + $nc) as $valid
  | "killed \($k), survived \($sv), timeout \($t), no coverage \($nc), compile errors \(n("CompileError")), ignored \(n("Ignored"))",
    "mutation score: " + (if $valid == 0 then "n/a" else ((($k + $t) * 10000 / $valid | round) / 100 | tostring) + " %" end)
      + " (\($k + $t) of \($valid)); \($elapsed) s"
' "$report" | sed "s|^|${folder}: |"
echo "report: $out/reports/mutation-report.html"
