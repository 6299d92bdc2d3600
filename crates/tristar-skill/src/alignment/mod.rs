//! The three-step alignment of a source object onto a substitute (paper 2.3.1): the mapping `t_src_sub` (the
//! substitute's frame in the source's) and the substitute's contact area.
//!
//! 1. **Global**: both point sets are centred and put into their minimum-volume boxes
//!    ([`tristar_percept::bbox::min_volume_obb`]); each of the 24 proper orientations of the substitute's box onto
//!    the source's (the authors' code tried 12) is tried with the substitute scaled per axis to the source's box,
//!    and scored by the *symmetric* mean nearest-neighbour distance (see [`ThreeStepAlignment::score_points`]).
//!    The best gives contact area 1: the substitute points within `contact_distance` (3 mm, the code's) of a
//!    source contact point, kept when it has more than `min_contact_points` (5). The segment holding it is the
//!    substitute's action part, or the contact area itself when no segment holds `action_part_share` (80 %) of it.
//! 2. **Local**: the two action parts aligned with a uniform scale (ratio of the longest box sides) and
//!    tristar-percept's registration (FPFH + RANSAC, then point-to-plane ICP), giving contact area 2.
//! 3. **Choose**: the candidate whose contact area is the more similar to the source's (the symmetric mean
//!    nearest-neighbour distance between the two contact areas under the candidate's scaled mapping; smaller is
//!    better, a tie goes to step 1).
//!
//! The returned mapping is rigid: the candidate's rotation, translated so that the substitute's contact area
//! centroid lands on the source's (the code's `step_7_align_tools`), or, for skills whose motion reaches the table,
//! so that along gravity the substitute reaches as far as the source ([`Placement`],
//! [`ThreeStepAlignment::align_placed`]). Manipulanda ([`ObjectRole::Manipulandum`])
//! use the contact area as the action part (paper; the code used the whole object).
//!
//! Why symmetric: a one-sided score (source → substitute, the code's) is small for any substitute that covers
//! the source, however much of it sticks out where the source has nothing (a long blade mapped across a short
//! head); the reverse alone forgives missing parts. After per-axis scaling both sets fill the same box, so a
//! wrong orientation shows up in one of the two directions, and the symmetric (chamfer) mean sees both.
//!
//! The code follows the steps: `global` (step 1) with its near-tie refinement (`near_tie`) and free roll
//! (`free_roll`), `local` (step 2), `choose` (step 3); `object` holds the objects, the scaled mapping and the
//! placement, `contact` the contact areas and action parts, `priors` the priors a mapping must keep.

mod choose;
mod contact;
mod error;
mod free_roll;
mod global;
mod local;
mod near_tie;
mod object;
mod priors;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;
use tristar_percept::bbox::{Obb, min_volume_obb_of_subset};

pub use error::AlignmentError;
pub use free_roll::{CONTACT_ELONGATION, FreeRoll, REVOLUTION_TOLERANCE, ROLL_EXTENT_RATIO};
pub use local::LocalRegistration;
pub use near_tie::{FACE_TOLERANCE, NearTie, NearTieRefinement};
pub use object::{AlignmentObject, LOWEST_SHARE, ObjectRole, Placement, ScaledMapping, lowest_along};
pub use priors::ANCHOR_DIRECTION_TOLERANCE;

use near_tie::default_near_tie;
use object::centroid;

/// Which step of the alignment gave the chosen mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AlignmentStep {
    /// Step 1, the whole objects in their boxes.
    Global,
    /// Step 2, the action parts registered.
    Local,
}

