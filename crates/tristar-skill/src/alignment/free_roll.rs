//! Step 1's free roll (paper 2.3.1, the global alignment): when the source is a body of revolution about a box axis,
//! the roll of the substitute about that axis, which the shape cannot decide, decided by the contact areas.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::angle;
use tristar_percept::bbox::Obb;
use tristar_percept::distance::symmetric_mean_distance;
use tristar_percept::sampling::{offset_subset, stride_subset};

use super::object::centroid;
use super::{AlignmentError, Problem, ScaledMapping, ThreeStepAlignment};

/// A roll about the source's axis of revolution that shape cannot decide, decided by the contact areas.
///
/// When the source turns into itself about a box axis (a plunger about its stick: its box's two other extents are
/// equal and its turned copies lie on it), every roll of the substitute about that axis fits the source's shape
/// equally well, and step 1's box axes, which then lie anywhere about the axis, would pick one at random. The roll
/// is then chosen so that the substitute's contact face, under the rigid mapping, spreads the way the source's
/// contact area does: the widest direction of each across the axis (the largest principal axis of its points
/// projected on the plane perpendicular to it) made to coincide. The source's is its contact area's (how the
/// demonstrations touched); the substitute's is its cross-section at its contact area (its points within the
/// area's span along the axis), since a contact area found by proximity is only the patch of that face that the
/// source's outline covers. The demonstrations touched the manipulandum with a strip of the
/// plunger's face along its long side; a rake's bar, a turner's edge or a knife's end then lie along that strip,
/// level across the push, instead of tilted by the arbitrary box roll.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FreeRoll {
    /// The axis of revolution, a unit vector in the source frame.
    pub axis: Vector3<f64>,
    /// The roll applied about it to step 1's best box orientation (rad, in (−π, π]); 0 when one of the contact
    /// areas has no widest direction (round within [`CONTACT_ELONGATION`]).
    pub angle: f64,
    /// The turned source's mean distance to itself over the sampling's own (see [`REVOLUTION_TOLERANCE`]).
    pub symmetry_ratio: f64,
}

/// A box axis of the source is tested for rotational symmetry when the two other extents are within this ratio.
pub const ROLL_EXTENT_RATIO: f64 = 0.9;

/// The source is a body of revolution about a box axis when its copies turned by 30°, 60°, ..., 150° about it lie
/// on it as closely as an independent sampling of the same surface does, within this factor: the symmetric mean
/// nearest-neighbour distance of a turned even subset to a second, disjoint subset, over that of the two subsets
/// unturned. A cylinder's copies score 1.0-1.1; a rake's bar turned by 30° moves by centimetres.
pub const REVOLUTION_TOLERANCE: f64 = 1.3;

/// A contact area has a widest direction across the axis only when the variance of its points along it is at
/// least this multiple of the variance across it (a strip at least 1.4 times as long as it is wide).
pub const CONTACT_ELONGATION: f64 = 2.0;

/// The axis about which a point set is a body of revolution ([`revolution_axis`]).
struct Revolution {
    /// The axis, unit, in the points' frame.
    axis: Vector3<f64>,
    /// A point on it: the points' centroid.
    centre: Point3<f64>,
    /// The worst ratio of [`REVOLUTION_TOLERANCE`] over the turns tested.
    symmetry_ratio: f64,
}

/// The roll tried at one pass of [`ThreeStepAlignment::free_roll`], with its score.
struct RollCandidate {
    /// The whole-object score on `score_points` (m).
    score: f64,
    /// The roll (rad, in (−π, π]).
    angle: f64,
    /// The mapping rolled by it.
    mapping: ScaledMapping,
}

/// The axis about which `points` are a body of revolution, or `None`. Only box axes whose two other extents are
/// within [`ROLL_EXTENT_RATIO`] are tested, and each as the principal axis of all the points nearest to it, through
/// their centroid (a body of revolution's axis is a principal axis and holds its centroid): the box's axes come from
/// a subset and may be a degree off, which turns the ends of a 30 cm stick by millimetres. `n` points of each of two
/// disjoint even subsets measure it.
fn revolution_axis(points: &[Point3<f64>], obb: &Obb, n: usize) -> Result<Option<Revolution>, AlignmentError> {
    let h = obb.half_extents;
    let axes = obb.t_world_box.rotation.to_rotation_matrix().into_inner();
    if points.len() < 20 {
        return Ok(None);
    }
    let centre = centroid(points.iter().copied());
    let cov = points.iter().fold(nalgebra::Matrix3::zeros(), |m, p| {
        let d = p - centre;
        m + d * d.transpose()
    }) / points.len() as f64;
    let principal = nalgebra::SymmetricEigen::new(cov).eigenvectors;
    let a = stride_subset(points, n.min(points.len() / 2));
    let b = offset_subset(points, n);
    let floor = symmetric_mean_distance(&a, &b)?;
    if floor <= 0.0 {
        return Ok(None);
    }
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let (lo, hi) = (h[i].min(h[j]), h[i].max(h[j]));
        if !(hi > 0.0 && lo / hi >= ROLL_EXTENT_RATIO) {
            continue;
        }
        let box_axis = axes.column(k).into_owned();
        let Some(axis) = (0..3)
            .map(|c| principal.column(c).into_owned())
            .max_by(|a, b| a.dot(&box_axis).abs().total_cmp(&b.dot(&box_axis).abs()))
        else {
            continue;
        };
        let axis = nalgebra::Unit::new_normalize(axis);
        let mut worst: f64 = 0.0;
        for deg in [30.0f64, 60.0, 90.0, 120.0, 150.0] {
            let q = UnitQuaternion::from_axis_angle(&axis, deg.to_radians());
            let turned: Vec<Point3<f64>> = a.iter().map(|p| centre + q * (p - centre)).collect();
            worst = worst.max(symmetric_mean_distance(&turned, &b)? / floor);
            if worst > REVOLUTION_TOLERANCE {
                break;
            }
        }
        if worst <= REVOLUTION_TOLERANCE {
            return Ok(Some(Revolution { axis: axis.into_inner(), centre, symmetry_ratio: worst }));
        }
    }
    Ok(None)
}

