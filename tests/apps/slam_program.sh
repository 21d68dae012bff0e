#!/bin/sh
# A user's run of a SLAM program: render a short world, run endoscope-slam on it, and check every output
# the program promises (one frames.csv row per frame, the report's frame count and shares, most frames
# tracked), that a bad argument gives the usage text and exit code 2, and that a still camera gives exit
# code 3 with the outputs written.
#   slam_program.sh BIN_DIR WORK_DIR
set -eu
bin=$1
work=$2
fail() { echo "slam_program: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
"$bin/maskslam-synth" --world endoscope --frames 60 --width 320 --height 240 --seed 5 --out "$work/data" > /dev/null
"$bin/endoscope-slam" --dataset "tum:$work/data" --segmenter gt --rejector mask --deterministic --quiet \
  --save-map "$work/world.map" --out "$work/run" > "$work/stdout"
for file in trajectory.txt keyframes.txt map.ply report.json frames.csv trajectory.png; do
  [ -s "$work/run/$file" ] || fail "no $file in the output directory"
done
header=$(head -1 "$work/run/frames.csv")
[ "$header" = "timestamp,state,tracked_points,keypoints_extracted,keypoints_rejected,new_keyframe,keyframe_deferred,segmentation_ms,extraction_ms,tracking_ms,mapping_ms,total_ms,local_keyframes,local_points_in_view,corners_detected,corners_masked,median_depth,motion_over_depth,mask_age_frames,mask_age_s,mask_source,mapper_wait_ms,reason" ] ||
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
# The instruments' mask is applied inside the extractor: the rejector drops nothing, the corner counts show
# what the mask took, in every frame (the instruments are always in view).
masked_rows=$(awk -F, 'NR > 1 && $5 == 0 && $16 > 0 && $16 < $15 { n++ } END { print n + 0 }' "$work/run/frames.csv")
[ "$masked_rows" -eq 60 ] || fail "$masked_rows of 60 frames.csv rows count masked corners and no rejected keypoints"
# The report's shares: the tracked frames and the ATE's frames against the frames with ground truth, and a
# smooth endoscope path raises no drift flag.
python3 - "$work/run/report.json" "$tracked" <<'PY' || fail "report.json's shares, drift or warnings"
import json, sys
r = json.load(open(sys.argv[1]))
tracked = int(sys.argv[2])
assert r["tracked_frames"] == tracked and abs(r["tracked_percent"] - 100 * tracked / 60) < 1e-6, r["tracked_percent"]
assert r["run_failed"] is False
assert r["ground_truth_frames"] == 60
assert abs(r["ate_coverage_percent"] - 100 * r["ate"]["n"] / 60) < 1e-6, r["ate_coverage_percent"]
assert r["drift"]["flagged"] is False and r["drift"]["steps"] >= tracked - 2, r["drift"]
assert len(r["corners_masked"]) == 60 and min(r["corners_masked"]) > 0
# The only warning such a run may give is that its ATE covers under 90 % of the frames.
assert [w for w in r["warnings"] if "covers too little" in w] == r["warnings"], r["warnings"]
assert (len(r["warnings"]) == 1) == (r["ate_coverage_percent"] < 90), r["warnings"]
# The wall-clock account: the frames' rate is theirs over the loop's time; no pacing without --realtime.
t = r["timing"]
assert t["startup_s"] >= 0 and t["frames_s"] > 0 and t["finish_s"] >= 0, t
assert abs(t["frames_per_second"] - 60 / t["frames_s"]) < 1e-9 * t["frames_per_second"], t
assert t["realtime"] is None, t
PY
grep -q "frames/s$" "$work/stdout" || fail "the summary does not give the frames' rate"
grep -q '"loops_closed": \[' "$work/run/report.json" || fail "report.json has no list of closed loops"
[ "$keyframes" -ge 2 ] || fail "frames.csv marks $keyframes keyframes"
# Inline, the mapper is idle at every frame, so no keyframe waits for it.
deferred=$(awk -F, 'NR > 1 { n += $7 } END { print n }' "$work/run/frames.csv")
[ "$deferred" -eq 0 ] || fail "a deterministic run's frames.csv marks $deferred deferred keyframes"
grep -q '"keyframes_deferred": 0,' "$work/run/report.json" || fail "report.json does not count 0 deferred keyframes"
grep -q '"orb_features": 1000,' "$work/run/report.json" && grep -q '"mask_support_radius": 3,' "$work/run/report.json" ||
  fail "report.json does not give the camera.yaml's 1000 features and the default mask support radius, 3"
grep -q '"mask_dilation": 0,' "$work/run/report.json" || fail "report.json does not give the default mask dilation, 0"
# A settings file without ORBextractor.nFeatures leaves the program's preset (driving: 2000) in force.
grep -v '^ORBextractor.nFeatures' "$work/data/camera.yaml" > "$work/no_orb_budget.yaml"
echo "ORBextractor.maskSupportRadius: 5" >> "$work/no_orb_budget.yaml"
# Three frames may not be enough to initialise: exit code 3 (almost nothing tracked) is as right as 0 here.
code=0
"$bin/driving-slam" --dataset "tum:$work/data" --settings "$work/no_orb_budget.yaml" --deterministic --quiet \
  --max-frames 3 --mask-dilation 4 --out "$work/run_preset" > /dev/null 2>&1 || code=$?
[ "$code" -eq 0 ] || [ "$code" -eq 3 ] || fail "a 3-frame run exited with $code"
grep -q '"orb_features": 2000,' "$work/run_preset/report.json" && grep -q '"mask_support_radius": 5,' "$work/run_preset/report.json" ||
  fail "a settings file without nFeatures replaced the preset, or its maskSupportRadius was not used"
grep -q '"mask_dilation": 4,' "$work/run_preset/report.json" || fail "report.json does not give --mask-dilation 4"
# maskslam-slam --preset driving is driving-slam: the same run, the same outputs.
code=0
"$bin/maskslam-slam" --preset driving --dataset "tum:$work/data" --settings "$work/no_orb_budget.yaml" \
  --deterministic --quiet --max-frames 3 --mask-dilation 4 --out "$work/run_generic" > /dev/null 2>&1 || code=$?
[ "$code" -eq 0 ] || [ "$code" -eq 3 ] || fail "maskslam-slam --preset driving exited with $code"
grep -q '"preset": "driving",' "$work/run_generic/report.json" || fail "report.json does not name the preset"
python3 -c 'import json, sys; r = json.load(open(sys.argv[1]))
assert (r["segmenter"], r["rejector"], r["backend"], r["mask_dilation"]) == ("motion", "mask", "ceres", 4)' \
  "$work/run_generic/report.json" || fail "maskslam-slam --preset driving did not take the driving preset's policies"
grep -q '"orb_features": 2000,' "$work/run_generic/report.json" || fail "maskslam-slam --preset driving lost its 2000 features"
for file in trajectory.txt keyframes.txt map.ply; do
  cmp -s "$work/run_preset/$file" "$work/run_generic/$file" ||
    fail "maskslam-slam --preset driving wrote another $file than driving-slam"
done
set +e
"$bin/maskslam-slam" --preset lunar --dataset "tum:$work/data" --out "$work/bad" > /dev/null 2> "$work/bad_preset"
code=$?
set -e
[ "$code" -eq 2 ] || fail "an unknown preset exited with $code, expected 2"
grep -q "unknown preset lunar (expected endoscope, driving, underwater, generic)" "$work/bad_preset" ||
  fail "an unknown preset was not refused with the known ones"
grep -q "^[^,]*,initializing,0,.*,\"waiting for a second frame\"$" "$work/run/frames.csv" ||
  fail "the first frame's row does not say why it is not tracked"
# A vocabulary of one's own (here a tiny one from a frame of each world) is what --vocabulary takes.
"$bin/maskslam-vocab" --synthetic-frames 1 --depth 2 --out "$work/vocabulary.bin" > /dev/null
"$bin/endoscope-slam" --dataset "tum:$work/data" --vocabulary "$work/vocabulary.bin" --no-loop-closing \
  --deterministic --quiet --max-frames 20 --out "$work/run_vocabulary" > /dev/null
[ -s "$work/run_vocabulary/trajectory.txt" ] || fail "no trajectory with --vocabulary"
# --realtime hands the frames over at their timestamps' pace (the world's 30 frames/s: the loop lasts at least
# the 19 frame intervals) and changes nothing else: the deterministic run's outputs are the same.
"$bin/endoscope-slam" --dataset "tum:$work/data" --vocabulary "$work/vocabulary.bin" --no-loop-closing \
  --deterministic --quiet --max-frames 20 --realtime --out "$work/run_realtime" > /dev/null
for file in trajectory.txt keyframes.txt map.ply; do
  cmp -s "$work/run_vocabulary/$file" "$work/run_realtime/$file" || fail "--realtime changed $file"
done
python3 - "$work/run_realtime/report.json" "$work/data/rgb.txt" <<'PY' || fail "report.json's realtime account"
import json, sys
r = json.load(open(sys.argv[1]))
stamps = [float(line.split()[0]) for line in open(sys.argv[2]) if line.strip() and not line.startswith("#")][:20]
assert len(stamps) == 20 and r["frames"] == 20, r["frames"]
t = r["timing"]
assert t["frames_s"] >= stamps[-1] - stamps[0], (t, stamps[-1] - stamps[0])
rt = t["realtime"]
assert 0 <= rt["late_frames"] <= 19 and 0 <= rt["mean_lag_s"] <= rt["max_lag_s"], rt
PY
set +e
"$bin/endoscope-slam" --dataset "tum:$work/data" --vocabulary "$work/no_such_vocabulary.bin" --out "$work/bad" \
  > /dev/null 2> "$work/bad_vocabulary"
code=$?
set -e
[ "$code" -ne 0 ] || fail "a missing vocabulary file exited with 0"
grep -q "no_such_vocabulary.bin" "$work/bad_vocabulary" || fail "a missing vocabulary file was not named"
# Photographs train one too: a 1280x960 image counts as itself fitted into 640x480 and, with --scales 2, as its
# four 640x480 windows at full size; a 320x240 one is never enlarged, so it counts once.
"$bin/maskslam-synth" --world driving --frames 1 --width 1280 --height 960 --seed 2 --out "$work/large" > /dev/null
small=$(ls "$work/data/rgb" | head -1)
"$bin/maskslam-vocab" --images "$work/large/rgb,$work/data/rgb/$small" --scales 2 --depth 2 --out "$work/photos.bin" \
  > "$work/photos.stdout"
grep -q " of 6 images;" "$work/photos.stdout" || fail "--scales 2 did not give 5 + 1 images: $(cat "$work/photos.stdout")"
# An image that would fit to zero pixels across is named in the error.
{ printf 'P5\n2000 1\n255\n'; head -c 2000 /dev/zero; } > "$work/sliver.pgm"
set +e
"$bin/maskslam-vocab" --images "$work/sliver.pgm" --out "$work/sliver.bin" > /dev/null 2> "$work/sliver.stderr"
code=$?
set -e
[ "$code" -eq 1 ] && grep -q "sliver.pgm.*too narrow" "$work/sliver.stderr" ||
  fail "maskslam-vocab, a 2000x1 image: $code $(cat "$work/sliver.stderr")"
# Place recognition along the 60 frames: every query's right keyframe is among the first ten candidates.
place=$("$bin/maskslam-eval" place "$work/vocabulary.bin" "tum:$work/data")
case "$place" in *" top10=1 "*" n=6") ;; *) fail "maskslam-eval place: $place" ;; esac
set +e
"$bin/maskslam-eval" place "$work/no_such_vocabulary.bin" "tum:$work/data" > /dev/null 2> "$work/bad_place"
code=$?
set -e
[ "$code" -eq 1 ] && grep -q "no_such_vocabulary.bin" "$work/bad_place" || fail "maskslam-eval place, missing vocabulary: $code"
set +e
"$bin/endoscope-slam" --no-such-flag > /dev/null 2> "$work/usage"
code=$?
set -e
[ "$code" -eq 2 ] || fail "a bad argument exited with $code, expected 2"
grep -qi "usage" "$work/usage" || fail "a bad argument printed no usage text"
grep -q "3 fewer than 10 % of the frames tracked" "$work/usage" || fail "the usage text does not give exit code 3"
# Asked for, the usage text goes to stdout with exit code 0, whatever else the command line holds.
"$bin/maskslam-slam" --dataset tum:/nonexistent --help > "$work/help" 2> "$work/help.stderr" ||
  fail "--help exited with $?"
