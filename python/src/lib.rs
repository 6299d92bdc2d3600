//! `tristar._tristar`: the native module under the `tristar` Python package. It takes and returns plain Python
//! values (poses as 7 floats `x, y, z, qx, qy, qz, qw`, configurations as lists); `tristar/__init__.py` converts
//! NumPy arrays, `(4, 4)` matrices and mesh objects to and from them. Long calls release the GIL. Bad input raises
//! `ValueError`, a valid request the robot or the method cannot meet raises `RuntimeError`, both with the messages
//! the CLI prints.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tristar_geom::Pose;
use tristar_percept::TriangleMesh;
use tristar_skill::alignment::{AlignmentObject, ThreeStepAlignment};
use tristar_skill::substitute::{SubstituteObjects, plan_substitution};
use tristar_skill::{ApplyParams, Demonstration, LearnParams, ObjectGeometry, Skill, Substitution, TaskConfig};

type Pose7 = [f64; 7];

fn bad(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

fn unmet(message: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(message.to_string())
}

fn pose_from(v: &Pose7, what: &str) -> PyResult<Pose> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(bad(format!("{what}: a non-finite number")));
    }
    let q = Quaternion::new(v[6], v[3], v[4], v[5]);
    if q.norm() < 1e-9 {
        return Err(bad(format!("{what}: the quaternion (qx, qy, qz, qw) is zero")));
    }
    Ok(Pose::from_parts(Translation3::new(v[0], v[1], v[2]), UnitQuaternion::from_quaternion(q)))
}

fn pose_to(t: &Pose) -> Pose7 {
    let (p, q) = (t.translation.vector, t.rotation.coords);
    [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
}

/// A mesh: a file (OBJ, PLY, STL) or vertices and triangles.
#[derive(FromPyObject)]
enum MeshInput {
    Path(PathBuf),
    Arrays(Vec<[f64; 3]>, Vec<[u32; 3]>),
}

impl MeshInput {
    fn load(&self, what: &str) -> PyResult<TriangleMesh> {
        match self {
            MeshInput::Path(p) => tristar_percept::io::read_mesh(p).map_err(|e| bad(format!("{what}: {e}"))),
            MeshInput::Arrays(v, f) => {
                TriangleMesh::new(v.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect(), f.clone())
                    .map_err(|e| bad(format!("{what}: {e}")))
            }
        }
    }
}

fn sample(mesh: &TriangleMesh, n: usize, seed: u64, what: &str) -> PyResult<Vec<Point3<f64>>> {
    let cloud = tristar_percept::sampling::sample_uniform(mesh, n, seed).map_err(|e| bad(format!("{what}: {e}")))?;
    Ok(cloud.points().to_vec())
}

fn write_text(path: &Path, text: String) -> PyResult<()> {
    std::fs::write(path, text).map_err(|e| bad(format!("{}: {e}", path.display())))
}

fn read_text(path: &Path, what: &str) -> PyResult<String> {
    std::fs::read_to_string(path).map_err(|e| bad(format!("{}: cannot read the {what}: {e}", path.display())))
}

/// A task configuration: where the manipulandum is and where it should go.
#[pyclass(name = "TaskConfig", module = "tristar._tristar", from_py_object)]
#[derive(Clone)]
struct PyTaskConfig {
    inner: Box<TaskConfig>,
}

#[pymethods]
impl PyTaskConfig {
    #[new]
    #[pyo3(signature = (start, goal=None, circles=None, scale=None, rotation=None))]
    fn new(
        start: Pose7,
        goal: Option<Pose7>,
        circles: Option<f64>,
        scale: Option<f64>,
        rotation: Option<f64>,
    ) -> PyResult<Self> {
        let start = pose_from(&start, "start")?;
        let goal = goal.map(|g| pose_from(&g, "goal")).transpose()?.unwrap_or(start);
        let mut inner = TaskConfig::new(start, goal);
        inner.circles = circles;
        inner.scale = scale;
        inner.rotation = rotation;
        Ok(Self { inner: Box::new(inner) })
    }

    /// Reads a configuration file (RON).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text = read_text(&path, "task configuration")?;
        TaskConfig::from_ron(&text)
            .map(|c| Self { inner: Box::new(c) })
            .map_err(|e| bad(format!("{}: {e}", path.display())))
    }

    /// Writes it as RON.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        write_text(&path, self.to_ron()?)
    }

    /// The configuration as RON text.
    fn to_ron(&self) -> PyResult<String> {
        self.inner.to_ron().map_err(bad)
    }

    /// A configuration from RON text.
    #[staticmethod]
    fn from_ron(text: &str) -> PyResult<Self> {
        TaskConfig::from_ron(text).map(|c| Self { inner: Box::new(c) }).map_err(bad)
    }

    #[getter]
    fn start(&self) -> Pose7 {
        pose_to(&self.inner.t_world_man_start)
    }

    #[getter]
    fn goal(&self) -> Pose7 {
        pose_to(&self.inner.t_world_man_goal)
    }
}

