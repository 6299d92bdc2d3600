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

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;
use tristar_percept::bbox::{Obb, min_volume_obb, proper_axis_orderings};
use tristar_percept::filter::voxel_down_sample;
use tristar_percept::normals::{NormalOrientation, with_estimated_normals};
use tristar_percept::registration::icp::rigid_from_pairs;
use tristar_percept::registration::{
    Fpfh, FpfhParams, IcpParams, RansacParams, compute_fpfh, icp_point_to_plane, register_ransac,
};
use tristar_percept::{KdTree, PerceptError, PointCloud};

/// Why an alignment could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum AlignmentError {
    /// A point set is too small (a box needs 3 points; an area more than `min_contact_points`).
    #[error("{object}: {found} points, need at least {needed}")]
    TooFewPoints {
        /// Which set.
        object: &'static str,
        /// Points given.
        found: usize,
        /// Points needed.
        needed: usize,
    },
    /// A point holds a NaN or an infinite coordinate.
    #[error("{object}: point {index} is not finite")]
    NonFinite {
        /// Which set.
        object: &'static str,
        /// The point.
        index: usize,
    },
    /// Segment labels do not match the points.
    #[error("{object}: {found} segment labels for {expected} points")]
    SegmentLength {
        /// Which object.
        object: &'static str,
        /// Labels given.
        found: usize,
        /// Points.
        expected: usize,
    },
    /// A contact index past the point set.
    #[error("source contact area: index {index} past the {len} source points")]
    ContactIndex {
        /// The bad index.
        index: usize,
        /// Number of source points.
        len: usize,
    },
    /// Neither step found a contact area on the substitute with enough points.
    #[error(
        "no contact area on the substitute: step 1 found {global} points and step 2 {local} within {distance} m of \
         the source's contact area (more than {needed} needed)"
    )]
    NoContactArea {
        /// Points of contact area 1.
        global: usize,
        /// Points of contact area 2.
        local: usize,
        /// The proximity threshold, m.
        distance: f64,
        /// The least count.
        needed: usize,
    },
    /// A parameter is out of range.
    #[error("alignment parameter `{name}`: expected {expected}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// tristar-percept failed (a box or a k-d tree on a degenerate set).
    #[error("perception: {0}")]
    Percept(#[from] PerceptError),
}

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
    /// supports), and the rotation is reduced to its turn about `down` ([`twist_about`]): the source manipulandum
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

/// Which step of the alignment gave the chosen mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AlignmentStep {
    /// Step 1, the whole objects in their boxes.
    Global,
    /// Step 2, the action parts registered.
    Local,
}

/// Parameters of the local step's registration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalRegistration {
    /// The voxel of the FPFH + RANSAC stage as a share of the source action part's longest box side. Default 1/22.
    pub voxel_fraction: f64,
    /// RANSAC hypothesis cap. Default 5,000 (the code: 400,000 at five voxel sizes).
    pub ransac_iterations: usize,
    /// ICP iterations of the refinement. Default 30.
    pub icp_iterations: usize,
    /// Seed of RANSAC.
    pub seed: u64,
}

impl Default for LocalRegistration {
    fn default() -> Self {
        Self { voxel_fraction: 1.0 / 22.0, ransac_iterations: 1_000, icp_iterations: 30, seed: 0 }
    }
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
    /// put the substitute's anchor far from the source's are not considered (see [`ThreeStepAlignment`]).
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

