#!/bin/sh
# A user's run of a SLAM program: render a short world, run endoscope_slam on it, and check every output
# the program promises (one frames.csv row per frame, the report's frame count, most frames tracked), then
# that a bad argument gives the usage text and exit code 2.
#   slam_program.sh BIN_DIR WORK_DIR
set -eu
bin=$1
work=$2
fail() { echo "slam_program: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
"$bin/maskslam-synth" --world endoscope --frames 60 --width 320 --height 240 --seed 5 --out "$work/data" > /dev/null
"$bin/endoscope_slam" --dataset "tum:$work/data" --segmenter gt --rejector mask --deterministic --quiet \
  --out "$work/run" > "$work/stdout"
for file in trajectory.txt keyframes.txt map.ply report.json frames.csv trajectory.png; do
  [ -s "$work/run/$file" ] || fail "no $file in the output directory"
done
header=$(head -1 "$work/run/frames.csv")
[ "$header" = "timestamp,state,tracked_points,keypoints_extracted,keypoints_rejected,new_keyframe,keyframe_deferred,segmentation_ms,extraction_ms,tracking_ms,mapping_ms,total_ms,local_keyframes,local_points_in_view,reason" ] ||
  fail "frames.csv header: $header"
rows=$(($(wc -l < "$work/run/frames.csv") - 1))
[ "$rows" -eq 60 ] || fail "frames.csv has $rows rows for 60 frames"
grep -q '"frames": 60,' "$work/run/report.json" || fail "report.json does not count 60 frames"
tracked=$(grep -c '^[^,]*,ok,' "$work/run/frames.csv" || true)
[ "$tracked" -ge 50 ] || fail "only $tracked of 60 frames tracked"
# Every tracked frame but the one that completes initialisation was tracked against a local map.
with_local_map=$(awk -F, 'NR > 1 && $2 == "ok" && $13 >= 1 && $13 <= 80 { n++ } END { print n + 0 }' "$work/run/frames.csv")
[ "$with_local_map" -eq $((tracked - 1)) ] || fail "$with_local_map of $tracked tracked frames name a local map"
keyframes=$(awk -F, 'NR > 1 { n += $6 } END { print n }' "$work/run/frames.csv")
grep -q "\"keyframes\": " "$work/run/report.json" || fail "report.json has no keyframe count"
grep -q '"loops_closed": \[' "$work/run/report.json" || fail "report.json has no list of closed loops"
[ "$keyframes" -ge 2 ] || fail "frames.csv marks $keyframes keyframes"
# Inline, the mapper is idle at every frame, so no keyframe waits for it.
deferred=$(awk -F, 'NR > 1 { n += $7 } END { print n }' "$work/run/frames.csv")
[ "$deferred" -eq 0 ] || fail "a deterministic run's frames.csv marks $deferred deferred keyframes"
grep -q '"keyframes_deferred": 0,' "$work/run/report.json" || fail "report.json does not count 0 deferred keyframes"
grep -q '"orb_features": 1000, "mask_support_radius": 3,' "$work/run/report.json" ||
  fail "report.json does not give the camera.yaml's 1000 features and the default mask support radius, 3"
grep -q '"mask_dilation": 0,' "$work/run/report.json" || fail "report.json does not give the default mask dilation, 0"
# A settings file without ORBextractor.nFeatures leaves the program's preset (driving: 2000) in force.
grep -v '^ORBextractor.nFeatures' "$work/data/camera.yaml" > "$work/no_orb_budget.yaml"
echo "ORBextractor.maskSupportRadius: 5" >> "$work/no_orb_budget.yaml"
"$bin/driving_slam" --dataset "tum:$work/data" --settings "$work/no_orb_budget.yaml" --deterministic --quiet \
  --max-frames 3 --mask-dilation 4 --out "$work/run_preset" > /dev/null
grep -q '"orb_features": 2000, "mask_support_radius": 5,' "$work/run_preset/report.json" ||
  fail "a settings file without nFeatures replaced the preset, or its maskSupportRadius was not used"
grep -q '"mask_dilation": 4,' "$work/run_preset/report.json" || fail "report.json does not give --mask-dilation 4"
grep -q "^[^,]*,initializing,0,.*,\"waiting for a second frame\"$" "$work/run/frames.csv" ||
  fail "the first frame's row does not say why it is not tracked"
# A vocabulary of one's own (here a tiny one from two frames per world) is what --vocabulary takes.
"$bin/maskslam-vocab" --synthetic-frames 2 --depth 2 --out "$work/vocabulary.bin" > /dev/null
"$bin/endoscope_slam" --dataset "tum:$work/data" --vocabulary "$work/vocabulary.bin" --no-loop-closing \
  --deterministic --quiet --max-frames 20 --out "$work/run_vocabulary" > /dev/null
[ -s "$work/run_vocabulary/trajectory.txt" ] || fail "no trajectory with --vocabulary"
set +e
"$bin/endoscope_slam" --dataset "tum:$work/data" --vocabulary "$work/no_such_vocabulary.bin" --out "$work/bad" \
  > /dev/null 2> "$work/bad_vocabulary"
code=$?
set -e
[ "$code" -ne 0 ] || fail "a missing vocabulary file exited with 0"
grep -q "no_such_vocabulary.bin" "$work/bad_vocabulary" || fail "a missing vocabulary file was not named"
set +e
"$bin/endoscope_slam" --no-such-flag > /dev/null 2> "$work/usage"
code=$?
set -e
[ "$code" -eq 2 ] || fail "a bad argument exited with $code, expected 2"
grep -qi "usage" "$work/usage" || fail "a bad argument printed no usage text"
echo "slam_program: $tracked of 60 frames tracked, $keyframes keyframes marked, outputs complete"
