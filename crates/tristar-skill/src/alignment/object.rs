//! The objects of the three-step alignment (paper 2.3.1) and what it maps between them: an object's points,
//! segments and anchor, its role, the scaled mapping of the substitute into the source's frame, and where the rigid
//! mapping that the robot executes puts the substitute ([`Placement`]).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::{Pose, so3};

use super::AlignmentError;

/// Whether an object is a tool (action part: a segment) or a manipulandum (action part: the contact area).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObjectRole {
    /// A tool: the action part is the segment that holds the contact area.
    Tool,
    /// A manipulandum: the action part is the contact area (paper 2.3.1).
    Manipulandum,
}

/// Where the rigid mapping puts the substitute (its translation; the rotation is the chosen candidate's).
///
/// The paper and the authors' code (`step_7_align_tools`) make the contact areas' centroids coincide. That is
/// right where the skill's motion is about the contact itself (a strike, a stir). A skill whose motion reaches the
/// surface the manipulandum rests on (a scoop slides its cup along the table under the object, a cut presses its
/// edge down to the table) was demonstrated for the source's extent along gravity: a substitute whose contact area
/// is bigger, deeper or placed otherwise on it (a bigger bowl, a lower blade) then reaches below where the source
/// reached, into the table. Those placements keep the centroids across `down` and, along it, what the source kept.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Placement {
    /// The contact areas' centroids coincide (the paper; the default).
    ContactCentroid,
    /// Across `down` (a direction in the source's frame) the contact areas' centroids coincide; along it, their
    /// lowest points ([`lowest_along`]): a scoop's cup bottom at the source cup's, a blade's edge at the source
    /// edge's height. For tools whose motion reaches the support.
    ContactLowest {
        /// The direction of gravity in the source's frame (need not be unit).
        down: Vector3<f64>,
    },
    /// Across `down` the contact areas' centroids coincide; along it, the whole objects' lowest points (their
    /// supports), and the rotation is reduced to its turn about `down` ([`so3::twist_about`]): the source manipulandum
    /// that the substitute stands for rests upright on the same table (a duck mapped onto a die with a 52° tilt
    /// had its tail 9 mm under the table). For manipulanda of skills whose motion reaches the support.
    SupportLowest {
        /// The direction of gravity in the source's frame (need not be unit).
        down: Vector3<f64>,
    },
}

/// The share of a point set that [`lowest_along`] treats as its extreme: the lowest point is the level below which
/// this share of the points lie, so that one stray sample (a scan's) does not set it. On a hemisphere of radius r
/// sampled evenly, 1 % of the points lie within 0.01 r of its bottom (0.4 mm on a 4 cm cup).
pub const LOWEST_SHARE: f64 = 0.01;

/// How far `points` reach along `down` (unit): the level along it that [`LOWEST_SHARE`] of the points pass (m,
/// as `p · down`). `None` for no points.
pub fn lowest_along<'p>(points: impl Iterator<Item = &'p Point3<f64>>, down: &Vector3<f64>) -> Option<f64> {
    let mut d: Vec<f64> = points.map(|p| p.coords.dot(down)).collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(|a, b| b.total_cmp(a));
    let k = ((LOWEST_SHARE * d.len() as f64).floor() as usize).min(d.len() - 1);
    Some(d[k])
}

impl Placement {
    /// The rigid mapping of a scaled one: its rotation, translated as this placement says.
    pub(super) fn rigid(
        &self,
        mapping: &ScaledMapping,
        source: &[Point3<f64>],
        source_contact: &[Point3<f64>],
        sub_points: &[Point3<f64>],
        contact: &[usize],
    ) -> Pose {
        let r = match self {
            // Both rest on the table: the mapping between them turns about the vertical only.
            Placement::SupportLowest { down } => so3::twist_about(&mapping.rotation(), down),
            _ => mapping.rotation(),
        };
        let c_src = centroid(source_contact.iter().copied());
        let c_sub = if contact.is_empty() {
            // No area: keep the mapping's own placement of the substitute's centroid.
            let c = centroid(sub_points.iter().copied());
            return Isometry3::from_parts(Translation3::from(mapping.apply(&c).coords - r * c.coords), r);
        } else {
            centroid(contact.iter().map(|&i| sub_points[i]))
        };
        let t = c_src.coords - r * c_sub.coords;
        let (down, src, sub): (Vector3<f64>, Vec<Point3<f64>>, Vec<Point3<f64>>) = match self {
            Placement::ContactCentroid => return Isometry3::from_parts(Translation3::from(t), r),
            Placement::ContactLowest { down } => (
                *down,
                source_contact.to_vec(),
                contact.iter().map(|&i| Point3::from(r * sub_points[i].coords)).collect(),
            ),
            Placement::SupportLowest { down } => {
                (*down, source.to_vec(), sub_points.iter().map(|p| Point3::from(r * p.coords)).collect())
            }
        };
        let Some(d) = down.try_normalize(1e-12) else { return Isometry3::from_parts(Translation3::from(t), r) };
        match (lowest_along(src.iter(), &d), lowest_along(sub.iter(), &d)) {
            // Along `down`, the substitute (rotated, then moved by t) reaches as far as the source.
            (Some(e_src), Some(e_sub)) => {
                let t = t - d * t.dot(&d) + d * (e_src - e_sub);
                Isometry3::from_parts(Translation3::from(t), r)
            }
            _ => Isometry3::from_parts(Translation3::from(t), r),
        }
    }
}