/// One candidate tool trajectory of a skill applied to a configuration.
#[pyclass(name = "Candidate", module = "tristar._tristar", get_all)]
struct PyCandidate {
    contact_angle: f64,
    t_tool_man: Pose7,
    touch_offset: Option<f64>,
    poses: Vec<Pose7>,
    components: Vec<String>,
}

/// A learned tool-use skill.
#[pyclass(name = "Skill", module = "tristar._tristar", from_py_object)]
#[derive(Clone)]
struct PySkill {
    // Boxed, as every class here: a Python object's memory is only 16-byte aligned.
    inner: Box<Skill>,
}

#[pymethods]
impl PySkill {
    /// Learns a skill from demonstration files (RON), with the meshes for contact areas when given.
    #[staticmethod]
    #[pyo3(signature = (demos, tool_mesh=None, manipulandum_mesh=None, samples=3000))]
    fn learn(
        py: Python<'_>,
        demos: Vec<PathBuf>,
        tool_mesh: Option<MeshInput>,
        manipulandum_mesh: Option<MeshInput>,
        samples: usize,
    ) -> PyResult<Self> {
        let demos = demos
            .iter()
            .map(|p| {
                Demonstration::from_ron(&read_text(p, "demonstration")?)
                    .map_err(|e| bad(format!("{}: {e}", p.display())))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let geometry = match (tool_mesh, manipulandum_mesh) {
            (Some(t), Some(m)) => {
                if samples == 0 {
                    return Err(bad("samples: must be at least 1"));
                }
                Some(ObjectGeometry {
                    tool_points: sample(&t.load("tool_mesh")?, samples, 11, "tool_mesh")?,
                    manipulandum_points: sample(&m.load("manipulandum_mesh")?, samples, 12, "manipulandum_mesh")?,
                })
            }
            (None, None) => None,
            _ => return Err(bad("give both tool_mesh and manipulandum_mesh, or neither")),
        };
        let skill = py.detach(|| Skill::learn(&demos, geometry.as_ref(), &LearnParams::default()));
        skill.map(|s| Self { inner: Box::new(s) }).map_err(bad)
    }

    /// Reads a skill file (RON, as `tristar learn` writes it).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text = read_text(&path, "skill")?;
        Skill::from_ron(&text).map(|s| Self { inner: Box::new(s) }).map_err(|e| bad(format!("{}: {e}", path.display())))
    }

    /// Writes the skill as RON.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        write_text(&path, self.to_ron()?)
    }

    /// The skill as RON text (what `save` writes).
    fn to_ron(&self) -> PyResult<String> {
        self.inner.to_ron().map_err(bad)
    }

    /// A skill from RON text.
    #[staticmethod]
    fn from_ron(text: &str) -> PyResult<Self> {
        Skill::from_ron(text).map(|s| Self { inner: Box::new(s) }).map_err(bad)
    }

    /// The task category: `NonPoseBased`, `FiniteGoal` or `InfiniteGoal`.
    #[getter]
    fn category(&self) -> String {
        format!("{:?}", self.inner.category)
    }