grep -q "^usage: maskslam-slam --dataset" "$work/help" || fail "--help printed no usage text on stdout"
[ ! -s "$work/help.stderr" ] || fail "--help wrote to stderr: $(cat "$work/help.stderr")"
# A still camera (the first image 20 times) at EuRoC-style times, 16 significant digits, with a focal length
# for another resolution (fx 12572 for 320 pixels: 1.5 degrees across): nothing can be tracked, so exit code
# 3 with every output written, the intrinsics warned about, and frames.csv giving the times exactly.
still=$work/still
mkdir -p "$still"
ln -s "$(realpath "$work/data/rgb")" "$still/rgb"
first_image=$(awk '!/^#/ { print $2; exit }' "$work/data/rgb.txt")
awk -v image="$first_image" 'BEGIN {
  for (k = 0; k < 20; ++k) {
    micro = 262142 + 50000 * k
    printf "%d.%06d %s\n", 1403715273 + int(micro / 1000000), micro % 1000000, image
  }
}' > "$still/rgb.txt"
sed 's/^Camera.fx: .*/Camera.fx: 12572.0/' "$work/data/camera.yaml" > "$still/camera.yaml"
set +e
"$bin/endoscope-slam" --dataset "tum:$still" --segmenter none --rejector none --deterministic --quiet \
  --out "$work/run_still" > /dev/null 2> "$work/still_stderr"
