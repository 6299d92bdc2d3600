//! Collision checks of an arm's capsules against a table plane and against each other.
//!
//! Pairs of links fewer than `min_joint_separation` joints apart are never checked (neighbours touch by
//! construction), and pairs that touch in nearly every configuration of a seeded random sample are disabled as
//! modelling artefacts (the same rule as MoveIt's "always in collision" matrix), so the check is about links that
//! can really meet.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use crate::chain::{Capsule, Chain};
use crate::error::KinematicsError;

/// Settings of a [`CollisionModel`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionOptions {
    /// The table frame in the chain's base frame; its z = 0 plane is the table top and +z is free space. `None`:
    /// no table.
    pub t_base_table: Option<Pose>,
    /// Extra distance kept from the table and between links (m).
    pub clearance: f64,
    /// How far two links' capsules may overlap before it counts as a self-collision (m). The capsules bound the
    /// URDF's cylinders, and a capsule's end caps overhang its cylinder by its radius (4-6 cm on the UR5e), so a
    /// graze of two caps at a joint is not a collision of the links. 0 (the default): any overlap counts.
    #[serde(default)]
    pub link_allowance: f64,
    /// Links fewer than this many joints apart in the chain are not checked against each other.
    pub min_joint_separation: usize,
    /// Only links moved by at least this many joints are checked against the table (the base and the first links
    /// stand on it).
    pub table_min_joints: usize,
    /// Random configurations sampled to find always-touching pairs (0 disables the sampling).
    pub samples: usize,
    /// A pair touching in more than this share of the samples is disabled.
    pub always_share: f64,
    /// Seed of the sampling.
    pub rng_seed: u64,
    /// For a movable joint none of whose links has a collision shape (a URDF whose collision geometry is meshes
    /// only, or none): add its skeleton, the segment from the joint's origin to the next joint's origin (or the
    /// tip), with this radius (m), so a link driven through the table is still caught. `None`: no skeleton.
    #[serde(default = "default_skeleton_radius")]
    pub skeleton_radius: Option<f64>,
}

/// The default [`CollisionOptions::skeleton_radius`]: the bare segment (no volume is guessed for a link whose
/// size the URDF does not give).
fn default_skeleton_radius() -> Option<f64> {
    Some(0.0)
}

impl Default for CollisionOptions {
    fn default() -> Self {
        CollisionOptions {
            t_base_table: None,
            clearance: 0.0,
            link_allowance: 0.0,
            min_joint_separation: 2,
            table_min_joints: 2,
            samples: 300,
            always_share: 0.95,
            rng_seed: 11,
            skeleton_radius: default_skeleton_radius(),
        }
    }
}

/// What touches what.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Contact {
    /// A link reaches below the table top (plus clearance).
    Table {
        /// The link.
        link: String,
        /// How far below (m).
        depth: f64,
    },
    /// The held tool reaches below the table top by more than its allowance
    /// ([`CollisionModel::with_held_tool`]).
    HeldToolTable {
        /// How far below the table top its lowest point is (m).
        depth: f64,
    },
    /// Two links overlap (plus clearance).
    Links {
        /// One link.
        a: String,
        /// The other.
        b: String,
        /// Overlap (m).
        depth: f64,
    },
}

impl std::fmt::Display for Contact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Contact::Table { link, depth } => write!(f, "link `{link}` is {:.1} mm into the table", depth * 1e3),
            Contact::HeldToolTable { depth } => write!(f, "the held tool is {:.1} mm into the table", depth * 1e3),
            Contact::Links { a, b, depth } => write!(f, "links `{a}` and `{b}` overlap by {:.1} mm", depth * 1e3),
        }
    }
}

/// The capsules of a chain with the pairs worth checking.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionModel {
    shapes: Vec<(usize, Capsule)>,
    pairs: Vec<(usize, usize)>,
    table: Option<(Vector3<f64>, f64)>,
    table_shapes: Vec<usize>,
    clearance: f64,
    link_allowance: f64,
    /// The held tool: points in the chain's tip frame (its convex hull's vertices bound it exactly against a
    /// plane) and how far below the table top they may reach.
    held: Option<HeldTool>,
}

#[derive(Debug, Clone, PartialEq)]
struct HeldTool {
    tip_link: usize,
    t_link_tip: Pose,
    points: Vec<Point3<f64>>,
    allowance: f64,
}

/// The overlap of two links' capsules that [`CollisionModel::at_table`] still accepts (m): see
/// [`CollisionOptions::link_allowance`].
pub const AT_TABLE_LINK_ALLOWANCE: f64 = 0.01;

