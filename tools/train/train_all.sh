#!/bin/sh
# Renders the training and held-out data with maskslam-synth, trains the three shipped models (and the
# plain U-Net baseline), exports them to ONNX, scores them on held-out sequences and checks parity.
#
#   tools/train/train_all.sh [--synth PATH] [--data DIR] [--models DIR] [--only WORLD] [--folds-all] [--folds-fcn8s]
#                            [--quick]
#
# --synth     maskslam-synth binary (default: $MASKSLAM_SYNTH or build/bin/maskslam-synth)
# --data      where the rendered sequences and logs go (default: $MASKSLAM_TRAIN_DATA or /tmp/maskslam-train)
# --models    where the models and manifests go (default: models/ of the source tree)
# --only      endoscope, driving or underwater: render and train that world's models only
# --folds-all also trains TernausNet-16 and ICNet on folds 1-3 of the 4-fold split (the shipped models are
#             fold 0) into DATA/folds/, and prints each network's four folds' validation scores with their
#             mean and std
# --folds-fcn8s also trains FCN8s on folds 1-3 the same way, all four stages (after the shipped FCN8s, in
#             its lane; about 7 hours more on one thread for the first three, and an hour a fold for the
#             fourth, so it is a separate option)
# --quick     checks the pipeline in a few minutes: 8 frames per sequence, 1 epoch, models into DATA/models
# Two jobs run side by side with one torch thread each ($MASKSLAM_TRAIN_THREADS): on this shared 2-core
# machine two single-threaded jobs were 4x faster than one job with two threads (docs/training.md). The
# fourth FCN8s stage, which runs alone, has two unless $MASKSLAM_TRAIN_THREADS is set.
set -eu

root=$(cd "$(dirname "$0")/../.." && pwd)
synth=${MASKSLAM_SYNTH:-$root/build/bin/maskslam-synth}
data=${MASKSLAM_TRAIN_DATA:-/tmp/maskslam-train}
models=
threads=${MASKSLAM_TRAIN_THREADS:-1}
worlds="endoscope driving underwater"
folds_all=no
folds_fcn8s=no
frames=40
epochs_endoscope=10
epochs_driving=12
epochs_underwater=32
epochs_underwater_third=24
epochs_underwater_fourth=12
epochs_underwater_fifth=12
quick=no
usage="usage: $0 [--synth PATH] [--data DIR] [--models DIR] [--only endoscope|driving|underwater] [--folds-all] [--folds-fcn8s] [--quick]"
while [ $# -gt 0 ]; do
  case $1 in
    --synth) synth=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --models) models=$2; shift 2 ;;
    --only)
      case ${2:-} in endoscope|driving|underwater) worlds=$2 ;; *) echo "$usage" >&2; exit 2 ;; esac
      shift 2 ;;
    --folds-all) folds_all=yes; shift ;;
    --folds-fcn8s) folds_fcn8s=yes; shift ;;
    --quick) quick=yes; frames=8; epochs_endoscope=1; epochs_driving=1; epochs_underwater=1; epochs_underwater_third=1; epochs_underwater_fourth=1; epochs_underwater_fifth=1; shift ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
done
if [ -z "$models" ]; then
  if [ $quick = yes ]; then models=$data/models; else models=$root/models; fi
fi
[ -x "$synth" ] || { echo "$0: no maskslam-synth at $synth (build it or pass --synth)" >&2; exit 1; }
wants() {  # world
  case " $worlds " in *" $1 "*) return 0 ;; *) return 1 ;; esac
}
python=/usr/bin/python3
train="nice -n 10 $python $root/tools/train/train.py"
for world in $worlds; do rm -rf "${data:?}/$world"; done
rm -rf "$data/logs" "$data/folds"
mkdir -p "$data/logs" "$data/folds" "$models"
start=$(date +%s)