    /// The names of the tool and the manipulandum it was learned with.
    #[getter]
    fn objects(&self) -> (String, String) {
        (self.inner.tool.clone(), self.inner.manipulandum.clone())
    }

    /// The candidate tool trajectories for `config`, one per contact pose (with `substitution`, of the substitute
    /// objects).
    #[pyo3(signature = (config, range_step_deg=1.0, substitution=None))]
    fn apply(
        &self,
        py: Python<'_>,
        config: PyTaskConfig,
        range_step_deg: f64,
        substitution: Option<PySubstitution>,
    ) -> PyResult<Vec<PyCandidate>> {
        candidates(py, &self.inner, &config.inner, range_step_deg, substitution.as_ref().map(|s| &*s.inner))
            .map(|cs| cs.iter().map(candidate).collect())
    }
}

fn candidates(
    py: Python<'_>,
    skill: &Skill,
    config: &TaskConfig,
    range_step_deg: f64,
    substitution: Option<&Substitution>,
) -> PyResult<Vec<tristar_skill::Candidate>> {
    if !(range_step_deg.is_finite() && range_step_deg > 0.0) {
        return Err(bad(format!("range_step_deg: expected a step > 0 degrees, got {range_step_deg}")));
    }
    let params = ApplyParams { range_step: range_step_deg.to_radians(), ..ApplyParams::default() };
    py.detach(|| match substitution {
        None => skill.apply(config, &params).map_err(bad),
        Some(s) => skill.substitute(s, config, &params).map_err(bad),
    })
}

fn candidate(c: &tristar_skill::Candidate) -> PyCandidate {
    let w = c.trajectory.waypoints();
    PyCandidate {
        contact_angle: c.contact_angle,
        t_tool_man: pose_to(&c.t_tool_man),
        touch_offset: c.touch_offset,
        poses: w.iter().map(|w| pose_to(&w.t_world_tool)).collect(),
        components: w.iter().map(|w| w.component.name().to_string()).collect(),
    }
}

/// A skill mapped onto a substitute tool and manipulandum (paper 2.3).
#[pyclass(name = "Substitution", module = "tristar._tristar", from_py_object)]
#[derive(Clone)]
struct PySubstitution {
    inner: Box<Substitution>,
}

#[pymethods]
impl PySubstitution {
    /// The substitute tool in the source tool's frame.
    #[getter]
    fn t_srctool_subtool(&self) -> Pose7 {
        pose_to(&self.inner.t_srctool_subtool)
    }

    /// The substitute manipulandum in the source manipulandum's frame.
    #[getter]
    fn t_srcman_subman(&self) -> Pose7 {
        pose_to(&self.inner.t_srcman_subman)
    }

    /// How much the functional motion is scaled.
    #[getter]
    fn functional_scale(&self) -> f64 {
        self.inner.functional_scale
    }

    /// Writes it as RON (what `tristar apply --substitution` reads).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        write_text(&path, ron::ser::to_string_pretty(&self.inner, ron::ser::PrettyConfig::default()).map_err(bad)?)
    }

    /// Reads a substitution file (RON, from `save` or `tristar substitute --save`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text = read_text(&path, "substitution")?;
        ron::from_str(&text).map(|s| Self { inner: Box::new(s) }).map_err(|e| bad(format!("{}: {e}", path.display())))
    }
}

/// Star 2: the three-step alignment of `skill`'s objects onto a substitute tool and manipulandum, as
/// `tristar substitute` runs it (3,000 points sampled on each mesh, the manipulanda upright).
#[pyfunction]
#[pyo3(signature = (skill, tool_mesh, manipulandum_mesh, samples=3000))]
fn substitute(
    py: Python<'_>,
    skill: PySkill,
    tool_mesh: MeshInput,
    manipulandum_mesh: MeshInput,
    samples: usize,
) -> PyResult<PySubstitution> {
    if samples == 0 {
        return Err(bad("samples: must be at least 1"));
    }
    let tool = sample(&tool_mesh.load("tool_mesh")?, samples, 21, "tool_mesh")?;
    let man = sample(&manipulandum_mesh.load("manipulandum_mesh")?, samples, 22, "manipulandum_mesh")?;
    let objects = SubstituteObjects {
        tool: AlignmentObject::new(&tool),
        manipulandum: AlignmentObject::new(&man),
        source_tool_segments: None,
        source_tool_anchor: None,
    };
    let params = ThreeStepAlignment { manipulandum_up: Some(Vector3::z()), ..ThreeStepAlignment::default() };
    let plan = py.detach(|| plan_substitution(&skill.inner, &objects, &params)).map_err(unmet)?;
    Ok(PySubstitution { inner: Box::new(plan.substitution) })
}

