//! `cargo xtask scoop-probe`: can a scoop lift the duck off a bare table at all? The scooper slid at the duck as a
//! dustpan is used (opening tilted up, its lowest point at a height above the table top), turned opening up about
//! its cavity point while rising, then lifted, from eight headings, for a sweep of tilts, heights and rises; each
//! path scored by the scenarios' own evaluator (`tristar_sim::evaluate`: the rigid-body world, the table holding
//! the tool up). It prints how many of the eight scoops end with the duck held in the cup (rating 1) and how many
//! lift it at some step (rating 0.5), per setting. The evidence behind docs/decisions.md, "Pushing and scooping are
//! judged by rigid bodies".

use nalgebra::{Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_geom::interpolation::{InterpolationStep, interpolate};
use tristar_sim::Task;
use tristar_sim::evaluate::{Target, Trial, evaluate};
use tristar_sim::sensor::resting_pose;

use crate::args::{Args, usage};

pub const USAGE: &str = "cargo xtask scoop-probe [--tool NAME] [--object NAME]\n  \
    --tool: a shipped tool with a cavity (default scooper)\n  --object: a shipped manipulandum (default duck)";

/// The rotation taking the tool-frame directions `a` and (as near as possible) `b` to `a_world` and `b_world`.
fn align(a: &Vector3<f64>, b: &Vector3<f64>, a_world: &Vector3<f64>, b_world: &Vector3<f64>) -> UnitQuaternion<f64> {
    let frame = |x: &Vector3<f64>, y: &Vector3<f64>| {
        let x = x.normalize();
        let y = (y - x * x.dot(y)).normalize();
        Rotation3::from_basis_unchecked(&[x, y, x.cross(&y)])
    };
    UnitQuaternion::from_rotation_matrix(&(frame(a_world, b_world) * frame(a, b).inverse()))
}

/// The keyframes joined by screw motions, poses at most 1 mm and 1° apart.
fn dense(keyframes: &[Pose]) -> anyhow::Result<Vec<Pose>> {
    let mut out = vec![keyframes[0]];
    for w in keyframes.windows(2) {
        out.extend_from_slice(&interpolate(&w[0], &w[1], &InterpolationStep::default())?[1..]);
    }
    Ok(out)
}

pub fn run(args: &[String]) -> anyhow::Result<()> {
    let mut a = Args::new(args);
    let tool_name = a.value::<String>("--tool", "a tool's name")?.unwrap_or_else(|| "scooper".into());
    let object_name = a.value::<String>("--object", "an object's name")?.unwrap_or_else(|| "duck".into());
    if let Some(extra) = a.finish()?.first() {
        usage!("unexpected argument `{extra}`");
    }
    let shipped =
        tristar_sim::Shipped::source_tree().ok_or_else(|| anyhow::anyhow!("no models folder in the source tree"))?;
    let tool = shipped.object(&tool_name)?;
    let object = shipped.object(&object_name)?;
    let feature =
        |name: &str| tool.spec.feature(name).ok_or_else(|| anyhow::anyhow!("`{tool_name}` has no `{name}` feature"));
    let (cavity, handle) = (feature("cavity")?, feature("handle")?);
    let n = cavity.direction.unwrap_or_else(Vector3::x);
    let h = handle.direction.unwrap_or_else(Vector3::z);
    let inner = cavity.size.unwrap_or(0.035);
    let (lo, hi) = object.mesh.bounds();
    let half = 0.5 * (hi.x - lo.x).max(hi.y - lo.y);
    println!("{tool_name} scooping {object_name}, 8 headings a setting: held (rating 1) / lifted at some step (0.5)");
    for tilt_deg in [0.0, 10.0, 20.0, 30.0, 45.0] {
        for height_mm in [1.0, 0.0, -1.0] {
            for rise in [0.02, 0.04] {
                let (mut held, mut lifted) = (0, 0);
                for heading in 0..8 {
                    let alpha = heading as f64 * std::f64::consts::FRAC_PI_4;
                    let start = resting_pose(&object.mesh, 0.0, 0.0, 0.37 * alpha);
                    let u = Vector3::new(alpha.cos(), alpha.sin(), 0.0);
                    let side = Vector3::z().cross(&u);
                    let tilt: f64 = f64::to_radians(tilt_deg);
                    let r = align(&n, &h, &(u * tilt.cos() + Vector3::z() * tilt.sin()), &-Vector3::z());
                    let on_floor = Pose::from_parts(Translation3::from(-(r * cavity.point.coords)), r);
                    let lowest = tristar_sim::world::lowest_height(&tool.mesh, &on_floor);
                    let engulf = Translation3::new(0.0, 0.0, height_mm * 1e-3 - lowest) * on_floor;
                    let shift = |t: &Pose, d: Vector3<f64>| Translation3::from(d) * t;
                    let before = shift(&engulf, -u * (inner * tilt.sin() + half + 0.01));
                    let pivot = engulf * cavity.point;
                    let q =
                        UnitQuaternion::from_axis_angle(&Unit::new_normalize(side), tilt - std::f64::consts::FRAC_PI_2);
                    let turn = Pose::from_parts(Translation3::from(pivot.coords - q * pivot.coords), q);
                    let upright = shift(&(turn * engulf), Vector3::z() * rise);
                    let keys = [
                        shift(&before, Vector3::z() * 0.08),
                        before,
                        engulf,
                        upright,
                        shift(&upright, Vector3::z() * 0.1),
                    ];
                    let executed = dense(&keys)?;
                    let trial = Trial {
                        task: Task::Scooping,
                        tool: &tool,
                        manipulandum: &object,
                        t_world_man_start: start,
                        executed: &executed,
                        target: &Target::Scoop,
                    };
                    let rating = evaluate(&trial)?.metric("rating").unwrap_or(0.0);
                    held += usize::from(rating == 1.0);
                    lifted += usize::from(rating == 0.5);
                }
                println!(
                    "tilt {tilt_deg:>4.0}°  lowest point {height_mm:+.0} mm  rise {:.0} cm:  held {held}/8, lifted {lifted}/8",
                    rise * 100.0
                );
            }
        }
    }
    Ok(())
}