/// The three-step alignment's parameters (paper 2.3.1; defaults from the authors' code where it has them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThreeStepAlignment {
    /// A substitute point belongs to a contact area when it is this close to a source contact point (m).
    /// Default 3 mm (the code's `_get_contact_surface`).
    pub contact_distance: f64,
    /// A contact area must have more than this many points. Default 5 (the code).
    pub min_contact_points: usize,
    /// The action part is the segment holding the contact area when it holds at least this share of it, otherwise
    /// the contact area itself. Default 0.8 (the code).
    pub action_part_share: f64,
    /// How many points of each set (an even stride) score the 24 orientations of step 1. Default 500.
    pub score_points: usize,
    /// Step 2.
    pub local: LocalRegistration,
    /// Manipulanda rest on the table in both the source's and the substitute's frames with this direction up
    /// (in each object's own frame); when set, a manipulandum's mapping must keep it up within 45° (a bowl is not
    /// aligned upside down, a drum not on its side). `None`: no constraint (the paper's purely geometric rule).
    #[serde(default)]
    pub manipulandum_up: Option<Vector3<f64>>,
    /// When both objects have an [`AlignmentObject::anchor`], a mapping must bring the substitute's within this
    /// share of the source's box diagonal of the source's anchor. Default 0.25.
    #[serde(default = "default_anchor_share")]
    pub anchor_share: f64,
    /// Step 1's near-tie refinement ([`NearTieRefinement`]); `None`: the best box orientation as it is.
    #[serde(default = "default_near_tie")]
    pub near_tie: Option<NearTieRefinement>,
}

fn default_anchor_share() -> f64 {
    0.25
}

impl Default for ThreeStepAlignment {
    fn default() -> Self {
        Self {
            contact_distance: 3e-3,
            min_contact_points: 5,
            action_part_share: 0.8,
            score_points: 500,
            local: LocalRegistration::default(),
            manipulandum_up: None,
            anchor_share: default_anchor_share(),
            near_tie: default_near_tie(),
        }
    }
}

/// One step's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlignmentCandidate {
    /// Which step.
    pub step: AlignmentStep,
    /// The scaled mapping the step found.
    pub mapping: ScaledMapping,
    /// The rigid mapping: the mapping's rotation, with the contact centroids made to coincide.
    pub t_src_sub: Pose,
    /// The substitute's contact area (indices into its points, sorted).
    pub contact: Vec<usize>,
    /// The step's own alignment score: step 1 the symmetric mean NN distance of the whole objects (on the
    /// `score_points` subsets), step 2 the RMSE of the registration's inliers (m).
    pub alignment_score: f64,
    /// The similarity of the contact areas (m, smaller is better): the symmetric mean NN distance between the
    /// source's contact area and this one under `mapping`. Infinite when the area is too small.
    pub similarity: f64,
}

/// The outcome of [`ThreeStepAlignment::align`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlignmentResult {
    /// The substitute's frame in the source's: `t_srctool_subtool` or `t_srcman_subman`.
    pub t_src_sub: Pose,
    /// The substitute's contact area (indices into its points, sorted).
    pub contact: Vec<usize>,
    /// The step that was chosen.
    pub chosen: AlignmentStep,
    /// Step 1's candidate.
    pub global: AlignmentCandidate,
    /// Step 2's candidate, or why it failed.
    pub local: Result<AlignmentCandidate, String>,
    /// The source's action part (indices into its points).
    pub source_action_part: Vec<usize>,
    /// The substitute's action part (indices into its points).
    pub substitute_action_part: Vec<usize>,
    /// Why step 2 could not register the action parts, when they came from a segmentation and step 2 then
    /// registered the whole objects instead (`local` is that registration). `None` otherwise.
    #[serde(default)]
    pub local_fallback: Option<String>,
    /// When the source is a body of revolution about one of its box axes, the roll about that axis that step 1
    /// chose from the contact areas (see [`FreeRoll`]); `None` when the source's shape fixes every rotation.
    #[serde(default)]
    pub free_roll: Option<FreeRoll>,
    /// Step 1's near ties, refined ([`NearTieRefinement`]): the winner first. Empty without the refinement or
    /// when no other orientation came within its ratio of the winner.
    #[serde(default)]
    pub near_ties: Vec<NearTie>,
}

