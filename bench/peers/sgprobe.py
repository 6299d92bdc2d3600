# CPU-time probe of small_gicp, the peer side of `cargo xtask icp-probe` (same calls as bench_icp.py).
# Run: python bench/peers/sgprobe.py 5000 50000 200000   (inputs in $PEERS_DATA, default target/peers, from make_clouds.py)
# Timing: time.process_time() (this process, single-threaded: OMP_NUM_THREADS=1 and num_threads=1). Each figure is
# the mean over as many calls as fill at least BATCH_S of CPU time, best of BATCHES batches, after one warm-up
# call: the same rule as the icp-probe.
import os, sys, time
os.environ.setdefault("OMP_NUM_THREADS", "1"); os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import numpy as np, small_gicp
sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.environ.get("PEERS_DATA", os.path.join(HERE, "..", "..", "target", "peers"))
sys.path.insert(0, HERE)
from make_clouds import read_ply_points
I4 = np.eye(4)
import json
_gt = np.array(json.load(open(os.path.join(DATA, "ground_truth.json")))["T_target_source"])
def pose_err(T):
    d = np.linalg.inv(T) @ _gt
    c = np.clip((np.trace(d[:3, :3]) - 1) / 2, -1, 1)
    return np.degrees(np.arccos(c)), np.linalg.norm(T[:3, 3] - _gt[:3, 3]) * 1e3
BATCH_S, BATCHES = 0.3, 3
def t(fn):
    out = fn(); best = 1e9
    for _ in range(BATCHES):
        t0 = time.process_time(); reps = 0
        while reps < 1 or time.process_time() - t0 < BATCH_S:
            out = fn(); reps += 1
        best = min(best, (time.process_time() - t0) / reps)
    return best * 1e3, out
for n in [int(x) for x in sys.argv[1:]]:
    sp, _ = read_ply_points(os.path.join(DATA, f"source_{n}.ply")); tp, _ = read_ply_points(os.path.join(DATA, f"target_{n}.ply"))
    tn, _ = t(lambda: small_gicp.estimate_normals_covariances(small_gicp.PointCloud(tp), num_neighbors=20, num_threads=1))
    tb, tree = t(lambda: small_gicp.KdTree(sp, num_threads=1))
    tq, _ = t(lambda: tree.batch_nearest_neighbor_search(tp, num_threads=1))
    tbq, _ = t(lambda: small_gicp.KdTree(sp, num_threads=1).batch_nearest_neighbor_search(tp, num_threads=1))
    s = small_gicp.PointCloud(sp); g = small_gicp.PointCloud(tp)
    small_gicp.estimate_normals_covariances(s, num_neighbors=20, num_threads=1); small_gicp.estimate_normals_covariances(g, num_neighbors=20, num_threads=1)
    res = {}
    for rt in ("PLANE_ICP", "GICP", "ICP"):
        ms, r = t(lambda: small_gicp.align(g, s, small_gicp.KdTree(g, num_threads=1), init_T_target_source=I4, registration_type=rt, max_correspondence_distance=0.05, num_threads=1, max_iterations=30))
        res[rt] = (ms, r.iterations + 1, *pose_err(r.T_target_source))
    print(f"SG n={n} normals {tn:.2f} | build {tb:.2f} + nn {tq:.2f} = {tb+tq:.2f}, together {tbq:.2f} | " + " | ".join(f"{k} {v[0]:.2f} ms it {v[1]} rot {v[2]:.3f} trans {v[3]:.2f}" for k, v in res.items()), flush=True)