    fn check(&self, object: &'static str) -> Result<(), AlignmentError> {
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

/// One of step 1's near ties, refined ([`NearTieRefinement`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NearTie {
    /// The box orientation (index into [`proper_axis_orderings`]).
    pub orientation: usize,
    /// Its unrefined score on `score_points` (m).
    pub score: f64,
    /// The refined mapping.
    pub refined: ScaledMapping,
    /// Its score on `score_points` (m).
    pub refined_score: f64,
    /// How far the refinement turned it (rad).
    pub turn: f64,
    /// Whether the refined mapping keeps the priors as the unrefined winner does.
    pub admissible: bool,
    /// The contact-area similarity (m; [`AlignmentCandidate::similarity`]) under the winner's unrefined mapping (for
    /// the winner) or the refined one, when it was compared (a challenger clearly better in shape, or one at least
    /// as good).
    pub contact_similarity: Option<f64>,
    /// The contact area's fit as executed (m; see [`NearTieRefinement::executed_margin`]) under the refined
    /// mapping; `None` when not admissible.
    #[serde(default)]
    pub executed_fit: Option<f64>,
    /// The same under the unrefined box mapping.
    #[serde(default)]
    pub box_executed_fit: Option<f64>,
    /// Whether this tie's refined mapping replaced the winner (by the shape or contact rule, or as the tool's
    /// other face).
    pub chosen: bool,
    /// Whether this orientation's unrefined box mapping replaced the winner (by the executed fit).
    #[serde(default)]
    pub box_chosen: bool,
}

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

/// How far (rad) the direction from the contact area to the grasp point may turn under a mapping (see
/// `ThreeStepAlignment::admissible`): 45°.
pub const ANCHOR_DIRECTION_TOLERANCE: f64 = std::f64::consts::FRAC_PI_4;

/// A tie is the tool's other face (see [`NearTieRefinement`]) when it is turned from the chosen mapping by a half
/// turn within this angle (rad), about an axis within it of the grasp direction: 30°.
pub const FACE_TOLERANCE: f64 = std::f64::consts::FRAC_PI_6;

/// Neighbours per FPFH descriptor in step 2 (the nearest within the radius; `register_global` takes 100). On
/// clouds down-sampled at 1/22 of the part, 40 neighbours of a 5-voxel radius still span the part's local
/// shape, and the features cost less than half.
const FPFH_NEIGHBOURS: usize = 40;

/// Step 1's near-tie rule: orientations whose box fit is nearly as good as the best one's are refined before the
/// choice, since two tools of one kind (a handle with a cup at its end) have boxes tilted against each other by
/// 10-20°, which makes the right orientation score worse than a wrong one whose error cancels the tilt.
///
/// Every finalist of the coarse stage (the best 4 on 100-point subsets, scored again on `score_points`) with the
/// winner's admissibility whose score is within `ratio` of the winner's is refined
/// rigidly (point-to-point ICP, both directions' nearest neighbours within `distance_share` of the source box's
/// diagonal, the turn applied to the substitute before it is scaled) with the per-axis scale re-fitted to the
/// source's box after each turn, and scored again on `score_points`. The unrefined winner is kept, unchanged,
/// unless a refined challenger (keeping the priors) is clearly better by one of two measures and not worse by the
/// other: the whole-object score against the refined winner's (or the unrefined one's, the lower), and the
/// contact-area similarity to the source's (step 3's measure) against the unrefined winner's. First the best
/// whole-object fit below `margin` times the winner's, taken when its contact area is not worse; else, among those
/// that fit the whole at least as well, the most similar contact area below `contact_margin` times the winner's.
/// Where the box fit was already right nothing moves; a better fit of the whole must not be a worse fit of the part
/// that acts, and a much better fit of the part that acts decides between wholes that fit alike. The contact
/// measure's margin is the stricter: it rests on a few dozen to a few hundred points, the whole's on 500 a side.
///
/// Both measures are taken under the scaled mapping, which stretches a thin substitute to the source's box (a
/// wooden spoon's 15 mm thickness ×7.5 to a gavel head's length): there the concave side of a bowl, its rim a ring
/// round the gavel face's edge, fits better than the back, which the stretch turns into a 10 cm bulge. The robot
/// executes the rigid mapping. So, last, every tie (its box mapping and, when admissible, its refined one) is
/// measured by the contact area's fit as executed: the mean distance from the source's contact area to the
/// substitute placed rigidly (its rotation, the contact areas placed as the alignment's [`Placement`] says).
/// One below `executed_margin` times the chosen mapping's replaces it. Within the ties every shape fits alike, so
/// the part that acts, as held, decides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NearTieRefinement {
    /// A finalist's score over the winner's at most (≥ 1). Default 1.5.
    pub ratio: f64,
    /// "Clearly better" for the whole-object score: below this share of the winner's. Default 0.8.
    pub margin: f64,
    /// "Clearly better" for the contact-area similarity: below this share of the winner's. Default 0.7.
    #[serde(default = "default_contact_margin")]
    pub contact_margin: f64,
    /// "Clearly better" for the contact area's fit as executed: below this share of the chosen mapping's. Default
    /// 0.8, the whole's margin.
    #[serde(default = "default_executed_margin")]
    pub executed_margin: f64,
    /// Correspondences within this share of the source box's diagonal. Default 0.1.
    pub distance_share: f64,
    /// ICP iterations. Default 15.
    pub iterations: usize,
}

impl Default for NearTieRefinement {
    fn default() -> Self {
        Self {
            ratio: 1.5,
            margin: 0.8,
            contact_margin: default_contact_margin(),
            executed_margin: default_executed_margin(),
            distance_share: 0.1,
            iterations: 15,
        }
    }
}

fn default_contact_margin() -> f64 {
    0.7
}

fn default_executed_margin() -> f64 {
    0.8
}

fn default_near_tie() -> Option<NearTieRefinement> {
    Some(NearTieRefinement::default())
}

/// The orientations (indices) among the finalists `fine` (score, index) of the winner's admissibility whose score
/// is within `ratio` of the winner's: the winner first, then by score (ties: the lower index).
fn near_ties(fine: &[(f64, usize)], ok: &[bool], winner: usize, ratio: f64) -> Vec<usize> {
    let s_w = fine.iter().find(|c| c.1 == winner).map(|c| c.0).unwrap_or(f64::INFINITY);
    let mut others: Vec<(f64, usize)> =
        fine.iter().copied().filter(|c| c.1 != winner && ok[c.1] == ok[winner] && c.0 <= ratio * s_w).collect();
    others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    std::iter::once(winner).chain(others.into_iter().map(|c| c.1)).collect()
}

/// A step-1 mapping with the substitute turned by `r_frame_sub` into the source box's frame and scaled per axis so
/// that its extents along the box's axes are the source's (centred on the box).
fn refit_scale(
    m: &ScaledMapping,
    h_src: &Vector3<f64>,
    sub: &[Point3<f64>],
    r_frame_sub: UnitQuaternion<f64>,
) -> ScaledMapping {
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    let r = r_frame_sub.to_rotation_matrix().into_inner();
    for p in sub {
        let l = r * p.coords;
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    let (c, h) = ((hi + lo) / 2.0, (hi - lo) / 2.0);
    let scale = h_src.zip_map(&h, |a, b| if b > 1e-12 { a / b } else { 1.0 });
    ScaledMapping {
        t_src_frame: m.t_src_frame,
        scale,
        t_frame_sub: Isometry3::from_parts(Translation3::from(-c), r_frame_sub),
    }
}

/// `m` refined by rigid point-to-point ICP on even 300-point subsets, the per-axis scale re-fitted
/// after each turn ([`NearTieRefinement`]).
fn refine_mapping(
    source: &[Point3<f64>],
    substitute: &[Point3<f64>],
    m: &ScaledMapping,
    h_src: &Vector3<f64>,
    max_distance: f64,
    iterations: usize,
) -> Result<ScaledMapping, AlignmentError> {
    const REFINE_POINTS: usize = 300;
    const REFIT_POINTS: usize = 1000;
    let src = stride_subset(source, REFINE_POINTS);
    let sub = stride_subset(substitute, REFINE_POINTS);
    // The extents while turning on an even subset (the scale moves by well under 1 %), on all points at the end.
    let fit = stride_subset(substitute, REFIT_POINTS);
    let src_tree = KdTree::new(&src)?;
    let b = m.t_src_frame.rotation;
    let mut r_fs = m.t_frame_sub.rotation;
    let mut cur = *m;
    for _ in 0..iterations {
        let mapped: Vec<Point3<f64>> = sub.iter().map(|p| cur.apply(p)).collect();
        let tree = KdTree::new(&mapped)?;
        let (mut from, mut to) = (Vec::new(), Vec::new());
        for q in &mapped {
            if let Some(n) = src_tree.nearest_within(q, max_distance) {
                from.push(*q);
                to.push(src[n.index]);
            }
        }
        for s in &src {
            if let Some(n) = tree.nearest_within(s, max_distance) {
                from.push(mapped[n.index]);
                to.push(*s);
            }
        }
        let Some(d) = rigid_from_pairs(&from, &to) else { break };
        // The turn in the box's frame, applied to the substitute before it is scaled; the box centres stay put.
        r_fs = b.inverse() * d.rotation * b * r_fs;
        cur = refit_scale(m, h_src, &fit, r_fs);
        if d.rotation.angle() < 1e-4 {
            break;
        }
    }
    // The extents on all the points once the turn is found.
    Ok(refit_scale(m, h_src, substitute, r_fs))
}

/// Step 1's outcome: the mapping, its score, the mapped substitute points, and the two boxes.
type GlobalStep = (ScaledMapping, f64, Vec<Point3<f64>>, Obb, Obb, Option<FreeRoll>, Vec<NearTie>);

/// What step 1's near-tie choice works on: the objects, the 24 box mappings with their admissibility, the finalists'
/// scores (score, orientation) and the winner among them.
struct Finalists<'a> {
    source: &'a AlignmentObject<'a>,
    source_contact: &'a [Point3<f64>],
    substitute: &'a AlignmentObject<'a>,
    role: ObjectRole,
    placement: &'a Placement,
    mappings: &'a [ScaledMapping],
    ok: &'a [bool],
    fine: &'a [(f64, usize)],
    winner: usize,
    h_src: Vector3<f64>,
    diagonal: f64,
    c_src: Point3<f64>,
}