/// The widest direction of `points` across `axis` (unit): the largest principal axis of the points projected on
/// the plane perpendicular to it, when its variance is at least [`CONTACT_ELONGATION`] times the other's.
fn widest_across(points: &[Point3<f64>], axis: &Vector3<f64>) -> Option<Vector3<f64>> {
    if points.len() < 3 {
        return None;
    }
    let helper = if axis.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = axis.cross(&helper).normalize();
    let v = axis.cross(&u);
    let c = centroid(points.iter().copied());
    let (mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0);
    for p in points {
        let d = p - c;
        let (x, y) = (d.dot(&u), d.dot(&v));
        suu += x * x;
        suv += x * y;
        svv += y * y;
    }
    let mean = 0.5 * (suu + svv);
    let root = (0.25 * (suu - svv).powi(2) + suv * suv).sqrt();
    let (l1, l2) = (mean + root, mean - root);
    if !(l1 > 0.0 && l1 >= CONTACT_ELONGATION * l2.max(0.0)) {
        return None;
    }
    let theta = 0.5 * (2.0 * suv).atan2(suu - svv);
    Some(u * theta.cos() + v * theta.sin())
}

/// `mapping` turned by `angle` about the line through `centre` along `axis` (source frame).
fn rolled(mapping: &ScaledMapping, axis: &Vector3<f64>, centre: &Point3<f64>, angle: f64) -> ScaledMapping {
    let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), angle);
    let turn = Isometry3::from_parts(Translation3::from(centre.coords - q * centre.coords), q);
    ScaledMapping { t_src_frame: turn * mapping.t_src_frame, ..*mapping }
}

impl ThreeStepAlignment {
    /// Step 1's free roll (see [`FreeRoll`]): when the source is a body of revolution about a box axis, `best` turned
    /// about it so that the substitute's contact area's widest direction across the axis (under the rigid rotation)
    /// lies on the source's. Of the two such rolls (a half turn apart) the admissible one with the better score on
    /// `score_points` is kept (ties: the smaller turn). Up to four passes, since the substitute's contact area moves with
    /// the roll. `None` when the source is not a body of revolution; an angle of 0 when a contact area is round or
    /// no roll keeps the priors that `best` keeps.
    pub(super) fn free_roll(
        &self,
        best: ScaledMapping,
        g: &Problem,
    ) -> Result<(ScaledMapping, Option<FreeRoll>), AlignmentError> {
        let Some(Revolution { axis, centre, symmetry_ratio }) =
            revolution_axis(g.source.points, &g.obb_src, self.score_points)?
        else {
            return Ok((best, None));
        };
        let mut current = best;
        let mut total = 0.0;
        let Some(e_src) = widest_across(g.source_contact, &axis) else {
            return Ok((best, Some(FreeRoll { axis, angle: 0.0, symmetry_ratio })));
        };
        for _ in 0..4 {
            let section = self.contact_section(&current, &axis, g)?;
            let Some(e_sub) = widest_across(&section, &axis) else { break };
            let phi = axis.dot(&e_sub.cross(&e_src)).atan2(e_sub.dot(&e_src));
            let mut pick: Option<RollCandidate> = None;
            for a in [angle::wrap_exact(phi), angle::wrap_exact(phi + std::f64::consts::PI)] {
                let m = rolled(&current, &axis, &centre, a);
                if !self.admissible(&m, g.source, g.substitute, g.role, g.diagonal, &g.c_src) {
                    continue;
                }
                let s = g.score(self.score_points, &m)?;
                if pick
                    .as_ref()
                    .is_none_or(|p| s < p.score - 1e-12 || ((s - p.score).abs() <= 1e-12 && a.abs() < p.angle.abs()))
                {
                    pick = Some(RollCandidate { score: s, angle: a, mapping: m });
                }
            }
            let Some(RollCandidate { angle: a, mapping: m, .. }) = pick else { break };
            current = m;
            total = angle::wrap_exact(total + a);
            if a.abs() < 1f64.to_radians() {
                break;
            }
        }
        Ok((current, Some(FreeRoll { axis, angle: total, symmetry_ratio })))
    }

    /// The substitute's cross-section at its contact area under `current`, rotated into the source's frame: its
    /// points within the area's span along `axis`, and `contact_distance` more. A contact area found by proximity is a
    /// patch of the face whose outline follows the source's, while the face itself says how the substitute spreads.
    fn contact_section(
        &self,
        current: &ScaledMapping,
        axis: &Vector3<f64>,
        g: &Problem,
    ) -> Result<Vec<Point3<f64>>, AlignmentError> {
        let sub = g.substitute.points;
        let contact = self.mapped_contact(g.source_contact, sub, current)?.contact;
        let r = current.rotation();
        let along = |p: &Point3<f64>| axis.dot(&(r * p.coords));
        let (lo, hi) = contact.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
            let t = along(&sub[i]);
            (lo.min(t), hi.max(t))
        });
        Ok(sub
            .iter()
            .filter(|p| (lo - self.contact_distance..=hi + self.contact_distance).contains(&along(p)))
            .map(|p| r * p)
            .collect())
    }
}
