//! Step 1 of the three-step alignment (paper 2.3.1), the global alignment: both objects in their minimum-volume
//! boxes, each of the 24 proper orientations of the substitute's box onto the source's tried with the substitute
//! scaled per axis to the source's box, scored by the symmetric mean nearest-neighbour distance, coarse to fine;
//! then the near ties refined ([`super::NearTieRefinement`]) and, for a source that is a body of revolution, the
//! free roll ([`super::FreeRoll`]).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use tristar_percept::bbox::{Obb, proper_axis_orderings};
use tristar_percept::distance::symmetric_mean_distance;
use tristar_percept::sampling::stride_subset;

use super::free_roll::FreeRoll;
use super::near_tie::{NearTie, NearTieChoice};
use super::{AlignmentError, Problem, ScaledMapping, ThreeStepAlignment};

/// How many orientations of the coarse stage (scored on a fifth of `score_points`) are scored again on
/// `score_points`.
const FINE_CANDIDATES: usize = 4;

/// Step 1's outcome.
pub(super) struct GlobalStep {
    /// The chosen scaled mapping.
    pub(super) mapping: ScaledMapping,
    /// Its whole-object score on `score_points` (m).
    pub(super) score: f64,
    /// The substitute's points under it.
    pub(super) mapped: Vec<Point3<f64>>,
    /// The free roll, when the source is a body of revolution.
    pub(super) free_roll: Option<FreeRoll>,
    /// The near ties, refined (the winner first).
    pub(super) near_ties: Vec<NearTie>,
}

impl Problem<'_> {
    /// A mapping's whole-object score on even subsets of `n` points of each object: their symmetric mean
    /// nearest-neighbour distance, the substitute's mapped (m).
    pub(super) fn score(&self, n: usize, m: &ScaledMapping) -> Result<f64, AlignmentError> {
        let src = stride_subset(self.source.points, n);
        let mapped: Vec<Point3<f64>> = stride_subset(self.substitute.points, n).iter().map(|p| m.apply(p)).collect();
        Ok(symmetric_mean_distance(&mapped, &src)?)
    }
}

/// A box orientation's whole-object score.
#[derive(Debug, Clone, Copy)]
pub(super) struct Scored {
    /// The score (m).
    pub(super) score: f64,
    /// The orientation (index into [`proper_axis_orderings`]).
    pub(super) orientation: usize,
}

/// What step 1's near-tie choice works on: the 24 box mappings with their admissibility, the finalists' scores on
/// `score_points`, and the winner among them.
pub(super) struct Finalists<'a> {
    pub(super) problem: &'a Problem<'a>,
    pub(super) mappings: &'a [ScaledMapping],
    pub(super) ok: &'a [bool],
    pub(super) fine: &'a [Scored],
    pub(super) winner: usize,
}

/// The winner of the box orientations' fine stage.
struct BoxWinner {
    /// Its orientation.
    orientation: usize,
    /// Whether it keeps the priors.
    admissible: bool,
    /// Its score on `score_points` (m).
    score: f64,
}

/// The substitute's box put onto the source's in each of the 24 proper orientations, the substitute scaled per axis
/// so that its box is the source's.
fn box_mappings(obb_src: &Obb, obb_sub: &Obb) -> Vec<ScaledMapping> {
    let h_src = obb_src.half_extents;
    proper_axis_orderings()
        .into_iter()
        .map(|r| {
            // The substitute's box re-labelled by r: its axis j is the old axis that r maps onto j.
            let t_sub_box = obb_sub.t_world_box
                * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_rotation_matrix(&r));
            let h = (r.matrix().transpose() * obb_sub.half_extents).abs();
            let scale = h_src.zip_map(&h, |a, b| if b > 1e-12 { a / b } else { 1.0 });
            ScaledMapping { t_src_frame: obb_src.t_world_box, scale, t_frame_sub: t_sub_box.inverse() }
        })
        .collect()
}

