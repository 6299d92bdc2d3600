//! Step 1's near-tie refinement (paper 2.3.1, the global alignment; see [`NearTieRefinement`]): the box
//! orientations that fit nearly as well as the best one, refined by rigid ICP, and the rules by which one of them
//! replaces the best.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_percept::KdTree;
use tristar_percept::distance::mean_nearest_distance;
use tristar_percept::registration::icp::rigid_from_pairs;
use tristar_percept::sampling::stride_subset;

use super::global::{Finalists, Scored};
use super::{AlignmentError, Problem, ScaledMapping, ThreeStepAlignment};

/// A tie is the tool's other face (see [`NearTieRefinement`]) when it is turned from the chosen mapping by a half
/// turn within this angle (rad), about an axis within it of the grasp direction: 30°.
pub const FACE_TOLERANCE: f64 = std::f64::consts::FRAC_PI_6;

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
/// substitute placed rigidly (its rotation, the contact areas placed as the alignment's [`Placement`](super::Placement) says).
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

pub(super) fn default_near_tie() -> Option<NearTieRefinement> {
    Some(NearTieRefinement::default())
}

/// One of step 1's near ties, refined ([`NearTieRefinement`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NearTie {
    /// The box orientation (index into [`proper_axis_orderings`](tristar_percept::bbox::proper_axis_orderings)).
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
    /// The contact-area similarity (m; [`AlignmentCandidate::similarity`](super::AlignmentCandidate::similarity)) under the winner's unrefined mapping (for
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

/// Step 1's near-tie choice: the mapping chosen, its score on `score_points`, and the record of every tie.
pub(super) struct NearTieChoice {
    /// The mapping chosen.
    pub(super) mapping: ScaledMapping,
    /// Its score on `score_points` (m).
    pub(super) score: f64,
    /// Every tie, the winner first; empty when nothing came near the winner.
    pub(super) ties: Vec<NearTie>,
}

/// A refined tie chosen by its contact area's similarity (m) to the source's.
struct ContactPick {
    similarity: f64,
    tie: usize,
}

/// A tie (its box mapping, or its refined one) chosen as the tool's other face by its fit as executed (m).
struct FacePick {
    fit: f64,
    tie: usize,
    refined: bool,
}

/// The orientations among the finalists `fine` of the winner's admissibility whose score is within `ratio` of the
/// winner's: the winner first, then by score (ties: the lower orientation).
fn near_ties(fine: &[Scored], ok: &[bool], winner: usize, ratio: f64) -> Vec<usize> {
    let s_w = fine.iter().find(|c| c.orientation == winner).map(|c| c.score).unwrap_or(f64::INFINITY);
    let mut others: Vec<Scored> = fine
        .iter()
        .copied()
        .filter(|c| c.orientation != winner && ok[c.orientation] == ok[winner] && c.score <= ratio * s_w)
        .collect();
    others.sort_by(|a, b| a.score.total_cmp(&b.score).then(a.orientation.cmp(&b.orientation)));
    std::iter::once(winner).chain(others.into_iter().map(|c| c.orientation)).collect()
}

impl ThreeStepAlignment {
    /// The source's contact area against the substitute as the robot will hold it: the mean distance from each
    /// source contact point to the nearest substitute point, the substitute placed by the rigid mapping of `m` (its
    /// rotation, translated by the placement; [`Placement::rigid`](super::Placement::rigid)) (m).
    ///
    /// One-sided on purpose: the question is whether the substitute has surface where the source touched. The
    /// other direction is the substitute's contact area, which is found near the source's by construction.
    fn executed_fit(&self, m: &ScaledMapping, g: &Problem) -> Result<f64, AlignmentError> {
        let sub = g.substitute.points;
        let contact = self.mapped_contact(g.source_contact, sub, m)?.contact;
        let t = g.placement.rigid(m, g.source.points, g.source_contact, sub, &contact);
        let placed: Vec<Point3<f64>> = sub.iter().map(|p| t * p).collect();
        Ok(mean_nearest_distance(g.source_contact, &KdTree::new(&placed)?))
    }

    /// Step 1's near ties ([`NearTieRefinement`]): the mapping chosen among them, its score on `score_points`, and
    /// the record of every tie (the winner first). `score0` is the winner's score.
    pub(super) fn near_tie_choice(
        &self,
        nt: &NearTieRefinement,
        f: &Finalists,
        score0: f64,
    ) -> Result<NearTieChoice, AlignmentError> {
        let winner = f.mappings[f.winner];
        let ties = near_ties(f.fine, f.ok, f.winner, nt.ratio);
        // Nothing near the winner: nothing to refine (the record stays empty).
        if ties.len() < 2 {
            return Ok(NearTieChoice { mapping: winner, score: score0, ties: Vec::new() });
        }
        let mut record = self.refined_ties(nt, f, &ties)?;
        let pick = self.shape_or_contact_pick(nt, f, score0, &mut record)?;
        let current = pick.map_or(winner, |k| record[k].refined);
        let face = self.other_face(nt, f, &current, &mut record)?;
        // (tie, refined): the other face when one was clearly better, else the shape or contact rule's pick.
        Ok(match face.map(|p| (p.tie, p.refined)).or(pick.map(|k| (k, true))) {
            Some((k, true)) => {
                record[k].chosen = true;
                NearTieChoice { mapping: record[k].refined, score: record[k].refined_score, ties: record }
            }
            Some((k, false)) => {
                record[k].box_chosen = true;
                NearTieChoice { mapping: f.mappings[record[k].orientation], score: record[k].score, ties: record }
            }
            None => NearTieChoice { mapping: winner, score: score0, ties: record },
        })
    }