/// Each object's box (step 1's and step 2's) takes its axes from an even subset of this many of its points (the
/// box search is the costly part); its centre and extents are measured on all of them
/// ([`tristar_percept::bbox::min_volume_obb_of_subset`]).
pub const BOX_POINTS: usize = 600;

/// One alignment problem as the steps see it: the objects, the source's contact area (its points), where the rigid
/// mapping puts the substitute, and both objects' boxes.
struct Problem<'a> {
    source: &'a AlignmentObject<'a>,
    source_contact: &'a [Point3<f64>],
    substitute: &'a AlignmentObject<'a>,
    role: ObjectRole,
    placement: &'a Placement,
    /// The source's box ([`BOX_POINTS`]).
    obb_src: Obb,
    /// The substitute's box.
    obb_sub: Obb,
    /// The source box's diagonal (m).
    diagonal: f64,
    /// The centroid of the source's contact area.
    c_src: Point3<f64>,
}

impl ThreeStepAlignment {
    fn check(&self) -> Result<(), AlignmentError> {
        if !(self.contact_distance.is_finite() && self.contact_distance > 0.0) {
            return Err(AlignmentError::InvalidParameter { name: "contact_distance", expected: "a distance > 0 m" });
        }
        if !(self.action_part_share > 0.0 && self.action_part_share <= 1.0) {
            return Err(AlignmentError::InvalidParameter { name: "action_part_share", expected: "a share in (0, 1]" });
        }
        if self.score_points < 10 {
            return Err(AlignmentError::InvalidParameter { name: "score_points", expected: "at least 10" });
        }
        let l = &self.local;
        if !(l.voxel_fraction.is_finite() && l.voxel_fraction > 0.0) || l.ransac_iterations == 0 {
            return Err(AlignmentError::InvalidParameter {
                name: "local",
                expected: "a voxel fraction > 0 and at least one RANSAC iteration",
            });
        }
        Ok(())
    }

    /// Aligns `substitute` onto `source`, whose contact area is `source_contact` (indices into its points), with
    /// the contact areas' centroids made to coincide ([`Placement::ContactCentroid`]).
    pub fn align(
        &self,
        source: &AlignmentObject,
        source_contact: &[usize],
        substitute: &AlignmentObject,
        role: ObjectRole,
    ) -> Result<AlignmentResult, AlignmentError> {
        self.align_placed(source, source_contact, substitute, role, &Placement::ContactCentroid)
    }

    /// [`ThreeStepAlignment::align`] with the rigid mapping's translation chosen by `placement`. The steps' scores
    /// use the scaled mappings and do not depend on it; step 1's test of a tool's other face measures the contact
    /// area as executed, placed by it ([`NearTieRefinement`]).
    pub fn align_placed(
        &self,
        source: &AlignmentObject,
        source_contact: &[usize],
        substitute: &AlignmentObject,
        role: ObjectRole,
        placement: &Placement,
    ) -> Result<AlignmentResult, AlignmentError> {
        let src_contact = self.checked_contact(source, source_contact, substitute)?;
        let obb_src = min_volume_obb_of_subset(source.points, BOX_POINTS)?;
        let obb_sub = min_volume_obb_of_subset(substitute.points, BOX_POINTS)?;
        let p = Problem {
            source,
            source_contact: &src_contact,
            substitute,
            role,
            placement,
            obb_src,
            obb_sub,
            diagonal: 2.0 * obb_src.half_extents.norm(),
            c_src: centroid(src_contact.iter().copied()),
        };
        let all_sub: Vec<usize> = (0..substitute.points.len()).collect();

        // Step 1.
        let step1 = self.global_step(&p)?;
        let contact1 = self.contact_area(&src_contact, &step1.mapped, &all_sub)?;
        let global = AlignmentCandidate {
            step: AlignmentStep::Global,
            mapping: step1.mapping,
            t_src_sub: placement.rigid(&step1.mapping, source.points, &src_contact, substitute.points, &contact1),
            similarity: self.similarity(&src_contact, &step1.mapped, &contact1),
            contact: contact1,
            alignment_score: step1.score,
        };
        let source_action_part = self.action_part(source, source_contact, role);
        let substitute_action_part = if global.contact.len() > self.min_contact_points {
            self.action_part(substitute, &global.contact, role)
        } else {
            all_sub
        };

        // Step 2.
        let local = self.local_with_fallback(&p, &source_action_part, &substitute_action_part);

        // Step 3.
        let chosen = self.choose(&global, &local.candidate)?;
        let (t_src_sub, contact, chosen) = (chosen.t_src_sub, chosen.contact.clone(), chosen.step);
        Ok(AlignmentResult {
            t_src_sub,
            contact,
            chosen,
            global,
            local: local.candidate,
            source_action_part,
            substitute_action_part,
            local_fallback: local.fallback,
            free_roll: step1.free_roll,
            near_ties: step1.near_ties,
        })
    }

