#!/usr/bin/env bash
# Re-makes the pictures of the README and the guide (docs/*.png) from the shipped worlds.
#
#   docs/make-figures.sh [path/to/dronecoil]      (default: target/release/dronecoil)
#
# The figures `dronecoil plot` draws (fig7-states.png, fleet-tracks.png) need nothing else. The
# Rerun viewer's pictures (patrol-viewer.png, hover-pad-3d.png, fleet-viewer.png) need the stock
# viewer 0.36.3 (`pip install rerun-sdk==0.36.3`: `rerun` on PATH) and Xvfb with a Vulkan driver
# (Debian: xvfb mesa-vulkan-drivers); without them they are left as they are, and the script says
# so. The viewer's shots are of its whole window (1600 × 1000 logical pixels, 3200 × 2000 on
# its default 2× scale) as each recording opens; the guide's hover-pad and fleet pictures are
# crops of the 3D view made from such shots. Every run is deterministic: any machine draws the
# same plots. Runs go to runs/figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/dronecoil}
[[ -x $bin ]] || { echo "make-figures: $bin is not an executable (cargo build --release)" >&2; exit 2; }
runs=runs/figures
mkdir -p "$runs"

# Plots: paper 000's Fig. 7, and the six-quadrotor fleet's tracks with its pads. The run
# folders' names are what the figures' titles say (`run bench`, `run fleet`).
"$bin" run worlds/bench_hover_pitch.toml --out "$runs/bench" > /dev/null
"$bin" plot "$runs/bench" --out "$runs/bench-figures" > /dev/null
cp "$runs/bench-figures/bench/states.png" docs/fig7-states.png
"$bin" run worlds/fleet_patrol.toml --threads 2 --quiet --out "$runs/fleet" > /dev/null
"$bin" plot "$runs/fleet" --out "$runs/fleet-figures" > /dev/null
cp "$runs/fleet-figures/fleet_tracks.png" docs/fleet-tracks.png
echo "made docs/fig7-states.png docs/fleet-tracks.png"

# The viewer's pictures, rendered headless at 1600 × 1000.
if ! command -v rerun > /dev/null || ! command -v Xvfb > /dev/null; then
  echo "make-figures: no \`rerun\` (0.36.3) or Xvfb on PATH: the viewer's pictures are left as they are" >&2
  exit 0
fi
shot() { # RECORDING OUT
  local disp=:$((90 + RANDOM % 9)) xpid
  Xvfb "$disp" -screen 0 1600x1000x24 > /dev/null 2>&1 &
  xpid=$!
  sleep 1
  rm -f "$2"
  # The viewer 0.36.3 exits non-zero after saving its screenshot: the file is what counts.
  DISPLAY=$disp XDG_RUNTIME_DIR=$(mktemp -d) timeout 60 rerun "$1" --renderer vulkan \
    --window-size 1600x1000 --bind 127.0.0.1 --port 0 --screenshot-to "$2" > "$runs/viewer.log" 2>&1 || true
  kill "$xpid" 2> /dev/null || true
  [[ -s $2 ]] || { echo "make-figures: no screenshot for $1; see $runs/viewer.log" >&2; exit 1; }
}
"$bin" run worlds/quad_patrol.toml --out "$runs/patrol" --record "$runs/patrol.rrd" > /dev/null
shot "$runs/patrol.rrd" docs/patrol-viewer.png
"$bin" run worlds/quad_hover_pad.toml --out "$runs/hover_pad" --record "$runs/hover_pad.rrd" > /dev/null
shot "$runs/hover_pad.rrd" docs/hover-pad-3d.png
"$bin" run worlds/fleet_patrol.toml --duration 60 --threads 2 --quiet --out "$runs/fleet60" \
  --record "$runs/fleet60.rrd" > /dev/null
shot "$runs/fleet60.rrd" docs/fleet-viewer.png
echo "made docs/patrol-viewer.png docs/hover-pad-3d.png docs/fleet-viewer.png"
