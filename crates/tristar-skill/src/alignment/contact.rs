//! The contact areas of the three-step alignment (paper 2.3.1): the substitute's points near the source's contact
//! area under a mapping, the action part that holds it, and how similar two contact areas are (step 3's measure).

use nalgebra::Point3;
use tristar_percept::KdTree;
use tristar_percept::distance::symmetric_mean_distance;

use super::{AlignmentError, AlignmentObject, ObjectRole, ScaledMapping, ThreeStepAlignment};

/// The substitute mapped into the source's frame, and its contact area there.
pub(super) struct MappedContact {
    /// Every substitute point, mapped.
    pub(super) points: Vec<Point3<f64>>,
    /// The contact area (indices into the substitute's points, sorted).
    pub(super) contact: Vec<usize>,
}

impl ThreeStepAlignment {
    /// The substitute points (among `candidates`) near the source's contact area under a mapping: each source
    /// contact point's nearest within `contact_distance`, and every candidate within it of the area. When that
    /// gives no more than `min_contact_points` (a substitute whose part is thinner than the source's, mapped by
    /// its box), the distance doubles, up to 8 times `contact_distance`, before the area counts as missing.
    pub(super) fn contact_area(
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
    pub(super) fn mapped_contact(
        &self,
        source_contact: &[Point3<f64>],
        substitute: &[Point3<f64>],
        m: &ScaledMapping,
    ) -> Result<MappedContact, AlignmentError> {
        let points: Vec<Point3<f64>> = substitute.iter().map(|p| m.apply(p)).collect();
        let all: Vec<usize> = (0..substitute.len()).collect();
        let contact = self.contact_area(source_contact, &points, &all)?;
        Ok(MappedContact { points, contact })
    }

    /// The action part: the segment holding most of `contact` if it holds `action_part_share` of it, else the
    /// contact area itself.
    pub(super) fn action_part(&self, object: &AlignmentObject, contact: &[usize], role: ObjectRole) -> Vec<usize> {
        if role == ObjectRole::Manipulandum {
            return contact.to_vec();
        }
        let Some(seg) = object.segments else { return (0..object.points.len()).collect() };
        let mut counts: Vec<SegmentCount> = Vec::new();
        for &i in contact {
            match counts.iter_mut().find(|c| c.label == seg[i]) {
                Some(c) => c.points += 1,
                None => counts.push(SegmentCount { label: seg[i], points: 1 }),
            }
        }
        // Most points first, the smaller label on a tie.
        counts.sort_by(|a, b| b.points.cmp(&a.points).then(a.label.cmp(&b.label)));
        match counts.first() {
            Some(c) if c.points as f64 >= self.action_part_share * contact.len() as f64 => {
                (0..object.points.len()).filter(|&i| seg[i] == c.label).collect()
            }
            _ => contact.to_vec(),
        }
    }

    /// The similarity of the contact areas (m, smaller is better; [`super::AlignmentCandidate::similarity`]).
    pub(super) fn similarity(&self, source_contact: &[Point3<f64>], mapped: &[Point3<f64>], contact: &[usize]) -> f64 {
        if contact.len() <= self.min_contact_points {
            return f64::INFINITY;
        }
        let sub: Vec<Point3<f64>> = contact.iter().map(|&i| mapped[i]).collect();
        symmetric_mean_distance(source_contact, &sub).unwrap_or(f64::INFINITY)
    }
}

/// How many points of a contact area one segment holds.
struct SegmentCount {
    label: usize,
    points: usize,
}
