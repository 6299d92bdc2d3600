//! Scratch probe of kiddo tree layouts (not part of the API).
use std::num::NonZeroUsize;
use std::time::Instant;

use kiddo::KdTree;
use kiddo::SquaredEuclidean;
use kiddo::leaf_strategies::{FlatVec, VecOfArenas};
use kiddo::stem_strategies::{Eytzinger, donnelly::Donnelly, donnelly::DonnellyUnrolled};

fn load(p: &str) -> Vec<[f64; 3]> {
    tristar_percept::io::read_cloud(p).unwrap().to_arrays()
}

macro_rules! probe {
    ($name:expr, $ty:ty, $src:expr, $qs:expr) => {{
        let t0 = Instant::now();
        let mut tree = None;
        for _ in 0..5 {
            tree = Some(<$ty>::new_from_slice($src).unwrap());
        }
        let tb = t0.elapsed().as_secs_f64() / 5.0 * 1e3;
        let tree = tree.unwrap();
        let mut out = String::new();
        for (qn, q) in $qs.iter() {
            let t0 = Instant::now();
            let mut s = 0u64;
            for _ in 0..3 {
                for p in q.iter() {
                    s += tree.query(p).nearest_one::<SquaredEuclidean<f64>>().execute().item as u64;
                }
            }
            let t1 = t0.elapsed().as_secs_f64() / 3.0 * 1e3;
            let t0 = Instant::now();
            for _ in 0..3 {
                for p in q.iter() {
                    let r = tree
                        .query(p)
                        .nearest_n::<SquaredEuclidean<f64>>(NonZeroUsize::MIN)
                        .within(0.0025)
                        .unsorted()
                        .execute();
                    s += r.first().map(|x| x.item as u64).unwrap_or(0);
                }
            }
            let t2 = t0.elapsed().as_secs_f64() / 3.0 * 1e3;
            out += &format!(" {qn}: nn1 {t1:.2} within {t2:.2} |");
            std::hint::black_box(s);
        }
        println!("{:28} build {tb:.2} ms |{out}", $name);
    }};
}

