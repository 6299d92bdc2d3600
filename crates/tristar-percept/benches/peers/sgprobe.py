import os, sys, time
os.environ.setdefault("OMP_NUM_THREADS", "1"); os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import numpy as np, small_gicp
sys.path.insert(0, "/work/shared/peers")
from make_clouds import read_ply_points
I4 = np.eye(4)
def t(fn, reps=3):
    best = 1e9; out = None
    for _ in range(reps + 1):
        t0 = time.process_time(); out = fn(); best = min(best, time.process_time() - t0)
    return best * 1e3, out
for n in [int(x) for x in sys.argv[1:]]:
    sp, _ = read_ply_points(f"/tmp/peersdata/source_{n}.ply"); tp, _ = read_ply_points(f"/tmp/peersdata/target_{n}.ply")
    tn, _ = t(lambda: small_gicp.estimate_normals_covariances(small_gicp.PointCloud(tp), num_neighbors=20, num_threads=1))
    tb, tree = t(lambda: small_gicp.KdTree(sp, num_threads=1))
    tq, _ = t(lambda: tree.batch_nearest_neighbor_search(tp, num_threads=1))
    s = small_gicp.PointCloud(sp); g = small_gicp.PointCloud(tp)
    small_gicp.estimate_normals_covariances(s, num_neighbors=20, num_threads=1); small_gicp.estimate_normals_covariances(g, num_neighbors=20, num_threads=1)
    res = {}
    for rt in ("PLANE_ICP", "GICP", "ICP"):
        ms, r = t(lambda: small_gicp.align(g, s, small_gicp.KdTree(g, num_threads=1), init_T_target_source=I4, registration_type=rt, max_correspondence_distance=0.05, num_threads=1, max_iterations=30))
        res[rt] = (ms, r.iterations + 1)
    print(f"SG n={n} normals {tn:.1f} | build {tb:.2f} + nn {tq:.1f} = {tb+tq:.1f} | " + " | ".join(f"{k} {v[0]:.1f} ms it {v[1]}" for k, v in res.items()), flush=True)
