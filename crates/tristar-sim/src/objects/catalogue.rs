//! The catalogue of tools and manipulanda: the source objects of the seven tasks (paper Figure 4) and three
//! substitute pairs for knocking, stirring, pushing, scooping and cutting (Figure 8), differing in size, in shape or
//! both, including geometrically distinct ones (a knife that pushes, a frying pan that scoops, a spoon that stirs).
//!
//! Each object is a recipe ([`Solid`]) with the features that the task evaluators measure against (a gavel's
//! striking face, a knife's edge, a screw's slot), in metres. [`ObjectModel::build`] polygonises and simplifies the
//! recipe into a closed mesh and centres it on its bounding box, as the paper does with scanned meshes; the
//! generator (`cargo xtask gen-objects`) writes each as `models/objects/<name>.obj` with a RON sidecar.

use nalgebra::{Point2, Point3, Unit, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_percept::TriangleMesh;

use super::polygonize::polygonize;
use super::simplify::{SimplifyLimits, simplify};
use super::solid::Solid;
use tristar_skill::object::{Feature, Kind, ObjectSpec, Role, SPEC_VERSION, Task};

/// An object's recipe: its solid, its features in the solid's frame, and the mesh resolution.
#[derive(Debug, Clone)]
pub struct ObjectModel {
    /// Name, role, task, kind, description; features as built (before centring).
    pub spec: ObjectSpec,
    /// The solid.
    pub solid: Solid,
    /// Grid cell of the polygoniser, m.
    pub cell: f64,
}

/// A built object: its mesh and its sidecar, both in the centred frame.
#[derive(Debug, Clone)]
pub struct BuiltObject {
    /// The closed mesh.
    pub mesh: TriangleMesh,
    /// The sidecar.
    pub spec: ObjectSpec,
}

impl ObjectModel {
    /// Polygonises (at `cell`), simplifies (surface error at most a quarter cell), centres the mesh on its bounding
    /// box and moves the features with it. Vertices are rounded to 0.1 µm so that files are short and stable.
    pub fn build(&self) -> Result<BuiltObject, tristar_percept::PerceptError> {
        let dense = polygonize(&self.solid, self.cell)
            .ok_or(tristar_percept::PerceptError::Empty { what: "solid (the recipe encloses no volume)" })?;
        let mesh = simplify(&dense, &SimplifyLimits { target_faces: 0, max_error: 0.25 * self.cell });
        let (lo, hi) = mesh.vertices.iter().fold(
            (Point3::from(Vector3::repeat(f64::INFINITY)), Point3::from(Vector3::repeat(f64::NEG_INFINITY))),
            |(lo, hi), v| (lo.inf(v), hi.sup(v)),
        );
        let centre = nalgebra::center(&lo, &hi).coords;
        let round = |x: f64| (x * 1e7).round() / 1e7;
        let vertices = mesh.vertices.iter().map(|v| (v - centre).map(round)).collect();
        let mut spec = self.spec.clone();
        for f in &mut spec.features {
            f.point = (f.point - centre).map(round);
        }
        Ok(BuiltObject { mesh: TriangleMesh::new(vertices, mesh.faces)?, spec })
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Building blocks

fn at(s: Solid, x: f64, y: f64, z: f64) -> Solid {
    s.placed(Pose::translation(x, y, z))
}

fn turned(s: Solid, axis: Vector3<f64>, angle: f64) -> Solid {
    s.placed(Pose::from_parts(
        nalgebra::Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), angle),
    ))
}

/// A cylinder along z from `z0` to `z1`.
fn rod(radius: f64, z0: f64, z1: f64) -> Solid {
    at(Solid::Cylinder { radius, half_height: 0.5 * (z1 - z0) }, 0.0, 0.0, 0.5 * (z0 + z1))
}

/// A cylinder along x, centred at `c`, of length `length`.
fn rod_x(radius: f64, length: f64, c: Point3<f64>) -> Solid {
    at(
        turned(Solid::Cylinder { radius, half_height: 0.5 * length }, Vector3::y(), std::f64::consts::FRAC_PI_2),
        c.x,
        c.y,
        c.z,
    )
}

fn cuboid(half: [f64; 3], rounding: f64, c: [f64; 3]) -> Solid {
    at(Solid::Box { half: Vector3::from(half), rounding }, c[0], c[1], c[2])
}

/// A bowl of revolution standing on z = 0: outer radius `floor` at the bottom, `rim` at height `height`, walls
/// `wall` thick.
fn bowl(floor: f64, rim: f64, height: f64, wall: f64) -> Solid {
    let p = |r: f64, z: f64| Point2::new(r, z);
    Solid::Lathe {
        profile: vec![
            p(0.0, 0.0),
            p(floor, 0.0),
            p(rim, height),
            p(rim - wall, height),
            p(floor - wall, wall),
            p(0.0, wall),
        ],
    }
}

/// A hemispherical shell of outer radius `r`, opening towards +z, its rim at z = 0.
fn cup(r: f64, wall: f64) -> Solid {
    Solid::Sphere { radius: r }.minus(Solid::Sphere { radius: r - wall }).minus(cuboid([r, r, r], 0.0, [0.0, 0.0, r]))
}

/// A prism with `thickness` along y whose profile is `outline` in the xz plane.
fn plate_xz(outline: &[(f64, f64)], thickness: f64) -> Solid {
    let polygon = outline.iter().map(|&(x, z)| Point2::new(x, z)).collect();
    // The prism extrudes along its own z; turn its (x, y, z) into the object's (x, z, −y).
    turned(Solid::Prism { polygon, half_height: 0.5 * thickness }, Vector3::x(), std::f64::consts::FRAC_PI_2)
}

/// A prism of `height` standing on z = 0 with the outline in the xy plane.
fn slab_xy(outline: Vec<Point2<f64>>, height: f64) -> Solid {
    at(Solid::Prism { polygon: outline, half_height: 0.5 * height }, 0.0, 0.0, 0.5 * height)
}

fn feature(name: &str, point: [f64; 3], direction: Option<[f64; 3]>) -> Feature {
    Feature {
        name: name.to_string(),
        point: Point3::from(point),
        direction: direction.map(|d| Vector3::from(d).normalize()),
        secondary: None,
        size: None,
    }
}

#[allow(clippy::too_many_arguments)]
fn model(
    name: &str,
    role: Role,
    task: Task,
    kind: Kind,
    description: &str,
    solid: Solid,
    cell: f64,
    features: Vec<Feature>,
) -> ObjectModel {
    ObjectModel {
        spec: ObjectSpec {
            version: SPEC_VERSION,
            name: name.to_string(),
            role,
            task,
            kind,
            units: "m".to_string(),
            description: description.to_string(),
            features,
            material: None,
        },
        solid,
        cell,
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Tools and manipulanda by task

/// A hammer-like tool: a handle along z from 0 to `handle_len`, a head along x centred on the handle's end.
fn hammer(handle_r: f64, handle_len: f64, head: Solid, head_half_x: f64, head_r: f64) -> (Solid, Vec<Feature>) {
    let zc = handle_len + head_r * 0.9;
    let solid = Solid::Union(vec![rod(handle_r, 0.0, handle_len + 0.5 * head_r), at(head, 0.0, 0.0, zc)]);
    // The head is symmetric end for end, so both of its ends are striking faces.
    let features = vec![
        feature("strike_face", [head_half_x, 0.0, zc], Some([1.0, 0.0, 0.0])),
        feature("strike_face_back", [-head_half_x, 0.0, zc], Some([-1.0, 0.0, 0.0])),
        feature("handle", [0.0, 0.0, 0.4 * handle_len], Some([0.0, 0.0, 1.0])),
    ];
    (solid, features)
}

fn knocking() -> Vec<ObjectModel> {
    use Kind::*;
    use Role::*;
    let t = Task::Knocking;
    let mut out = Vec::new();
    let (gavel, f) = hammer(0.011, 0.20, rod_x(0.022, 0.11, Point3::origin()), 0.055, 0.022);
    out.push(model("gavel", Tool, t, Source, "wooden gavel: round handle, cylindrical head", gavel, 0.002, f));
    let block = |name: &str, kind, desc: &str, half: [f64; 3]| {
        let top = half[2];
        model(
            name,
            Manipulandum,
            t,
            kind,
            desc,
            cuboid(half, 0.003, [0.0, 0.0, 0.0]),
            0.003,
            vec![feature("target", [0.0, 0.0, top], Some([0.0, 0.0, 1.0]))],
        )
    };
    out.push(block("gavel_target", Source, "sound block struck by the gavel", [0.05, 0.05, 0.02]));

    let (toy, f) = hammer(0.007, 0.135, cuboid([0.035, 0.012, 0.012], 0.002, [0.0, 0.0, 0.0]), 0.035, 0.012);
    out.push(model(
        "toy_hammer",
        Tool,
        t,
        Substitute { pair: 1 },
        "small hammer with a box head (smaller, other head shape)",
        toy,
        0.0015,
        f,
    ));
    out.push(block("wood_block", Substitute { pair: 1 }, "longer, taller wooden block", [0.07, 0.035, 0.03]));

    let (mallet, f) = hammer(0.014, 0.26, rod_x(0.035, 0.12, Point3::origin()), 0.06, 0.035);
    out.push(model("mallet", Tool, t, Substitute { pair: 2 }, "large mallet (same shape, larger)", mallet, 0.0025, f));
    out.push(model(
        "drum",
        Manipulandum,
        t,
        Substitute { pair: 2 },
        "hand drum: a short wide cylinder",
        Solid::Cylinder { radius: 0.09, half_height: 0.04 },
        0.003,
        vec![feature("target", [0.0, 0.0, 0.04], Some([0.0, 0.0, 1.0]))],
    ));

    // A wooden spoon struck with the back of its bowl: geometrically distinct.
    let bowl_c = [0.0, 0.0, 0.23];
    let spoon_bowl = at(
        Solid::Ellipsoid { radii: Vector3::new(0.025, 0.009, 0.035) }.minus(at(
            Solid::Ellipsoid { radii: Vector3::new(0.021, 0.008, 0.031) },
            0.0,
            0.006,
            0.0,
        )),
        bowl_c[0],
        bowl_c[1],
        bowl_c[2],
    );
    let spoon = Solid::Union(vec![at(Solid::Capsule { radius: 0.006, half_length: 0.1 }, 0.0, 0.0, 0.1), spoon_bowl]);
    out.push(model(
        "wooden_spoon",
        Tool,
        t,
        Substitute { pair: 3 },
        "wooden spoon, knocked with the back of its bowl (distinct shape)",
        spoon,
        0.0015,
        vec![
            feature("strike_face", [0.0, -0.009, 0.23], Some([0.0, -1.0, 0.0])),
            feature("handle", [0.0, 0.0, 0.06], Some([0.0, 0.0, 1.0])),
        ],
    ));
    out.push(model(
        "tin_can",
        Manipulandum,
        t,
        Substitute { pair: 3 },
        "tin can standing upright, struck on its lid",
        Solid::Cylinder { radius: 0.04, half_height: 0.06 },
        0.003,
        vec![feature("target", [0.0, 0.0, 0.06], Some([0.0, 0.0, 1.0]))],
    ));
    out
}

fn container(name: &str, kind: Kind, desc: &str, floor: f64, rim: f64, height: f64, wall: f64) -> ObjectModel {
    let mut f = feature("floor", [0.0, 0.0, wall], Some([0.0, 0.0, 1.0]));
    f.size = Some(floor - wall);
    let mut r = feature("rim", [0.0, 0.0, height], Some([0.0, 0.0, 1.0]));
    r.size = Some(rim - wall);
    model(name, Role::Manipulandum, Task::Stirring, kind, desc, bowl(floor, rim, height, wall), 0.003, vec![f, r])
}

/// A stirring or pushing tool: a round handle along z and a part at its end; the contact is the part's far end.
fn stick_tool(handle_r: f64, handle_len: f64, part: Solid, tip_z: f64) -> (Solid, Vec<Feature>) {
    let solid = Solid::Union(vec![rod(handle_r, 0.0, handle_len + 0.005), part]);
    let features = vec![
        feature("tip", [0.0, 0.0, tip_z], Some([0.0, 0.0, 1.0])),
        feature("handle", [0.0, 0.0, 0.4 * handle_len], Some([0.0, 0.0, 1.0])),
    ];
    (solid, features)
}

fn stirring() -> Vec<ObjectModel> {
    use Kind::*;
    use Role::*;
    let t = Task::Stirring;
    let mut out = Vec::new();
    let (s, f) = stick_tool(0.008, 0.17, cuboid([0.02, 0.003, 0.04], 0.002, [0.0, 0.0, 0.21]), 0.25);
    out.push(model("spatula", Tool, t, Source, "small spatula: round handle, flat blade", s, 0.0015, f));
    out.push(container("large_bowl", Source, "large bowl of revolution", 0.07, 0.11, 0.09, 0.006));

    let spoon_bowl = at(
        Solid::Ellipsoid { radii: Vector3::new(0.018, 0.006, 0.026) }.minus(at(
            Solid::Ellipsoid { radii: Vector3::new(0.015, 0.005, 0.023) },
            0.0,
            0.004,
            0.0,
        )),
        0.0,
        0.0,
        0.18,
    );
    let (s, f) = stick_tool(0.004, 0.155, spoon_bowl, 0.206);
    out.push(model(
        "plastic_spoon",
        Tool,
        t,
        Substitute { pair: 1 },
        "small spoon: thin handle, concave bowl (distinct shape)",
        s,
        0.001,
        f,
    ));
    out.push(container("ramen_bowl", Substitute { pair: 1 }, "smaller, steeper bowl", 0.045, 0.085, 0.075, 0.005));

    let (s, f) = stick_tool(0.006, 0.2, at(Solid::Sphere { radius: 0.006 }, 0.0, 0.0, 0.205), 0.211);
    out.push(model(
        "chopstick",
        Tool,
        t,
        Substitute { pair: 2 },
        "round stick with a rounded end (no blade)",
        s,
        0.0015,
        f,
    ));
    out.push(container("mug", Substitute { pair: 2 }, "tall narrow mug", 0.04, 0.045, 0.1, 0.005));

    let (s, f) = stick_tool(0.01, 0.22, cuboid([0.035, 0.004, 0.06], 0.003, [0.0, 0.0, 0.285]), 0.345);
    out.push(model("paddle", Tool, t, Substitute { pair: 3 }, "large paddle: wide, long blade (larger)", s, 0.002, f));
    out.push(container("pot", Substitute { pair: 3 }, "wide cooking pot", 0.12, 0.13, 0.11, 0.006));
    out
}

fn puck_like(name: &str, kind: Kind, desc: &str, solid: Solid, cell: f64) -> ObjectModel {
    model(name, Role::Manipulandum, Task::Pushing, kind, desc, solid, cell, vec![])
}

fn pushing() -> Vec<ObjectModel> {
    use Kind::*;
    use Role::*;
    let t = Task::Pushing;
    let mut out = Vec::new();
    let p = |r: f64, z: f64| Point2::new(r, z);
    let bell =
        Solid::Lathe { profile: vec![p(0.0, 0.27), p(0.012, 0.27), p(0.038, 0.305), p(0.038, 0.32), p(0.0, 0.32)] };
    let (s, f) = stick_tool(0.01, 0.27, bell, 0.32);
    // The source pair is polygonised at 1 mm, not 2: pushing is scored to a tenth of a millimetre, and at 2 mm the
    // simplified bell face is wavy by 0.3 mm and the puck's rim lumpy by 1-3 mm in radius, which tilts the contact
    // normal by a degree or two and sent a 10 cm push 1-2 mm sideways (docs/decisions.md).
    out.push(model(
        "plunger",
        Tool,
        t,
        Source,
        "plunger: stick with a rubber bell, pushing with the bell's face",
        s,
        0.001,
        f,
    ));
    out.push(puck_like("puck", Source, "hockey puck", Solid::Cylinder { radius: 0.038, half_height: 0.0125 }, 0.001));

    // A butcher knife pushing with the flat of its blade: distinct shape.
    let knife = knife_solid(0.18, 0.05, 0.003, 0.11);
    let knife_handle = knife.3;
    out.push(model(
        "butcher_knife_pusher",
        Tool,
        t,
        Substitute { pair: 1 },
        "butcher knife pushing with the flat of its blade (distinct shape)",
        knife.0,
        0.001,
        vec![
            feature("tip", [0.0, -0.0015, 0.20], Some([0.0, -1.0, 0.0])),
            feature("handle", knife_handle, Some([0.0, 0.0, 1.0])),
        ],
    ));
    let mut octopus = vec![at(Solid::Sphere { radius: 0.025 }, 0.0, 0.0, 0.03)];
    for k in 0..6 {
        let a = k as f64 * std::f64::consts::TAU / 6.0;
        let leg =
            turned(Solid::Capsule { radius: 0.007, half_length: 0.022 }, Vector3::new(-a.sin(), a.cos(), 0.0), 1.3);
        octopus.push(at(leg, 0.03 * a.cos(), 0.03 * a.sin(), 0.012));
    }
    out.push(puck_like(
        "octopus",
        Substitute { pair: 1 },
        "toy octopus: round head and six legs (irregular)",
        Solid::Union(octopus),
        0.002,
    ));

    let (s, f) = stick_tool(0.008, 0.17, cuboid([0.03, 0.003, 0.045], 0.002, [0.0, 0.0, 0.215]), 0.26);
    out.push(model(
        "turner",
        Tool,
        t,
        Substitute { pair: 2 },
        "kitchen turner: flat blade pushing edge-on",
        s,
        0.0015,
        f,
    ));
    out.push(puck_like(
        "toy_block",
        Substitute { pair: 2 },
        "toy cube",
        cuboid([0.03, 0.03, 0.03], 0.004, [0.0, 0.0, 0.0]),
        0.002,
    ));

    let (s, mut f) = stick_tool(0.008, 0.3, cuboid([0.07, 0.008, 0.012], 0.003, [0.0, 0.0, 0.31]), 0.322);
    f[0].secondary = Some(Vector3::x());
    out.push(model(
        "rake",
        Tool,
        t,
        Substitute { pair: 3 },
        "toy rake: long handle, wide cross bar (larger)",
        s,
        0.002,
        f,
    ));
    out.push(puck_like(
        "can",
        Substitute { pair: 3 },
        "wide low can",
        Solid::Cylinder { radius: 0.05, half_height: 0.03 },
        0.002,
    ));
    out
}

/// A knife with its blade in the xz plane: handle along z from 0 to `handle_len`, blade of `length` and `height`
/// beyond it, edge along the blade's −x side. As on a real butcher's knife or cleaver, the handle is in line with
/// the spine (+x), flush with it, and the blade hangs below it towards the edge; so the knife is not symmetric
/// edge for spine, and a substitute knife aligned by shape alone (paper 2.3.1) maps edge onto edge. The handle is
/// 24 mm tall, or 60 % of a lower blade. Returns the solid, the edge's ends and the handle's centre.
fn knife_solid(length: f64, height: f64, thickness: f64, handle_len: f64) -> (Solid, [f64; 3], [f64; 3], [f64; 3]) {
    let z0 = handle_len;
    let outline = [
        (-0.5 * height, z0),
        (0.5 * height, z0),
        (0.5 * height, z0 + length),
        (-0.5 * height + 0.01, z0 + length),
        (-0.5 * height, z0 + length - 0.02),
    ];
    let blade = plate_xz(&outline, thickness);
    let handle_half = 0.012f64.min(0.3 * height);
    let handle_x = 0.5 * height - handle_half;
    let handle = cuboid([handle_half, 0.009, 0.5 * handle_len + 0.004], 0.004, [handle_x, 0.0, 0.5 * handle_len]);
    (
        Solid::Union(vec![handle, blade]),
        [-0.5 * height, 0.0, z0 + 0.01],
        [-0.5 * height, 0.0, z0 + length - 0.025],
        [handle_x, 0.0, 0.05],
    )
}

fn edge_features(start: [f64; 3], end: [f64; 3], handle: [f64; 3]) -> Vec<Feature> {
    let mut s = feature("edge_start", start, Some([-1.0, 0.0, 0.0]));
    s.secondary = Some(Vector3::y());
    let mut e = feature("edge_end", end, Some([-1.0, 0.0, 0.0]));
    e.secondary = Some(Vector3::y());
    vec![s, e, feature("handle", handle, Some([0.0, 0.0, 1.0]))]
}

fn putty(name: &str, kind: Kind, desc: &str, outline: Vec<Point2<f64>>, height: f64) -> ObjectModel {
    model(
        name,
        Role::Manipulandum,
        Task::Cutting,
        kind,
        desc,
        slab_xy(outline, height),
        0.002,
        vec![feature("top", [0.0, 0.0, height], Some([0.0, 0.0, 1.0]))],
    )
}

fn star(points: usize, outer: f64, inner: f64) -> Vec<Point2<f64>> {
    (0..2 * points)
        .map(|k| {
            let a = k as f64 * std::f64::consts::PI / points as f64 + std::f64::consts::FRAC_PI_2;
            let r = if k % 2 == 0 { outer } else { inner };
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn circle(r: f64, n: usize) -> Vec<Point2<f64>> {
    (0..n)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / n as f64;
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn heart(size: f64) -> Vec<Point2<f64>> {
    (0..64)
        .map(|k| {
            let t = k as f64 * std::f64::consts::TAU / 64.0;
            let x = 16.0 * t.sin().powi(3);
            let y = 13.0 * t.cos() - 5.0 * (2.0 * t).cos() - 2.0 * (3.0 * t).cos() - (4.0 * t).cos();
            Point2::new(x * size / 32.0, y * size / 32.0)
        })
        .collect()
}

fn cutting() -> Vec<ObjectModel> {
    use Kind::*;
    use Role::*;
    let t = Task::Cutting;
    let mut out = Vec::new();
    let (s, a, b, h) = knife_solid(0.18, 0.05, 0.003, 0.11);
    out.push(model(
        "butcher_knife",
        Tool,
        t,
        Source,
        "butcher knife: straight edge along the blade's lower side",
        s,
        0.001,
        edge_features(a, b, h),
    ));
    let square =
        vec![Point2::new(-0.04, -0.04), Point2::new(0.04, -0.04), Point2::new(0.04, 0.04), Point2::new(-0.04, 0.04)];
    out.push(putty("square_putty", Source, "square block of putty", square, 0.03));

    // A long spatula cutting with a long side of its flat blade, as a spatula is used to cut (paper 3.3.5: Baxter
    // cut with one): distinct shape. The blade is symmetric side for side, so either side is its edge (`edge_*` and
    // `edge_back_*`, both of which the cutting evaluator accepts). (Its 32 mm end, the edge before, is shorter than
    // any putty is wide: no straight cut down could halve one.)
    let (s, mut f) = stick_tool(0.008, 0.18, cuboid([0.016, 0.002, 0.06], 0.001, [0.0, 0.0, 0.24]), 0.3);
    f.remove(0); // the blade's sides are the edges, not a tip
    for (side, names) in [(-1.0, ["edge_start", "edge_end"]), (1.0, ["edge_back_start", "edge_back_end"])] {
        for (name, z) in names.into_iter().zip([0.19, 0.29]) {
            let mut e = feature(name, [0.016 * side, 0.0, z], Some([side, 0.0, 0.0]));
            e.secondary = Some(Vector3::y());
            f.push(e);
        }
    }
    out.push(model(
        "long_spatula",
        Tool,
        t,
        Substitute { pair: 1 },
        "long spatula cutting with a long side of its blade (distinct shape)",
        s,
        0.001,
        f,
    ));
    out.push(putty("circle_putty", Substitute { pair: 1 }, "round disc of putty", circle(0.04, 48), 0.03));

    let (s, a, b, h) = knife_solid(0.16, 0.08, 0.004, 0.1);
    out.push(model(
        "cleaver",
        Tool,
        t,
        Substitute { pair: 2 },
        "cleaver: tall rectangular blade",
        s,
        0.001,
        edge_features(a, b, h),
    ));
    out.push(putty("heart_putty", Substitute { pair: 2 }, "heart-shaped putty", heart(0.09), 0.025));

    let (s, a, b, h) = knife_solid(0.10, 0.022, 0.003, 0.09);
    out.push(model(
        "plastic_knife",
        Tool,
        t,
        Substitute { pair: 3 },
        "small plastic knife (smaller)",
        s,
        0.001,
        edge_features(a, b, h),
    ));
    out.push(putty("star_putty", Substitute { pair: 3 }, "five-pointed star of putty", star(5, 0.05, 0.022), 0.025));
    out
}

fn scooping() -> Vec<ObjectModel> {
    use Kind::*;
    use Role::*;
    let t = Task::Scooping;
    let mut out = Vec::new();
    // A scooper: handle along z, a hemispherical cup at its end opening towards +x.
    let scoop_tool = |handle_r: f64, handle_len: f64, cup_r: f64, wall: f64| {
        let c = handle_len + cup_r * 0.85;
        let cupped = at(turned(cup(cup_r, wall), Vector3::y(), std::f64::consts::FRAC_PI_2), 0.0, 0.0, c);
        let solid = Solid::Union(vec![rod(handle_r, 0.0, handle_len + 0.2 * cup_r), cupped]);
        let mut cavity = feature("cavity", [0.0, 0.0, c], Some([1.0, 0.0, 0.0]));
        cavity.size = Some(cup_r - wall);
        (solid, vec![cavity, feature("handle", [0.0, 0.0, 0.4 * handle_len], Some([0.0, 0.0, 1.0]))])
    };
    let (s, f) = scoop_tool(0.009, 0.15, 0.04, 0.003);
    out.push(model("scooper", Tool, t, Source, "scooper: round handle, hemispherical cup", s, 0.0015, f));
    let duck = Solid::Union(vec![
        at(Solid::Ellipsoid { radii: Vector3::new(0.03, 0.022, 0.018) }, 0.0, 0.0, 0.018),
        at(Solid::Sphere { radius: 0.013 }, 0.017, 0.0, 0.038),
        at(Solid::Ellipsoid { radii: Vector3::new(0.008, 0.005, 0.003) }, 0.031, 0.0, 0.036),
    ]);
    out.push(model("duck", Manipulandum, t, Source, "small rubber duck", duck, 0.0015, vec![]));

    // A frying pan scoops with its flat pan: distinct shape.
    let pan = Solid::Union(vec![
        at(turned(bowl(0.07, 0.09, 0.03, 0.003), Vector3::y(), std::f64::consts::FRAC_PI_2), -0.0, 0.0, 0.25),
        rod(0.01, 0.0, 0.17),
    ]);
    let mut cavity = feature("cavity", [0.003, 0.0, 0.25], Some([1.0, 0.0, 0.0]));
    cavity.size = Some(0.07);
    out.push(model(
        "frying_pan",
        Tool,
        t,
        Substitute { pair: 1 },
        "frying pan scooping with its flat pan (distinct shape)",
        pan,
        0.002,
        vec![cavity, feature("handle", [0.0, 0.0, 0.07], Some([0.0, 0.0, 1.0]))],
    ));
    let penguin = Solid::Union(vec![
        at(Solid::Ellipsoid { radii: Vector3::new(0.02, 0.018, 0.03) }, 0.0, 0.0, 0.03),
        at(Solid::Sphere { radius: 0.013 }, 0.0, 0.0, 0.066),
    ]);
    out.push(model(
        "penguin",
        Manipulandum,
        t,
        Substitute { pair: 1 },
        "toy penguin, upright",
        penguin,
        0.0015,
        vec![],
    ));

    let (s, f) = scoop_tool(0.007, 0.2, 0.03, 0.0025);
    out.push(model(
        "ladle",
        Tool,
        t,
        Substitute { pair: 2 },
        "ladle: long handle, deep small cup (smaller cup)",
        s,
        0.0015,
        f,
    ));
    out.push(model(
        "dice",
        Manipulandum,
        t,
        Substitute { pair: 2 },
        "large die",
        cuboid([0.011, 0.011, 0.011], 0.002, [0.0, 0.0, 0.0]),
        0.001,
        vec![],
    ));

    let (s, f) = scoop_tool(0.011, 0.16, 0.055, 0.004);
    out.push(model("big_scoop", Tool, t, Substitute { pair: 3 }, "big scoop (larger)", s, 0.002, f));
    out.push(model(
        "ball",
        Manipulandum,
        t,
        Substitute { pair: 3 },
        "rubber ball",
        Solid::Sphere { radius: 0.02 },
        0.0015,
        vec![],
    ));
    out
}

fn writing() -> Vec<ObjectModel> {
    use Kind::*;
    use Role::*;
    let t = Task::Writing;
    let p = |r: f64, z: f64| Point2::new(r, z);
    let brush = Solid::Lathe {
        profile: vec![p(0.0, 0.0), p(0.006, 0.0), p(0.006, 0.18), p(0.005, 0.19), p(0.0025, 0.21), p(0.0, 0.2105)],
    };
    let board = cuboid([0.15, 0.1, 0.01], 0.002, [0.0, 0.0, 0.0]);
    vec![
        model(
            "writing_brush",
            Tool,
            t,
            Source,
            "writing brush: round handle, conical tip blunted to 5 mm",
            brush,
            0.001,
            vec![
                feature("tip", [0.0, 0.0, 0.2105], Some([0.0, 0.0, 1.0])),
                feature("handle", [0.0, 0.0, 0.07], Some([0.0, 0.0, 1.0])),
            ],
        ),
        model(
            "writing_board",
            Manipulandum,
            t,
            Source,
            "water-writing board",
            board,
            0.004,
            vec![feature("surface", [0.0, 0.0, 0.01], Some([0.0, 0.0, 1.0]))],
        ),
    ]
}

fn screw_driving() -> Vec<ObjectModel> {
    use Kind::*;
    use Role::*;
    let t = Task::ScrewDriving;
    let p = |r: f64, z: f64| Point2::new(r, z);
    let handle = Solid::Lathe { profile: vec![p(0.0, 0.0), p(0.013, 0.0), p(0.016, 0.05), p(0.013, 0.1), p(0.0, 0.1)] };
    let driver =
        Solid::Union(vec![handle, rod(0.003, 0.095, 0.19), cuboid([0.0035, 0.001, 0.006], 0.0, [0.0, 0.0, 0.19])]);
    let mut tip = feature("tip", [0.0, 0.0, 0.196], Some([0.0, 0.0, 1.0]));
    tip.secondary = Some(Vector3::x());
    let head_top = 0.0;
    let screw = Solid::Union(vec![
        Solid::Cylinder { radius: 0.008, half_height: 0.0025 }
            .placed(Pose::translation(0.0, 0.0, head_top - 0.0025))
            .minus(cuboid([0.01, 0.0013, 0.0015], 0.0, [0.0, 0.0, head_top])),
        rod(0.004, head_top - 0.035, head_top - 0.004),
    ]);
    let mut slot = feature("slot", [0.0, 0.0, head_top - 0.0015], Some([0.0, 0.0, 1.0]));
    slot.secondary = Some(Vector3::x());
    vec![
        model(
            "flat_screwdriver",
            Tool,
            t,
            Source,
            "flat screwdriver: turned handle, round shaft, flat tip",
            driver,
            0.0006,
            vec![tip, feature("handle", [0.0, 0.0, 0.05], Some([0.0, 0.0, 1.0]))],
        ),
        model(
            "slotted_screw",
            Manipulandum,
            t,
            Source,
            "slotted screw, head up; the slot bottom is the feature",
            screw,
            0.0005,
            vec![slot],
        ),
    ]
}

/// Every object of the catalogue, in a fixed order: task by task, source pair first.
pub fn catalogue() -> Vec<ObjectModel> {
    [knocking(), stirring(), pushing(), scooping(), cutting(), writing(), screw_driving()]
        .into_iter()
        .flatten()
        .collect()
}

/// The object of that name.
pub fn object(name: &str) -> Option<ObjectModel> {
    catalogue().into_iter().find(|m| m.spec.name == name)
}

/// The sidecar as pretty RON, as the generator writes it.
pub fn spec_to_ron(spec: &ObjectSpec) -> Result<String, ron::Error> {
    ron::ser::to_string_pretty(spec, ron::ser::PrettyConfig::new().struct_names(false)).map(|mut s| {
        s.push('\n');
        s
    })
}
