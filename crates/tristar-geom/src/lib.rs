//! SE(3) and screw math for TRI-STAR (being written; see issue 2).

/// A rigid transform: `t_a_b` is the pose of frame b expressed in frame a, so `t_a_b * t_b_c == t_a_c`.
pub type Pose = nalgebra::Isometry3<f64>;