/// An arm: a URDF chain standing at a base pose in the world (table) frame.
#[pyclass(name = "Arm", module = "tristar._tristar", from_py_object)]
#[derive(Clone)]
struct PyArm {
    // Boxed: the arm holds over-aligned (SIMD) data, and a Python object's memory is only 16-byte aligned.
    inner: Box<tristar_robot::Arm>,
}

#[pymethods]
impl PyArm {
    /// Any serial chain of a URDF, from `base` to `tip`, standing at `base_pose` (default the identity).
    #[staticmethod]
    #[pyo3(signature = (path, base, tip, base_pose=None))]
    fn from_urdf(path: PathBuf, base: &str, tip: &str, base_pose: Option<Pose7>) -> PyResult<Self> {
        let t = base_pose.map(|p| pose_from(&p, "base_pose")).transpose()?.unwrap_or_else(Pose::identity);
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let chain = tristar_robot::Chain::from_urdf_file(&path, base, tip)
            .map_err(|e| bad(format!("{}: {e}", path.display())))?;
        let arm = match tristar_robot::Arm::new(&name, chain.clone(), t, path.clone()) {
            Ok(a) => a,
            // as `tristar apply --robot`: an arm whose base cannot reach the home pose starts from the home seed
            Err(tristar_robot::ArmError::Home { .. }) => {
                let collision = tristar_robot::CollisionModel::at_table(&chain, &t);
                let q_home = tristar_robot::home_seed(&chain);
                let solver = tristar_robot::IkSolver::new(chain);
                tristar_robot::Arm {
                    robot: tristar_robot::Robot { name, solver, collision: Some(collision), t_world_base: t },
                    q_home,
                    urdf: path,
                    grasp_depth: tristar_robot::default_grasp_depth(),
                    stations: Vec::new(),
                }
            }
            Err(e) => return Err(bad(e)),
        };
        Ok(Self { inner: Box::new(arm) })
    }

    /// A shipped arm (`ur5e`, `baxter_left_arm`, `youbot_arm`) of a placements file (default: the source tree's
    /// `models/robots/placements.ron`).
    #[staticmethod]
    #[pyo3(signature = (name, placements=None))]
    fn shipped(name: &str, placements: Option<PathBuf>) -> PyResult<Self> {
        let file = match placements {
            Some(f) => f,
            None => tristar_sim::Shipped::source_tree()
                .ok_or_else(|| bad("no models folder in the source tree: give placements="))?
                .root()
                .join("robots/placements.ron"),
        };
        tristar_robot::Arm::from_placements(&file, name).map(|a| Self { inner: Box::new(a) }).map_err(bad)
    }

    /// The joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }

    /// Where every task starts: the home configuration.
    #[getter]
    fn home(&self) -> Vec<f64> {
        self.inner.q_home.clone()
    }

    /// The base's pose in the world.
    #[getter]
    fn base_pose(&self) -> Pose7 {
        pose_to(&self.inner.robot.t_world_base)
    }

    /// The tip link's pose in the world at `q`.
    fn fk(&self, q: Vec<f64>) -> PyResult<Pose7> {
        let t = self.inner.chain().fk(&q).map_err(bad)?;
        Ok(pose_to(&(self.inner.robot.t_world_base * t)))
    }

