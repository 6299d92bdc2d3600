//! A rigid-body world stepped by rapier: the table static, the manipulandum a dynamic body, the tool a kinematic
//! body that follows the tool poses it is given, at a fixed time step. The outcome is what the bodies do: nothing
//! is attached to the tool, and a body pushed into another is pushed out by the contact solver, not let through.
//!
//! The manipulandum collides as the convex decomposition of its mesh (parry's VHACD) and weighs its mesh's volume
//! times [`Material::density`]; the tool collides as the convex decomposition of its mesh too (a kinematic body
//! needs no mass; a triangle-mesh collider has no inside, so an object pushed by one can end up through it). The world's
//! z is up and the table top is the plane z = 0, as in [`crate::world`]. Each world steps on one thread, so the
//! same inputs give the same bits on one machine.
//!
//! This is the engine issue 19 makes the judge of the scenarios; the evaluators do not use it yet.

use nalgebra::{Translation3, UnitQuaternion};
use rapier3d_f64::math::{Pose as RPose, Rotation, Vector};
use rapier3d_f64::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle};
use tristar_geom::Pose;
use tristar_geom::pose::is_finite;
use tristar_percept::TriangleMesh;

/// Earth's gravity, m/s², along −z.
pub const GRAVITY: f64 = 9.81;

/// The fixed time step, s.
pub const TIME_STEP: f64 = 1.0 / 240.0;

/// Half the thickness of the table's slab, m (its top at z = 0).
const TABLE_HALF_THICKNESS: f64 = 0.05;

/// Half the table's width and depth, m.
const TABLE_HALF_SIZE: f64 = 1.5;

/// What a dynamic object is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// kg/m³. Default 500 (light wood, plastic toys).
    pub density: f64,
    /// Coulomb friction coefficient against the table and the tool. Default 0.5.
    pub friction: f64,
    /// Restitution. Default 0 (the objects do not bounce).
    pub restitution: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self { density: 500.0, friction: 0.5, restitution: 0.0 }
    }
}

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RigidError {
    /// A mesh has no faces or a non-finite vertex.
    #[error("the {what} mesh cannot be a rigid body: {message}")]
    BadMesh {
        /// `"object"` or `"tool"`.
        what: &'static str,
        /// Why.
        message: String,
    },
    /// A material value is out of range.
    #[error("material: {0}")]
    BadMaterial(String),
    /// A pose holds a non-finite number.
    #[error("the {0} pose holds a non-finite number")]
    BadPose(&'static str),
}

/// A table, one dynamic object on it and one kinematic tool.
pub struct RigidWorld {
    world: PhysicsWorld,
    object: RigidBodyHandle,
    tool: RigidBodyHandle,
}

impl std::fmt::Debug for RigidWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidWorld").field("t_world_object", &self.object_pose()).finish()
    }
}

fn to_rapier(t: &Pose) -> RPose {
    let q = t.rotation.quaternion();
    let p = t.translation.vector;
    RPose::from_parts(Vector::new(p.x, p.y, p.z), Rotation::from_xyzw(q.i, q.j, q.k, q.w))
}