/// The skeleton capsules of the movable joints none of whose links has a shape: from the joint's origin to the next
/// joint's origin (the tip after the last joint), on the first link the joint moves. Both ends are rigid in that
/// link's frame, so the segment is computed once, at q = 0 (clamped into the limits).
fn skeleton(chain: &Chain, radius: f64) -> Vec<(usize, Capsule)> {
    let links = chain.links();
    let q0: Vec<f64> = chain.joints().iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect();
    let (Ok(frames), Ok(poses), Ok(tip)) = (chain.joint_frames(&q0), chain.link_poses(&q0), chain.fk(&q0)) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for j in 0..chain.dof() {
        let moved_by_j = |l: &crate::chain::Link| l.after_joint == Some(j);
        if links.iter().any(|l| moved_by_j(l) && !l.collision.is_empty()) {
            continue;
        }
        let Some(link) = links.iter().position(moved_by_j) else { continue };
        let end = frames.get(j + 1).map_or(tip.translation.vector, |f| f.translation.vector);
        let to_link = poses[link].inverse();
        let a = to_link * Point3::from(frames[j].translation.vector);
        let b = to_link * Point3::from(end);
        if (b - a).norm() > 1e-9 || radius > 0.0 {
            out.push((link, Capsule { a, b, radius }));
        }
    }
    out
}