fn morton(v: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let key = |p: &[f64; 3]| {
        let mut k = 0u64;
        let c: Vec<u64> = (0..3).map(|a| (((p[a] - lo[a]) / (hi[a] - lo[a] + 1e-12)) * 1023.0) as u64).collect();
        for b in (0..10).rev() {
            for a in 0..3 {
                k = (k << 1) | ((c[a] >> b) & 1);
            }
        }
        k
    };
    let mut w = v.to_vec();
    w.sort_by_key(key);
    w
}

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(5000);
    let src = load(&format!("/tmp/peersdata/source_{n}.ply"));
    let tgt = load(&format!("/tmp/peersdata/target_{n}.ply"));
    let tm = morton(&tgt);
    let gt = [
        [0.9690550871400723, -0.214372808342781, -0.12237866289176519, 0.03],
        [0.20394193883943457, 0.974618217541857, -0.09234184110112732, -0.02],
        [0.13906805409711948, 0.06452618909220349, 0.9881783478962074, 0.015],
    ];
    let al: Vec<[f64; 3]> = tgt
        .iter()
        .map(|p| {
            let d = [p[0] - gt[0][3], p[1] - gt[1][3], p[2] - gt[2][3]];
            [0, 1, 2].map(|c| gt[0][c] * d[0] + gt[1][c] * d[1] + gt[2][c] * d[2])
        })
        .collect();
    let am = morton(&al);
    let qs = vec![("loaded", tgt.clone()), ("loaded_morton", tm), ("aligned", al), ("aligned_m", am)];
    let s = &src[..];
    for (qn, q) in qs.iter() {
        let t0 = Instant::now();
        let mut tot = 0u64;
        for _ in 0..3 {
            let a = kiddo::ImmutableKdTree::<f64, 3>::new_from_slice(s).unwrap();
            let b = kiddo::ImmutableKdTree::<f64, 3>::new_from_slice(q).unwrap();
            let r = b.query_tree(&a).nearest_one::<SquaredEuclidean<f64>>().execute();
            tot += r.len() as u64 + r[0].right_item as u64;
        }
        println!("dual-tree build both + join {qn}: {:.2} ms ({tot})", t0.elapsed().as_secs_f64() / 3.0 * 1e3);
    }
    if std::env::args().nth(2).as_deref() == Some("bound") {
        let tree = kiddo::ImmutableKdTree::<f64, 3>::new_from_slice(s).unwrap();
        for (qn, q) in qs.iter() {
            let d: Vec<f64> =
                q.iter().map(|p| tree.query(p).nearest_one::<SquaredEuclidean<f64>>().execute().distance).collect();
            let t0 = Instant::now();
            let mut tot = 0usize;
            for _ in 0..3 {
                for p in q.iter() {
                    tot += tree.query(p).nearest_one::<SquaredEuclidean<f64>>().execute().item as usize;
                }
            }
            let a = t0.elapsed().as_secs_f64() / 3.0 * 1e3;
            let t0 = Instant::now();
            for _ in 0..3 {
                for (p, &dd) in q.iter().zip(&d) {
                    let r = tree
                        .query(p)
                        .nearest_n::<SquaredEuclidean<f64>>(NonZeroUsize::MIN)
                        .within(dd * (1.0 + 1e-9))
                        .unsorted()
                        .execute();
                    tot += r.len();
                }
            }
            let b = t0.elapsed().as_secs_f64() / 3.0 * 1e3;
            let t0 = Instant::now();
            for _ in 0..3 {
                for (p, &dd) in q.iter().zip(&d) {
                    let mut best = (f64::INFINITY, 0u32);
                    tree.query(p).within::<SquaredEuclidean<f64>>(dd * (1.0 + 1e-9)).unsorted().visit(|x| {
                        if x.distance < best.0 {
                            best = (x.distance, x.item)
                        }
                    });
                    tot += best.1 as usize;
                }
            }
            let c = t0.elapsed().as_secs_f64() / 3.0 * 1e3;
            let t0 = Instant::now();
            for _ in 0..3 {
                for p in q.iter() {
                    let mut best = (f64::INFINITY, 0u32);
                    tree.query(p).within::<SquaredEuclidean<f64>>(0.0025).unsorted().visit(|x| {
                        if x.distance < best.0 {
                            best = (x.distance, x.item)
                        }
                    });
                    tot += best.1 as usize;
                }
            }
            let e = t0.elapsed().as_secs_f64() / 3.0 * 1e3;
            println!(
                "{qn}: nn1 {a:.2} | nn_n1 within(exact d) {b:.2} | visit within(exact d) {c:.2} | visit within 5cm {e:.2} ({tot})"
            );
        }
        return;
    }
    if std::env::args().nth(2).is_some() {
        return;
    }
    probe!("immutable(eyt,arenas,32)", kiddo::ImmutableKdTree<f64, 3>, s, qs);
    probe!("eyt flat 8", KdTree<f64, u32, Eytzinger, FlatVec<f64, u32, 3, 8>, 3, 8>, s, qs);
    probe!("eyt flat 16", KdTree<f64, u32, Eytzinger, FlatVec<f64, u32, 3, 16>, 3, 16>, s, qs);
    probe!("eyt flat 32", KdTree<f64, u32, Eytzinger, FlatVec<f64, u32, 3, 32>, 3, 32>, s, qs);
    probe!("eyt arenas 16", KdTree<f64, u32, Eytzinger, VecOfArenas<f64, u32, 3, 16>, 3, 16>, s, qs);
    probe!("eyt arenas 64", KdTree<f64, u32, Eytzinger, VecOfArenas<f64, u32, 3, 64>, 3, 64>, s, qs);
    probe!("donnelly3 arenas 32", KdTree<f64, u32, Donnelly<3>, VecOfArenas<f64, u32, 3, 32>, 3, 32>, s, qs);
    probe!("donnellyU3 arenas 32", KdTree<f64, u32, DonnellyUnrolled<3>, VecOfArenas<f64, u32, 3, 32>, 3, 32>, s, qs);
    probe!("donnellyU3 arenas 16", KdTree<f64, u32, DonnellyUnrolled<3>, VecOfArenas<f64, u32, 3, 16>, 3, 16>, s, qs);
    probe!("donnellyU3 flat 16", KdTree<f64, u32, DonnellyUnrolled<3>, FlatVec<f64, u32, 3, 16>, 3, 16>, s, qs);
}