# Rendered at 320x256 (the loader area-resizes to each network's input). Per world: 8 training sequences
# of 40 frames (4-fold cross-validation by sequence; fold 0's sequences validate) with different seeds and
# moving-object shares, and 2 held-out sequences with seeds used nowhere else. The underwater FCN8s
# generalised better from more training sequences (the 8 shares repeated, new seeds): it is trained on the
# first 24, then trained on from those weights on the first 36, then on the first 48, then on all 72, and
# last (the shipped fifth stage) on 48 domain-randomised real-look sequences with transfer augmentations, see
# docs/training.md. Its training seeds skip the held-out ones (351, 352).
train_fractions="0.10 0.15 0.20 0.25 0.30 0.35 0.40 0.45"
test_fractions="0.30 0.20"
render() {  # world seed dynamic-fraction
  nice -n 10 "$synth" --world "$1" --seed "$2" --frames $frames --dynamic-fraction "$3" --width 320 --height 256 \
    --out "$data/$1/seed$2" > "$data/logs/render_$1_$2.log" 2>&1 || echo "$1 seed $2" >> "$data/logs/render_failures"
}
base_seed() {
  case $1 in endoscope) echo 100 ;; driving) echo 200 ;; underwater) echo 300 ;; esac
}
training_sequences() {
  case $1 in underwater) echo 72 ;; *) echo 8 ;; esac
}
# The held-out sequences have the seeds base + 51 and base + 52; the training seeds count up from base + 1
# and step over them.
held_out_offset=51
training_seed() {  # world 1-based training sequence index
  offset=$2
  if [ "$offset" -ge $held_out_offset ]; then offset=$((offset + 2)); fi
  echo $(( $(base_seed $1) + offset ))
}
fraction_of() {  # world seed: the shares repeat every 8 seeds
  echo $train_fractions | cut -d' ' -f$(( ($2 - $(base_seed $1) - 1) % 8 + 1 ))
}
for world in $worlds; do
  i=1
  while [ $i -le "$(training_sequences $world)" ]; do
    seed=$(training_seed $world $i)
    render $world $seed "$(fraction_of $world $seed)" &
    if [ $(( i % 2 )) -eq 0 ]; then wait; fi
    i=$((i + 1))
  done
  seed=$(( $(base_seed $world) + held_out_offset ))
  for fraction in $test_fractions; do
    render $world $seed "$fraction" &
    seed=$((seed + 1))
  done
  wait
done
# The underwater network's last stage trains on domain-randomised renders: the real look with every
# effect's strength drawn per sequence from its seed (tools/train/underwater_looks.py), seeds 401-448.
underwater_looks_first=401
underwater_looks_count=48
if wants underwater; then
  i=0
  while [ $i -lt $underwater_looks_count ]; do
    seed=$((underwater_looks_first + i))
    nice -n 10 "$synth" --world underwater --seed $seed --frames $frames --width 320 --height 256 \
      $($python "$root/tools/train/underwater_looks.py" $seed) --out "$data/underwater/dr$seed" \
      > "$data/logs/render_underwater_looks$seed.log" 2>&1 || echo "underwater looks seed $seed" >> "$data/logs/render_failures"
    i=$((i + 1))
  done
fi
if [ -f "$data/logs/render_failures" ]; then
  echo "$0: rendering failed for: $(cat "$data/logs/render_failures") (logs in $data/logs)" >&2
  exit 1
fi
echo "rendered in $(( $(date +%s) - start )) s"

recipe() {  # world
  count=$(training_sequences $1)
  seeds="$(training_seed $1 1)..$(training_seed $1 $count)"
  [ "$count" -ge $held_out_offset ] && seeds="$(training_seed $1 1)..$(training_seed $1 $((held_out_offset - 1))) and $(training_seed $1 $held_out_offset)..$(training_seed $1 $count)"
  repeated=
  [ "$count" -gt 8 ] && repeated=" (repeated every 8 seeds)"
  echo "maskslam-synth --world $1 --width 320 --height 256 --frames $frames: training seeds $seeds" \
    "with --dynamic-fraction $train_fractions$repeated, held-out seeds $(( $(base_seed $1) + held_out_offset )), $(( $(base_seed $1) + held_out_offset + 1 ))" \
    "with $test_fractions (all rendered by tools/train/train_all.sh)"
}
training_folders() {  # world count: the first count training sequences
  i=1
  while [ $i -le "$2" ]; do echo "$data/$1/seed$(training_seed $1 $i)"; i=$((i + 1)); done
}
held_out_folders() {  # world
  echo "$data/$1/seed$(( $(base_seed $1) + held_out_offset ))" "$data/$1/seed$(( $(base_seed $1) + held_out_offset + 1 ))"
}

