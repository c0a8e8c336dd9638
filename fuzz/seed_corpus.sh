#!/usr/bin/env bash
# Seeds each target's corpus with the shipped files (fuzz/corpus/<target>/).
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p corpus/{world,model,coil,vehicle,set_value}
cp ../worlds/*.toml corpus/world/
for m in ../models/*.urdf; do
  { cat "$m"; echo "#--- sidecar ---"; cat "${m%.urdf}.toml"; } > "corpus/model/$(basename "$m" .urdf)"
done
cp ../models/coils/*.toml corpus/coil/
cp ../models/vehicles/*.toml corpus/vehicle/
printf 'vehicle.quad.control.position_pole_rad_s=3\n' > corpus/set_value/pole
printf 'vehicle.quad.count=3\nvehicle.quad.grid={spacing_m=[30.0,30.0],columns=3}\n' > corpus/set_value/grid
printf 'dt_s=0.002\nseed=7\n' > corpus/set_value/top
printf 'coil.coupling_rate_hz=50\n' > corpus/set_value/coil
