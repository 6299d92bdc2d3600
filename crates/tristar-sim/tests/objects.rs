//! The committed object files: each is closed, consistently wound, matches its sidecar, and is what the catalogue
//! generates today.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use tristar_percept::TriangleMesh;
use tristar_sim::objects::{catalogue, catalogue::spec_to_ron, object};
use tristar_skill::object::{ObjectSpec, Role};

fn objects_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/objects")
}

fn load(name: &str) -> (TriangleMesh, ObjectSpec) {
    let dir = objects_dir();
    let mesh = tristar_percept::io::read_mesh(dir.join(format!("{name}.obj"))).expect("committed mesh loads");
    let text = std::fs::read_to_string(dir.join(format!("{name}.ron"))).expect("committed sidecar exists");
    (mesh, ron::from_str(&text).expect("committed sidecar parses"))
}

/// Every directed edge once, and its reverse once.
fn is_closed_and_oriented(mesh: &TriangleMesh) -> bool {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for f in mesh.faces() {
        for e in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
            *directed.entry(e).or_default() += 1;
        }
    }
    directed.iter().all(|(&(a, b), &n)| n == 1 && directed.get(&(b, a)) == Some(&1))
}

#[test]
fn every_catalogue_object_is_committed_closed_and_described() {
    let models = catalogue();
    assert!(models.len() >= 44, "the catalogue shrank to {}", models.len());
    for model in &models {
        let name = &model.spec.name;
        let (mesh, spec) = load(name);
        assert!(is_closed_and_oriented(&mesh), "{name} is not closed and consistently wound");
        assert!(mesh.volume() > 0.0, "{name} has faces wound inwards");
        assert_eq!(spec.name, *name);
        assert_eq!(spec.role, model.spec.role, "{name}");
        assert_eq!(spec.task, model.spec.task, "{name}");
        assert_eq!(spec.units, "m");
        // Centred on its bounding box.
        let (lo, hi) = mesh.bounds();
        assert!((lo.coords + hi.coords).norm() < 1e-6, "{name} is not centred: {lo} {hi}");
        // Features that name a surface lie on it.
        for f in &spec.features {
            let on_surface =
                ["strike_face", "target", "tip", "top", "surface", "edge_start", "edge_end"].contains(&f.name.as_str());
            if on_surface {
                let d = mesh.closest_point(&f.point).distance;
                assert!(d < 1.5e-3, "{name}: feature {} is {d} m from the surface", f.name);
            }
        }
        if spec.role == Role::Tool {
            assert!(spec.feature("handle").is_some(), "{name}: a tool must say where it is held");
        }
    }
}

#[test]
fn every_task_has_its_source_pair_and_five_have_three_substitutes() {
    use tristar_sim::Task;
    use tristar_skill::object::Kind;
    let models = catalogue();
    for task in Task::ALL {
        let of = |role, kind: fn(&Kind) -> bool| {
            models.iter().filter(|m| m.spec.task == task && m.spec.role == role && kind(&m.spec.kind)).count()
        };
        assert_eq!(of(Role::Tool, |k| *k == Kind::Source), 1, "{task}");
        assert_eq!(of(Role::Manipulandum, |k| *k == Kind::Source), 1, "{task}");
        let subs = if matches!(task, Task::Writing | Task::ScrewDriving) { 0 } else { 3 };
        assert_eq!(of(Role::Tool, |k| matches!(k, Kind::Substitute { .. })), subs, "{task}");
        assert_eq!(of(Role::Manipulandum, |k| matches!(k, Kind::Substitute { .. })), subs, "{task}");
    }
}

/// Regenerating gives the committed bytes. The cheapest objects only: the full set is `cargo xtask gen-objects`.
#[test]
fn regenerated_objects_match_the_committed_bytes() {
    let tmp = std::env::temp_dir().join(format!("tristar-objects-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    for name in ["gavel_target", "square_putty", "dice", "toy_block", "ball"] {
        let built = object(name).expect("in the catalogue").build().expect("builds");
        let path = tmp.join(format!("{name}.obj"));
        tristar_percept::io::write_obj(&path, &built.mesh).unwrap();
        let fresh = std::fs::read(&path).unwrap();
        let committed = std::fs::read(objects_dir().join(format!("{name}.obj"))).unwrap();
        assert!(
            fresh == committed,
            "{name}.obj differs from what the catalogue generates: run `cargo xtask gen-objects`"
        );
        let sidecar = std::fs::read_to_string(objects_dir().join(format!("{name}.ron"))).unwrap();
        assert_eq!(spec_to_ron(&built.spec).unwrap(), sidecar, "{name}.ron is stale");
    }
    std::fs::remove_dir_all(&tmp).ok();
}
