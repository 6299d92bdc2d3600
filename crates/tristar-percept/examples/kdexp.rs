//! Scratch experiment: kiddo layouts for build + 1-NN (not part of the API).
use kiddo::SquaredEuclidean;
use kiddo::leaf_strategies::{FlatVec, VecOfArenas};
use kiddo::stem_strategies::Eytzinger;
use tristar_percept::{KdTree, io};

fn cpu_ms() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
    s.split_whitespace().next().unwrap().parse::<f64>().unwrap() / 1e6
}
fn time<T>(mut f: impl FnMut() -> T) -> f64 {
    let _ = f();
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = cpu_ms();
        let mut reps = 0usize;
        while reps < 1 || cpu_ms() - t0 < 200.0 {
            std::hint::black_box(f());
            reps += 1;
        }
        best = best.min((cpu_ms() - t0) / reps as f64);
    }
    best
}

macro_rules! variant {
    ($name:expr, $ty:ty, $src:expr, $qs:expr) => {{
        let src: &Vec<[f32; 3]> = $src;
        let qs: &Vec<[f32; 3]> = $qs;
        let b = time(|| <$ty>::new_from_slice(src).unwrap());
        let tree = <$ty>::new_from_slice(src).unwrap();
        let q = time(|| {
            let mut s = 0u64;
            for p in qs {
                s += tree.query(p).nearest_one::<SquaredEuclidean<f32>>().execute().item as u64;
            }
            s
        });
        let bs = time(|| <$ty>::builder().with_serial_construction().build_from_slice(src).unwrap());
        println!("  {:40} build {b:.3} (serial {bs:.3}) query {q:.3} total {:.3}", $name, b + q);
    }};
}

fn sweep(n: usize) {
    use tristar_percept::normals::estimate_normals_covariances;
    use tristar_percept::registration::*;
    let s = io::read_cloud(format!("/tmp/peersdata/source_{n}.ply")).unwrap();
    let t = io::read_cloud(format!("/tmp/peersdata/target_{n}.ply")).unwrap();
    let s = estimate_normals_covariances(&s, 20, 1e-3).unwrap();
    let t = estimate_normals_covariances(&t, 20, 1e-3).unwrap();
    let id = nalgebra::Isometry3::identity();
    let bt = time(|| KdTree::new(t.points()).unwrap());
    let tree = KdTree::new(t.points()).unwrap();
    println!("n={n} target tree build {bt:.3}");
    let mut last = 0.0;
    for it in 1..=8 {
        let p = IcpParams { max_iterations: it, ..Default::default() };
        let ms = time(|| icp_point_to_plane_elementwise(&s, &t, Some(&tree), &id, &p).unwrap());
        let g = time(|| gicp(&s, &t, Some(&tree), &id, &p).unwrap());
        println!("  iters {it}: eplane {ms:.3} (+{:.3})  gicp {g:.3}", ms - last);
        last = ms;
    }
    let r = icp_point_to_plane_elementwise(&s, &t, Some(&tree), &id, &IcpParams::default()).unwrap();
    let ev = time(|| evaluate_registration(&s, &tree, &r.t_target_source, 0.05));
    println!("  evaluate_registration at the result {ev:.3}");
}

