//! Objects and a skill shared by the Star 2 tests.

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};
use tristar_geom::Pose;
use tristar_percept::{sampling, shapes};
use tristar_skill::{Demonstration, LearnParams, Skill};

/// Points of the percept crate's hammer mesh.
pub fn hammer_points(n: usize, seed: u64) -> Vec<Point3<f64>> {
    sampling::sample_poisson_disk(&shapes::hammer_mesh().unwrap(), n, seed).unwrap().points().to_vec()
}

/// The hammer's striking face (the +x end of the striking block, x = 0.1).
pub fn striking_face(points: &[Point3<f64>]) -> Vec<usize> {
    (0..points.len()).filter(|&i| points[i].x > 0.099).collect()
}

/// The centroid of the points at `idx`.
pub fn centroid(points: &[Point3<f64>], idx: &[usize]) -> Point3<f64> {
    Point3::from(idx.iter().map(|&i| points[i].coords).sum::<Vector3<f64>>() / idx.len() as f64)
}

/// A knocking skill learned from six straight strikes, without object geometry.
pub fn knocking_skill() -> Skill {
    let demos: Vec<Demonstration> = (0..6)
        .map(|i| {
            let t_world_man = Pose::translation(0.5, 0.1 * i as f64 - 0.3, 0.0);
            let t_world_hover = t_world_man * Pose::translation(0.0, 0.0, 0.10) * Pose::rotation(Vector3::x() * PI);
            let keyframes = vec![
                t_world_hover * Pose::translation(0.1, 0.0, -0.2),
                t_world_hover,
                t_world_hover * Pose::translation(0.0, 0.0, 0.05),
                t_world_hover * Pose::translation(0.0, 0.0, -0.03),
            ];
            Demonstration::new("knocking", "gavel", "block", t_world_man, t_world_man, keyframes)
        })
        .collect();
    Skill::learn(&demos, None, &LearnParams::default()).unwrap()
}
