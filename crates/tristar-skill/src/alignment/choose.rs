//! Step 3 of the three-step alignment (paper 2.3.1): of step 1's and step 2's candidates, the one whose contact
//! area is the more similar to the source's.

use super::{AlignmentCandidate, AlignmentError, ThreeStepAlignment};

impl ThreeStepAlignment {
    /// Step 3: the candidate whose contact area is the more similar to the source's (the symmetric mean
    /// nearest-neighbour distance between the two contact areas under the candidate's scaled mapping; smaller is
    /// better, a tie goes to step 1). An error when neither step found a contact area.
    pub(super) fn choose<'c>(
        &self,
        global: &'c AlignmentCandidate,
        local: &'c Result<AlignmentCandidate, String>,
    ) -> Result<&'c AlignmentCandidate, AlignmentError> {
        let chosen = match local {
            Ok(l) if l.similarity < global.similarity => l,
            _ => global,
        };
        if !chosen.similarity.is_finite() {
            return Err(AlignmentError::NoContactArea {
                global: global.contact.len(),
                local: local.as_ref().map(|l| l.contact.len()).unwrap_or(0),
                distance: self.contact_distance,
                needed: self.min_contact_points + 1,
            });
        }
        Ok(chosen)
    }
}