endoscope() {  # arch out [more train.py arguments]
  arch=$1 out=$2
  shift 2
  $train --arch $arch --width 0.125 --size 160x128 --labels binary --vertical-flip --epochs $epochs_endoscope --lr 1e-3 \
    --train $(training_folders endoscope "$(training_sequences endoscope)") --test $(held_out_folders endoscope) --threads "$threads" \
    --data-recipe "$(recipe endoscope)" --out "$out" "$@"
}
driving() {  # out [more train.py arguments]
  out=$1
  shift
  $train --arch icnet --width 0.5 --size 320x256 --labels driving_classes --epochs $epochs_driving --lr 1e-3 \
    --train $(training_folders driving "$(training_sequences driving)") --test $(held_out_folders driving) --threads "$threads" \
    --data-recipe "$(recipe driving)" --out "$out" "$@"
}
underwater() {  # out training-sequences epochs learning-rate [more train.py arguments]
  out=$1 used=$2 epochs=$3 rate=$4
  shift 4
  $train --arch fcn8s --width 0.1875 --size 320x256 --labels binary --dropout 0 --epochs "$epochs" --lr "$rate" \
    --train $(training_folders underwater "$used") --test $(held_out_folders underwater) --threads "$threads" \
    --data-recipe "$(recipe underwater)" --out "$out" "$@"
}
# Four stages: from scratch on the first 24 sequences, then on the first 36 from those weights at half the
# rate, warmed up (a fresh RMSProp's first steps are ~10x the rate and undid the first stage otherwise),
# then on the first 48 from the second stage's weights at 3e-5 for 24 epochs, then on all 72 at 2e-5 for 12,
# each warmed up the same way. The first 24, 36 and 48 keep their fold positions among the 72, so each stage
# validates on the same quarter (growing with the sequences). The fourth stage, the longest, has two torch
# threads unless MASKSLAM_TRAIN_THREADS says otherwise: it runs after the first lane has finished, and alone
# one job with two threads was faster than with one (311 s an epoch against over 540 s).
underwater_stages() {  # out first-stage-out second-stage-out third-stage-out [more train.py arguments]
  # Not out/first: sh functions share one scope, and underwater() sets out.
  fourth_stage=$1 first_stage=$2 second_stage=$3 third_stage=$4
  shift 4
  underwater "$first_stage" 24 $epochs_underwater 1e-4 "$@"
  underwater "$second_stage" 36 $epochs_underwater 5e-5 --warmup-epochs 1 --init-from "$first_stage.onnx" "$@"
  underwater "$third_stage" 48 $epochs_underwater_third 3e-5 --warmup-epochs 1 --init-from "$second_stage.onnx" "$@"
  underwater "$fourth_stage" "$(training_sequences underwater)" $epochs_underwater_fourth 2e-5 --warmup-epochs 1 \
    --init-from "$third_stage.onnx" --threads "${MASKSLAM_TRAIN_THREADS:-2}" "$@"
}
# Fifth stage (shipped): from the fourth stage's weights on the 48 domain-randomised sequences, every second
# frame, with the transfer augmentations of docs/training.md ("The shipped models"), on one thread.
underwater_looks_folders() {
  i=0
  while [ $i -lt $underwater_looks_count ]; do echo "$data/underwater/dr$((underwater_looks_first + i))"; i=$((i + 1)); done
}
underwater_transfer() {  # out fourth-stage-out
  $train --arch fcn8s --width 0.1875 --size 320x256 --labels binary --dropout 0 --epochs $epochs_underwater_fifth \
    --lr 5e-5 --warmup-epochs 1 --init-from "$2.onnx" --train $(underwater_looks_folders) --fold -1 --every 2 \
    --water-veil 0.8 --open-water 0.8 --hue-jitter 10 --colour-cast 0.15 --crop-zoom 2 --blur 0.3 --jpeg 0.3 --jitter 0.3 \
    --test $(held_out_folders underwater) --threads 1 \
    --data-recipe "maskslam-synth --world underwater --width 320 --height 256 --frames $frames: training seeds $underwater_looks_first..$((underwater_looks_first + underwater_looks_count - 1)) with the flags tools/train/underwater_looks.py prints for each seed; held-out seeds 351, 352 (clean look) with $test_fractions (all rendered by tools/train/train_all.sh)" \
    --out "$1"
}
# Folds 1-3: each shipped command (same data, width, input, epochs, optimiser, seed) with --fold k.
endoscope_folds() {
  for fold in 1 2 3; do endoscope ternausnet16 "$data/folds/endoscope_ternausnet16_small_fold$fold" --fold $fold; done
}
driving_folds() {
  for fold in 1 2 3; do driving "$data/folds/driving_icnet_small_fold$fold" --fold $fold; done
}
underwater_folds() {
  for fold in 1 2 3; do
    underwater_stages "$data/folds/underwater_fcn8s_small_fold$fold" "$data/folds/underwater_fcn8s_24seq_fold$fold" \
      "$data/folds/underwater_fcn8s_36seq_fold$fold" "$data/folds/underwater_fcn8s_48seq_fold$fold" --fold $fold
  done
}
# The four FCN8s stages at 320x256 take longer than all the others together, so they have a lane of their own.
first_lane() {
  if wants endoscope; then
    endoscope ternausnet16 "$models/endoscope_ternausnet16_small"
    endoscope unet "$data/endoscope_unet_small"
  fi
  if wants driving; then driving "$models/driving_icnet_small"; fi
  if wants endoscope && [ $folds_all = yes ]; then endoscope_folds; fi
  if wants driving && [ $folds_all = yes ]; then driving_folds; fi
}
second_lane() {
  if wants underwater; then
    underwater_stages "$data/underwater_fcn8s_72seq" "$data/underwater_fcn8s_24seq" "$data/underwater_fcn8s_36seq" \
      "$data/underwater_fcn8s_48seq"
    underwater_transfer "$models/underwater_fcn8s_small" "$data/underwater_fcn8s_72seq"
  fi
  if wants underwater && [ $folds_fcn8s = yes ]; then underwater_folds; fi
}
first_lane > "$data/logs/lane1.log" 2>&1 &
lane_a=$!
second_lane > "$data/logs/lane2.log" 2>&1 &
lane_b=$!
status=0
wait $lane_a || status=1
wait $lane_b || status=1
grep -h -v -i warning "$data/logs/lane1.log" "$data/logs/lane2.log" | grep '^\[' || true
[ $status -eq 0 ] || { echo "$0: a training job failed (logs in $data/logs)" >&2; exit 1; }

