#!/bin/sh
# Renders the training and held-out data with maskslam-synth, trains the three shipped models (and the
# plain U-Net baseline), exports them to ONNX, scores them on held-out sequences and checks parity.
#
#   tools/train/train_all.sh [--synth PATH] [--data DIR] [--models DIR] [--quick]
#
# --synth  maskslam-synth binary (default: $MASKSLAM_SYNTH or build/bin/maskslam-synth)
# --data   where the rendered sequences and logs go (default: $MASKSLAM_TRAIN_DATA or /tmp/maskslam-train)
# --models where the models and manifests go (default: models/ of the source tree)
# --quick  checks the pipeline in a few minutes: 8 frames per sequence, 1 epoch, models into DATA/models
# Two jobs run side by side with one torch thread each ($MASKSLAM_TRAIN_THREADS): on this shared 2-core
# machine two single-threaded jobs were 4x faster than one job with two threads (docs/training.md).
set -eu

root=$(cd "$(dirname "$0")/../.." && pwd)
synth=${MASKSLAM_SYNTH:-$root/build/bin/maskslam-synth}
data=${MASKSLAM_TRAIN_DATA:-/tmp/maskslam-train}
models=
threads=${MASKSLAM_TRAIN_THREADS:-1}
frames=40
epochs_endoscope=10
epochs_driving=12
epochs_underwater=14
quick=no
while [ $# -gt 0 ]; do
  case $1 in
    --synth) synth=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --models) models=$2; shift 2 ;;
    --quick) quick=yes; frames=8; epochs_endoscope=1; epochs_driving=1; epochs_underwater=1; shift ;;
    *) echo "usage: $0 [--synth PATH] [--data DIR] [--models DIR] [--quick]" >&2; exit 2 ;;
  esac
done
if [ -z "$models" ]; then
  if [ $quick = yes ]; then models=$data/models; else models=$root/models; fi
fi
[ -x "$synth" ] || { echo "$0: no maskslam-synth at $synth (build it or pass --synth)" >&2; exit 1; }
python=/usr/bin/python3
train="nice -n 10 $python $root/tools/train/train.py"
rm -rf "$data/endoscope" "$data/driving" "$data/underwater" "$data/logs"
mkdir -p "$data/logs" "$models"
start=$(date +%s)

# Rendered at 320x256 (the loader area-resizes to each network's input). Per world: 8 training sequences
# of 40 frames (4-fold cross-validation by sequence; fold 0's 2 sequences validate) with different seeds
# and moving-object shares, and 2 held-out sequences with seeds used nowhere else.
train_fractions="0.10 0.15 0.20 0.25 0.30 0.35 0.40 0.45"
test_fractions="0.30 0.20"
render() {  # world seed dynamic-fraction
  nice -n 10 "$synth" --world "$1" --seed "$2" --frames $frames --dynamic-fraction "$3" --width 320 --height 256 \
    --out "$data/$1/seed$2" > "$data/logs/render_$1_$2.log" 2>&1 || echo "$1 seed $2" >> "$data/logs/render_failures"
}
base_seed() {
  case $1 in endoscope) echo 100 ;; driving) echo 200 ;; underwater) echo 300 ;; esac
}
for world in endoscope driving underwater; do
  seed=$(( $(base_seed $world) + 1 ))
  for fraction in $train_fractions; do
    render $world $seed "$fraction" &
    if [ $(( seed % 2 )) -eq 0 ]; then wait; fi
    seed=$((seed + 1))
  done
  seed=$(( $(base_seed $world) + 51 ))
  for fraction in $test_fractions; do
    render $world $seed "$fraction" &
    seed=$((seed + 1))
  done
  wait
done
if [ -f "$data/logs/render_failures" ]; then
  echo "$0: rendering failed for: $(cat "$data/logs/render_failures") (logs in $data/logs)" >&2
  exit 1
fi
echo "rendered in $(( $(date +%s) - start )) s"

recipe() {  # world
  echo "maskslam-synth --world $1 --width 320 --height 256 --frames $frames: training seeds $(( $(base_seed $1) + 1 ))..$(( $(base_seed $1) + 8 ))" \
    "with --dynamic-fraction $train_fractions, held-out seeds $(( $(base_seed $1) + 51 )), $(( $(base_seed $1) + 52 ))" \
    "with $test_fractions (all rendered by tools/train/train_all.sh)"
}
sequences() {  # world first-offset count
  i=0
  while [ $i -lt "$3" ]; do echo "$data/$1/seed$(( $(base_seed $1) + $2 + i ))"; i=$((i + 1)); done
}

endoscope_lane() {
  for arch in ternausnet16 unet; do
    case $arch in ternausnet16) out=$models/endoscope_ternausnet16_small ;; unet) out=$data/endoscope_unet_small ;; esac
    $train --arch $arch --width 0.125 --size 160x128 --labels binary --vertical-flip --epochs $epochs_endoscope --lr 1e-3 \
      --train $(sequences endoscope 1 8) --test $(sequences endoscope 51 2) --threads "$threads" \
      --data-recipe "$(recipe endoscope)" --out "$out"
  done
}
second_lane() {
  $train --arch icnet --width 0.5 --size 320x256 --labels driving_classes --epochs $epochs_driving --lr 1e-3 \
    --train $(sequences driving 1 8) --test $(sequences driving 51 2) --threads "$threads" \
    --data-recipe "$(recipe driving)" --out "$models/driving_icnet_small"
  $train --arch fcn8s --width 0.1875 --size 160x128 --labels binary --dropout 0 --epochs $epochs_underwater --lr 1e-4 \
    --train $(sequences underwater 1 8) --test $(sequences underwater 51 2) --threads "$threads" \
    --data-recipe "$(recipe underwater)" --out "$models/underwater_fcn8s_small"
}
endoscope_lane > "$data/logs/endoscope.log" 2>&1 &
lane_a=$!
second_lane > "$data/logs/driving_underwater.log" 2>&1 &
lane_b=$!
status=0
wait $lane_a || status=1
wait $lane_b || status=1
grep -h -v -i warning "$data/logs/endoscope.log" "$data/logs/driving_underwater.log" | grep '^\[' || true
[ $status -eq 0 ] || { echo "$0: a training job failed (logs in $data/logs)" >&2; exit 1; }

$python "$root/tools/train/compare.py" "$models/endoscope_ternausnet16_small.json" "$data/endoscope_unet_small.json" \
  --into "$models/endoscope_ternausnet16_small.json"
$python "$root/tools/train/parity.py" "$models"/endoscope_ternausnet16_small.json \
  "$models"/driving_icnet_small.json "$models"/underwater_fcn8s_small.json
echo "train_all.sh finished in $(( $(date +%s) - start )) s"