/// An object to align: surface points in its own frame and, optionally, a segment label per point (from
/// [`tristar_percept::segmentation`]). Without labels the whole object is one segment.
#[derive(Debug, Clone, Copy)]
pub struct AlignmentObject<'a> {
    /// Surface points, in the object's frame (m).
    pub points: &'a [Point3<f64>],
    /// A segment label per point.
    pub segments: Option<&'a [usize]>,
    /// A point known to correspond between source and substitute, in the object's frame: for tools, where the
    /// gripper holds it (both tools are grasped by their handles). When both objects have one, orientations that
    /// put the substitute's anchor far from the source's are not considered (see [`ThreeStepAlignment`](super::ThreeStepAlignment)).
    pub anchor: Option<Point3<f64>>,
}

impl<'a> AlignmentObject<'a> {
    /// An object without segments.
    pub fn new(points: &'a [Point3<f64>]) -> Self {
        Self { points, segments: None, anchor: None }
    }

    /// An object with a segment label per point.
    pub fn with_segments(points: &'a [Point3<f64>], segments: &'a [usize]) -> Self {
        Self { points, segments: Some(segments), anchor: None }
    }

    /// The same object with a known corresponding point (a tool's grasp point).
    pub fn with_anchor(self, anchor: Point3<f64>) -> Self {
        Self { anchor: Some(anchor), ..self }
    }

    pub(super) fn check(&self, object: &'static str) -> Result<(), AlignmentError> {
        if self.points.len() < 3 {
            return Err(AlignmentError::TooFewPoints { object, found: self.points.len(), needed: 3 });
        }
        if let Some(index) = self.points.iter().position(|p| !p.coords.iter().all(|x| x.is_finite())) {
            return Err(AlignmentError::NonFinite { object, index });
        }
        if let Some(s) = self.segments
            && s.len() != self.points.len()
        {
            return Err(AlignmentError::SegmentLength { object, found: s.len(), expected: self.points.len() });
        }
        Ok(())
    }
}

/// A scaled mapping of substitute points into the source frame: `p_src = t_src_frame · (scale ⊙ (t_frame_sub ·
/// p_sub))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScaledMapping {
    /// The scaled frame in the source frame.
    pub t_src_frame: Pose,
    /// Per-axis scale in the scaled frame (uniform for step 2).
    pub scale: Vector3<f64>,
    /// The substitute frame in the scaled frame.
    pub t_frame_sub: Pose,
}

impl ScaledMapping {
    /// A substitute point in the source frame.
    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        self.t_src_frame * Point3::from((self.t_frame_sub * p).coords.component_mul(&self.scale))
    }

    /// The substitute point that [`Self::apply`] maps onto `p` (a source-frame point).
    pub fn invert(&self, p: &Point3<f64>) -> Point3<f64> {
        let scaled = (self.t_src_frame.inverse() * p).coords;
        let unscaled = scaled.zip_map(&self.scale, |x, s| if s.abs() > 1e-12 { x / s } else { x });
        self.t_frame_sub.inverse() * Point3::from(unscaled)
    }

    /// The rotation part, substitute frame to source frame.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        self.t_src_frame.rotation * self.t_frame_sub.rotation
    }
}

/// The centroid of `points` (the origin for none).
pub(super) fn centroid(points: impl Iterator<Item = Point3<f64>>) -> Point3<f64> {
    tristar_percept::cloud::centroid(points).unwrap_or_else(Point3::origin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_mapping_composes_rotation_scale_and_translation() {
        let m = ScaledMapping {
            t_src_frame: Pose::translation(1.0, 0.0, 0.0),
            scale: Vector3::new(2.0, 3.0, 4.0),
            t_frame_sub: Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
            ),
        };
        // (1, 0, 0) turns to (0, 1, 0), scales to (0, 3, 0), moves to (1, 3, 0).
        let p = m.apply(&Point3::new(1.0, 0.0, 0.0));
        assert!((p - Point3::new(1.0, 3.0, 0.0)).norm() < 1e-12);
    }
}
