//! Why the three-step alignment (paper 2.3.1) could not be computed.

use tristar_percept::PerceptError;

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