fn block(n: usize) {
    let s = io::read_cloud(format!("/tmp/peersdata/source_{n}.ply")).unwrap();
    let t = io::read_cloud(format!("/tmp/peersdata/target_{n}.ply")).unwrap();
    let text = std::fs::read_to_string("/tmp/peersdata/ground_truth.json").unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = nalgebra::Matrix3::from_fn(|i, j| v["T_target_source"][i][j].as_f64().unwrap());
    let tt = |i: usize| v["T_target_source"][i][3].as_f64().unwrap();
    let truth = nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(tt(0), tt(1), tt(2)), nalgebra::UnitQuaternion::from_matrix(&m));
    let so = tristar_percept::kdtree::morton_order(s.points());
    let c0 = t.points()[0];
    type T16 = kiddo::KdTree<f32, u32, Eytzinger, FlatVec<f32, u32, 3, 16>, 3, 16>;
    let tgt: Vec<[f32; 3]> = t.points().iter().map(|q| { let p = q - c0; [p.x as f32, p.y as f32, p.z as f32] }).collect();
    let tree = T16::new_from_slice(&tgt).unwrap();
    let qs: Vec<[f32; 3]> = so.iter().map(|&i| { let p = truth * s.points()[i as usize] - c0; [p.x as f32, p.y as f32, p.z as f32] }).collect();
    let nn: Vec<(u32, f32)> = qs.iter().map(|q| { let r = tree.query(q).nearest_one::<SquaredEuclidean<f32>>().execute(); (r.item, r.distance) }).collect();
    let one = time(|| { let mut s = 0u64; for q in &qs { s += tree.query(q).nearest_one::<SquaredEuclidean<f32>>().execute().item as u64; } s });
    let two = time(|| { let mut s = 0u64; for q in &qs { s += tree.query(q).nearest_n::<SquaredEuclidean<f32>>(std::num::NonZeroUsize::new(2).unwrap()).unsorted().execute()[0].item as u64; } s });
    let within = time(|| { let mut s = 0u64; for (q, h) in qs.iter().zip(&nn) { s += tree.query(q).nearest_n::<SquaredEuclidean<f32>>(std::num::NonZeroUsize::MIN).within(h.1 * 1.3 + 1e-9).unsorted().execute().len() as u64; } s });
    let approx = time(|| { let mut s = 0u64; for q in &qs { s += tree.query(q).nearest_one::<SquaredEuclidean<f32>>().approx().execute().item as u64; } s });
    println!("n={n} aligned: nearest_one {one:.3} nearest_n(2) {two:.3} nearest_n(1).within(1.3 d) {within:.3} approx {approx:.3}");
    for b in [4usize, 8, 16, 32] {
        let mut ncand = 0usize;
        let mut wrong = 0usize;
        let ms = time(|| {
            let mut cand: Vec<(u32, [f32; 3])> = Vec::new();
            let mut out = 0u64;
            ncand = 0; wrong = 0;
            for (bi, blk) in qs.chunks(b).enumerate() {
                let mut c = [0f32; 3];
                for q in blk { for a in 0..3 { c[a] += q[a]; } }
                for a in 0..3 { c[a] /= blk.len() as f32; }
                let mut r = 0f32;
                for (j, q) in blk.iter().enumerate() {
                    let dc = ((q[0]-c[0]).powi(2) + (q[1]-c[1]).powi(2) + (q[2]-c[2]).powi(2)).sqrt();
                    r = r.max(dc + nn[bi * b + j].1.sqrt() * 1.05 + 1e-6);
                }
                cand.clear();
                tree.query(&c).within::<SquaredEuclidean<f32>>(r * r).unsorted().visit(|x| cand.push((x.item, tgt[x.item as usize])));
                ncand += cand.len();
                for (j, q) in blk.iter().enumerate() {
                    let mut best = (u32::MAX, f32::INFINITY);
                    for &(it, p) in &cand {
                        let d = (p[0]-q[0]).powi(2) + (p[1]-q[1]).powi(2) + (p[2]-q[2]).powi(2);
                        if d < best.1 { best = (it, d); }
                    }
                    if best.0 != nn[bi * b + j].0 { wrong += 1; }
                    out += best.0 as u64;
                }
            }
            out
        });
        println!("  block {b}: {ms:.3} ms, {:.1} candidates per block, {wrong} differ", ncand as f64 / (qs.len() as f64 / b as f64));
    }
}

