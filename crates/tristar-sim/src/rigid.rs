//! A rigid-body world stepped by rapier: the table static, the manipulandum (and any small loose bodies, such as
//! the beads in a bowl) dynamic, the tool a kinematic body that follows the tool poses it is given, at a fixed time
//! step. The outcome is what the bodies do: nothing is attached to the tool, and a body pushed into another is
//! pushed out by the contact solver, not let through.
//!
//! A mesh collides as its convex decomposition (parry's VHACD, [`collision_shape`], computed once per mesh and
//! cached for the process), a dynamic one weighing its decomposition's volume times [`Material::density`]; a
//! kinematic tool needs no mass. A triangle-mesh collider is not used: it has no inside, so an object pushed by one
//! can end up through it. The world's z is up and the table top is the plane z = 0, as in [`crate::world`]. Each
//! world steps on one thread, so the same inputs give the same bits on one machine.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Mutex, OnceLock};

use nalgebra::{Point3, Translation3, UnitQuaternion};
use rapier3d_f64::math::{Pose as RPose, Rotation, Vector};
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, SharedShape,
};
use tristar_geom::Pose;
use tristar_geom::pose::is_finite;
use tristar_percept::TriangleMesh;
pub use tristar_skill::object::Material;

/// Earth's gravity, m/s², along −z.
pub const GRAVITY: f64 = 9.81;

/// The fixed time step, s.
pub const TIME_STEP: f64 = 1.0 / 240.0;

/// The length scale rapier's tolerances are relative to, m: the size of a tabletop object. With it the solver lets
/// bodies overlap by at most 0.1 mm and predicts contacts 2 mm ahead.
const LENGTH_UNIT: f64 = 0.1;

/// Half the thickness of the table's slab, m (its top at z = 0).
const TABLE_HALF_THICKNESS: f64 = 0.05;

/// Half the table's width and depth, m.
const TABLE_HALF_SIZE: f64 = 1.5;

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RigidError {
    /// A mesh has no faces or a non-finite vertex, or its decomposition is empty.
    #[error("the {what} mesh cannot be a rigid body: {message}")]
    BadMesh {
        /// `"object"`, `"tool"`, ...
        what: &'static str,
        /// Why.
        message: String,
    },
    /// A material value is out of range.
    #[error("material: {0}")]
    BadMaterial(String),
    /// A pose or a size holds a non-finite or out-of-range number.
    #[error("the {0} holds a non-finite or out-of-range number")]
    BadValue(&'static str),
}

/// A body of a [`RigidWorld`], for contact queries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    /// The table.
    Table,
    /// The tool.
    Tool,
    /// A dynamic body, by the index [`RigidWorld::add_object`] or [`RigidWorld::add_ball`] returned.
    Dynamic(usize),
}

/// A table, dynamic bodies on it and one kinematic tool.
pub struct RigidWorld {
    world: PhysicsWorld,
    table: ColliderHandle,
    tool: (RigidBodyHandle, ColliderHandle),
    dynamic: Vec<(RigidBodyHandle, ColliderHandle)>,
    time: f64,
}

impl std::fmt::Debug for RigidWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidWorld")
            .field("time", &self.time)
            .field("t_world_tool", &self.tool_pose())
            .field("dynamic", &self.dynamic.len())
            .finish()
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

fn check_material(material: &Material) -> Result<(), RigidError> {
    let Material { density, friction, restitution } = *material;
    if !(density.is_finite() && density > 0.0) {
        return Err(RigidError::BadMaterial(format!("density {density} kg/m³: expected a finite value > 0")));
    }
    if !(friction.is_finite() && friction >= 0.0 && restitution.is_finite() && (0.0..=1.0).contains(&restitution)) {
        return Err(RigidError::BadMaterial(format!(
            "friction {friction}, restitution {restitution}: expected friction >= 0 and restitution in [0, 1]"
        )));
    }
    Ok(())
}

