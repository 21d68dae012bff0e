# Sourced by the table scripts. render_world DIR WORLD KIND FRAMES SEED [more maskslam-synth arguments]
# renders WORLD (KIND static, or dynamic with moving objects on 30 % of the image) into DIR unless DIR
# already holds a complete render with the same arguments (DIR/render.args). Needs $bin, the build's bin/.
render_world() {
  local dir=$1 world=$2 kind=$3 frames=$4 seed=$5
  shift 5
  local stamp="$world $kind $frames $seed $*"
  if [ ! -f "$dir/groundtruth.txt" ] || [ "$(cat "$dir/render.args" 2>/dev/null)" != "$stamp" ]; then
    rm -rf "$dir"
    local kind_args=(--dynamic-fraction 0.3)
    [ "$kind" = static ] && kind_args=(--static)
    "$bin/maskslam-synth" --world "$world" --frames "$frames" --seed "$seed" "$@" "${kind_args[@]}" --out "$dir" >/dev/null
    echo "$stamp" >"$dir/render.args"
  fi
}