fn main() {
    if std::env::var("BLOCK").is_ok() {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build_global();
        for n in std::env::args().skip(1).filter_map(|s| s.parse::<usize>().ok()) { block(n); }
        return;
    }
    if std::env::var("SWEEP").is_ok() {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build_global();
        for n in std::env::args().skip(1).filter_map(|s| s.parse::<usize>().ok()) { sweep(n); }
        return;
    }
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build_global();
    for n in std::env::args().skip(1).filter_map(|s| s.parse::<usize>().ok()) {
        let s = io::read_cloud(format!("/tmp/peersdata/source_{n}.ply")).unwrap();
        let t = io::read_cloud(format!("/tmp/peersdata/target_{n}.ply")).unwrap();
        println!("n={n}");
        let base = time(|| KdTree::new(s.points()).unwrap().nearest_batch(t.points()));
        let tree = KdTree::new(s.points()).unwrap();
        let bb = time(|| KdTree::new(s.points()).unwrap());
        let bq = time(|| tree.nearest_batch(t.points()));
        let mo = time(|| tristar_percept::kdtree::morton_order(s.points()));
        println!("  baseline total {base:.3}: build {bb:.3} batch {bq:.3} morton(src) {mo:.3}");
        // raw f32, source in Morton order, queries in Morton order
        let so = tristar_percept::kdtree::morton_order(s.points());
        let qo = tristar_percept::kdtree::morton_order(t.points());
        let c = s.points()[0];
        let src: Vec<[f32; 3]> = so.iter().map(|&i| { let p = s.points()[i as usize] - c; [p.x as f32, p.y as f32, p.z as f32] }).collect();
        let qs: Vec<[f32; 3]> = qo.iter().map(|&i| { let p = t.points()[i as usize] - c; [p.x as f32, p.y as f32, p.z as f32] }).collect();
        let qs_raw: Vec<[f32; 3]> = t.points().iter().map(|q| { let p = q - c; [p.x as f32, p.y as f32, p.z as f32] }).collect();
        variant!("Eyt FlatVec16", kiddo::KdTree<f32, u32, Eytzinger, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        variant!("Eyt FlatVec16 unordered q", kiddo::KdTree<f32, u32, Eytzinger, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs_raw);
        variant!("Eyt FlatVec8", kiddo::KdTree<f32, u32, Eytzinger, FlatVec<f32, u32, 3, 8>, 3, 8>, &src, &qs);
        variant!("Eyt FlatVec32", kiddo::KdTree<f32, u32, Eytzinger, FlatVec<f32, u32, 3, 32>, 3, 32>, &src, &qs);
        variant!("Eyt Arenas16", kiddo::KdTree<f32, u32, Eytzinger, VecOfArenas<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        variant!("Eyt Arenas32", kiddo::KdTree<f32, u32, Eytzinger, VecOfArenas<f32, u32, 3, 32>, 3, 32>, &src, &qs);
        variant!("EytNoPf FlatVec16", kiddo::KdTree<f32, u32, kiddo::EytzingerNoPf, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        variant!("Donnelly3 FlatVec16", kiddo::KdTree<f32, u32, kiddo::Donnelly<3>, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        variant!("Donnelly4 FlatVec16", kiddo::KdTree<f32, u32, kiddo::Donnelly<4>, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        variant!("DonnellyNoPf4 FlatVec16", kiddo::KdTree<f32, u32, kiddo::DonnellyNoPf<4>, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        variant!("DonnellySimdFull4 FlatVec16", kiddo::KdTree<f32, u32, kiddo::DonnellySimdFull<4>, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        variant!("DonnellyUnrolled4 FlatVec16", kiddo::KdTree<f32, u32, kiddo::DonnellyUnrolled<4>, FlatVec<f32, u32, 3, 16>, 3, 16>, &src, &qs);
        // dual tree
        type T16 = kiddo::KdTree<f32, u32, Eytzinger, FlatVec<f32, u32, 3, 16>, 3, 16>;
        let qt = T16::new_from_slice(&qs).unwrap();
        let st = T16::new_from_slice(&src).unwrap();
        let dq = time(|| qt.query_tree(&st).nearest_one::<SquaredEuclidean<f32>>().execute());
        let qb = time(|| T16::new_from_slice(&qs).unwrap());
        println!("  dual tree: query-tree build {qb:.3} join {dq:.3}");
    }
}