/// Closest distance between segments p1-q1 and p2-q2 (Ericson, Real-Time Collision Detection 5.1.9).
pub fn segment_distance(p1: &Point3<f64>, q1: &Point3<f64>, p2: &Point3<f64>, q2: &Point3<f64>) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let eps = 1e-18;
    let (s, t);
    if a <= eps && e <= eps {
        return r.norm();
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > eps { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm()
}

impl CollisionModel {
    /// Builds the model from the chain's link capsules.
    pub fn new(chain: &Chain, options: &CollisionOptions) -> CollisionModel {
        let mut shapes = Vec::new();
        for (i, l) in chain.links().iter().enumerate() {
            for c in &l.collision {
                shapes.push((i, *c));
            }
        }
        if let Some(radius) = options.skeleton_radius {
            shapes.extend(skeleton(chain, radius.max(0.0)));
        }
        let moved = |link: usize| chain.links()[link].after_joint.map(|j| j + 1).unwrap_or(0);
        let mut pairs = Vec::new();
        for a in 0..shapes.len() {
            for b in a + 1..shapes.len() {
                let (la, lb) = (shapes[a].0, shapes[b].0);
                if la != lb && moved(la).abs_diff(moved(lb)) >= options.min_joint_separation {
                    pairs.push((a, b));
                }
            }
        }
        let table = options.t_base_table.map(|t| {
            let n = t.rotation * Vector3::z();
            (n, n.dot(&t.translation.vector))
        });
        let table_shapes = (0..shapes.len()).filter(|&s| moved(shapes[s].0) >= options.table_min_joints).collect();
        let mut model = CollisionModel {
            shapes,
            pairs,
            table,
            table_shapes,
            clearance: options.clearance,
            link_allowance: options.link_allowance.max(0.0),
            held: None,
        };
        if options.samples > 0 && !model.pairs.is_empty() {
            let mut hits = vec![0usize; model.pairs.len()];
            let mut rng = ChaCha8Rng::seed_from_u64(options.rng_seed);
            let mut q = vec![0.0; chain.dof()];
            let mut poses = vec![Pose::identity(); chain.links().len()];
            for _ in 0..options.samples {
                for (v, j) in q.iter_mut().zip(chain.joints()) {
                    let lo = if j.lower.is_finite() { j.lower } else { -std::f64::consts::PI };
                    let hi = if j.upper.is_finite() { j.upper } else { std::f64::consts::PI };
                    *v = rng.random_range(lo..=hi);
                }
                if chain.link_poses_into(&q, &mut poses).is_err() {
                    break;
                }
                for (k, &(a, b)) in model.pairs.iter().enumerate() {
                    if model.pair_depth(&poses, a, b) > model.link_allowance {
                        hits[k] += 1;
                    }
                }
            }
            let limit = (options.always_share * options.samples as f64).ceil() as usize;
            let mut k = 0;
            model.pairs.retain(|_| {
                let keep = hits[k] < limit;
                k += 1;
                keep
            });
        }
        model
    }

    /// The model of an arm standing at a table: link capsules, self-collision and the table top, for a chain whose
    /// base stands at `t_world_base` in a world whose z = 0 plane is the table top and +z is up (the table frame
    /// of `models/robots/placements.ron`, and the frame of the task configurations), with
    /// [`AT_TABLE_LINK_ALLOWANCE`] for the links' overlap; default options otherwise.
    pub fn at_table(chain: &Chain, t_world_base: &Pose) -> CollisionModel {
        CollisionModel::new(
            chain,
            &CollisionOptions {
                t_base_table: Some(t_world_base.inverse()),
                link_allowance: AT_TABLE_LINK_ALLOWANCE,
                ..CollisionOptions::default()
            },
        )
    }

    /// The same model with a tool held at the tip: `points` (in the tool frame; e.g. its mesh's vertices, or only
    /// those of its convex hull) held with `t_tip_tool` (the grasp `t_ee_tool`), checked against the table top.
    /// The tool may reach `allowance` metres below it (a tool that works on the table top touches it; the
    /// allowance absorbs that and perception noise) before it counts as a collision. The tool is not checked
    /// against the arm's links (the gripper holds it, so it touches them). Without a table this adds nothing.
    pub fn with_held_tool(&self, chain: &Chain, points: &[Point3<f64>], t_tip_tool: &Pose, allowance: f64) -> Self {
        let mut out = self.clone();
        out.held = None;
        if self.table.is_none() || points.is_empty() {
            return out;
        }
        // the tip's pose relative to a link the chain computes (the tip link itself when it is one)
        let q0: Vec<f64> = chain.joints().iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect();
        let (Ok(poses), Ok(tip)) = (chain.link_poses(&q0), chain.fk(&q0)) else { return out };
        let last = chain.dof().checked_sub(1);
        let link = chain
            .link_index(chain.tip_link())
            .or_else(|| chain.links().iter().rposition(|l| l.after_joint == last))
            .unwrap_or(0);
        let points: Vec<Point3<f64>> =
            points.iter().map(|p| t_tip_tool * p).filter(|p| p.coords.iter().all(|v| v.is_finite())).collect();
        if !points.is_empty() {
            out.held = Some(HeldTool {
                tip_link: link,
                t_link_tip: poses[link].inverse() * tip,
                points,
                allowance: allowance.max(0.0),
            });
        }
        out
    }

    /// Whether a held tool is checked.
    pub fn has_held_tool(&self) -> bool {
        self.held.is_some()
    }

    /// Number of capsules (the URDF's shapes and any skeleton segments).
    pub fn shape_count(&self) -> usize {
        self.shapes.len()
    }

    fn world(&self, poses: &[Pose], s: usize) -> (Point3<f64>, Point3<f64>, f64) {
        let (l, c) = &self.shapes[s];
        (poses[*l] * c.a, poses[*l] * c.b, c.radius)
    }

    fn pair_depth(&self, poses: &[Pose], a: usize, b: usize) -> f64 {
        let (pa, qa, ra) = self.world(poses, a);
        let (pb, qb, rb) = self.world(poses, b);
        ra + rb + self.clearance - segment_distance(&pa, &qa, &pb, &qb)
    }

    /// Number of link pairs checked.
    pub fn pair_count(&self) -> usize {
        self.pairs.len()
    }

    /// The first contact at `q`, if any (table first, then link pairs).
    pub fn check(&self, chain: &Chain, q: &[f64]) -> Result<Option<Contact>, KinematicsError> {
        let poses = chain.link_poses(q)?;
        Ok(self.check_poses(chain, &poses))
    }

    /// As [`check`](Self::check) with the link poses already computed (from [`Chain::link_poses`]).
    pub fn check_poses(&self, chain: &Chain, poses: &[Pose]) -> Option<Contact> {
        if let Some((n, d)) = self.table {
            for &s in &self.table_shapes {
                let (p, q, r) = self.world(poses, s);
                let low = n.dot(&p.coords).min(n.dot(&q.coords)) - r - self.clearance;
                if low < d {
                    return Some(Contact::Table { link: chain.links()[self.shapes[s].0].name.clone(), depth: d - low });
                }
            }
            if let Some(h) = &self.held {
                let t = poses[h.tip_link] * h.t_link_tip;
                let low = h.points.iter().map(|p| n.dot(&(t * p).coords)).fold(f64::INFINITY, f64::min);
                if low + h.allowance < d {
                    return Some(Contact::HeldToolTable { depth: d - low });
                }
            }
        }
        for &(a, b) in &self.pairs {
            let depth = self.pair_depth(poses, a, b);
            if depth > self.link_allowance {
                let links = chain.links();
                return Some(Contact::Links {
                    a: links[self.shapes[a].0].name.clone(),
                    b: links[self.shapes[b].0].name.clone(),
                    depth,
                });
            }
        }
        None
    }
}