fn stride_subset(points: &[Point3<f64>], n: usize) -> Vec<Point3<f64>> {
    if points.len() <= n {
        return points.to_vec();
    }
    (0..n).map(|i| points[i * points.len() / n]).collect()
}

fn mean_nn(from: &[Point3<f64>], to: &KdTree) -> f64 {
    from.iter().map(|p| to.nearest(p).distance_squared.max(0.0).sqrt()).sum::<f64>() / from.len().max(1) as f64
}

/// The symmetric mean nearest-neighbour distance between two non-empty point sets (m).
pub fn symmetric_mean_distance(a: &[Point3<f64>], b: &[Point3<f64>]) -> Result<f64, AlignmentError> {
    let ta = KdTree::new(a)?;
    let tb = KdTree::new(b)?;
    Ok(0.5 * (mean_nn(a, &tb) + mean_nn(b, &ta)))
}

fn centroid(points: impl Iterator<Item = Point3<f64>>) -> Point3<f64> {
    let (s, n) = points.fold((Vector3::zeros(), 0usize), |(s, n), p| (s + p.coords, n + 1));
    Point3::from(s / n.max(1) as f64)
}

/// The minimum-volume box's axes from an even subset of at most `SUBSET_OBB` points (the box search is the costly
/// part), with the centre and extents then measured on all points along those axes, longest first.
pub fn fast_obb(points: &[Point3<f64>]) -> Result<Obb, AlignmentError> {
    const SUBSET_OBB: usize = 600;
    let sub = stride_subset(points, SUBSET_OBB);
    let obb = min_volume_obb(&sub)?;
    if sub.len() == points.len() {
        return Ok(obb);
    }
    let r = obb.t_world_box.rotation;
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for p in points {
        let l = r.inverse() * p.coords;
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    let half = (hi - lo) / 2.0;
    let centre = r * ((hi + lo) / 2.0);
    // The subset's order of the axes holds unless the full extents swap two of them; re-sort then.
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| half[b].total_cmp(&half[a]).then(a.cmp(&b)));
    let m = r.to_rotation_matrix().into_inner();
    let (a0, a1) = (m.column(idx[0]).into_owned(), m.column(idx[1]).into_owned());
    let rm = nalgebra::Matrix3::from_columns(&[a0, a1, a0.cross(&a1)]);
    let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(rm));
    Ok(Obb {
        t_world_box: Isometry3::from_parts(Translation3::from(centre), rot),
        half_extents: Vector3::new(half[idx[0]], half[idx[1]], half[idx[2]]),
    })
}

fn longest_side(points: &[Point3<f64>]) -> Result<f64, AlignmentError> {
    Ok(2.0 * fast_obb(points)?.half_extents.x)
}

/// The second of two disjoint even subsets of `n` points (the first is [`stride_subset`]'s): the points half a
/// stride further on.
fn offset_subset(points: &[Point3<f64>], n: usize) -> Vec<Point3<f64>> {
    let n = n.min(points.len() / 2).max(1);
    (0..n).map(|i| points[((2 * i + 1) * points.len() / (2 * n)).min(points.len() - 1)]).collect()
}