shipped=
if wants endoscope; then
  $python "$root/tools/train/compare.py" "$models/endoscope_ternausnet16_small.json" "$data/endoscope_unet_small.json" \
    --into "$models/endoscope_ternausnet16_small.json"
  shipped="$shipped $models/endoscope_ternausnet16_small.json"
fi
if wants driving; then shipped="$shipped $models/driving_icnet_small.json"; fi
if wants underwater; then shipped="$shipped $models/underwater_fcn8s_small.json"; fi
$python "$root/tools/train/parity.py" $shipped
cross_validate() {  # shipped model name [fold-0 manifest, default the shipped one]
  $python "$root/tools/train/cross_validation.py" "${2:-$models/$1.json}" "$data/folds/$1"_fold[123].json \
    --json "$data/folds/$1.json"
}
if wants endoscope && [ $folds_all = yes ]; then cross_validate endoscope_ternausnet16_small; fi
if wants driving && [ $folds_all = yes ]; then cross_validate driving_icnet_small; fi
# The folds are of the four clean stages; the shipped fifth stage is not cross-validated.
if wants underwater && [ $folds_fcn8s = yes ]; then cross_validate underwater_fcn8s_small "$data/underwater_fcn8s_72seq.json"; fi
echo "train_all.sh finished in $(( $(date +%s) - start )) s"
