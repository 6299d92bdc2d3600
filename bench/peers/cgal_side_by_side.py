#!/usr/bin/env python3
"""The side by side against CGAL 5.5's SDF segmentation: `cgal_sdf MESH 1` (cgal_sdf.cpp, built into $PEERS_DATA as
README.md says) and `cargo xtask seg-probe MESH --threads 1` and `--threads 2`, back to back, on the refined
hammers of make_sdf_meshes.py, two repetitions per mesh, with the load average before each.

Writes bench/peers/results/cgal_side_by_side.json, which `cargo xtask results` renders into docs/results.md:
wall times of CGAL's own timers (single thread, its only mode) and of tristar's.

Run from anywhere:  python3 bench/peers/cgal_side_by_side.py [hammer_5k hammer_20k]
The probe is built in release first, unless $SEGPROBE names a prebuilt xtask binary.
"""
import json
import os
import re
import subprocess
import sys
import time

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from side_by_side import load, machine, write_result, xtask  # noqa: E402
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
DATA = os.environ.get("PEERS_DATA", os.path.join(ROOT, "target", "peers"))
OUT = os.path.join(HERE, "results", "cgal_side_by_side.json")
REPETITIONS = 2
THREADS = (1, 2)


def cgal(mesh):
    out = subprocess.run([os.path.join(DATA, "cgal_sdf"), mesh, "1"], check=True, capture_output=True, text=True)
    d = json.loads(next(l for l in out.stdout.splitlines() if l.startswith("{")))
    return {"sdf_ms": d["sdf_ms"], "sweep_ms": d["sweep_ms"], "faces": d["faces"], "cgal": d["cgal"]}


def tristar(probe, mesh, threads):
    out = subprocess.run([probe, "seg-probe", mesh, "--threads", str(threads)], check=True, capture_output=True,
                         text=True).stdout
    m = re.search(r"SDF (\d+) ms wall / (\d+) ms CPU; sweep \(SDF excluded\) (\d+) ms wall / (\d+) ms CPU", out)
    return {"threads": threads, "sdf_ms": float(m.group(1)), "sdf_cpu_ms": float(m.group(2)),
            "sweep_ms": float(m.group(3)), "sweep_cpu_ms": float(m.group(4))}


def main():
    meshes = sys.argv[1:] or ["hammer_5k", "hammer_20k"]
    probe = os.environ.get("SEGPROBE") or xtask(native=False)
    runs = []
    for name in meshes:
        for rep in range(1, REPETITIONS + 1):
            when, l0 = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), load()
            # CGAL reads the OFF file, tristar its OBJ twin (same vertices and faces, make_sdf_meshes.py).
            c = cgal(os.path.join(DATA, name + ".off"))
            ours = [tristar(probe, os.path.join(DATA, name + ".obj"), t) for t in THREADS]
            runs.append({"mesh": name, "repetition": rep, "start": when, "load_before": l0, "cgal": c, "tristar": ours})
            print(f"# {name} rep {rep}: CGAL SDF {c['sdf_ms']:.0f} ms, sweep {c['sweep_ms']:.0f} ms; tristar "
                  + ", ".join(f"{o['threads']} thread(s) {o['sdf_ms']:.0f} / {o['sweep_ms']:.0f} ms" for o in ours),
                  file=sys.stderr, flush=True)
    result = {"what": "wall time of the SDF (face graph included) and of the sweep of 49 segmentations (SDF excluded)",
              "machine": machine(), "runs": runs}
    write_result(OUT, result)


if __name__ == "__main__":
    main()