/// The convex decomposition of `mesh` (VHACD with parry's defaults) as a compound shape, computed once per mesh
/// (by the bits of its vertices and faces) and shared by every world of the process after that.
///
/// Errors: [`RigidError::BadMesh`] for a mesh with no faces, a non-finite vertex or an empty decomposition.
pub fn collision_shape(mesh: &TriangleMesh, what: &'static str) -> Result<SharedShape, RigidError> {
    static CACHE: OnceLock<Mutex<HashMap<u64, SharedShape>>> = OnceLock::new();
    if mesh.faces().is_empty() {
        return Err(RigidError::BadMesh { what, message: "no faces".into() });
    }
    if !mesh.vertices().iter().all(|v| v.coords.iter().all(|x| x.is_finite())) {
        return Err(RigidError::BadMesh { what, message: "a non-finite vertex".into() });
    }
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    mesh.vertices().len().hash(&mut hasher);
    for v in mesh.vertices() {
        v.coords.iter().for_each(|x| x.to_bits().hash(&mut hasher));
    }
    mesh.faces().hash(&mut hasher);
    let key = hasher.finish();
    let cache = CACHE.get_or_init(Mutex::default);
    if let Some(shape) = cache.lock().map_err(|_| poisoned(what))?.get(&key) {
        return Ok(shape.clone());
    }
    // Decomposed outside the lock: two threads may both decompose a new mesh, and get the same shape.
    let vertices: Vec<Vector> = mesh.vertices().iter().map(|v| Vector::new(v.x, v.y, v.z)).collect();
    let shape = SharedShape::convex_decomposition(&vertices, mesh.faces());
    if shape.as_compound().is_none_or(|c| c.shapes().is_empty()) {
        return Err(RigidError::BadMesh { what, message: "its convex decomposition is empty".into() });
    }
    cache.lock().map_err(|_| poisoned(what))?.insert(key, shape.clone());
    Ok(shape)
}

fn poisoned(what: &'static str) -> RigidError {
    RigidError::BadMesh { what, message: "the decomposition cache was poisoned by a panic".into() }
}

