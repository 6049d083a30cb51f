#!/usr/bin/env bash
# Joins EgoGestAR clips (or, with --arsl, ArSL sign clips) into one continuous video for
# `mudra live`, with its truth file:
#
#   scripts/joined-stream.sh OUT.mp4 [CLASS/N ...]
#   scripts/joined-stream.sh --arsl [--signer USER] [--rep RNN] OUT.mp4 [CLASS/SIGNER_RNN ...]
#
# Each clip is converted to 30 fps and 640x480 and preceded by a pause of 2 s holding its first
# frame (the scene changes at the pause, the hand is still when the gesture begins); a last pause
# of 2 s holds the final frame. Without clips, twelve are joined: clip 1 of each of the ten
# gestures and unclassified clips 1 and 2 (movements that are no gesture), in a fixed order.
# OUT.truth.json (a `mudra-truth` file) says where each clip lies, so that
# `mudra evaluate --model MODEL --stream OUT.mp4` scores the stream with the shipped scorer, and
# OUT.labels lists the gestures in order (one a line, `unclassified` for the non-gestures).
# With --arsl the clips keep their 960x540 at 15 fps, each preceded by 2 s of its first frame
# (the signer at rest), and without clips the ten signs of one signer (--signer, user06 unless
# given) in one repetition (--rep, R01 unless given) are joined in a fixed order.
# Reads only ../shared/data/egogestar/videos or ../shared/data/arsl (MUDRA_SHARED_DIR overrides
# ../shared); needs ffmpeg.
set -euo pipefail

set_=egogestar
signer=user06
rep=R01
usage="usage: scripts/joined-stream.sh [--arsl [--signer USER] [--rep RNN]] OUT.mp4 [CLIP ...]"
if [ "${1:-}" = --arsl ]; then
  set_=arsl
  shift
  while [ $# -gt 0 ]; do
    case $1 in
      --signer) signer=${2:?$usage}; shift 2 ;;
      --rep) rep=${2:?$usage}; shift 2 ;;
      *) break ;;
    esac
  done
fi
case $signer$rep in
  */* | *' '*) echo "joined-stream: --signer and --rep name a file's parts ($signer, $rep)" >&2; exit 1 ;;
esac
out=${1:?$usage}
shift
here=$(cd "$(dirname "$0")/.." && pwd)
shared=${MUDRA_SHARED_DIR:-$here/../shared}
if [ "$set_" = arsl ]; then
  videos=$shared/data/arsl
  fps=15
  scale=960:540
else
  videos=$shared/data/egogestar/videos
  fps=30
  scale=640:480
fi
[ -d "$videos" ] || { echo "joined-stream: $videos not found (set MUDRA_SHARED_DIR)" >&2; exit 1; }
command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null ||
  { echo "joined-stream: ffmpeg and ffprobe are needed" >&2; exit 1; }
clips=("$@")
if [ ${#clips[@]} -eq 0 ] && [ "$set_" = arsl ]; then
  for c in G03_what G01_hi G07_eat G05_university G10_uae G02_please G08_sleep G04_arabic G09_go \
    G06_you; do
    clips+=("$c/${signer}_$rep")
  done
fi
[ ${#clips[@]} -gt 0 ] || clips=(up/1 left/1 unclassified/1 right/1 down/1 circlecc/1 square/1
  unclassified/2 star/1 tick/1 carret/1 del/1)

pause=$((2 * fps))
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
: >"$work/list"
segments=()
labels=()
at=0
last=$((${#clips[@]} - 1))
for i in "${!clips[@]}"; do
  clip=${clips[$i]}
  src=$videos/$clip.mp4
  [ -f "$src" ] || { echo "joined-stream: $src not found" >&2; exit 1; }
  tail=""
  [ "$i" -eq "$last" ] && tail=":stop_mode=clone:stop_duration=2"
  ffmpeg -nostdin -v error -i "$src" -an \
    -vf "fps=$fps,scale=$scale,setsar=1,tpad=start_mode=clone:start_duration=2$tail" \
    -c:v libx264 -preset veryfast -crf 18 -pix_fmt yuv420p -r $fps "$work/$i.mp4"
  frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames \
    -of csv=p=0 "$work/$i.mp4")
  played=$((frames - pause))
  [ "$i" -eq "$last" ] && played=$((played - pause))
  class=${clip%%/*}
  label="\"$class\""
  [ "$class" = unclassified ] && label=null
  start=$(awk -v f=$((at + pause)) -v r=$fps 'BEGIN { printf "%.4f", f / r }')
  end=$(awk -v f=$((at + pause + played - 1)) -v r=$fps 'BEGIN { printf "%.4f", f / r }')
  segments+=("{\"start\": $start, \"end\": $end, \"label\": $label, \"source\": \"$clip.mp4\"}")
  labels+=("$class")
  at=$((at + frames))
  echo "file '$work/$i.mp4'" >>"$work/list"
done
ffmpeg -nostdin -v error -y -f concat -safe 0 -i "$work/list" -c copy "$work/joined.mp4"
mv "$work/joined.mp4" "$out"
duration=$(awk -v f=$at -v r=$fps 'BEGIN { printf "%.4f", f / r }')
{
  printf '{\n  "format": "mudra-truth",\n  "version": 1,\n  "fps": %s,\n  "duration_s": %s,\n  "segments": [\n' \
    "$fps" "$duration"
  for k in "${!segments[@]}"; do
    sep=","
    [ "$k" -eq $((${#segments[@]} - 1)) ] && sep=""
    printf '    %s%s\n' "${segments[$k]}" "$sep"
  done
  printf '  ]\n}\n'
} >"$out.truth.json.tmp"
mv "$out.truth.json.tmp" "$out.truth.json"
printf '%s\n' "${labels[@]}" >"$out.labels.tmp"
mv "$out.labels.tmp" "$out.labels"
echo "joined-stream: ${#clips[@]} clips, $duration s at $fps fps: $out, $out.truth.json, $out.labels"