    /// Every joint solution that reaches the tip pose `pose` (world frame), nearest `seed` (default: home) first.
    #[pyo3(signature = (pose, seed=None))]
    fn ik(&self, pose: Pose7, seed: Option<Vec<f64>>) -> PyResult<Vec<Vec<f64>>> {
        let t_base_tip = self.inner.robot.t_world_base.inverse() * pose_from(&pose, "pose")?;
        let seed = seed.unwrap_or_else(|| self.inner.q_home.clone());
        match self.inner.robot.solver.solve_all(&t_base_tip, &seed) {
            Ok(all) => Ok(all
                .into_iter()
                .filter(|s| s.position_error < 1e-4 && s.orientation_error < 1e-3)
                .map(|s| s.q)
                .collect()),
            Err(tristar_robot::IkError::Unreachable { .. }) => Ok(Vec::new()),
            Err(e) => Err(bad(e)),
        }
    }
}

/// A joint trajectory the arm executes: the configurations and what each belongs to.
#[pyclass(name = "Plan", module = "tristar._tristar", get_all)]
struct PyPlan {
    joint_names: Vec<String>,
    positions: Vec<Vec<f64>>,
    components: Vec<String>,
    candidate: usize,
    status: String,
}

/// The joint trajectory of `skill` applied to `config` on `arm` holding the tool at `grasp` (`t_ee_tool`, the
/// tool in the tip link's frame), by the paper's execution rules (tristar_robot::plan_execution, as `tristar
/// apply` with an arm and `--grasp`; the held tool is not checked against the table).
#[pyfunction]
#[pyo3(signature = (skill, config, arm, grasp, range_step_deg=1.0))]
fn plan(
    py: Python<'_>,
    skill: PySkill,
    config: PyTaskConfig,
    arm: PyArm,
    grasp: Pose7,
    range_step_deg: f64,
) -> PyResult<PyPlan> {
    let grasp = pose_from(&grasp, "grasp")?;
    let cands = candidates(py, &skill.inner, &config.inner, range_step_deg, None)?;
    let trajectories: Vec<_> = cands.iter().map(|c| c.trajectory.clone()).collect();
    let arm = &arm.inner;
    let options = tristar_robot::ExecutionOptions::default();
    let planned = py.detach(|| tristar_robot::plan_execution(&arm.robot, &trajectories, &grasp, &arm.q_home, &options));
    let p = planned.map_err(|e| match e {
        tristar_robot::ExecutionError::BadInput(m) => bad(m),
        other => unmet(format!("not executable on {}: {other}", arm.robot.name)),
    })?;
    Ok(PyPlan {
        joint_names: arm.joint_names(),
        positions: p.waypoints.iter().map(|w| w.q.clone()).collect(),
        components: p.waypoints.iter().map(|w| w.component.name().to_string()).collect(),
        candidate: p.candidate,
        status: if p.cuts.is_empty() { "full" } else { "partial" }.to_string(),
    })
}

/// Runs a scenario file in the simulation (as `tristar simulate`); one dict per trial: `task`, `condition`,
/// `method`, `index`, `success`, `aborted` (the reason or None) and `metrics`.
#[pyfunction]
#[pyo3(signature = (scenario, trials=None, models=None))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    trials: Option<usize>,
    models: Option<PathBuf>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let shipped = match models {
        Some(m) => tristar_sim::Shipped::at(m),
        None => tristar_sim::Shipped::source_tree()
            .ok_or_else(|| bad("no models folder in the source tree: give models="))?,
    };
    let mut s = tristar_sim::scenario::Scenario::from_file(&scenario).map_err(bad)?;
    if let Some(n) = trials {
        if n == 0 {
            return Err(bad("trials: at least 1"));
        }
        s.trials = n;
    }
    let results = py.detach(|| tristar_sim::scenario::run_scenarios(&shipped, &[s], &|_| {})).map_err(unmet)?;
    let mut out = Vec::new();
    for r in &results {
        for c in &r.conditions {
            for t in &c.trials {
                let d = PyDict::new(py);
                let res = &t.result;
                d.set_item("task", format!("{:?}", res.task))?;
                d.set_item("condition", &c.condition)?;
                d.set_item("method", format!("{:?}", res.method))?;
                d.set_item("index", res.index)?;
                d.set_item("success", res.outcome.as_ref().is_some_and(|o| o.success))?;
                d.set_item("aborted", res.aborted.clone())?;
                let metrics = PyDict::new(py);
                if let Some(o) = &res.outcome {
                    for (k, v) in &o.metrics {
                        metrics.set_item(k, v)?;
                    }
                }
                d.set_item("metrics", metrics)?;
                out.push(d);
            }
        }
    }
    Ok(out)
}

