#!/bin/sh
# Bad input to the SLAM programs, one case a row: what is given, the exit code, the message, and whether the
# outputs exist and report.json parses (and says what happened). No case may abort, hang or exit 0 silently.
#   bad_inputs.sh BIN_DIR WORK_DIR
set -eu
bin=$1
work=$2
fail() { echo "bad_inputs: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
"$bin/maskslam-synth" --world endoscope --frames 120 --width 320 --height 240 --seed 3 --out "$work/data" > /dev/null

# A copy of the dataset whose 40th image is cut off after 300 bytes.
cp -r "$work/data" "$work/truncated"
image=$(awk '!/^#/ { print $2 }' "$work/truncated/rgb.txt" | sed -n 40p)
head -c 300 "$work/data/$image" > "$work/truncated/$image"
# One whose every image is unreadable.
cp -r "$work/data" "$work/unreadable"
for f in "$work/unreadable"/rgb/*.png; do : > "$f"; done
# Settings files with an absurd pyramid and feature budget.
sed 's/^ORBextractor.nLevels: .*/ORBextractor.nLevels: 1000000000/' "$work/data/camera.yaml" > "$work/levels.yaml"
grep -q '^ORBextractor.nLevels: 1000000000' "$work/levels.yaml" || echo "ORBextractor.nLevels: 1000000000" >> "$work/levels.yaml"
sed 's/^ORBextractor.nFeatures: .*/ORBextractor.nFeatures: 1000000000/' "$work/data/camera.yaml" > "$work/features.yaml"
# A dataset folder whose name JSON must escape.
odd="$work/odd \"quoted\" back\\slash"
cp -r "$work/data" "$odd"
touch "$work/a_file"

cases=0
# case NAME EXPECTED_CODE MESSAGE OUTPUTS(none|report) -- COMMAND...
case_() {
  name=$1 expected=$2 message=$3 outputs=$4
  shift 5
  cases=$((cases + 1))
  out="$work/out_$name"
  set +e
  "$@" --out "$out" > "$work/$name.stdout" 2> "$work/$name.stderr"
  code=$?
  set -e
  [ "$code" -eq "$expected" ] || fail "$name: exit code $code, expected $expected ($(tail -1 "$work/$name.stderr"))"
  [ -z "$message" ] || grep -qF -- "$message" "$work/$name.stderr" || fail "$name: stderr lacks '$message': $(cat "$work/$name.stderr")"
  if [ "$outputs" = report ]; then
    python3 -c "import json, sys; json.load(open(sys.argv[1]))" "$out/report.json" || fail "$name: report.json does not parse"
  elif [ -e "$out/report.json" ]; then
    fail "$name: a report.json for a run that never started"
  fi
}

slam="$bin/endoscope-slam"
case_ unknown_flag 2 "unknown argument --frobnicate" none -- "$slam" --dataset "tum:$work/data" --frobnicate
case_ unknown_preset 2 "unknown preset lunar" none -- "$bin/maskslam-slam" --dataset "tum:$work/data" --preset lunar
case_ unknown_segmenter 2 "unknown segmenter segformer (expected none, gt," none -- "$slam" --dataset "tum:$work/data" --segmenter segformer
case_ huge_dilation 1 "dilation_radius must be in 0..64, got 1000" none -- "$slam" --dataset "tum:$work/data" --mask-dilation 1000
case_ overflowing_dilation 2 "--mask-dilation takes a count, got 99999999999" none -- "$slam" --dataset "tum:$work/data" --mask-dilation 99999999999
case_ missing_model 1 "/no/such/net.onnx" none -- "$slam" --dataset "tum:$work/data" --segmenter ternausnet --model /no/such/net.onnx
case_ model_for_rules 2 "--model needs --segmenter ternausnet, icnet or fcn8s" none -- "$slam" --dataset "tum:$work/data" --model x.onnx
case_ size_for_rules 2 "--segmentation-size needs --segmenter ternausnet, icnet or fcn8s" none -- "$slam" --dataset "tum:$work/data" --segmentation-size 640x512
case_ size_malformed 2 "--segmentation-size: '640x' is not WIDTHxHEIGHT with each side 16..4096" none -- "$slam" --dataset "tum:$work/data" --segmenter fcn8s --segmentation-size 640x
case_ size_huge 2 "--segmentation-size: '99999x512' is not WIDTHxHEIGHT" none -- "$slam" --dataset "tum:$work/data" --segmenter fcn8s --segmentation-size 99999x512
case_ size_network_cannot 1 "driving_icnet_small.onnx" none -- "$slam" --dataset "tum:$work/data" --segmenter icnet --segmentation-size 640x480
case_ no_dataset_folder 1 "no such dataset folder" none -- "$slam" --dataset tum:/nonexistent/dataset
case_ levels 1 "ORBextractor.nLevels must be in 1..32" none -- "$slam" --dataset "tum:$work/data" --settings "$work/levels.yaml"
case_ features 1 "ORBextractor.nFeatures must be in 1..100000" none -- "$slam" --dataset "tum:$work/data" --settings "$work/features.yaml"
case_ all_unreadable 1 "the dataset has no frames it can read" none -- "$slam" --dataset "tum:$work/unreadable" --max-frames 5
# Map files: --localize alone, a file that is no map, and a --save-map with nowhere to go (before the run).
printf 'not a map, just a file of some length that passes the header size' > "$work/text.map"
case_ localize_alone 2 "--localize needs --load-map FILE" none -- "$slam" --dataset "tum:$work/data" --localize
case_ not_a_map 1 "not a maskslam map file (bad magic)" none -- "$slam" --dataset "tum:$work/data" --load-map "$work/text.map"
case_ no_map_file 1 "cannot open the map file" none -- "$slam" --dataset "tum:$work/data" --load-map "$work/none.map"
case_ save_map_nowhere 1 "--save-map: no folder to write the map in" none -- "$slam" --dataset "tum:$work/data" --save-map /nonexistent/x.map
case_ segment_every_zero 1 "segment_every must be in 1..1000, got 0" none -- "$slam" --dataset "tum:$work/data" --segment-every 0
case_ mask_carry_unknown 2 "--mask-carry is flow or hold, got warp" none -- "$slam" --dataset "tum:$work/data" --mask-carry warp
case_ mask_age_negative 2 "--max-mask-age takes seconds, finite and >= 0, got -1" none -- "$slam" --dataset "tum:$work/data" --max-mask-age -1
case_ mask_age_nan 2 "--max-mask-age takes seconds" none -- "$slam" --dataset "tum:$work/data" --max-mask-age nan
case_ fallback_network 2 "--fallback-segmenter takes a weight-free segmenter, got fcn8s" none -- "$slam" --dataset "tum:$work/data" --fallback-segmenter fcn8s
case_ fallback_unknown 2 "unknown segmenter paint" none -- "$slam" --dataset "tum:$work/data" --fallback-segmenter paint
# The other programs keep the same codes.
synth="$bin/maskslam-synth"
case_ synth_unknown 2 "unknown option --colour" none -- "$synth" --world endoscope --frames 3 --seed 1 --colour red
case_ synth_fps 1 "fps" none -- "$synth" --world endoscope --frames 3 --seed 1 --fps 1e7
case_ synth_frames 1 "frames" none -- "$synth" --world endoscope --frames 2147483647 --seed 1
case_ synth_not_integer 2 "--frames: '1e300' is not an integer in the int range" none -- "$synth" --world endoscope --frames 1e300 --seed 1
case_ synth_look 2 "--look: 'dreamy' is neither clean nor real" none -- "$synth" --world endoscope --frames 3 --seed 1 --look dreamy
case_ synth_jpeg 1 "jpeg_quality = 101" none -- "$synth" --world endoscope --frames 3 --seed 1 --look real --jpeg 101
case_ synth_gain 2 "--gain: 'lots' is not a number" none -- "$synth" --world driving --frames 3 --seed 1 --gain lots
case_ synth_defocus 1 "defocus_radius = -2" none -- "$synth" --world driving --frames 3 --seed 1 --defocus -2
case_ synth_distortion 2 "--distortion: '0.1,0' is not K1,K2,P1,P2[,K3]" none -- "$synth" --world underwater --frames 3 --seed 1 --distortion 0.1,0
case_ synth_folding_lens 1 "does not map pixel" none -- "$synth" --world endoscope --frames 3 --seed 1 --distortion -0.9,0,0,0
case_ synth_image_circle 2 "--image-circle: 'wide' is not a number" none -- "$synth" --world endoscope --frames 3 --seed 1 --image-circle wide
case_ synth_marine_snow 1 "marine_snow = 30000" none -- "$synth" --world underwater --frames 3 --seed 1 --look real --marine-snow 30000
case_ vocab_unknown 2 "unknown option --words" none -- "$bin/maskslam-vocab" --words 10
case_ label_unknown 2 "unknown option --colour" none -- "$bin/maskslam-label" --method endoscope --colour red x.png
# --out naming a file, or a place that cannot be created, is refused before the first frame.
set +e
"$slam" --dataset "tum:$work/data" --out "$work/a_file" > /dev/null 2> "$work/out_file.stderr"; code=$?
set -e
cases=$((cases + 1))
[ "$code" -eq 1 ] && grep -q "the output directory names a file" "$work/out_file.stderr" || fail "--out naming a file: $code"
set +e
"$slam" --dataset "tum:$work/data" --out /proc/maskslam/out > /dev/null 2> "$work/out_proc.stderr"; code=$?
set -e
cases=$((cases + 1))
[ "$code" -eq 1 ] && grep -q "cannot create the output directory" "$work/out_proc.stderr" || fail "--out under /proc: $code"

# A truncated image mid-run is skipped and reported; with --strict it ends the run, whose outputs hold what
# was tracked before it.
case_ truncated 0 "frame 39 skipped" report -- "$slam" --dataset "tum:$work/truncated" --segmenter gt --deterministic --quiet
python3 - "$work/out_truncated/report.json" <<'PY' || fail "truncated: report.json"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["frames"] == 119 and len(r["skipped_frames"]) == 1 and r["skipped_frames"][0]["input_frame"] == 39, r["skipped_frames"]
assert "cannot read image" in r["skipped_frames"][0]["error"] and r["finished"] is True and r["error"] is None
PY
case_ truncated_strict 1 "cannot read image (the outputs hold what was tracked before)" report -- \
  "$slam" --dataset "tum:$work/truncated" --segmenter gt --deterministic --quiet --strict
python3 - "$work/out_truncated_strict/report.json" "$work/out_truncated_strict/trajectory.txt" <<'PY' || fail "strict: outputs"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["frames"] == 39 and "cannot read image" in r["error"] and r["finished"] is True, (r["frames"], r["error"])
poses = [l for l in open(sys.argv[2]) if not l.startswith("#")]
assert len(poses) >= r["tracked_frames"] > 20, (len(poses), r["tracked_frames"])
PY
# JSON escapes a dataset path with a quote and a backslash.
case_ odd_path 0 "" report -- "$slam" --dataset "tum:$odd" --segmenter gt --deterministic --quiet --max-frames 10
python3 - "$work/out_odd_path/report.json" "$odd" <<'PY' || fail "odd path: report.json"
import json, sys
assert json.load(open(sys.argv[1]))["dataset"] == "tum:" + sys.argv[2]
PY
# A path whose bytes are not UTF-8 still gives a report.json that strict parsers read (U+FFFD in their place).
latin1=$(printf '%s/caf\351' "$work")
cp -r "$work/data" "$latin1"
case_ latin1_path 0 "" report -- "$slam" --dataset "tum:$latin1" --segmenter gt --deterministic --quiet --max-frames 10
python3 - "$work/out_latin1_path/report.json" <<'PY' || fail "latin-1 path: report.json"
import json, sys
dataset = json.loads(open(sys.argv[1], "rb").read().decode("utf-8", errors="strict"))["dataset"]
assert dataset.endswith("caf\ufffd"), dataset
PY

# SIGTERM mid-run: tracking stops, everything is written, exit code 128 + 15.
cases=$((cases + 1))
"$slam" --dataset "tum:$work/data" --segmenter gt --quiet --out "$work/out_term" > /dev/null 2> "$work/term.stderr" &
pid=$!
rows=0
while [ "$rows" -lt 20 ] && kill -0 "$pid" 2> /dev/null; do
  sleep 0.05
  rows=$(wc -l < "$work/out_term/frames.csv" 2> /dev/null || echo 0)
done
kill -TERM "$pid" 2> /dev/null || true
set +e
wait "$pid"
code=$?
set -e
if [ "$rows" -ge 20 ]; then
  [ "$code" -eq 143 ] || fail "SIGTERM: exit code $code, expected 143"
  grep -q "stopped by signal 15" "$work/term.stderr" || fail "SIGTERM: no warning"
  python3 - "$work/out_term" <<'PY' || fail "SIGTERM: outputs"
import json, sys
out = sys.argv[1]
r = json.load(open(out + "/report.json"))
assert r["stopped_by_signal"] == 15 and r["finished"] is True and 0 < r["frames"] < 120, r
rows = open(out + "/frames.csv").read().splitlines()
assert len(rows) == r["frames"] + 1, (len(rows), r["frames"])
header = open(out + "/map.ply").read().split("end_header")[0]
assert "element vertex %d" % r["map_points"] in header
PY
fi
leftovers=$(find "$work" -name '*.partial*' | wc -l)
[ "$leftovers" -eq 0 ] || fail "$leftovers temporary files left behind"
echo "bad_inputs: $cases cases, each refused or reported as documented"