    /// Every tie refined ([`refine_mapping`]) and scored, none chosen yet.
    fn refined_ties(
        &self,
        nt: &NearTieRefinement,
        f: &Finalists,
        ties: &[usize],
    ) -> Result<Vec<NearTie>, AlignmentError> {
        let g = f.problem;
        let mut record = Vec::with_capacity(ties.len());
        for &i in ties {
            let m = refine_mapping(
                g.source.points,
                g.substitute.points,
                &f.mappings[i],
                &g.obb_src.half_extents,
                nt.distance_share * g.diagonal,
                nt.iterations,
            )?;
            record.push(NearTie {
                orientation: i,
                score: f.fine.iter().find(|c| c.orientation == i).map_or(f64::NAN, |c| c.score),
                refined: m,
                refined_score: g.score(self.score_points, &m)?,
                turn: (m.rotation().inverse() * f.mappings[i].rotation()).angle(),
                admissible: self.admissible(&m, g.source, g.substitute, g.role, g.diagonal, &g.c_src) == f.ok[i],
                contact_similarity: None,
                executed_fit: None,
                box_executed_fit: None,
                chosen: false,
                box_chosen: false,
            });
        }
        Ok(record)
    }

    /// The shape and contact rules: the tie (index into `record`) whose refined mapping is clearly better in shape
    /// (below `margin`) and not worse at the contact area, else the one at least as good in shape and clearly
    /// better at the contact area (below `contact_margin`); `None` to keep the winner. Records the contact
    /// similarities it compared.
    fn shape_or_contact_pick(
        &self,
        nt: &NearTieRefinement,
        f: &Finalists,
        score0: f64,
        record: &mut [NearTie],
    ) -> Result<Option<usize>, AlignmentError> {
        let g = f.problem;
        let contact_similarity = |m: &ScaledMapping| -> Result<f64, AlignmentError> {
            let mc = self.mapped_contact(g.source_contact, g.substitute.points, m)?;
            Ok(self.similarity(g.source_contact, &mc.points, &mc.contact))
        };
        let r_w = record[0].refined_score.min(score0);
        let challenger = record
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, t)| t.admissible && t.refined_score < nt.margin * r_w)
            .min_by(|a, b| a.1.refined_score.total_cmp(&b.1.refined_score).then(a.0.cmp(&b.0)))
            .map(|(k, _)| k);
        let even: Vec<usize> =
            (1..record.len()).filter(|&k| record[k].admissible && record[k].refined_score <= r_w).collect();
        if challenger.is_none() && even.is_empty() {
            return Ok(None);
        }
        let s_w = contact_similarity(&f.mappings[f.winner])?;
        record[0].contact_similarity = Some(s_w);
        if let Some(k) = challenger {
            let s_c = contact_similarity(&record[k].refined)?;
            record[k].contact_similarity = Some(s_c);
            if s_c <= s_w {
                return Ok(Some(k));
            }
        }
        let mut best: Option<ContactPick> = None;
        for k in even {
            let s_c = match record[k].contact_similarity {
                Some(s) => s,
                None => contact_similarity(&record[k].refined)?,
            };
            record[k].contact_similarity = Some(s_c);
            if s_c < nt.contact_margin * s_w && best.as_ref().is_none_or(|b| s_c < b.similarity) {
                best = Some(ContactPick { similarity: s_c, tie: k });
            }
        }
        Ok(best.map(|b| b.tie))
    }

    /// The tool's other face: the ties a half turn about the grasp axis from `current` (box and refined), against
    /// it by the contact area's fit as executed; one below `executed_margin` times its fit replaces it (the best;
    /// ties to the earlier tie, box before refined). Records the fits it measured. `None` without a source anchor or
    /// when none is clearly better.
    fn other_face(
        &self,
        nt: &NearTieRefinement,
        f: &Finalists,
        current: &ScaledMapping,
        record: &mut [NearTie],
    ) -> Result<Option<FacePick>, AlignmentError> {
        let g = f.problem;
        let Some(grasp) = g.source.anchor.and_then(|a| (a - g.c_src).try_normalize(1e-9)) else { return Ok(None) };
        let half_turn = |m: &ScaledMapping| {
            let q = m.rotation() * current.rotation().inverse();
            q.angle() >= std::f64::consts::PI - FACE_TOLERANCE
                && q.axis().is_some_and(|a| a.dot(&grasp).abs() >= FACE_TOLERANCE.cos())
        };
        let f_cur = self.executed_fit(current, g)?;
        let mut better: Option<FacePick> = None;
        for (k, tie) in record.iter_mut().enumerate() {
            let box_m = f.mappings[tie.orientation];
            let b = if half_turn(&box_m) { Some(self.executed_fit(&box_m, g)?) } else { None };
            let r = if tie.admissible && half_turn(&tie.refined) {
                Some(self.executed_fit(&tie.refined, g)?)
            } else {
                None
            };
            (tie.box_executed_fit, tie.executed_fit) = (b, r);
            for (fit, refined) in [(b, false), (r, true)] {
                if let Some(fit) = fit
                    && fit < nt.executed_margin * f_cur
                    && better.as_ref().is_none_or(|p| fit < p.fit)
                {
                    better = Some(FacePick { fit, tie: k, refined });
                }
            }
        }
        Ok(better)
    }
}
