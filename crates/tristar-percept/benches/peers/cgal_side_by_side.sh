#!/bin/bash
# Side by side: CGAL's cgal_sdf (../shared/peers, built as its README says, in $PEERS_DATA) and tristar's
# segprobe (cargo build --release -p tristar-percept --example segprobe) on the peers' meshes, back to back.
# Run from the repository root.
PEERS_DATA=${PEERS_DATA:-/tmp/peersdata}
for m in hammer_5k hammer_20k; do
  for rep in 1 2; do
    echo "== $m rep $rep $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
    /usr/bin/time -f "cgal process: %e s wall, %U s user" $PEERS_DATA/cgal_sdf $PEERS_DATA/$m.obj 1 2>&1 | python3 -c "import json,sys
for l in sys.stdin:
    l=l.strip()
    if l.startswith('{'):
        d=json.loads(l); print('cgal: sdf %.0f ms wall, sweep %.0f ms wall' % (d['sdf_ms'], d['sweep_ms']))
    else: print(l)"
    for t in 1 2; do ./target/release/examples/segprobe $PEERS_DATA/$m.obj --threads $t | sed -n 1p | sed "s/^/tristar $t thread(s): /"; done
  done
done
echo "== done $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