fn from_rapier(t: &RPose) -> Pose {
    let (p, q) = (t.translation, t.rotation);
    Pose::from_parts(
        Translation3::new(p.x, p.y, p.z),
        UnitQuaternion::new_normalize(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

/// The mesh's vertices and faces as rapier takes them.
fn mesh_buffers(mesh: &TriangleMesh, what: &'static str) -> Result<(Vec<Vector>, Vec<[u32; 3]>), RigidError> {
    if mesh.faces().is_empty() {
        return Err(RigidError::BadMesh { what, message: "no faces".into() });
    }
    if !mesh.vertices().iter().all(|v| v.coords.iter().all(|x| x.is_finite())) {
        return Err(RigidError::BadMesh { what, message: "a non-finite vertex".into() });
    }
    Ok((mesh.vertices().iter().map(|v| Vector::new(v.x, v.y, v.z)).collect(), mesh.faces().to_vec()))
}

impl RigidWorld {
    /// The table, `object` at rest at `t_world_object` (a dynamic body of `material`) and `tool` at
    /// `t_world_tool` (kinematic, following [`RigidWorld::move_tool`]).
    pub fn new(
        object: &TriangleMesh,
        t_world_object: &Pose,
        material: &Material,
        tool: &TriangleMesh,
        t_world_tool: &Pose,
    ) -> Result<Self, RigidError> {
        let Material { density, friction, restitution } = *material;
        if !(density.is_finite() && density > 0.0) {
            return Err(RigidError::BadMaterial(format!("density {density} kg/m³: expected a finite value > 0")));
        }
        if !(friction.is_finite() && friction >= 0.0 && restitution.is_finite() && (0.0..=1.0).contains(&restitution)) {
            return Err(RigidError::BadMaterial(format!(
                "friction {friction}, restitution {restitution}: expected friction >= 0 and restitution in [0, 1]"
            )));
        }
        if !is_finite(t_world_object) {
            return Err(RigidError::BadPose("object"));
        }
        if !is_finite(t_world_tool) {
            return Err(RigidError::BadPose("tool"));
        }
        let (object_vertices, object_faces) = mesh_buffers(object, "object")?;
        let (tool_vertices, tool_faces) = mesh_buffers(tool, "tool")?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -GRAVITY);
        world.integration_parameters.dt = TIME_STEP;
        let table = RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -TABLE_HALF_THICKNESS));
        let slab = ColliderBuilder::cuboid(TABLE_HALF_SIZE, TABLE_HALF_SIZE, TABLE_HALF_THICKNESS).friction(friction);
        world.insert(table, slab);
        // Never asleep: a sleeping body is not woken by a kinematic tool moving into it, which then passes inside.
        let body = RigidBodyBuilder::dynamic().pose(to_rapier(t_world_object)).ccd_enabled(true).can_sleep(false);
        let shape = ColliderBuilder::convex_decomposition(&object_vertices, &object_faces)
            .density(density)
            .friction(friction)
            .restitution(restitution);
        let (object, _) = world.insert(body, shape);
        let kinematic = RigidBodyBuilder::kinematic_position_based().pose(to_rapier(t_world_tool));
        let tool_shape = ColliderBuilder::convex_decomposition(&tool_vertices, &tool_faces).friction(friction);
        let (tool, _) = world.insert(kinematic, tool_shape);
        Ok(Self { world, object, tool })
    }

    /// One time step with the tool moving to `t_world_tool` over it (a pose with a non-finite number holds the
    /// tool where it is).
    pub fn move_tool(&mut self, t_world_tool: &Pose) {
        let target = if is_finite(t_world_tool) { *t_world_tool } else { self.tool_pose() };
        if let Some(tool) = self.world.bodies.get_mut(self.tool) {
            tool.set_next_kinematic_position(to_rapier(&target));
        }
        self.world.step();
    }

    /// The tool moved along `poses`, `steps_per_pose` time steps to each (linearly in translation, by slerp in
    /// rotation, from where the tool was).
    pub fn follow(&mut self, poses: &[Pose], steps_per_pose: usize) {
        let steps = steps_per_pose.max(1);
        for target in poses {
            let from = self.tool_pose();
            for k in 1..=steps {
                self.move_tool(&from.lerp_slerp(target, k as f64 / steps as f64));
            }
        }
    }

    /// `steps` time steps with the tool held still.
    pub fn settle(&mut self, steps: usize) {
        let here = self.tool_pose();
        for _ in 0..steps {
            self.move_tool(&here);
        }
    }

    /// Where the object is.
    pub fn object_pose(&self) -> Pose {
        self.world.bodies.get(self.object).map_or_else(Pose::identity, |b| from_rapier(b.position()))
    }

    /// Where the tool is.
    pub fn tool_pose(&self) -> Pose {
        self.world.bodies.get(self.tool).map_or_else(Pose::identity, |b| from_rapier(b.position()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tristar_percept::shapes;

    /// A 6 cm cube resting on the table at the origin, and a 1 cm by 4 cm by 4 cm paddle.
    fn world(t_world_tool: &Pose) -> RigidWorld {
        let cube = shapes::box_mesh(&nalgebra::Vector3::new(0.06, 0.06, 0.06)).unwrap();
        let paddle = shapes::box_mesh(&nalgebra::Vector3::new(0.01, 0.04, 0.04)).unwrap();
        RigidWorld::new(&cube, &Pose::translation(0.0, 0.0, 0.03), &Material::default(), &paddle, t_world_tool).unwrap()
    }

    #[test]
    fn an_object_rests_on_the_table() {
        let mut w = world(&Pose::translation(0.5, 0.0, 0.1));
        w.settle(240);
        let t = w.object_pose();
        assert!((t.translation.vector.z - 0.03).abs() < 2e-3, "{t}");
        assert!(t.translation.vector.xy().norm() < 1e-3, "{t}");
    }

    fn pushed() -> Pose {
        let mut w = world(&Pose::translation(-0.1, 0.0, 0.03));
        w.settle(60);
        let path: Vec<Pose> = (1..=20).map(|i| Pose::translation(-0.1 + 0.01 * i as f64, 0.0, 0.03)).collect();
        w.follow(&path, 12);
        w.settle(120);
        w.object_pose()
    }

    #[test]
    fn a_push_from_the_side_moves_the_object_and_never_passes_through_it() {
        let t = pushed();
        assert_eq!(t, pushed(), "the same push gives the same bits");
        // the paddle's face ends at x = 0.105: the cube (half width 0.03) is pushed ahead of it, not left behind
        assert!(t.translation.vector.x > 0.1, "{t}");
        assert!(t.translation.vector.x - 0.03 > 0.105 - 0.003, "the cube is ahead of the paddle: {t}");
    }

    #[test]
    fn a_tool_passing_above_the_object_does_not_move_it() {
        let mut w = world(&Pose::translation(-0.1, 0.0, 0.1));
        w.settle(60);
        let path: Vec<Pose> = (1..=20).map(|i| Pose::translation(-0.1 + 0.01 * i as f64, 0.0, 0.1)).collect();
        w.follow(&path, 12);
        w.settle(60);
        let t = w.object_pose();
        assert!((t.translation.vector - nalgebra::Vector3::new(0.0, 0.0, 0.03)).norm() < 1e-3, "{t}");
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let cube = shapes::box_mesh(&nalgebra::Vector3::new(0.06, 0.06, 0.06)).unwrap();
        let bad = Material { density: 0.0, ..Material::default() };
        let p = Pose::identity();
        assert!(matches!(RigidWorld::new(&cube, &p, &bad, &cube, &p), Err(RigidError::BadMaterial(_))));
        let nan = Pose::translation(f64::NAN, 0.0, 0.0);
        let ok = Material::default();
        assert!(matches!(RigidWorld::new(&cube, &nan, &ok, &cube, &p), Err(RigidError::BadPose("object"))));
        let mut w = world(&Pose::translation(0.5, 0.0, 0.1));
        w.move_tool(&nan);
        assert_eq!(w.tool_pose().translation.vector, nalgebra::Vector3::new(0.5, 0.0, 0.1));
    }
}