impl RigidWorld {
    /// The table (of `table_friction`) and the tool, `tool` at `t_world_tool` (kinematic, following
    /// [`RigidWorld::move_tool`], with `tool_friction`).
    pub fn new(
        table_friction: f64,
        tool: &TriangleMesh,
        t_world_tool: &Pose,
        tool_friction: f64,
    ) -> Result<Self, RigidError> {
        for friction in [table_friction, tool_friction] {
            if !(friction.is_finite() && friction >= 0.0) {
                return Err(RigidError::BadMaterial(format!("friction {friction}: expected a finite value >= 0")));
            }
        }
        if !is_finite(t_world_tool) {
            return Err(RigidError::BadValue("tool pose"));
        }
        let tool_shape = collision_shape(tool, "tool")?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -GRAVITY);
        world.integration_parameters.dt = TIME_STEP;
        world.integration_parameters.length_unit = LENGTH_UNIT;
        let slab = RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -TABLE_HALF_THICKNESS));
        let top =
            ColliderBuilder::cuboid(TABLE_HALF_SIZE, TABLE_HALF_SIZE, TABLE_HALF_THICKNESS).friction(table_friction);
        let (_, table) = world.insert(slab, top);
        let kinematic = RigidBodyBuilder::kinematic_position_based().pose(to_rapier(t_world_tool));
        let tool = world.insert(kinematic, ColliderBuilder::new(tool_shape).friction(tool_friction));
        Ok(Self { world, table, tool, dynamic: Vec::new(), time: 0.0 })
    }

    fn add_dynamic(&mut self, pose: RPose, collider: ColliderBuilder, material: &Material) -> usize {
        // Never asleep: a sleeping body is not woken by a kinematic tool moving into it, which then passes inside.
        let body = RigidBodyBuilder::dynamic().pose(pose).ccd_enabled(true).can_sleep(false);
        let collider = collider.density(material.density).friction(material.friction).restitution(material.restitution);
        self.dynamic.push(self.world.insert(body, collider));
        self.dynamic.len() - 1
    }

    /// Adds `mesh` at `t_world_object`, a dynamic body of `material`; returns its index ([`Body::Dynamic`]).
    pub fn add_object(
        &mut self,
        mesh: &TriangleMesh,
        t_world_object: &Pose,
        material: &Material,
    ) -> Result<usize, RigidError> {
        check_material(material)?;
        if !is_finite(t_world_object) {
            return Err(RigidError::BadValue("object pose"));
        }
        let shape = collision_shape(mesh, "object")?;
        Ok(self.add_dynamic(to_rapier(t_world_object), ColliderBuilder::new(shape), material))
    }

    /// Adds a ball of `radius` centred at `centre`, a dynamic body of `material`; returns its index.
    pub fn add_ball(&mut self, radius: f64, centre: &Point3<f64>, material: &Material) -> Result<usize, RigidError> {
        check_material(material)?;
        if !(radius.is_finite() && radius > 0.0 && centre.coords.iter().all(|x| x.is_finite())) {
            return Err(RigidError::BadValue("ball"));
        }
        let pose = RPose::from_parts(Vector::new(centre.x, centre.y, centre.z), Rotation::IDENTITY);
        Ok(self.add_dynamic(pose, ColliderBuilder::ball(radius), material))
    }

    /// One time step with the tool moving to `t_world_tool` over it (a pose with a non-finite number holds the
    /// tool where it is).
    pub fn move_tool(&mut self, t_world_tool: &Pose) {
        let target = if is_finite(t_world_tool) { *t_world_tool } else { self.tool_pose() };
        if let Some(tool) = self.world.bodies.get_mut(self.tool.0) {
            tool.set_next_kinematic_position(to_rapier(&target));
        }
        self.world.step();
        self.time += TIME_STEP;
    }

    /// The tool moved along `poses` reaching each at its time in `times` (s, from the first pose, at which the
    /// tool starts; non-decreasing), interpolated at the time step; `each_step` sees the world after every step.
    /// Poses past the end of `times` are left out.
    pub fn follow_timed(&mut self, poses: &[Pose], times: &[f64], mut each_step: impl FnMut(&RigidWorld)) {
        let start = self.time;
        for (w, t) in poses.windows(2).zip(times.windows(2)) {
            let (a, b) = (&w[0], &w[1]);
            let (t0, t1) = (t[0], t[1]);
            // a jump (no time, or a time that is not a number): the next segment starts from its own first pose
            if t1.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            while self.time - start + 0.5 * TIME_STEP < t1 {
                let s = ((self.time - start + TIME_STEP - t0) / (t1 - t0)).clamp(0.0, 1.0);
                self.move_tool(&a.lerp_slerp(b, s));
                each_step(self);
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

    /// Simulated time so far, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Where dynamic body `index` is (the identity for an index never returned).
    pub fn object_pose(&self, index: usize) -> Pose {
        self.dynamic
            .get(index)
            .and_then(|(h, _)| self.world.bodies.get(*h))
            .map_or_else(Pose::identity, |b| from_rapier(b.position()))
    }

    /// How fast dynamic body `index` moves, m/s (0 for an index never returned).
    pub fn speed(&self, index: usize) -> f64 {
        self.dynamic.get(index).and_then(|(h, _)| self.world.bodies.get(*h)).map_or(0.0, |b| b.linvel().length())
    }

    /// Where the tool is.
    pub fn tool_pose(&self) -> Pose {
        self.world.bodies.get(self.tool.0).map_or_else(Pose::identity, |b| from_rapier(b.position()))
    }

    fn collider(&self, body: Body) -> Option<ColliderHandle> {
        match body {
            Body::Table => Some(self.table),
            Body::Tool => Some(self.tool.1),
            Body::Dynamic(i) => self.dynamic.get(i).map(|(_, c)| *c),
        }
    }

    /// The least distance between two bodies as the last step's contact detection saw it, m (negative when they
    /// overlap); `None` when they are further apart than the contact prediction distance (2 mm).
    pub fn gap(&self, a: Body, b: Body) -> Option<f64> {
        let (a, b) = (self.collider(a)?, self.collider(b)?);
        self.world.contact_pair(a, b)?.find_deepest_contact().map(|(_, c)| c.dist)
    }

    /// Whether the two bodies touch: closer than `tolerance` (m) at the last step.
    pub fn touching(&self, a: Body, b: Body, tolerance: f64) -> bool {
        self.gap(a, b).is_some_and(|d| d <= tolerance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tristar_percept::shapes;

    const CUBE: usize = 0;

    /// A 6 cm cube resting on the table at the origin, and a 1 cm by 4 cm by 4 cm paddle.
    fn world(t_world_tool: &Pose) -> RigidWorld {
        let cube = shapes::box_mesh(&nalgebra::Vector3::new(0.06, 0.06, 0.06)).unwrap();
        let paddle = shapes::box_mesh(&nalgebra::Vector3::new(0.01, 0.04, 0.04)).unwrap();
        let mut w = RigidWorld::new(0.5, &paddle, t_world_tool, 0.5).unwrap();
        assert_eq!(w.add_object(&cube, &Pose::translation(0.0, 0.0, 0.03), &Material::default()).unwrap(), CUBE);
        w
    }

    #[test]
    fn an_object_rests_on_the_table() {
        let mut w = world(&Pose::translation(0.5, 0.0, 0.1));
        w.settle(240);
        let t = w.object_pose(CUBE);
        assert!((t.translation.vector.z - 0.03).abs() < 1e-3, "{t}");
        assert!(t.translation.vector.xy().norm() < 1e-3, "{t}");
        assert!(w.touching(Body::Dynamic(CUBE), Body::Table, 1e-3));
        assert!(!w.touching(Body::Dynamic(CUBE), Body::Tool, 1e-3));
    }

    fn pushed() -> Pose {
        let mut w = world(&Pose::translation(-0.1, 0.0, 0.03));
        w.settle(60);
        let path: Vec<Pose> = (0..=20).map(|i| Pose::translation(-0.1 + 0.01 * i as f64, 0.0, 0.03)).collect();
        let times: Vec<f64> = (0..=20).map(|i| 0.05 * i as f64).collect();
        w.follow_timed(&path, &times, |_| {});
        assert!((w.time() - (0.25 + 1.0)).abs() < 1.5 * TIME_STEP, "{}", w.time());
        assert!(w.touching(Body::Dynamic(CUBE), Body::Tool, 1e-3), "the paddle is pushing the cube");
        w.settle(120);
        w.object_pose(CUBE)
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
        let path: Vec<Pose> = (0..=20).map(|i| Pose::translation(-0.1 + 0.01 * i as f64, 0.0, 0.1)).collect();
        let times: Vec<f64> = (0..=20).map(|i| 0.05 * i as f64).collect();
        w.follow_timed(&path, &times, |_| {});
        w.settle(60);
        let t = w.object_pose(CUBE);
        assert!((t.translation.vector - nalgebra::Vector3::new(0.0, 0.0, 0.03)).norm() < 1e-3, "{t}");
    }

    #[test]
    fn a_ball_dropped_into_nothing_falls_to_the_table() {
        let mut w = world(&Pose::translation(0.5, 0.0, 0.1));
        let ball = w.add_ball(0.005, &Point3::new(0.2, 0.0, 0.05), &Material::default()).unwrap();
        w.settle(240);
        let z = w.object_pose(ball).translation.vector.z;
        assert!((z - 0.005).abs() < 1e-3, "{z}");
    }

    #[test]
    fn a_mesh_is_decomposed_once() {
        let cube = shapes::box_mesh(&nalgebra::Vector3::new(0.061, 0.06, 0.06)).unwrap();
        let a = collision_shape(&cube, "object").unwrap();
        let b = collision_shape(&cube.clone(), "object").unwrap();
        assert!(std::sync::Arc::ptr_eq(&a.0, &b.0));
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let cube = shapes::box_mesh(&nalgebra::Vector3::new(0.06, 0.06, 0.06)).unwrap();
        let p = Pose::identity();
        let nan = Pose::translation(f64::NAN, 0.0, 0.0);
        assert!(matches!(RigidWorld::new(0.5, &cube, &nan, 0.5), Err(RigidError::BadValue("tool pose"))));
        assert!(matches!(RigidWorld::new(-1.0, &cube, &p, 0.5), Err(RigidError::BadMaterial(_))));
        let mut w = world(&Pose::translation(0.5, 0.0, 0.1));
        let bad = Material { density: 0.0, ..Material::default() };
        assert!(matches!(w.add_object(&cube, &p, &bad), Err(RigidError::BadMaterial(_))));
        assert!(matches!(w.add_object(&cube, &nan, &Material::default()), Err(RigidError::BadValue(_))));
        assert!(matches!(w.add_ball(-1.0, &Point3::origin(), &Material::default()), Err(RigidError::BadValue(_))));
        w.move_tool(&nan);
        assert_eq!(w.tool_pose().translation.vector, nalgebra::Vector3::new(0.5, 0.0, 0.1));
    }
}
