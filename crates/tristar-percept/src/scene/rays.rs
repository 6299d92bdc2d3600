//! The ray model of a depth sensor's measurements (paper 2.1.3, pose estimation): the measured ranges along the
//! sensors' rays compared with the ranges at which the rays meet the object's mesh at a pose ([`ray_cost`]), and
//! the upright refinement of a pose on them ([`refine_upright`]), which finds a small feature (a screw's slot)
//! that nearest-point registration cannot lock onto. All rays and poses are in the world frame, z up, with the
//! support plane (the table) at z = 0.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use crate::mesh::TriangleMesh;

/// One measured range: the ray from a sensor's eye through an object point, and the range it measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorRay {
    /// The sensor's eye (world frame).
    pub origin: Point3<f64>,
    /// The unit direction of the ray (world frame).
    pub direction: Vector3<f64>,
    /// The measured range along it (m).
    pub range: f64,
}

impl SensorRay {
    /// The ray from `eye` through the measured point `p`; `None` when they coincide.
    pub fn towards(eye: &Point3<f64>, p: &Point3<f64>) -> Option<Self> {
        let d = p - eye;
        let range = d.norm();
        d.try_normalize(1e-9).map(|direction| Self { origin: *eye, direction, range })
    }
}

/// What the sensors and the segmentation do to a measured range, for [`ray_cost`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RayModel {
    /// Squared range errors are capped at this (m): a ray that misses the mesh, or meets it far from where it
    /// measured, costs this squared.
    pub truncation: f64,
    /// The sensors' range noise (standard deviation, m); 0 drops the correction below.
    pub sigma: f64,
    /// Background subtraction drops points within about this of the table (m, its height z = 0), so a surface
    /// standing only a few σ above it keeps the points whose noise lifted them and loses those it lowered.
    pub cutoff: f64,
}

/// How badly the mesh at `t_world_object` explains the measured rays: the negative log-likelihood (times 2σ²)
/// of the measured ranges under the pose. Per ray: the squared difference between the measured range and the
/// range at which the ray meets the mesh, capped at `model.truncation`² (a ray that misses the mesh costs the
/// cap), plus, for a Gaussian noise of `model.sigma` whose measurements below `model.cutoff` were dropped by the
/// segmentation, the log of the share kept (2σ² ln Φ(e_max / σ), with e_max the range error that would take the
/// point to the cutoff): without it, a screw head 12 mm high, 4 mm over the 8 mm cutoff, is fitted 0.3 mm too
/// high at 2 mm of noise. The sensors' noise is along their rays, so this compares ranges, not point sets.
pub fn ray_cost(mesh: &TriangleMesh, rays: &[SensorRay], t_world_object: &Isometry3<f64>, model: &RayModel) -> f64 {
    let t_object_world = t_world_object.inverse();
    let cap = model.truncation * model.truncation;
    let sigma = model.sigma;
    rays.iter()
        .map(|r| {
            let o = t_object_world * r.origin;
            let d = t_object_world.rotation * r.direction;
            match mesh.first_hit(&o, &d, r.range + model.truncation) {
                Some((_, t)) => {
                    let e = r.range - t;
                    let kept = if sigma > 0.0 && r.direction.z < -1e-6 {
                        // the hit's height above the table, and the range error that takes it to the cutoff
                        let z = r.origin.z + r.direction.z * t;
                        let e_max = (z - model.cutoff) / -r.direction.z;
                        2.0 * sigma * sigma * ln_normal_cdf((e_max / sigma).max(-4.0))
                    } else {
                        0.0
                    };
                    (e * e).min(cap) + kept
                }
                None => cap,
            }
        })
        .sum()
}

/// ln Φ(x) of the standard normal distribution (Abramowitz and Stegun 7.1.26 for erfc, error below 1.5e-7).
fn ln_normal_cdf(x: f64) -> f64 {
    let z = -x / std::f64::consts::SQRT_2;
    let erfc = |z: f64| {
        let t = 1.0 / (1.0 + 0.327_591_1 * z.abs());
        let poly =
            t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
        let e = poly * (-z * z).exp();
        if z >= 0.0 { e } else { 2.0 - e }
    };
    (0.5 * erfc(z)).max(1e-300).ln()
}