/// The axis (unit, in the points' frame), a point on it and the ratio of [`REVOLUTION_TOLERANCE`] about which
/// `points` are a body of revolution, or `None`. Only box axes whose two other extents are within
/// [`ROLL_EXTENT_RATIO`] are tested, and each as the principal axis of all the points nearest to it, through their
/// centroid (a body of revolution's axis is a principal axis and holds its centroid): the box's axes come from a
/// subset and may be a degree off, which turns the ends of a 30 cm stick by millimetres.
type Revolution = (Vector3<f64>, Point3<f64>, f64);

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
    let (ta, tb) = (KdTree::new(&a)?, KdTree::new(&b)?);
    let floor = 0.5 * (mean_nn(&a, &tb) + mean_nn(&b, &ta));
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
        let axis = (0..3)
            .map(|c| principal.column(c).into_owned())
            .max_by(|a, b| a.dot(&box_axis).abs().total_cmp(&b.dot(&box_axis).abs()))
            .expect("three principal axes");
        let axis = nalgebra::Unit::new_normalize(axis);
        let mut worst: f64 = 0.0;
        for deg in [30.0f64, 60.0, 90.0, 120.0, 150.0] {
            let q = UnitQuaternion::from_axis_angle(&axis, deg.to_radians());
            let turned: Vec<Point3<f64>> = a.iter().map(|p| centre + q * (p - centre)).collect();
            let tt = KdTree::new(&turned)?;
            worst = worst.max(0.5 * (mean_nn(&turned, &tb) + mean_nn(&b, &tt)) / floor);
            if worst > REVOLUTION_TOLERANCE {
                break;
            }
        }
        if worst <= REVOLUTION_TOLERANCE {
            return Ok(Some((axis.into_inner(), centre, worst)));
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

/// The part of `q` that turns about `axis` (the twist of its swing–twist decomposition): the rotation about `axis`
/// nearest to `q`. A half turn about an axis perpendicular to `axis` has no twist; the identity then.
pub fn twist_about(q: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    let Some(a) = axis.try_normalize(1e-12) else { return *q };
    let v = q.imag();
    let t = nalgebra::Quaternion::from_parts(q.w, a * v.dot(&a));
    if t.norm() < 1e-9 { UnitQuaternion::identity() } else { UnitQuaternion::from_quaternion(t) }
}

/// An angle wrapped into (−π, π].
fn wrapped(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a - t * (a / t).round();
    if w <= -std::f64::consts::PI { w + t } else { w }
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

    /// The substitute points within `contact_distance` of a source contact point, with the substitute mapped.
    /// The substitute points (among `candidates`) near the source's contact area under a mapping: each source
    /// contact point's nearest within `contact_distance`, and every candidate within it of the area. When that
    /// gives no more than `min_contact_points` (a substitute whose part is thinner than the source's, mapped by
    /// its box), the distance doubles, up to 8 times `contact_distance`, before the area counts as missing.
    fn contact_area(
        &self,
        source_contact: &[Point3<f64>],
        mapped: &[Point3<f64>],
        candidates: &[usize],
    ) -> Result<Vec<usize>, AlignmentError> {
        let pts: Vec<Point3<f64>> = candidates.iter().map(|&i| mapped[i]).collect();
        let tree = KdTree::new(&pts)?;
        let src_tree = KdTree::new(source_contact)?;
        let mut distance = self.contact_distance;
        loop {
            let mut out: Vec<usize> = source_contact
                .iter()
                .filter_map(|p| tree.nearest_within(p, distance).map(|n| candidates[n.index]))
                .collect();
            // Also every substitute point near the source area, so that a denser substitute gives a full area.
            out.extend(candidates.iter().copied().filter(|&i| src_tree.nearest_within(&mapped[i], distance).is_some()));
            out.sort_unstable();
            out.dedup();
            if out.len() > self.min_contact_points || distance >= 8.0 * self.contact_distance {
                return Ok(out);
            }
            distance *= 2.0;
        }
    }

    /// `substitute` mapped by `m`, and its contact area against the source's ([`Self::contact_area`], every point a
    /// candidate).
    fn mapped_contact(
        &self,
        source_contact: &[Point3<f64>],
        substitute: &[Point3<f64>],
        m: &ScaledMapping,
    ) -> Result<(Vec<Point3<f64>>, Vec<usize>), AlignmentError> {
        let mapped: Vec<Point3<f64>> = substitute.iter().map(|p| m.apply(p)).collect();
        let all: Vec<usize> = (0..substitute.len()).collect();
        let contact = self.contact_area(source_contact, &mapped, &all)?;
        Ok((mapped, contact))
    }

    /// The action part: the segment holding most of `contact` if it holds `action_part_share` of it, else the
    /// contact area itself.
    fn action_part(&self, object: &AlignmentObject, contact: &[usize], role: ObjectRole) -> Vec<usize> {
        if role == ObjectRole::Manipulandum {
            return contact.to_vec();
        }
        let Some(seg) = object.segments else { return (0..object.points.len()).collect() };
        let mut counts: Vec<(usize, usize)> = Vec::new();
        for &i in contact {
            match counts.iter_mut().find(|(s, _)| *s == seg[i]) {
                Some(c) => c.1 += 1,
                None => counts.push((seg[i], 1)),
            }
        }
        // Most points first, the smaller label on a tie.
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        match counts.first() {
            Some(&(s, n)) if n as f64 >= self.action_part_share * contact.len() as f64 => {
                (0..object.points.len()).filter(|&i| seg[i] == s).collect()
            }
            _ => contact.to_vec(),
        }
    }

    fn similarity(&self, source_contact: &[Point3<f64>], mapped: &[Point3<f64>], contact: &[usize]) -> f64 {
        if contact.len() <= self.min_contact_points {
            return f64::INFINITY;
        }
        let sub: Vec<Point3<f64>> = contact.iter().map(|&i| mapped[i]).collect();
        symmetric_mean_distance(source_contact, &sub).unwrap_or(f64::INFINITY)
    }

    /// The rigid mapping of a scaled one: its rotation, translated as `placement` says (see [`Placement`]).
    fn rigid(
        mapping: &ScaledMapping,
        source: &[Point3<f64>],
        source_contact: &[Point3<f64>],
        sub_points: &[Point3<f64>],
        contact: &[usize],
        placement: &Placement,
    ) -> Pose {
        let r = match placement {
            // Both rest on the table: the mapping between them turns about the vertical only.
            Placement::SupportLowest { down } => twist_about(&mapping.rotation(), down),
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
        let (down, src, sub): (Vector3<f64>, Vec<Point3<f64>>, Vec<Point3<f64>>) = match placement {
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

    /// Whether a mapping keeps the priors: a manipulandum upright ([`Self::manipulandum_up`]), the anchors
    /// together ([`AlignmentObject::anchor`]). `diagonal` is the source box's diagonal; `source_centre` the centroid
    /// of the source's contact area.
    ///
    /// The anchors are together when the scaled mapping brings the substitute's within [`Self::anchor_share`] of
    /// the diagonal of the source's, **and** the substitute is held the same way relative to the part that acts:
    /// under the mapping's rotation alone (what the robot executes: the rigid mapping), the direction from the
    /// substitute point the mapping puts on the source's contact centroid to the substitute's anchor lies within
    /// [`ANCHOR_DIRECTION_TOLERANCE`] of the direction from that centroid to the source's anchor. The scaled test
    /// alone passes orientations whose per-axis scale crushes a long tool across a short side (a chopstick mapped
    /// across a spatula's blade, 20 × scaled in thickness, ⅕ in length, lands its handle near the spatula's; rigidly
    /// it then lies across the stroke).
    fn admissible(
        &self,
        mapping: &ScaledMapping,
        source: &AlignmentObject,
        substitute: &AlignmentObject,
        role: ObjectRole,
        diagonal: f64,
        source_centre: &Point3<f64>,
    ) -> bool {
        if role == ObjectRole::Manipulandum
            && let Some(up) = self.manipulandum_up.and_then(|u| u.try_normalize(1e-12))
            && (mapping.rotation() * up).dot(&up) < std::f64::consts::FRAC_1_SQRT_2
        {
            return false;
        }
        if let (Some(a_src), Some(a_sub)) = (source.anchor, substitute.anchor) {
            if (mapping.apply(&a_sub) - a_src).norm() > self.anchor_share * diagonal {
                return false;
            }
            let v_src = a_src - source_centre;
            let v_sub = mapping.rotation() * (a_sub - mapping.invert(source_centre));
            if let (Some(a), Some(b)) = (v_src.try_normalize(1e-9), v_sub.try_normalize(1e-9))
                && a.dot(&b) < ANCHOR_DIRECTION_TOLERANCE.cos()
            {
                return false;
            }
        }
        true
    }

    /// Step 1's free roll (see [`FreeRoll`]): when the source is a body of revolution about a box axis, `best` turned
    /// about it so that the substitute's contact area's widest direction across the axis (under the rigid rotation)
    /// lies on the source's. Of the two such rolls (a half turn apart) the admissible one with the better score on
    /// `score_points` is kept (ties: the smaller turn). Up to four passes, since the substitute's contact area moves with
    /// the roll. `None` when the source is not a body of revolution; an angle of 0 when a contact area is round or
    /// no roll keeps the priors that `best` keeps.
    #[allow(clippy::too_many_arguments)]
    fn free_roll(
        &self,
        best: ScaledMapping,
        obb_src: &Obb,
        source: &AlignmentObject,
        source_contact: &[Point3<f64>],
        substitute: &AlignmentObject,
        role: ObjectRole,
        score: &dyn Fn(&ScaledMapping) -> Result<f64, AlignmentError>,
    ) -> Result<(ScaledMapping, Option<FreeRoll>), AlignmentError> {
        let Some((axis, centre, symmetry_ratio)) = revolution_axis(source.points, obb_src, self.score_points)? else {
            return Ok((best, None));
        };
        let diagonal = 2.0 * obb_src.half_extents.norm();
        let c_src = centroid(source_contact.iter().copied());
        let mut current = best;
        let mut total = 0.0;
        let Some(e_src) = widest_across(source_contact, &axis) else {
            return Ok((best, Some(FreeRoll { axis, angle: 0.0, symmetry_ratio })));
        };
        for _ in 0..4 {
            let (_, contact) = self.mapped_contact(source_contact, substitute.points, &current)?;
            // The substitute's cross-section at its contact area (its points within the area's span along the
            // axis, and `contact_distance` more): a contact area found by proximity is a patch of the face
            // whose outline follows the source's, while the face itself says how the substitute spreads.
            let r = current.rotation();
            let along = |p: &Point3<f64>| axis.dot(&(r * p.coords));
            let (lo, hi) = contact.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
                let t = along(&substitute.points[i]);
                (lo.min(t), hi.max(t))
            });
            let section: Vec<Point3<f64>> = substitute
                .points
                .iter()
                .filter(|p| (lo - self.contact_distance..=hi + self.contact_distance).contains(&along(p)))
                .map(|p| r * p)
                .collect();
            let Some(e_sub) = widest_across(&section, &axis) else { break };
            let phi = axis.dot(&e_sub.cross(&e_src)).atan2(e_sub.dot(&e_src));
            let mut pick: Option<(f64, f64, ScaledMapping)> = None;
            for a in [wrapped(phi), wrapped(phi + std::f64::consts::PI)] {
                let m = rolled(&current, &axis, &centre, a);
                if !self.admissible(&m, source, substitute, role, diagonal, &c_src) {
                    continue;
                }
                let s = score(&m)?;
                if pick
                    .as_ref()
                    .is_none_or(|(ps, pa, _)| s < *ps - 1e-12 || ((s - ps).abs() <= 1e-12 && a.abs() < pa.abs()))
                {
                    pick = Some((s, a, m));
                }
            }
            let Some((_, a, m)) = pick else { break };
            current = m;
            total = wrapped(total + a);
            if a.abs() < 1f64.to_radians() {
                break;
            }
        }
        Ok((current, Some(FreeRoll { axis, angle: total, symmetry_ratio })))
    }

    /// The source's contact area against the substitute as the robot will hold it: the mean distance from each
    /// source contact point to the nearest substitute point, the substitute placed by the rigid mapping of `m` (its
    /// rotation, translated by `placement`; [`Self::rigid`]) (m).
    ///
    /// One-sided on purpose: the question is whether the substitute has surface where the source touched. The
    /// other direction is the substitute's contact area, which is found near the source's by construction.
    fn executed_fit(&self, m: &ScaledMapping, f: &Finalists) -> Result<f64, AlignmentError> {
        let sub = f.substitute.points;
        let (_, contact) = self.mapped_contact(f.source_contact, sub, m)?;
        let t = Self::rigid(m, f.source.points, f.source_contact, sub, &contact, f.placement);
        let placed: Vec<Point3<f64>> = sub.iter().map(|p| t * p).collect();
        Ok(mean_nn(f.source_contact, &KdTree::new(&placed)?))
    }

    /// Step 1's near ties ([`NearTieRefinement`]): the mapping chosen among them, its score on `score_points`, and
    /// the record of every tie (the winner first). `score0` is the winner's score.
    fn near_tie_choice(
        &self,
        nt: &NearTieRefinement,
        f: &Finalists,
        score0: f64,
        score: &dyn Fn(&ScaledMapping) -> Result<f64, AlignmentError>,
    ) -> Result<(ScaledMapping, f64, Vec<NearTie>), AlignmentError> {
        let winner = f.mappings[f.winner];
        let ties = near_ties(f.fine, f.ok, f.winner, nt.ratio);
        // Nothing near the winner: nothing to refine (the record stays empty).
        if ties.len() < 2 {
            return Ok((winner, score0, Vec::new()));
        }
        let contact_similarity = |m: &ScaledMapping| -> Result<f64, AlignmentError> {
            let (mapped, area) = self.mapped_contact(f.source_contact, f.substitute.points, m)?;
            Ok(self.similarity(f.source_contact, &mapped, &area))
        };
        let mut record = Vec::with_capacity(ties.len());
        for i in ties {
            let m = refine_mapping(
                f.source.points,
                f.substitute.points,
                &f.mappings[i],
                &f.h_src,
                nt.distance_share * f.diagonal,
                nt.iterations,
            )?;
            record.push(NearTie {
                orientation: i,
                score: f.fine.iter().find(|c| c.1 == i).map_or(f64::NAN, |c| c.0),
                refined: m,
                refined_score: score(&m)?,
                turn: (m.rotation().inverse() * f.mappings[i].rotation()).angle(),
                admissible: self.admissible(&m, f.source, f.substitute, f.role, f.diagonal, &f.c_src) == f.ok[i],
                contact_similarity: None,
                executed_fit: None,
                box_executed_fit: None,
                chosen: false,
                box_chosen: false,
            });
        }
        let r_w = record[0].refined_score.min(score0);
        // Clearly better in shape (below `margin`) and not worse at the contact area; else, at least as good in
        // shape and clearly better at the contact area (below `contact_margin`).
        let challenger = record
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, t)| t.admissible && t.refined_score < nt.margin * r_w)
            .min_by(|a, b| a.1.refined_score.total_cmp(&b.1.refined_score).then(a.0.cmp(&b.0)))
            .map(|(k, _)| k);
        let even: Vec<usize> =
            (1..record.len()).filter(|&k| record[k].admissible && record[k].refined_score <= r_w).collect();
        let mut pick = None;
        if challenger.is_some() || !even.is_empty() {
            let s_w = contact_similarity(&winner)?;
            record[0].contact_similarity = Some(s_w);
            if let Some(k) = challenger {
                let s_c = contact_similarity(&record[k].refined)?;
                record[k].contact_similarity = Some(s_c);
                if s_c <= s_w {
                    pick = Some(k);
                }
            }
            if pick.is_none() {
                let mut best: Option<(f64, usize)> = None;
                for k in even {
                    let s_c = match record[k].contact_similarity {
                        Some(s) => s,
                        None => contact_similarity(&record[k].refined)?,
                    };
                    record[k].contact_similarity = Some(s_c);
                    if s_c < nt.contact_margin * s_w && best.is_none_or(|(b, _)| s_c < b) {
                        best = Some((s_c, k));
                    }
                }
                pick = best.map(|(_, k)| k);
            }
        }
        // The tool's other face: the ties a half turn about the grasp axis from the mapping chosen so far (box and
        // refined), against it by the contact area's fit as executed; one below `executed_margin` times its fit
        // replaces it (the best; ties to the earlier tie, box before refined).
        let current = pick.map_or(winner, |k| record[k].refined);
        let mut better: Option<(f64, usize, bool)> = None;
        if let Some(grasp) = f.source.anchor.and_then(|a| (a - f.c_src).try_normalize(1e-9)) {
            let half_turn = |m: &ScaledMapping| {
                let q = m.rotation() * current.rotation().inverse();
                q.angle() >= std::f64::consts::PI - FACE_TOLERANCE
                    && q.axis().is_some_and(|a| a.dot(&grasp).abs() >= FACE_TOLERANCE.cos())
            };
            let f_cur = self.executed_fit(&current, f)?;
            for (k, tie) in record.iter_mut().enumerate() {
                let box_m = f.mappings[tie.orientation];
                let b = if half_turn(&box_m) { Some(self.executed_fit(&box_m, f)?) } else { None };
                let r = if tie.admissible && half_turn(&tie.refined) {
                    Some(self.executed_fit(&tie.refined, f)?)
                } else {
                    None
                };
                (tie.box_executed_fit, tie.executed_fit) = (b, r);
                for (fit, refined) in [(b, false), (r, true)] {
                    if let Some(fit) = fit
                        && fit < nt.executed_margin * f_cur
                        && better.is_none_or(|(bf, _, _)| fit < bf)
                    {
                        better = Some((fit, k, refined));
                    }
                }
            }
        }
        // (tie, refined): the other face when one was clearly better, else the shape or contact rule's pick.
        Ok(match better.map(|(_, k, refined)| (k, refined)).or(pick.map(|k| (k, true))) {
            Some((k, true)) => {
                record[k].chosen = true;
                (record[k].refined, record[k].refined_score, record)
            }
            Some((k, false)) => {
                record[k].box_chosen = true;
                (f.mappings[record[k].orientation], record[k].score, record)
            }
            None => (winner, score0, record),
        })
    }

    /// Step 1: the 24 box orientations with per-axis scaling; the best admissible one, or the best of all when
    /// none is admissible.
    fn global_step(
        &self,
        source: &AlignmentObject,
        source_contact: &[Point3<f64>],
        substitute: &AlignmentObject,
        role: ObjectRole,
        placement: &Placement,
    ) -> Result<GlobalStep, AlignmentError> {
        let obb_src = fast_obb(source.points)?;
        let obb_sub = fast_obb(substitute.points)?;
        let h_src = obb_src.half_extents;
        let mappings: Vec<ScaledMapping> = proper_axis_orderings()
            .into_iter()
            .map(|r| {
                // The substitute's box re-labelled by r: its axis j is the old axis that r maps onto j.
                let t_sub_box = obb_sub.t_world_box
                    * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_rotation_matrix(&r));
                let h = (r.matrix().transpose() * obb_sub.half_extents).abs();
                let scale = h_src.zip_map(&h, |a, b| if b > 1e-12 { a / b } else { 1.0 });
                ScaledMapping { t_src_frame: obb_src.t_world_box, scale, t_frame_sub: t_sub_box.inverse() }
            })
            .collect();
        // Coarse to fine: all 24 on subsets of a fifth of `score_points`, then the best `FINE_CANDIDATES` again
        // on `score_points` (a wrong orientation is off by a centimetre or more, the subsets' spacing is a few
        // millimetres; ties go to the earlier orientation).
        let score = |n: usize, m: &ScaledMapping| -> Result<f64, AlignmentError> {
            let src = stride_subset(source.points, n);
            let mapped: Vec<Point3<f64>> = stride_subset(substitute.points, n).iter().map(|p| m.apply(p)).collect();
            let (ts, tm) = (KdTree::new(&src)?, KdTree::new(&mapped)?);
            Ok(0.5 * (mean_nn(&mapped, &ts) + mean_nn(&src, &tm)))
        };
        // Admissible orientations (the priors of `admissible`) rank before the others at both stages.
        const FINE_CANDIDATES: usize = 4;
        let diagonal = 2.0 * h_src.norm();
        let c_src = centroid(source_contact.iter().copied());
        let ok: Vec<bool> =
            mappings.iter().map(|m| self.admissible(m, source, substitute, role, diagonal, &c_src)).collect();
        let coarse_n = (self.score_points / 5).max(10);
        let mut coarse: Vec<(f64, usize)> = mappings
            .iter()
            .enumerate()
            .map(|(i, m)| Ok((score(coarse_n, m)?, i)))
            .collect::<Result<_, AlignmentError>>()?;
        coarse.sort_by(|a, b| ok[b.1].cmp(&ok[a.1]).then(a.0.total_cmp(&b.0)).then(a.1.cmp(&b.1)));
        let mut best: Option<(bool, f64, ScaledMapping)> = None;
        let mut finalists: Vec<usize> = coarse.iter().take(FINE_CANDIDATES).map(|c| c.1).collect();
        finalists.sort_unstable();
        let mut fine_scores: Vec<(f64, usize)> = Vec::with_capacity(FINE_CANDIDATES);
        for i in finalists {
            let s = score(self.score_points, &mappings[i])?;
            fine_scores.push((s, i));
            if best.as_ref().is_none_or(|(b_ok, b, _)| (ok[i] && !b_ok) || (ok[i] == *b_ok && s < *b)) {
                best = Some((ok[i], s, mappings[i]));
            }
        }
        let (best_ok, score0, mapping) = best.expect("24 orientations were scored");
        let winner = mappings.iter().position(|m| *m == mapping).expect("the winner is one of the 24");
        // Near ties: refined; the winner changes only for a challenger clearly better in shape or at the contact
        // area and not worse by the other, or clearly better at the contact area as executed (NearTieRefinement).
        let (mapping, score0, record) = match &self.near_tie {
            Some(nt) => {
                let finalists = Finalists {
                    source,
                    source_contact,
                    substitute,
                    role,
                    placement,
                    mappings: &mappings,
                    ok: &ok,
                    fine: &fine_scores,
                    winner,
                    h_src,
                    diagonal,
                    c_src,
                };
                self.near_tie_choice(nt, &finalists, score0, &|m| score(self.score_points, m))?
            }
            None => (mapping, score0, Vec::new()),
        };
        // A roll about the source's axis of revolution is free by shape; the contact areas decide it. Only from an
        // admissible mapping (always, without priors), and the roll must keep the priors too.
        let fine = |m: &ScaledMapping| score(self.score_points, m);
        let (mapping, roll) = if best_ok {
            self.free_roll(mapping, &obb_src, source, source_contact, substitute, role, &fine)?
        } else {
            (mapping, None)
        };
        let score = if roll.is_some_and(|r| r.angle != 0.0) { fine(&mapping)? } else { score0 };
        let mapped: Vec<Point3<f64>> = substitute.points.iter().map(|p| mapping.apply(p)).collect();
        Ok((mapping, score, mapped, obb_src, obb_sub, roll, record))
    }

    /// Step 2: the action parts, the substitute's scaled uniformly, registered globally then by ICP.
    fn local_step(
        &self,
        source: &AlignmentObject,
        source_action: &[usize],
        substitute: &AlignmentObject,
        sub_action: &[usize],
        (obb_src, obb_sub): (&Obb, &Obb),
    ) -> Result<(ScaledMapping, f64), AlignmentError> {
        let a_src: Vec<Point3<f64>> = source_action.iter().map(|&i| source.points[i]).collect();
        let a_sub: Vec<Point3<f64>> = sub_action.iter().map(|&i| substitute.points[i]).collect();
        // The whole object's box is step 1's; a part needs its own.
        let l_src =
            if a_src.len() == source.points.len() { 2.0 * obb_src.half_extents.x } else { longest_side(&a_src)? };
        let l_sub =
            if a_sub.len() == substitute.points.len() { 2.0 * obb_sub.half_extents.x } else { longest_side(&a_sub)? };
        if !(l_src > 0.0 && l_sub > 0.0) {
            return Err(AlignmentError::InvalidParameter { name: "action part", expected: "a part with extent" });
        }
        let sigma = l_src / l_sub;
        let scaled: Vec<Point3<f64>> = a_sub.iter().map(|p| Point3::from(p.coords * sigma)).collect();
        let voxel = l_src * self.local.voxel_fraction;
        let (scaled, a_src) = (PointCloud::new(scaled)?, PointCloud::new(a_src)?);
        // Coarse: FPFH + RANSAC on clouds down-sampled at `voxel` (what `register_global` does).
        let prep = |c: &PointCloud| -> Result<(PointCloud, Vec<Fpfh>), PerceptError> {
            let d = with_estimated_normals(&voxel_down_sample(c, voxel)?, 20, NormalOrientation::AwayFromCentroid)?;
            let f = compute_fpfh(&d, &FpfhParams { radius: 5.0 * voxel, max_neighbors: FPFH_NEIGHBOURS })?;
            Ok((d, f))
        };
        let (sd, sf) = prep(&scaled)?;
        let (td, tf) = prep(&a_src)?;
        let ransac = RansacParams {
            max_correspondence_distance: 1.5 * voxel,
            max_iterations: self.local.ransac_iterations,
            seed: self.local.seed,
            ..Default::default()
        };
        let coarse = register_ransac(&sd, &td, &sf, &tf, &ransac)?;
        // Fine: point-to-plane ICP on clouds down-sampled at half the voxel, so that the target's normals (k = 10)
        // and the correspondence searches stay cheap; on the bench's pair the full clouds moved the result by
        // less than 0.1°.
        let fine = voxel / 2.0;
        let fs = voxel_down_sample(&scaled, fine)?;
        let ft = with_estimated_normals(&voxel_down_sample(&a_src, fine)?, 10, NormalOrientation::Unoriented)?;
        let icp = IcpParams {
            max_correspondence_distance: 2.0 * voxel,
            max_iterations: self.local.icp_iterations,
            ..Default::default()
        };
        let reg = icp_point_to_plane(&fs, &ft, None, &coarse.t_target_source, &icp)?;
        let mapping = ScaledMapping {
            t_src_frame: reg.t_target_source,
            scale: Vector3::repeat(sigma),
            t_frame_sub: Pose::identity(),
        };
        Ok((mapping, reg.inlier_rmse))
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
        let src_contact: Vec<Point3<f64>> = source_contact.iter().map(|&i| source.points[i]).collect();
        let all_sub: Vec<usize> = (0..substitute.points.len()).collect();

        // Step 1.
        let (mapping1, score1, mapped1, obb_src, obb_sub, free_roll, near_ties) =
            self.global_step(source, &src_contact, substitute, role, placement)?;
        let contact1 = self.contact_area(&src_contact, &mapped1, &all_sub)?;
        let similarity1 = self.similarity(&src_contact, &mapped1, &contact1);
        let global = AlignmentCandidate {
            step: AlignmentStep::Global,
            mapping: mapping1,
            t_src_sub: Self::rigid(&mapping1, source.points, &src_contact, substitute.points, &contact1, placement),
            contact: contact1.clone(),
            alignment_score: score1,
            similarity: similarity1,
        };
        let source_action_part = self.action_part(source, source_contact, role);
        let substitute_action_part = if contact1.len() > self.min_contact_points {
            self.action_part(substitute, &contact1, role)
        } else {
            all_sub.clone()
        };

        // Step 2, on the action parts; when parts cut out by a segmentation cannot be registered (too unlike for
        // RANSAC's checks: a contact patch against a whole segment), on the whole objects, which is step 2 as it is
        // without segments.
        let local_on = |src_part: &[usize], sub_part: &[usize]| {
            self.local_step(source, src_part, substitute, sub_part, (&obb_src, &obb_sub)).and_then(
                |(mapping2, score2)| {
                    let c_src = centroid(src_contact.iter().copied());
                    if !self.admissible(&mapping2, source, substitute, role, 2.0 * obb_src.half_extents.norm(), &c_src)
                    {
                        return Err(AlignmentError::InvalidParameter {
                            name: "local registration",
                            expected: "a mapping that keeps the manipulandum upright and the anchors together",
                        });
                    }
                    let mapped2: Vec<Point3<f64>> = substitute.points.iter().map(|p| mapping2.apply(p)).collect();
                    let contact2 = self.contact_area(&src_contact, &mapped2, sub_part)?;
                    let similarity2 = self.similarity(&src_contact, &mapped2, &contact2);
                    Ok(AlignmentCandidate {
                        step: AlignmentStep::Local,
                        mapping: mapping2,
                        t_src_sub: Self::rigid(
                            &mapping2,
                            source.points,
                            &src_contact,
                            substitute.points,
                            &contact2,
                            placement,
                        ),
                        contact: contact2,
                        alignment_score: score2,
                        similarity: similarity2,
                    })
                },
            )
        };
        let all_src: Vec<usize> = (0..source.points.len()).collect();
        let segmented = role == ObjectRole::Tool && (source.segments.is_some() || substitute.segments.is_some());
        let parts_are_whole =
            source_action_part.len() == all_src.len() && substitute_action_part.len() == all_sub.len();
        let mut local_fallback = None;
        let local = match local_on(&source_action_part, &substitute_action_part) {
            Err(e) if segmented && !parts_are_whole => {
                local_fallback = Some(e.to_string());
                local_on(&all_src, &all_sub)
            }
            r => r,
        }
        .map_err(|e| e.to_string());

        // Step 3.
        let chosen = match &local {
            Ok(l) if l.similarity < global.similarity => l,
            _ => &global,
        };
        if !chosen.similarity.is_finite() {
            return Err(AlignmentError::NoContactArea {
                global: global.contact.len(),
                local: local.as_ref().map(|l| l.contact.len()).unwrap_or(0),
                distance: self.contact_distance,
                needed: self.min_contact_points + 1,
            });
        }
        Ok(AlignmentResult {
            t_src_sub: chosen.t_src_sub,
            contact: chosen.contact.clone(),
            chosen: chosen.step,
            global: global.clone(),
            local: local.clone(),
            source_action_part,
            substitute_action_part,
            local_fallback,
            free_roll,
            near_ties,
        })
    }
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

    #[test]
    fn symmetric_distance_sees_both_directions() {
        let a: Vec<Point3<f64>> = (0..11).map(|i| Point3::new(i as f64 * 0.1, 0.0, 0.0)).collect();
        // b covers only a's first half: a → b is large for the far half, b → a is zero.
        let b: Vec<Point3<f64>> = a[..6].to_vec();
        let d = symmetric_mean_distance(&a, &b).unwrap();
        // a → b: distances 0 ×6, 0.1, 0.2, 0.3, 0.4, 0.5 → 1.5 / 11; b → a: 0.
        assert!((d - 0.5 * 1.5 / 11.0).abs() < 1e-12, "{d}");
    }
}
