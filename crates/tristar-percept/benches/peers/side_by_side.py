#!/usr/bin/env python3
"""The full side-by-side against small_gicp: CPU time of tristar (examples/icpprobe.rs) and of small_gicp
(benches/peers/sgprobe.py) on the same inputs (/tmp/peersdata, from shared/peers/make_clouds.py), interleaved
(small_gicp, tristar, small_gicp), with the load average around each run. Prints the markdown table of the crate
README: the small_gicp figure is the faster of its two runs (for the k-d tree its `together` figure, build and
search in one call), the ratio is tristar / small_gicp, and the accuracy columns are the errors against the
ground truth.

Run from the workspace root:  python3 crates/tristar-percept/benches/peers/side_by_side.py [5000 50000 200000]
(needs /tmp/peersvenv with small_gicp, see shared/peers/README.md; builds the probe in release first, with
RUSTFLAGS="-C target-cpu=native" into target/native).
"""
import os, re, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", "..", ".."))
PY = os.environ.get("PEERS_PYTHON", "/tmp/peersvenv/bin/python")
sizes = sys.argv[1:] or ["5000", "50000", "200000"]
TARGETS = {"plane": 0.7, "eplane": 0.7, "gicp": 0.7, "nn": 0.5, "normals": 0.7, "p2p": None}


def load():
    return open("/proc/loadavg").read().split()[0]


def run(cmd):
    t0 = time.strftime("%H:%M:%S", time.gmtime())
    l0 = load()
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    print(f"# {t0}-{time.strftime('%H:%M:%S', time.gmtime())} UTC load {l0} -> {load()}: {' '.join(cmd[:2])}", flush=True)
    sys.stdout.write("".join("#   " + l + "\n" for l in out.splitlines()))
    return out


def parse_sg(out):
    r = {}
    for line in out.splitlines():
        m = re.match(r"SG n=(\d+) normals ([\d.]+) \| build ([\d.]+) \+ nn ([\d.]+) = ([\d.]+), together ([\d.]+) \| (.*)", line)
        if not m:
            continue
        n = int(m.group(1))
        r[(n, "normals")] = (float(m.group(2)), None, None, None)
        r[(n, "nn")] = (min(float(m.group(5)), float(m.group(6))), None, None, None)
        for part in m.group(7).split(" | "):
            p = re.match(r"(\w+) ([\d.]+) ms it (\d+) rot ([\d.]+) trans ([\d.]+)", part)
            key = {"PLANE_ICP": "eplane", "GICP": "gicp", "ICP": "p2p"}[p.group(1)]
            r[(n, key)] = (float(p.group(2)), int(p.group(3)), float(p.group(4)), float(p.group(5)))
    return r


def parse_ours(out):
    r, n = {}, None
    for line in out.splitlines():
        if m := re.match(r"n=(\d+)", line):
            n = int(m.group(1))
        elif m := re.match(r"\s+normals\+covs k=20 \(target\): ([\d.]+) ms", line):
            r[(n, "normals")] = (float(m.group(1)), None, None, None)
        elif m := re.match(r"\s+build\+nn: ([\d.]+) ms", line):
            r[(n, "nn")] = (float(m.group(1)), None, None, None)
        elif m := re.match(r"\s+(\w+): ([\d.]+) ms iters (\d+) rot ([\d.]+) deg trans ([\d.]+) mm", line):
            r[(n, m.group(1))] = (float(m.group(2)), int(m.group(3)), float(m.group(4)), float(m.group(5)))
    return r


probe = os.environ.get("ICPPROBE")  # a prebuilt probe binary; otherwise it is built here
if not probe:
    # Built for this machine's CPU (kiddo's AVX-512 leaf scan where there is one, see src/kdtree.rs), in a target
    # directory of its own so that the workspace's default build keeps its cache.
    env = dict(os.environ, RUSTFLAGS="-C target-cpu=native", CARGO_TARGET_DIR=os.path.join(ROOT, "target", "native"))
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "tristar-percept", "--example", "icpprobe"], cwd=ROOT, check=True, env=env)
    probe = os.path.join(ROOT, "target", "native", "release", "examples", "icpprobe")
sg_cmd = [PY, os.path.join(HERE, "sgprobe.py"), *sizes]
ours_cmd = [probe, *sizes]
sg1 = parse_sg(run(sg_cmd))
ours = parse_ours(run(ours_cmd))
sg2 = parse_sg(run(sg_cmd))
sg = {k: min(sg1[k], sg2[k], key=lambda v: v[0]) for k in sg1}

names = {"plane": "point-to-plane ICP (projected, `icp_point_to_plane`)",
         "eplane": "point-to-plane ICP (element-wise, `icp_point_to_plane_elementwise` = small_gicp's PLANE_ICP)",
         "gicp": "GICP", "p2p": "point-to-point ICP", "nn": "k-d tree build + 1-NN of every target point",
         "normals": "normals + covariances, k = 20"}
print("\n| N | operation | tristar ms | small_gicp ms | ratio | target | verdict | tristar rot ° / trans mm / iters | small_gicp |")
print("|---|---|---:|---:|---:|---:|---|---|---|")
for n in [int(s) for s in sizes]:
    for op in ["eplane", "plane", "gicp", "p2p", "nn", "normals"]:
        if (n, op) not in ours:
            continue
        o = ours[(n, op)]
        s = sg[(n, "eplane" if op == "plane" else op)]
        ratio = o[0] / s[0]
        tgt = TARGETS[op]
        acc_o = acc_s = ""
        verdict = ""
        if o[1] is not None:
            acc_o = f"{o[2]:.3f} / {o[3]:.2f} / {o[1]}"
            acc_s = f"{s[2]:.3f} / {s[3]:.2f} / {s[1]}"
        if tgt is not None:
            ok = ratio <= tgt
            if o[1] is not None:
                ok = ok and o[2] <= s[2] and o[3] <= s[3]
            verdict = "met" if ok else "**missed**"
        print(f"| {n:,} | {names[op]} | {o[0]:.2f} | {s[0]:.2f} | {ratio:.3f} | {'≤ ' + str(tgt) if tgt else '–'} | {verdict} | {acc_o} | {acc_s} |")