    /// The inputs checked, and the source's contact area as points.
    fn checked_contact(
        &self,
        source: &AlignmentObject,
        source_contact: &[usize],
        substitute: &AlignmentObject,
    ) -> Result<Vec<Point3<f64>>, AlignmentError> {
        self.check()?;
        source.check("source")?;
        substitute.check("substitute")?;
        if let Some(&index) = source_contact.iter().find(|&&i| i >= source.points.len()) {
            return Err(AlignmentError::ContactIndex { index, len: source.points.len() });
        }
        if source_contact.len() <= self.min_contact_points {
            return Err(AlignmentError::TooFewPoints {
                object: "source contact area",
                found: source_contact.len(),
                needed: self.min_contact_points + 1,
            });
        }
        Ok(source_contact.iter().map(|&i| source.points[i]).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A segmentation whose action part cannot be registered (a segment of a dozen points) sends step 2 to the
    /// whole objects, and says why; without segments step 2 never falls back.
    #[test]
    fn step_two_falls_back_to_the_whole_objects_when_the_parts_cannot_be_registered() {
        let mesh = tristar_percept::segmentation::voxel::voxel_boxes_mesh(
            &[
                (Point3::new(0.0, 0.0, 0.0), Vector3::repeat(0.06)),
                (Point3::new(0.0, 0.0, 0.09), Vector3::new(0.01, 0.01, 0.12)),
            ],
            0.005,
        )
        .unwrap();
        let points = tristar_percept::sampling::sample_uniform(&mesh, 2000, 5).unwrap().points().to_vec();
        let top = Point3::new(0.0, 0.0, 0.15);
        let contact: Vec<usize> = (0..points.len()).filter(|&i| (points[i] - top).norm() < 0.004).collect();
        assert!(contact.len() > 5, "{}", contact.len());
        let labels: Vec<usize> = points.iter().map(|p| usize::from((p - top).norm() < 0.008)).collect();
        let source = AlignmentObject::new(&points);
        let params = ThreeStepAlignment::default();
        let plain = params.align(&source, &contact, &AlignmentObject::new(&points), ObjectRole::Tool).unwrap();
        assert!(plain.local_fallback.is_none());
        let segmented = AlignmentObject::with_segments(&points, &labels);
        let r = params.align(&source, &contact, &segmented, ObjectRole::Tool).unwrap();
        let part = labels.iter().filter(|&&l| l == 1).count();
        assert_eq!(r.substitute_action_part.len(), part, "the action part is the small segment");
        assert!(r.local_fallback.is_some(), "{:?}", r.local);
        // The whole objects were registered instead: the same step 2 as without segments.
        assert_eq!(r.local.as_ref().map(|l| l.t_src_sub).ok(), plain.local.as_ref().map(|l| l.t_src_sub).ok());
    }
}
