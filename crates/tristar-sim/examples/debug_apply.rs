use tristar_sim::Task;
use tristar_sim::scenario::{ScenarioParams, TaskSetup, trials};
use tristar_skill::{ApplyParams, Component};
fn main() {
    let task = Task::ALL.into_iter().find(|t| Some(t.name()) == std::env::args().nth(1).as_deref()).unwrap();
    let setup = TaskSetup::learn(task).unwrap();
    let mut tr = trials(&setup, &ScenarioParams { trials: 1, ..Default::default() })[0].clone();
    if std::env::args().nth(2).is_some() {
        tr.config.scale = None;
        tr.config.rotation = None;
    }
    let c = setup.skill.apply(&tr.config, &ApplyParams::default()).unwrap();
    let tip = setup.tool.spec.feature("tip").map(|f| f.point).unwrap_or(nalgebra::Point3::origin());
    println!("target {:?}\nstart {}", tr.target, tr.t_world_man_start);
    if let Some(slot) = setup.manipulandum.spec.feature("slot") {
        let tipf = setup.tool.spec.feature("tip").unwrap();
        println!(
            "slot world {:?} dir {:?}",
            (tr.t_world_man_start * slot.point).coords.as_slice(),
            (tr.t_world_man_start.rotation * slot.secondary.unwrap()).as_slice()
        );
        for cand in &c0(&setup, &tr) {
            let w = cand.trajectory.component(Component::Functional);
            let t = w[0].t_world_tool;
            println!(
                "cand angle {:.3}: tip {:?} width {:?}",
                cand.contact_angle,
                (t * tipf.point).coords.as_slice(),
                (t.rotation * tipf.secondary.unwrap()).as_slice()
            );
        }
    }
    for comp in Component::ALL {
        let w = c[0].trajectory.component(comp);
        if w.is_empty() {
            continue;
        }
        let p = |k: usize| w[k].t_world_tool * tip;
        println!(
            "{comp:?}: {} poses, tip first {:?} last {:?}",
            w.len(),
            p(0).coords.as_slice(),
            p(w.len() - 1).coords.as_slice()
        );
    }
    for (i, d) in setup.demonstrations.iter().enumerate() {
        let c = tristar_skill::trajectory::components(d, i, setup.skill.category, &Default::default()).unwrap();
        let t = c.t_world_funcstart * tip;
        let m = d.t_world_man_start.translation.vector;
        println!(
            "demo {i}: {} kf, {} functional, funcstart tip z {:.4} (man z {:.4})",
            d.keyframes.len(),
            c.functional.len(),
            t.z,
            m.z
        );
    }
    println!("origin {}", setup.skill.contact.t_tool_man_origin);
    let ax = &setup.skill.contact.axis;
    println!(
        "class axis omega {:?} point {:?} pitch {:?}; tool tip {:?}; angles {:?}; contact_from {:?}",
        ax.omega().as_slice(),
        ax.point().map(|p| p.coords),
        ax.pitch(),
        tip.coords.as_slice(),
        setup.skill.contact.angles,
        setup.skill.report.contact_from
    );
    for m in &setup.skill.template.functional {
        println!("template segment theta {:.4} axis {:?}", m.theta, m.axis.to_vector().as_slice());
    }
    let d = &setup.demonstrations[0];
    println!("demo0 man start {}", d.t_world_man_start);
    for k in &d.keyframes {
        println!("  kf tip {:?}", (k * tip).coords.as_slice());
    }
}
fn c0(setup: &TaskSetup, tr: &tristar_sim::scenario::TrialSetup) -> Vec<tristar_skill::Candidate> {
    setup.skill.apply(&tr.config, &ApplyParams::default()).unwrap()
}
