#!/usr/bin/env bash
# Reference poses for tests/data/real/visp-mbt-cube, from ViSP's model-based edge tracker on the full-size
# frames of the same Debian package (visp-images-data). Not motion capture: see REFERENCE.md, which this writes
# beside the poses. A maintainer tool: needs libvisp-dev installed (apt-get install libvisp-dev); the tests and
# scripts/real_table read the committed file.
#   tools/visp_reference.sh [OUT_DIR]    (default tests/data/real/visp-mbt-cube)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-tests/data/real/visp-mbt-cube}
max_deg=15  # the tracker's projection error rises from 8-14 degrees to 15-20 once the model slips (REFERENCE.md)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && apt-get download visp-images-data >/dev/null 2>&1)
dpkg -x "$work"/visp-images-data_*.deb "$work/x"
mbt="$work/x/usr/share/visp-images-data/ViSP-images/mbt"
g++ -O2 -std=c++17 tools/visp_reference.cpp -o "$work/visp_reference" $(pkg-config --cflags --libs visp)
frames=$(ls "$out/images" | wc -l)
fps=$(awk '/^Camera.fps:/ {print $2}' "$out/camera.yaml")
# ViSP prints its XML parsing to stdout: keep the pose lines only.
"$work/visp_reference" "$mbt" "$frames" "$fps" "$max_deg" 2>"$work/errors.txt" | grep -E '^[0-9]' >"$out/reference_poses.txt"
kept=$(wc -l <"$out/reference_poses.txt")
echo "visp-mbt-cube: reference poses for $kept of $frames frames"
