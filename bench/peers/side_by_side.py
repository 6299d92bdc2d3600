#!/usr/bin/env python3
"""The side by side against small_gicp: CPU time of tristar (`cargo xtask icp-probe`) and of small_gicp
(sgprobe.py) on the same inputs ($PEERS_DATA, default target/peers, written by make_clouds.py), interleaved
(small_gicp, tristar, small_gicp), with the load average around each run.

Writes bench/peers/results/icp_side_by_side.json (every run's output, and per size and operation both sides'
figures), which `cargo xtask results` renders into docs/results.md: the small_gicp figure is the faster of its two
runs (for the k-d tree its `together` figure, build and search in one call, when faster), the ratio is
tristar / small_gicp, and the accuracy columns are the errors against the ground truth.

Run from anywhere:  python3 bench/peers/side_by_side.py [5000 50000 200000]
The Python that runs sgprobe.py is $PEERS_PYTHON (default: this one); it needs small_gicp (README.md). The probe is
built in release for this machine's CPU (RUSTFLAGS="-C target-cpu=native") into target/native, unless $ICPPROBE
names a prebuilt xtask binary.
"""
import json
import os
import platform
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
OUT = os.path.join(HERE, "results", "icp_side_by_side.json")
# Issue 3's targets: tristar's time at most this share of small_gicp's.
TARGETS = {"plane": 0.7, "eplane": 0.7, "gicp": 0.7, "nn": 0.5, "normals": 0.7, "p2p": None}
# The small_gicp figure each of tristar's operations is compared with.
PEER_OF = {"plane": "eplane", "eplane": "eplane", "gicp": "gicp", "p2p": "p2p", "nn": "nn", "normals": "normals"}


def load():
    return float(open("/proc/loadavg").read().split()[0])


def machine():
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version()}


def xtask(native):
    """Builds xtask in release (for this machine's CPU into target/native when `native`) and returns the binary."""
    env, target = dict(os.environ), os.path.join(ROOT, "target")
    if native:
        # kiddo's AVX-512 leaf scan where there is one (see kdtree.rs), in a target directory of its own so that the
        # workspace's default build keeps its cache.
        target = os.path.join(target, "native")
        env.update(RUSTFLAGS="-C target-cpu=native", CARGO_TARGET_DIR=target)
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "xtask"], cwd=ROOT, check=True, env=env)
    return os.path.join(target, "release", "xtask")


def write_result(path, result):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    print(f"wrote {path}; `cargo xtask results` renders it into docs/results.md", file=sys.stderr)


def run(cmd):
    start, l0 = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), load()
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    end = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    print(f"# {start} - {end} load {l0} -> {load()}: {' '.join(cmd[:2])}", file=sys.stderr, flush=True)
    return {"command": " ".join(cmd), "start": start, "end": end, "load_before": l0, "load_after": load(),
            "output": out.splitlines()}


def figure(ms, iterations=None, rot=None, trans=None):
    f = {"ms": ms}
    if iterations is not None:
        f.update(iterations=iterations, rotation_error_deg=rot, translation_error_mm=trans)
    return f


def parse_sg(lines):
    r = {}
    for line in lines:
        m = re.match(r"SG n=(\d+) normals ([\d.]+) \| build ([\d.]+) \+ nn ([\d.]+) = ([\d.]+), together ([\d.]+) \| (.*)",
                     line)
        if not m:
            continue
        n = int(m.group(1))
        r[(n, "normals")] = figure(float(m.group(2)))
        r[(n, "nn")] = figure(min(float(m.group(5)), float(m.group(6))))
        for part in m.group(7).split(" | "):
            p = re.match(r"(\w+) ([\d.]+) ms it (\d+) rot ([\d.]+) trans ([\d.]+)", part)
            key = {"PLANE_ICP": "eplane", "GICP": "gicp", "ICP": "p2p"}[p.group(1)]
            r[(n, key)] = figure(float(p.group(2)), int(p.group(3)), float(p.group(4)), float(p.group(5)))
    return r


def parse_ours(lines):
    r, n = {}, None
    for line in lines:
        if m := re.match(r"n=(\d+)", line.strip()):
            n = int(m.group(1))
        elif m := re.match(r"\s*normals\+covs k=20 \(target\): ([\d.]+) ms", line):
            r[(n, "normals")] = figure(float(m.group(1)))
        elif m := re.match(r"\s*build\+nn: ([\d.]+) ms", line):
            r[(n, "nn")] = figure(float(m.group(1)))
        elif m := re.match(r"\s*(\w+): ([\d.]+) ms iters (\d+) rot ([\d.]+) deg trans ([\d.]+) mm", line):
            r[(n, m.group(1))] = figure(float(m.group(2)), int(m.group(3)), float(m.group(4)), float(m.group(5)))
    return r


def rows(ours, sg_runs):
    """Per size and operation: tristar's figure, small_gicp's (the faster of its runs), the target."""
    sg = [parse_sg(s) for s in sg_runs]
    out = []
    for (n, op), o in sorted(ours.items()):
        peers = [s[(n, PEER_OF[op])] for s in sg if (n, PEER_OF[op]) in s]
        if not peers:
            continue
        out.append({"n": n, "operation": op, "target_ratio": TARGETS[op], "tristar": o,
                    "small_gicp": min(peers, key=lambda f: f["ms"])})
    return out


def main():
    sizes = sys.argv[1:] or ["5000", "50000", "200000"]
    probe = os.environ.get("ICPPROBE") or xtask(native=True)
    python = os.environ.get("PEERS_PYTHON", sys.executable)
    sg_cmd = [python, os.path.join(HERE, "sgprobe.py"), *sizes]
    version = subprocess.run([python, "-c", "from importlib.metadata import version; print(version('small_gicp'))"],
                             check=True, capture_output=True, text=True).stdout.strip()
    runs = [run(sg_cmd), run([probe, "icp-probe", *sizes]), run(sg_cmd)]
    result = {
        "what": "CPU time of the computing thread, tristar (cargo xtask icp-probe) against small_gicp (sgprobe.py)",
        "machine": machine(),
        "small_gicp": version,
        "tristar_build": "release, RUSTFLAGS=-C target-cpu=native" if not os.environ.get("ICPPROBE") else probe,
        "runs": runs,
        "rows": rows(parse_ours(runs[1]["output"]), [runs[0]["output"], runs[2]["output"]]),
    }
    write_result(OUT, result)


if __name__ == "__main__":
    main()
