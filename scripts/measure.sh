#!/usr/bin/env bash
# The measurements of docs/MEASUREMENTS.md, one sub-command a table. Each writes
# OUT/TABLE.json (default docs/measurements/), stamped with the commit, the date and the machine,
# and prints the table's rows. The halves of the shared EgoGestAR videos are built here as
# class-per-folder trees of links in a temporary folder, never by hand.
#
#   scripts/measure.sh TABLE...      bench | egogestar | trajectories | teach |
#                                    stream-egogestar | stream-synth | all (all but stream-synth)
#
# Environment: MUDRA (a mudra binary; default: `cargo build --release --locked` here and
# target/release/mudra), SHARED (default ../shared beside the repository), OUT, TRACKERS
# (default "classical hybrid learned" for egogestar). Figures are timed with one rayon thread and
# `nice`; the machine's other load still moves the times, never the accuracies.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

usage() { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[[ $# -gt 0 ]] || usage
for t in "$@"; do
  case $t in bench | egogestar | trajectories | teach | stream-egogestar | stream-synth | all) ;;
    *) echo "measure: no table '$t'" >&2; usage ;; esac
done
command -v jq >/dev/null || { echo "measure: needs jq (apt-get install jq)" >&2; exit 1; }

SHARED=${SHARED:-$root/../shared}
OUT=${OUT:-$root/docs/measurements}
TRACKERS=${TRACKERS:-classical hybrid learned}
videos=$SHARED/data/egogestar/videos
trajectories=$SHARED/data/egogestar/trajectories
export RAYON_NUM_THREADS=1

if [[ -z ${MUDRA:-} ]]; then
  cargo build --release --locked --quiet
  MUDRA=${CARGO_TARGET_DIR:-$root/target}/release/mudra
fi
[[ -x $MUDRA ]] || { echo "measure: $MUDRA is not an executable mudra" >&2; exit 1; }
# show ARGS...: a command line as the docs print it (the shared folder and the scratch folder by name).
show() { local s="$*"; s=${s//$work\//}; echo "${s//$SHARED/../shared}"; }

work=$(mktemp -d "${TMPDIR:-/tmp}/mudra-measure.XXXXXX")
trap 'rm -rf "$work"' EXIT
mkdir -p "$OUT"

# One binary for the whole run: a copy, so that a rebuild of MUDRA meanwhile (another worktree's
# cargo build) cannot mix two builds in one table. The stamp names the original and its build time.
binary_path=$(readlink -f "$MUDRA")
binary_built=$(date -u -r "$binary_path" +%Y-%m-%dT%H:%M:%SZ)
cp "$binary_path" "$work/mudra"
MUDRA=$work/mudra
mudra() { nice -n 10 "$MUDRA" "$@"; }

need() { [[ -e $1 ]] || { echo "measure: $1 is absent (the shared data beside the repository; set SHARED)" >&2; exit 1; }; }

# half NAME FIRST LAST: a class-per-folder tree of links to videos FIRST..LAST of every class.
half() {
  local dir=$work/$1 class n
  # Made once a run: `all` and several tables in one run share the halves.
  [[ -d $dir ]] && { echo "$dir"; return; }
  need "$videos"
  for class in "$videos"/*/; do
    class=$(basename "$class")
    mkdir -p "$dir/$class"
    for ((n = $2; n <= $3; n++)); do
      [[ -f $videos/$class/$n.mp4 ]] && ln -s "$videos/$class/$n.mp4" "$dir/$class/$n.mp4"
    done
  done
  echo "$dir"
}

# stamp TABLE FILE: wraps the results in FILE with the commit of this checkout, the binary's path,
# its modification time and the HEAD of the checkout it lies in (when MUDRA points into another
# worktree, that HEAD is the one at measuring time, which a later commit there may have moved past
# the build), the date, the machine and the binary's version, and writes OUT/TABLE.json atomically.
stamp() {
  local commit dirty bdir bcommit bdirty
  commit=$(git rev-parse HEAD 2>/dev/null || echo unknown)
  dirty=$([[ -z $(git status --porcelain --untracked-files=no 2>/dev/null) ]] && echo false || echo true)
  # The binary's own checkout (MUDRA may come from another worktree than this one).
  bdir=$(dirname "$binary_path")
  bcommit=$(git -C "$bdir" rev-parse HEAD 2>/dev/null || echo unknown)
  bdirty=$([[ $bcommit != unknown && -z $(git -C "$bdir" status --porcelain --untracked-files=no 2>/dev/null) ]] && echo false || echo true)
  jq --arg table "$1" --arg commit "$commit" --argjson dirty "$dirty" \
    --arg bpath "$binary_path" --arg bcommit "$bcommit" --argjson bdirty "$bdirty" \
    --arg bbuilt "$binary_built" \
    --arg date "$(date -u +%Y-%m-%dT%H:%M:%SZ)" --arg cpu "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')" \
    --argjson cores "$(nproc)" --arg kernel "$(uname -sr)" --arg load "$(cut -d' ' -f1-3 /proc/loadavg)" \
    --arg version "$("$MUDRA" --version)" \
    '{table: $table, commit: $commit, dirty: $dirty, date: $date,
      binary: {path: $bpath, built: $bbuilt, checkout_head: $bcommit, checkout_dirty: $bdirty},
      machine: {cpu: $cpu, cores: $cores, kernel: $kernel, load_at_end: $load}, mudra: $version,
      rayon_threads: 1, runs: .}' "$2" >"$OUT/$1.json.tmp"
  mv "$OUT/$1.json.tmp" "$OUT/$1.json"
  echo "measure: wrote $OUT/$1.json" >&2
}

# evaluate_row LABEL ARGS...: one `mudra evaluate --json`, kept with its command line and its
# figures (the per-sample outcomes too, so that a reader can see which video went wrong).
evaluate_row() {
  local label=$1 t0 t1
  shift
  t0=$(date +%s.%N)
  mudra evaluate "$@" --json --quiet >"$work/eval.json"
  t1=$(date +%s.%N)
  jq --arg name "$label" --argjson neg "$(jq -c '.negative_classes // []' "$work/eval.json")" \
    --arg cmd "mudra evaluate $(show "$@") --json" --argjson wall "$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')" \
    '{"label": $name, command: $cmd, wall_s: $wall, results: [.results[] | {features, classifier, accuracy,
      accuracy_with_rejection, negatives, negatives_rejected, false_rejection_rate, timing, error,
      wrong: [.samples[] | select(if (.truth | IN($neg[])) then .label != null else .label != .truth end)
        | {sample, truth, best, "label": .label, rejected_because}]}],
      failed_samples: (.failed_samples // .skipped_samples // []), left_out: (.left_out // [])}' "$work/eval.json"
  # negatives_rejected is a share of the negatives: printed as a count.
  jq -r --arg name "$label" 'def pct: if . == null then "-" else "\(. * 1000 | round / 10)%" end;
    def ms: if . == null then "-" else "\(. * 100 | round / 100) ms" end;
    .results[] | "| \($name) | \(.features) | \(.classifier) | \(.accuracy | pct) | \(.accuracy_with_rejection | pct) | \(if .negatives_rejected == null then "-" else "\(.negatives_rejected * .negatives | round) of \(.negatives)" end) | \(.timing.recognition_ms_median | ms) |\(if .error then " error: \(.error)" else "" end)"' "$work/eval.json" >&2
}

table_bench() {
  mudra bench --json >"$work/bench.json"
  jq '[{"label": "mudra bench --json", command: "RAYON_NUM_THREADS=1 mudra bench --json", figures: .}]' \
    "$work/bench.json" >"$work/rows.json"
  stamp bench "$work/rows.json"
}

table_egogestar() {
  need "$trajectories/train"
  local h1 h2 t
  h1=$(half videos-1-5 1 5)
  h2=$(half videos-6-10 6 10)
  for t in $TRACKERS; do
    for h in "$h1" "$h2"; do
      evaluate_row "$t, $(basename "$h")" --train "$trajectories/train" --test "$h" \
        --features fingertip --classifier dtw --tracker "$t"
    done
  done | jq -s . >"$work/rows.json"
  stamp egogestar "$work/rows.json"
}

table_trajectories() {
  need "$trajectories/validation"
  evaluate_row "train -> validation" --train "$trajectories/train" --test "$trajectories/validation" \
    --features path,path-trim --classifier dtw,dtw-ratio,hmm,dtw-band-ratio | jq -s . >"$work/rows.json"
  stamp trajectories "$work/rows.json"
}

# Three takes a class (videos 1-3 of each gesture), as a user teaches on the Teach page, tested
# on videos 6-10 of every class (the `unclassified` ones as negatives).
table_teach() {
  local takes test t
  takes=$(half takes-1-3 1 3)
  rm -rf "$takes/unclassified"
  test=$(half videos-6-10 6 10)
  for t in classical hybrid; do
    evaluate_row "$t" --train "$takes" --test "$test" --features fingertip --classifier dtw --tracker "$t"
  done | jq -s . >"$work/rows.json"
  stamp teach "$work/rows.json"
}

# stream_row LABEL MODEL ARGS...: the live engine on a stream, scored.
stream_row() {
  local label=$1 model=$2
  shift 2
  mudra evaluate --model "$model" "$@" --json --quiet >"$work/stream.json"
  jq --arg name "$label" --arg cmd "mudra evaluate --model $(basename "$model") $(show "$@") --json" \
    '{"label": $name, command: $cmd, report: (del(.missed, .wrong) + {missed: (.missed | length), wrong: .wrong})}' \
    "$work/stream.json"
  jq -r --arg name "$label" '"| \($name) | \(.f1 * 1000 | round / 1000) | \(.precision * 1000 | round / 1000) / \(.recall * 1000 | round / 1000) | \(.mean_jaccard * 1000 | round / 1000) | \(.levenshtein_accuracy * 1000 | round / 1000) | \(if .latency_ms_median == null then "-" else "\(.latency_ms_median | round) ms" end) | \(.movement_false_alarms) |"' "$work/stream.json" >&2
}

# The EgoGestAR halves joined into streams (pauses of 1-3 s holding each clip's first frame):
# videos 1-5 with seed 1 (where the engine's tracked-hand settings were chosen) and 6-10 with
# seed 2, with fingertip models trained on the trajectory files for each tracker.
table_stream_egogestar() {
  need "$trajectories/train"
  local h1 h2 t
  h1=$(half videos-1-5 1 5)
  h2=$(half videos-6-10 6 10)
  for t in classical hybrid; do
    mudra train "$trajectories/train" --features fingertip --classifier dtw --tracker "$t" \
      --output "$work/point-$t.json" >/dev/null
    stream_row "$t, videos 1-5, seed 1" "$work/point-$t.json" --stream-folder "$h1" --seed 1
    stream_row "$t, videos 6-10, seed 2" "$work/point-$t.json" --stream-folder "$h2" --seed 2
  done | jq -s . >"$work/rows.json"
  stamp stream-egogestar "$work/rows.json"
}

# Synthetic signs on performers the models never saw: trained on 8 performers of seed 10, the
# engine's whole-frame settings chosen on the System A stream of seed 1, reported on seed 2
# (System B: DTW chosen on seed 1, the null class after seed 2, reported on seed 3). Heavy:
# renders some 2,000 clips and four 10-minute streams.
table_stream_synth() {
  local d=$work/synth
  mkdir -p "$d"
  mudra synth --protocol a --width 320 --height 240 --format mp4 --out "$d/train-a8" --seed 10 --performers 8 --samples 40 >/dev/null
  mudra train "$d/train-a8" --features orientation --classifier bhattacharyya --output "$d/a8.json" >/dev/null
  mudra synth --protocol b --width 320 --height 240 --format mp4 --out "$d/train-b8" --seed 10 --performers 8 --samples 40 >/dev/null
  mudra synth --protocol b --width 320 --height 240 --format mp4 --out "$d/ns10" --seed 10 --performers 8 --gestures ALL --samples 1 --non-signs 120 >/dev/null
  mv "$d/ns10/unclassified" "$d/train-b8/"
  mudra train "$d/train-b8" --features orientation --classifier dtw --null-class --output "$d/b8.json" >/dev/null
  {
    for s in 1 2; do
      mudra synth --continuous --out "$d/a-$s.mp4" --protocol a --minutes 10 --width 320 --height 240 --seed "$s" >/dev/null
      stream_row "System A, seed $s" "$d/a8.json" --stream "$d/a-$s.mp4"
    done
    for s in 1 2 3; do
      mudra synth --continuous --out "$d/b-$s.mp4" --protocol b --minutes 10 --width 320 --height 240 --seed "$s" >/dev/null
      stream_row "System B, seed $s" "$d/b8.json" --stream "$d/b-$s.mp4"
    done
  } | jq -s . >"$work/rows.json"
  stamp stream-synth "$work/rows.json"
}

for t in "$@"; do
  if [[ $t == all ]]; then
    for a in bench egogestar trajectories teach stream-egogestar; do "table_${a//-/_}"; done
  else
    "table_${t//-/_}"
  fi
done