/// Refines the pose of an object that stands upright (its frame's z axis along world up; only x, y, z and the yaw
/// unknown: a manipulandum on the table, a screw in its hole) on measured rays, by [`ray_cost`]. Starts: the
/// given pose turned upright, and the object's top at the highest measured points over their centroid; from each,
/// every yaw at 3° steps is scored, the best few (at least 20° apart) are refined by a pattern search over
/// (x, y, z, yaw) down to 0.05 mm and 0.1°, and the lowest cost wins. A small feature that registration's
/// nearest-point matching cannot lock onto (a screw's slot, 1.5 mm deep) is then found by the rays that fall into
/// it. The yaw is found modulo the object's own symmetry: a slotted head gives the slot's direction, not its
/// sign.
pub fn refine_upright(
    mesh: &TriangleMesh,
    rays: &[SensorRay],
    start: &Isometry3<f64>,
    model: &RayModel,
) -> Isometry3<f64> {
    use std::f64::consts::TAU;
    let pose = |x: &[f64; 4]| {
        Isometry3::from_parts(
            Vector3::new(x[0], x[1], x[2]).into(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), x[3]),
        )
    };
    let cost = |x: &[f64; 4]| ray_cost(mesh, rays, &pose(x), model);
    let x_axis = start.rotation * Vector3::x();
    let yaw0 = x_axis.y.atan2(x_axis.x);
    let t0 = start.translation.vector;
    let mut starts = vec![[t0.x, t0.y, t0.z]];
    let points: Vec<Point3<f64>> = rays.iter().map(|r| r.origin + r.direction * r.range).collect();
    if !points.is_empty() {
        let n = points.len() as f64;
        let c: Vector3<f64> = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
        let mut z: Vec<f64> = points.iter().map(|p| p.z).collect();
        z.sort_by(f64::total_cmp);
        let top = z[(z.len() * 9 / 10).min(z.len() - 1)];
        let (lo, hi) = mesh.bounds();
        let centre = nalgebra::center(&lo, &hi);
        // the bounding-box centre (any yaw: the shipped meshes are centred) under the centroid, the top at the top
        starts.push([c.x - centre.x, c.y - centre.y, top - hi.z]);
    }
    // pattern search over the coordinates `free` of x, from `step` down to `floor`
    let search = |x0: [f64; 4], step0: [f64; 4], free: usize| {
        let (mut c, mut x) = (cost(&x0), x0);
        let mut step = step0;
        let floor = [5e-5, 5e-5, 5e-5, 0.1f64.to_radians()];
        while (0..free).any(|k| step[k] >= floor[k]) {
            let mut moved = false;
            for k in 0..free {
                if step[k] < floor[k] {
                    continue;
                }
                for sign in [1.0, -1.0] {
                    let mut y = x;
                    y[k] += sign * step[k];
                    let cy = cost(&y);
                    if cy < c {
                        (c, x) = (cy, y);
                        moved = true;
                        break;
                    }
                }
            }
            if !moved {
                for s in &mut step {
                    *s *= 0.5;
                }
            }
        }
        (c, x)
    };
    // 1. the position (the yaw held): the head's top and rim fix it whatever the yaw of a small feature
    let position = starts
        .iter()
        .map(|s| search([s[0], s[1], s[2], yaw0], [1e-3, 1e-3, 5e-4, 0.0], 3))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, x)| x)
        .unwrap_or([t0.x, t0.y, t0.z, yaw0]);
    // 2. every yaw at 3° steps there; the best few, at least 20° apart, are the seeds
    let steps = (TAU / 3f64.to_radians()).round() as usize;
    let mut scored: Vec<(f64, [f64; 4])> = (0..steps)
        .map(|k| {
            let x = [position[0], position[1], position[2], yaw0 + k as f64 * TAU / steps as f64];
            (cost(&x), x)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut seeds: Vec<[f64; 4]> = Vec::new();
    for (_, x) in scored {
        let apart = seeds.iter().all(|k| {
            let d = (x[3] - k[3]).rem_euclid(TAU);
            d.min(TAU - d) >= 20f64.to_radians()
        });
        if apart {
            seeds.push(x);
        }
        if seeds.len() == 3 {
            break;
        }
    }
    // 3. all four coordinates from each seed; the lowest cost wins
    let best = seeds
        .into_iter()
        .map(|x| search(x, [5e-4, 5e-4, 2.5e-4, 1.5f64.to_radians()], 4))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, mut x)) = best else { return *start };
    // 4. the height again, on the rays that meet a face looking up (the head's top, the slot's floor) only: the
    // background subtraction keeps the points of a low side wall whose noise lifted them and drops those it
    // lowered, which biases a fit on the side walls upwards (by 0.2-0.4 mm at 2 mm of noise); the top stands
    // clear of it
    let at = pose(&x).inverse();
    let up: Vec<SensorRay> = rays
        .iter()
        .filter(|r| {
            mesh.cast_ray(&(at * r.origin), &(at.rotation * r.direction), r.range + model.truncation)
                .is_some_and(|h| h.normal.z.abs() > 0.9)
        })
        .copied()
        .collect();
    if up.len() >= 10 {
        let cost_up = |x: &[f64; 4]| ray_cost(mesh, &up, &pose(x), model);
        let (mut c, mut step) = (cost_up(&x), 2.5e-4);
        while step >= 1e-5 {
            let moved = [step, -step].into_iter().find_map(|d| {
                let mut y = x;
                y[2] += d;
                let cy = cost_up(&y);
                (cy < c).then_some((cy, y))
            });
            match moved {
                Some((cy, y)) => (c, x) = (cy, y),
                None => step *= 0.5,
            }
        }
    }
    pose(&x)
}
