//! Shared fixtures for the registration tests.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr_free::normal;

use crate::cloud::PointCloud;
use crate::normals::{NormalOrientation, with_estimated_normals};
use crate::sampling::sample_uniform;
use crate::shapes::hammer_mesh;

mod rand_distr_free {
    use rand::Rng;
    /// A standard normal sample (Box–Muller), to avoid another dependency.
    pub fn normal(rng: &mut impl Rng) -> f64 {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The peers' transform: 15° about (0.3, −0.5, 0.8), t = (30, −20, 15) mm.
pub fn known_pose() -> Isometry3<f64> {
    let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
    Isometry3::from_parts(
        Translation3::new(0.03, -0.02, 0.015),
        UnitQuaternion::from_axis_angle(&axis, 15f64.to_radians()),
    )
}

/// Source and target sampled independently from the hammer; the target has `cut` of its points with the largest
/// projection on a fixed direction removed, is moved by the known pose, and gets Gaussian noise `noise` (m per
/// axis). Returns (source with normals, target without normals, t_target_source).
pub fn hammer_pair(n: usize, noise: f64, cut: f64, seed: u64) -> (PointCloud, PointCloud, Isometry3<f64>) {
    let m = hammer_mesh().unwrap();
    let src = sample_uniform(&m, n, seed).unwrap();
    let tgt0 = sample_uniform(&m, n, seed + 1000).unwrap();
    let dir = Vector3::new(0.2, 0.1, -1.0).normalize();
    let mut proj: Vec<(f64, usize)> = tgt0.points().iter().enumerate().map(|(i, p)| (p.coords.dot(&dir), i)).collect();
    proj.sort_by(|a, b| a.0.total_cmp(&b.0));
    let keep_n = ((1.0 - cut) * n as f64).round() as usize;
    let mut keep: Vec<usize> = proj[..keep_n].iter().map(|x| x.1).collect();
    keep.sort();
    let t = known_pose();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 7);
    let pts = keep
        .iter()
        .map(|&i| {
            let p = t * tgt0.points()[i];
            p + Vector3::new(normal(&mut rng), normal(&mut rng), normal(&mut rng)) * noise
        })
        .collect();
    (src, PointCloud::new(pts).unwrap(), t)
}

/// The cloud with k = 20 normals.
pub fn with_normals(c: &PointCloud) -> PointCloud {
    with_estimated_normals(c, 20, NormalOrientation::Unoriented).unwrap()
}
