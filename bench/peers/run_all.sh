#!/usr/bin/env bash
# Every peer run of this folder: the inputs, the peers' own benchmarks, and both side by sides with tristar.
#   bash bench/peers/run_all.sh
# $PEERS_PYTHON (default python3) must have requirements.txt installed; $PEERS_DATA (default target/peers) gets
# the inputs and the peers' outputs. CGAL (apt-get install libcgal-dev) and g++ are needed only for the
# segmentation peer; without them it is skipped. results/ gets what `cargo xtask results` renders.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
PY="${PEERS_PYTHON:-python3}"
export PEERS_PYTHON="$PY"
export PEERS_DATA="${PEERS_DATA:-$ROOT/target/peers}"
"$PY" -c "import open3d" 2>/dev/null || { echo "open3d does not import: pip install -r requirements.txt; apt-get install libusb-1.0-0" >&2; exit 1; }
mkdir -p "$PEERS_DATA"
cd "$HERE"
"$PY" make_clouds.py "$PEERS_DATA" > "$PEERS_DATA/make_clouds.out"
"$PY" make_sdf_meshes.py "$PEERS_DATA" > "$PEERS_DATA/make_sdf_meshes.out"
"$PY" bench_kin.py --data "$PEERS_DATA" > "$PEERS_DATA/bench_kin.out"
"$PY" bench_icp.py --data "$PEERS_DATA" > "$PEERS_DATA/bench_icp.out"
cp "$PEERS_DATA/results_icp.json" results/results_icp.json
"$PY" bench_alignment.py --data "$PEERS_DATA" > "$PEERS_DATA/bench_alignment.out"
"$PY" side_by_side.py
if [ -d /usr/include/CGAL ]; then
  g++ -O3 -DNDEBUG -std=c++17 cgal_sdf.cpp -o "$PEERS_DATA/cgal_sdf" -lgmp -lmpfr
  for m in hammer.obj hammer_5k.off hammer_20k.off; do "$PEERS_DATA/cgal_sdf" "$PEERS_DATA/$m" 3; done > "$PEERS_DATA/cgal_sdf.out"
  "$PY" cgal_side_by_side.py
else
  echo "CGAL headers not found: segmentation peer skipped (apt-get install libcgal-dev)" >&2
fi
echo "peers' outputs: $PEERS_DATA; rendered by \`cargo xtask results\`: $HERE/results" >&2
