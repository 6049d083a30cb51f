#!/usr/bin/env bash
# Fetches MediaPipe's hand models for mudra's learned tracker (`--tracker learned`) and records the
# reference outputs its tests compare against. Nothing else in mudra downloads anything.
#
#   scripts/fetch-models.sh             # into ~/.cache/mudra/models
#   MUDRA_MODELS=DIR scripts/fetch-models.sh
#
# The models come from the mediapipe==0.10.14 wheel on PyPI (Apache-2.0), taken with pip; a
# virtualenv under the cache (never the system Python) converts them to ONNX with tflite2onnx and
# runs the TFLite interpreter and MediaPipe's own Hands solution for the references (see
# scripts/fetch_models.py). Both sizes are kept: `full` (MediaPipe's model_complexity=1) and `lite`
# (model_complexity=0, mudra's default). The wheel, the four .tflite files and the four .onnx files must match
# the SHA-256 pinned below. The references are checked against the SHA256SUMS the run that made
# them wrote: they are TFLite's float results on this CPU, which another instruction set may
# round differently in the last bits, so they are not pinned. A second run with good files present
# does nothing. Needs python3.11 (the wheel is cp311) and ../shared/data/egogestar/videos
# (MUDRA_EGOGESTAR_VIDEOS overrides).
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
cache="${MUDRA_MODELS:-$HOME/.cache/mudra/models}"
videos="${MUDRA_EGOGESTAR_VIDEOS:-$here/../../shared/data/egogestar/videos}"

wheel=mediapipe-0.10.14-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl
pinned="a807328339e7356fda0bb14df12fedbf1d33bdf81649c5f8666b0026b1cc30b4  wheel/$wheel
1b14e9422c6ad006cde6581a46c8b90dd573c07ab7f3934b5589e7cea3f89a54  palm_detection_full.tflite
11c272b891e1a99ab034208e23937a8008388cf11ed2a9d776ed3d01d0ba00e3  hand_landmark_full.tflite
2dbb260e78327168546272db4792d1a5c57a5f9963a4d9d8b8b52a0b6fa12531  palm_detection_full.onnx
d8b9ebfb2664ab3ff20049c5e29f092e00b81d2934fc45ecf80f794bafd2a650  hand_landmark_full.onnx
e9a4aaddf90dda56a87235303cf00e4c2d3fb28725f68fd88772997dac905c18  palm_detection_lite.tflite
048edd3645c9bf7397d19a9f6e3a42957d6e414c9bea6598030a2e9b624156e6  hand_landmark_lite.tflite
d39e89f7e26e8761e1425977b47c293285c367615e51d0ad93d02134eb8964e3  palm_detection_lite.onnx
a5b815edd898a86c8e21d4ec299620554f763ee82ca7639d50035ad80236b4db  hand_landmark_lite.onnx"
# The venv's packages, pinned so that the conversion is the same byte for byte.
requirements=(numpy==1.26.4 protobuf==4.25.9 opencv-contrib-python==4.11.0.86 onnx==1.22.0
  tflite==2.18.0 tflite2onnx==0.4.1 tflite-runtime==2.14.0)

mkdir -p "$cache"
cd "$cache"

up_to_date() {
  sha256sum --check --quiet --status <<<"$pinned" 2>/dev/null &&
    [ -f reference/SHA256SUMS ] &&
    (cd reference && sha256sum --check --quiet --status SHA256SUMS 2>/dev/null)
}

if up_to_date; then
  echo "fetch-models: $cache is up to date"
  exit 0
fi

python="$(command -v python3.11 || command -v python3 || true)"
if [ -z "$python" ] || [ "$("$python" -c 'import sys; print(sys.version_info[:2] == (3, 11))')" != True ]; then
  echo "fetch-models: needs Python 3.11 (the mediapipe 0.10.14 wheel used is cp311)" >&2
  exit 1
fi
if [ ! -d "$videos" ]; then
  echo "fetch-models: $videos is missing (the EgoGestAR clips the references are recorded on; set MUDRA_EGOGESTAR_VIDEOS)" >&2
  exit 1
fi

# 1. A virtualenv of its own (pip runs from it, not from the system Python).
stamp="$wheel ${requirements[*]}"
if [ "$(cat venv/.mudra-stamp 2>/dev/null)" != "$stamp" ]; then
  rm -rf venv
  "$python" -m venv venv
fi

# 2. The wheel, from PyPI with pip; its model files are what is wanted from it.
if ! sha256sum --check --quiet --status <<<"$(head -1 <<<"$pinned")" 2>/dev/null; then
  rm -rf wheel.tmp
  venv/bin/pip download --quiet --no-deps --only-binary=:all: --dest wheel.tmp mediapipe==0.10.14
  mkdir -p wheel
  mv "wheel.tmp/$wheel" "wheel/$wheel"
  rm -rf wheel.tmp
  sha256sum --check --quiet <<<"$(head -1 <<<"$pinned")" ||
    { echo "fetch-models: wheel/$wheel does not match its pinned SHA-256" >&2; exit 1; }
fi

# 3. Into the venv: mediapipe from that same wheel (its Hands solution records the landmark
# references), the converter and the TFLite interpreter. The stamp says the install completed.
if [ "$(cat venv/.mudra-stamp 2>/dev/null)" != "$stamp" ]; then
  venv/bin/pip install --quiet "wheel/$wheel" "${requirements[@]}"
  echo "$stamp" >venv/.mudra-stamp
fi

# 4. Extract, convert, record.
rm -f reference/SHA256SUMS
venv/bin/python "$here/fetch_models.py" "wheel/$wheel" "$cache" "$videos" 2>fetch.log ||
  { cat fetch.log >&2; echo "fetch-models: the conversion failed (log above, also in $cache/fetch.log)" >&2; exit 1; }
if ! sha256sum --check --quiet <<<"$pinned"; then
  echo "fetch-models: a produced model does not match its pinned SHA-256 (log in $cache/fetch.log)" >&2
  exit 1
fi
(cd reference && sha256sum -- *.json *.f32 *.png >SHA256SUMS.tmp && mv SHA256SUMS.tmp SHA256SUMS)
echo "fetch-models: models and references ready in $cache"
