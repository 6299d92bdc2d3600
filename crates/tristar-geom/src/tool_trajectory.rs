//! Candidate tool trajectories: what a skill produces and what a robot executes (paper 2.2.2).
//!
//! A tool trajectory is a sequence of tool poses in the world frame, each labelled with the component of the tool
//! use it belongs to. Components always appear in the order preparation, contact, functional, finishing; any of
//! them may be empty except the functional one, which a trajectory must have for the robot to be judged able to do
//! the task (paper 2.4). It holds tool poses only, never joint angles or gripper poses: that is what lets the same
//! skill run on any arm.

use std::fmt;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::Pose;

/// The four components of a tool use (paper 2.1.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Component {
    /// From where the tool starts to just before contact ("hovering" in the authors' code).
    Preparation,
    /// From the end of preparation to the contact pose at the start of the functional component.
    Contact,
    /// The part of the motion that does the task (knock, stir, push, ...).
    Functional,
    /// Moving the tool away after the functional component ("unhovering" in the authors' code).
    Finishing,
}

impl Component {
    /// All components in execution order.
    pub const ALL: [Component; 4] =
        [Component::Preparation, Component::Contact, Component::Functional, Component::Finishing];

    /// The component's name as written in files and reports (`"preparation"`, `"contact"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Component::Preparation => "preparation",
            Component::Contact => "contact",
            Component::Functional => "functional",
            Component::Finishing => "finishing",
        }
    }
}

/// One labelled pose of a tool trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ToolWaypoint {
    /// Which component of the tool use this pose belongs to.
    pub component: Component,
    /// The pose of the tool in the world frame.
    pub t_world_tool: Pose,
}

/// Why a [`ToolTrajectory`] could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum ToolTrajectoryError {
    /// Components must appear in the order preparation, contact, functional, finishing.
    OutOfOrder {
        /// Index of the offending waypoint.
        index: usize,
        /// Its component.
        found: Component,
        /// The component of the waypoint before it.
        previous: Component,
    },
    /// A trajectory without a functional component cannot do a task.
    NoFunctionalComponent,
    /// A pose holds a NaN or infinite number.
    NonFinite {
        /// Index of the offending waypoint.
        index: usize,
    },
}

impl fmt::Display for ToolTrajectoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OutOfOrder { index, found, previous } => write!(
                f,
                "waypoint {index} is labelled {found:?} after a {previous:?} waypoint: components must appear in the \
                 order preparation, contact, functional, finishing"
            ),
            Self::NoFunctionalComponent => write!(f, "the trajectory has no functional waypoint"),
            Self::NonFinite { index } => write!(f, "waypoint {index} holds a non-finite number"),
        }
    }
}

impl std::error::Error for ToolTrajectoryError {}

/// A line of a tool: the line about which a turn of the tool leaves its task's outcome unchanged. An arm with
/// fewer than 6 joints that cannot reach a tool pose in full keeps this line and lets the tool turn about it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ToolLine {
    /// A point of the line (tool frame).
    pub point: Point3<f64>,
    /// Its direction (unit length): in the tool frame, or in the world when `in_world`.
    pub direction: Vector3<f64>,
    /// Whether the direction is fixed in the world (the line then moves with the point, not with the tool's
    /// orientation).
    pub in_world: bool,
}

impl ToolLine {
    /// The line through `point` along `direction`, both in the tool frame.
    pub fn in_tool(point: Point3<f64>, direction: Vector3<f64>) -> Self {
        Self { point, direction, in_world: false }
    }
}

/// A candidate tool trajectory: tool poses in the world frame, labelled by component, in execution order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToolTrajectory {
    waypoints: Vec<ToolWaypoint>,
}