code=$?
set -e
[ "$code" -eq 3 ] || fail "a run with nothing tracked exited with $code, expected 3"
for file in trajectory.txt keyframes.txt map.ply report.json frames.csv trajectory.png; do
  [ -e "$work/run_still/$file" ] || fail "no $file after a failed run"
done
grep -q "warning: fx = 12572 gives a horizontal field of view of 1.45" "$work/still_stderr" ||
  fail "fx 12572 for a 320-pixel image was not warned about"
grep -q "only 0 of 20 frames tracked" "$work/still_stderr" || fail "the failed run did not say why"
python3 - "$work/run_still/report.json" <<'PY' || fail "report.json of the failed run"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["run_failed"] is True and r["tracked_frames"] == 0 and r["ate"] is None
assert any(w.startswith("fx = 12572") for w in r["warnings"]) and "exit code 3" in r["warnings"][-1], r["warnings"]
PY
# Compared as numbers: each side's text read as a double.
rows=$(awk 'NR == FNR { t[n++] = $1; next }
            FNR > 1 && $1 + 0 == t[FNR - 2] + 0 { same++ }
            END { print same + 0 }' "$still/rgb.txt" FS=, "$work/run_still/frames.csv")
[ "$rows" -eq 20 ] || fail "only $rows of 20 frames.csv timestamps read back as rgb.txt's (1403715273.262142 ...)"
# The map the first run saved, localised in by the next: every frame tracked against it, nothing added, the
# file unchanged; and the report says so.
grep -q "map saved to $work/world.map" "$work/stdout" || fail "the map was not said to be saved"
[ ! -e "$work/world.map.partial" ] || fail "a world.map.partial was left"
before=$(cksum < "$work/world.map")
"$bin/endoscope-slam" --dataset "tum:$work/data" --segmenter gt --rejector mask --deterministic --quiet \
  --load-map "$work/world.map" --localize --out "$work/run_localised" > /dev/null
[ "$(cksum < "$work/world.map")" = "$before" ] || fail "localisation changed the map file"
python3 - "$work/run/report.json" "$work/run_localised/report.json" <<'PY' || fail "report.json of the localised run"
import json, sys
made, localised = (json.load(open(p)) for p in sys.argv[1:])
m = localised["loaded_map"]
assert made["saved_map"] and localised["saved_map"] is None, (made["saved_map"], localised["saved_map"])
assert m["use"] == "localisation" and m["keyframes"] == made["keyframes"] == localised["keyframes"], (m, made["keyframes"])
assert m["first_localised_frame"] == 0 and m["localised_frames"] == localised["frames"] == 60, m
PY
# Carried to a place it never saw (another world's frames, on the same clock), the camera cannot relocalise:
# with Tracker.newMapAfterLostSeconds 0.5 the first map is set aside and a second one started, each map's
# trajectory written and counted in report.json.
"$bin/maskslam-synth" --world endoscope --frames 60 --width 320 --height 240 --seed 6 --static --out "$work/other" > /dev/null
carried="$work/carried"
mkdir -p "$carried"
ln -s "$work/data" "$carried/first"
ln -s "$work/other" "$carried/second"
awk '/^#/ { next } FNR == NR { print $1, "first/" $2; last = $1; next } { printf "%.6f second/%s\n", last + 0.033333 + $1, $2 }' \
  "$work/data/rgb.txt" "$work/other/rgb.txt" > "$carried/rgb.txt"
{ cat "$work/data/camera.yaml"; echo "Tracker.newMapAfterLostSeconds: 0.5"; } > "$carried/camera.yaml"
"$bin/endoscope-slam" --dataset "tum:$carried" --segmenter none --rejector none --deterministic --quiet \
  --out "$work/run_carried" > /dev/null 2> "$work/carried_stderr"
for file in trajectory_map0.txt trajectory_map1.txt keyframes_map0.txt keyframes_map1.txt; do
  [ -s "$work/run_carried/$file" ] || fail "no $file after a map was set aside"
done
grep -q "relocalisation failed for good 1 time(s): 2 maps" "$work/carried_stderr" || fail "the second map was not warned about"
python3 - "$work/run_carried/report.json" "$work/run_carried" <<'PY' || fail "report.json's maps"
import json, sys
r = json.load(open(sys.argv[1]))
maps = r["maps"]
assert len(maps) == 2 and maps[0]["tracked_frames"] >= 40 and maps[1]["tracked_frames"] >= 30, maps
assert maps[0]["last_timestamp"] < maps[1]["first_timestamp"], maps
lines = [sum(1 for l in open(f"{sys.argv[2]}/trajectory_map{k}.txt") if not l.startswith("#")) for k in (0, 1)]
assert lines == [m["tracked_frames"] for m in maps], (lines, maps)
main = max(range(2), key=lambda k: (maps[k]["tracked_frames"], k))
assert r["main_map"] == main, (r["main_map"], maps)
PY
# A later run in the same folder removes those per-map files with the rest of the earlier run's outputs.
"$bin/endoscope-slam" --dataset "tum:$work/data" --deterministic --quiet --max-frames 5 --out "$work/run_carried" \
  > /dev/null 2>&1 || true
[ ! -e "$work/run_carried/trajectory_map0.txt" ] || fail "an earlier run's trajectory_map0.txt was left"
echo "slam_program: $tracked of 60 frames tracked, $keyframes keyframes marked, outputs complete, a saved map localised in, a lost map set aside"
