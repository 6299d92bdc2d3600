//! Scratch: one timed run of each registration on the peer inputs (not part of the API).

use nalgebra::Isometry3;
use tristar_percept::normals::estimate_normals_covariances;
use tristar_percept::registration::{
    IcpParams, evaluate_registration, gicp, icp_point_to_plane, icp_point_to_point, pose_error,
};
use tristar_percept::{KdTree, io};

fn cpu_ms() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
    s.split_whitespace().next().unwrap().parse::<f64>().unwrap() / 1e6
}

#[derive(Clone, Copy)]
struct Instant(f64);
impl Instant {
    fn now() -> Self {
        Instant(cpu_ms())
    }
    fn elapsed(&self) -> std::time::Duration {
        std::time::Duration::from_secs_f64((cpu_ms() - self.0) / 1e3)
    }
}
impl std::ops::Sub for Instant {
    type Output = std::time::Duration;
    fn sub(self, o: Instant) -> std::time::Duration {
        std::time::Duration::from_secs_f64((self.0 - o.0) / 1e3)
    }
}

fn main() {
    // CPU time of this thread, which is the pool's only worker: insensitive to other processes' load.
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build_global();
    for n in std::env::args().skip(1).filter_map(|s| s.parse::<usize>().ok()) {
        let s = io::read_cloud(format!("/tmp/peersdata/source_{n}.ply")).unwrap();
        let t = io::read_cloud(format!("/tmp/peersdata/target_{n}.ply")).unwrap();
        let t0 = Instant::now();
        let s = estimate_normals_covariances(&s, 20, 1e-3).unwrap();
        let t1 = Instant::now();
        let t = estimate_normals_covariances(&t, 20, 1e-3).unwrap();
        let t2 = Instant::now();
        println!(
            "n={n} normals src {:.1} ms tgt {:.1} ms",
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - Instant(t1.0)).as_secs_f64() * 1e3
        );
        let t0 = Instant::now();
        let tree = KdTree::new(s.points()).unwrap();
        let nn = tree.nearest_batch(t.points());
        println!("  build+nn {:.1} ms ({})", t0.elapsed().as_secs_f64() * 1e3, nn.len());
        let g = [
            [0.9690550871400723, -0.214372808342781, -0.12237866289176519, 0.03],
            [0.20394193883943457, 0.974618217541857, -0.09234184110112732, -0.02],
            [0.13906805409711948, 0.06452618909220349, 0.9881783478962074, 0.015],
        ];
        let m = nalgebra::Matrix3::from_fn(|i, j| g[i][j]);
        let truth = Isometry3::from_parts(
            nalgebra::Translation3::new(g[0][3], g[1][3], g[2][3]),
            nalgebra::UnitQuaternion::from_matrix(&m),
        );
        let p = IcpParams::default();
        let id = Isometry3::identity();
        for (name, f) in [
            (
                "plane",
                &(|| icp_point_to_plane(&s, &t, Some(&KdTree::new(t.points()).unwrap()), &id, &p)) as &dyn Fn() -> _,
            ),
            ("gicp", &|| gicp(&s, &t, Some(&KdTree::new(t.points()).unwrap()), &id, &p)),
            ("p2p", &|| icp_point_to_point(&s, &t, Some(&KdTree::new(t.points()).unwrap()), &id, &p)),
        ] {
            let mut best = f64::INFINITY;
            let mut r = None;
            for _ in 0..3 {
                let t0 = Instant::now();
                r = Some(f().unwrap());
                best = best.min(t0.elapsed().as_secs_f64() * 1e3);
            }
            let r = r.unwrap();
            let (er, et) = pose_error(&r.t_target_source, &truth);
            let tt = KdTree::new(t.points()).unwrap();
            let (f3, _, _) = evaluate_registration(&s, &tt, &r.t_target_source, 3e-3);
            println!(
                "  {name}: {best:.1} ms iters {} rot {:.3} deg trans {:.2} mm fit@3mm {:.4} rmse {:.2} mm",
                r.iterations,
                er.to_degrees(),
                et * 1e3,
                f3,
                r.inlier_rmse * 1e3
            );
        }
    }
}