impl ThreeStepAlignment {
    /// Step 1: the 24 box orientations with per-axis scaling; the best admissible one, or the best of all when
    /// none is admissible, its near ties refined and its free roll decided.
    pub(super) fn global_step(&self, p: &Problem) -> Result<GlobalStep, AlignmentError> {
        let mappings = box_mappings(&p.obb_src, &p.obb_sub);
        // Admissible orientations (the priors of `admissible`) rank before the others at both stages.
        let ok: Vec<bool> =
            mappings.iter().map(|m| self.admissible(m, p.source, p.substitute, p.role, p.diagonal, &p.c_src)).collect();
        let fine = self.fine_scores(p, &mappings, &ok)?;
        let best = best_box(&fine, &ok);
        // Near ties: refined; the winner changes only for a challenger clearly better in shape or at the contact
        // area and not worse by the other, or clearly better at the contact area as executed (NearTieRefinement).
        let choice = match &self.near_tie {
            Some(nt) => {
                let f = Finalists { problem: p, mappings: &mappings, ok: &ok, fine: &fine, winner: best.orientation };
                self.near_tie_choice(nt, &f, best.score)?
            }
            None => NearTieChoice { mapping: mappings[best.orientation], score: best.score, ties: Vec::new() },
        };
        // A roll about the source's axis of revolution is free by shape; the contact areas decide it. Only from an
        // admissible mapping (always, without priors), and the roll must keep the priors too.
        let (mapping, roll) = if best.admissible { self.free_roll(choice.mapping, p)? } else { (choice.mapping, None) };
        let score =
            if roll.is_some_and(|r| r.angle != 0.0) { p.score(self.score_points, &mapping)? } else { choice.score };
        let mapped: Vec<Point3<f64>> = p.substitute.points.iter().map(|q| mapping.apply(q)).collect();
        Ok(GlobalStep { mapping, score, mapped, free_roll: roll, near_ties: choice.ties })
    }

    /// Coarse to fine: all 24 on subsets of a fifth of `score_points`, then the best [`FINE_CANDIDATES`] again on
    /// `score_points` (a wrong orientation is off by a centimetre or more, the subsets' spacing is a few
    /// millimetres), the admissible before the others (ties go to the earlier orientation). The finalists' scores on
    /// `score_points`, by orientation.
    fn fine_scores(&self, p: &Problem, mappings: &[ScaledMapping], ok: &[bool]) -> Result<Vec<Scored>, AlignmentError> {
        let coarse_n = (self.score_points / 5).max(10);
        let mut coarse: Vec<Scored> = mappings
            .iter()
            .enumerate()
            .map(|(i, m)| Ok(Scored { score: p.score(coarse_n, m)?, orientation: i }))
            .collect::<Result<_, AlignmentError>>()?;
        coarse.sort_by(|a, b| {
            ok[b.orientation]
                .cmp(&ok[a.orientation])
                .then(a.score.total_cmp(&b.score))
                .then(a.orientation.cmp(&b.orientation))
        });
        let mut finalists: Vec<usize> = coarse.iter().take(FINE_CANDIDATES).map(|c| c.orientation).collect();
        finalists.sort_unstable();
        finalists
            .into_iter()
            .map(|i| Ok(Scored { score: p.score(self.score_points, &mappings[i])?, orientation: i }))
            .collect()
    }
}

/// The best of the finalists `fine` (in orientation order): the admissible before the others, then the lower score,
/// then the earlier orientation.
fn best_box(fine: &[Scored], ok: &[bool]) -> BoxWinner {
    let mut best: Option<BoxWinner> = None;
    for c in fine {
        let (i, s) = (c.orientation, c.score);
        if best.as_ref().is_none_or(|b| (ok[i] && !b.admissible) || (ok[i] == b.admissible && s < b.score)) {
            best = Some(BoxWinner { orientation: i, admissible: ok[i], score: s });
        }
    }
    best.expect("the 24 orientations leave FINE_CANDIDATES finalists")
}