/// A depth image file (16-bit PNG at `scale` m per unit, or `.npy`) as rows of depths in metres (NaN: none).
#[pyfunction]
#[pyo3(signature = (path, scale=tristar_percept::depth::MILLIMETRES))]
fn read_depth(path: PathBuf, scale: f64) -> PyResult<Vec<Vec<f32>>> {
    let image = tristar_percept::depth::read_depth(&path, scale).map_err(bad)?;
    Ok(image.depths().chunks(image.width() as usize).map(<[f32]>::to_vec).collect())
}

/// The objects on the table in calibrated views (as `tristar perceive`): `views` are (depth file, camera file)
/// pairs, `known` (name, mesh) pairs; one dict per object, largest first, with `points`, `centroid` and, when a
/// known mesh matched, `name`, `t_world_object` (7 floats), `fitness`, `inlier_rmse` and `equivalent_turns_deg`;
/// and the names of the known meshes that fit nothing.
#[pyfunction]
#[pyo3(signature = (views, known, depth_scale=tristar_percept::depth::MILLIMETRES, min_depth=0.1, max_depth=5.0))]
fn perceive<'py>(
    py: Python<'py>,
    views: Vec<(PathBuf, PathBuf)>,
    known: Vec<(String, MeshInput)>,
    depth_scale: f64,
    min_depth: f64,
    max_depth: f64,
) -> PyResult<(Vec<Bound<'py, PyDict>>, Vec<String>)> {
    use tristar_percept::scene::{KnownObject, ObjectsParams, View, find_objects};
    let mut clouds = Vec::with_capacity(views.len());
    for (depth, camera) in &views {
        let camera = tristar_percept::camera::read_camera(camera).map_err(bad)?;
        let cloud =
            tristar_percept::depth::read_world_cloud(depth, &camera, depth_scale, min_depth, max_depth).map_err(bad)?;
        clouds.push(View { cloud, background: None });
    }
    let known = known
        .iter()
        .map(|(name, mesh)| Ok(KnownObject { name: name.clone(), mesh: mesh.load(name)? }))
        .collect::<PyResult<Vec<_>>>()?;
    let scene = py.detach(|| find_objects(&clouds, &known, &ObjectsParams::default())).map_err(bad)?;
    let mut out = Vec::with_capacity(scene.objects.len());
    for o in &scene.objects {
        let d = PyDict::new(py);
        d.set_item("points", o.points)?;
        d.set_item("centroid", [o.centroid.x, o.centroid.y, o.centroid.z])?;
        if let Some(k) = &o.known {
            d.set_item("name", &k.name)?;
            d.set_item("t_world_object", pose_to(&k.t_world_object))?;
            d.set_item("fitness", k.fitness)?;
            d.set_item("inlier_rmse", k.inlier_rmse)?;
            d.set_item("equivalent_turns_deg", k.equivalent_turns_deg.clone())?;
        }
        out.push(d);
    }
    Ok((out, scene.not_found))
}

#[pymodule]
fn _tristar(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySkill>()?;
    m.add_class::<PyTaskConfig>()?;
    m.add_class::<PyCandidate>()?;
    m.add_class::<PySubstitution>()?;
    m.add_class::<PyArm>()?;
    m.add_class::<PyPlan>()?;
    m.add_function(wrap_pyfunction!(substitute, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(read_depth, m)?)?;
    m.add_function(wrap_pyfunction!(perceive, m)?)?;
    Ok(())
}