impl ToolTrajectory {
    /// Builds a trajectory from its waypoints, checking the component order, that a functional component exists and
    /// that every number is finite.
    pub fn new(waypoints: Vec<ToolWaypoint>) -> Result<Self, ToolTrajectoryError> {
        for (index, w) in waypoints.iter().enumerate() {
            let finite = w.t_world_tool.translation.vector.iter().all(|x| x.is_finite())
                && w.t_world_tool.rotation.coords.iter().all(|x| x.is_finite());
            if !finite {
                return Err(ToolTrajectoryError::NonFinite { index });
            }
            if index > 0 {
                let previous = waypoints[index - 1].component;
                if w.component < previous {
                    return Err(ToolTrajectoryError::OutOfOrder { index, found: w.component, previous });
                }
            }
        }
        if !waypoints.iter().any(|w| w.component == Component::Functional) {
            return Err(ToolTrajectoryError::NoFunctionalComponent);
        }
        Ok(Self { waypoints })
    }

    /// Builds a trajectory from the poses of each component, in order.
    pub fn from_components(
        preparation: &[Pose],
        contact: &[Pose],
        functional: &[Pose],
        finishing: &[Pose],
    ) -> Result<Self, ToolTrajectoryError> {
        let parts = [preparation, contact, functional, finishing];
        let waypoints = Component::ALL
            .iter()
            .zip(parts)
            .flat_map(|(&component, poses)| {
                poses.iter().map(move |&t_world_tool| ToolWaypoint { component, t_world_tool })
            })
            .collect();
        Self::new(waypoints)
    }

    /// All waypoints in execution order.
    pub fn waypoints(&self) -> &[ToolWaypoint] {
        &self.waypoints
    }

    /// The index range of one component's waypoints (empty when the component is absent).
    pub fn range(&self, component: Component) -> std::ops::Range<usize> {
        let start = self.waypoints.partition_point(|w| w.component < component);
        let end = self.waypoints.partition_point(|w| w.component <= component);
        start..end
    }

    /// The waypoints of one component.
    pub fn component(&self, component: Component) -> &[ToolWaypoint] {
        &self.waypoints[self.range(component)]
    }

    /// Number of waypoints.
    pub fn len(&self) -> usize {
        self.waypoints.len()
    }

    /// Always false for a built trajectory (it has a functional waypoint); here for API completeness.
    pub fn is_empty(&self) -> bool {
        self.waypoints.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64) -> Pose {
        Pose::translation(x, 0.0, 0.0)
    }

    #[test]
    fn components_come_back_in_order() {
        let t = ToolTrajectory::from_components(&[at(0.0)], &[at(1.0), at(2.0)], &[at(3.0)], &[]).unwrap();
        assert_eq!(t.range(Component::Preparation), 0..1);
        assert_eq!(t.range(Component::Contact), 1..3);
        assert_eq!(t.range(Component::Functional), 3..4);
        assert_eq!(t.range(Component::Finishing), 4..4);
        assert_eq!(t.component(Component::Contact)[1].t_world_tool.translation.vector, Vector3::new(2.0, 0.0, 0.0));
    }

    #[test]
    fn out_of_order_is_refused() {
        let w = |component, x| ToolWaypoint { component, t_world_tool: at(x) };
        let err = ToolTrajectory::new(vec![w(Component::Functional, 0.0), w(Component::Contact, 1.0)]).unwrap_err();
        assert_eq!(
            err,
            ToolTrajectoryError::OutOfOrder { index: 1, found: Component::Contact, previous: Component::Functional }
        );
    }

    #[test]
    fn functional_component_is_required() {
        let err = ToolTrajectory::from_components(&[at(0.0)], &[], &[], &[at(1.0)]).unwrap_err();
        assert_eq!(err, ToolTrajectoryError::NoFunctionalComponent);
    }

    #[test]
    fn non_finite_is_refused() {
        let err = ToolTrajectory::from_components(&[], &[], &[at(f64::NAN)], &[]).unwrap_err();
        assert_eq!(err, ToolTrajectoryError::NonFinite { index: 0 });
    }
}
