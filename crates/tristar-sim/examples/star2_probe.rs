use nalgebra::{Point3, Vector3};
use tristar_sim::Task;
use tristar_sim::scenario::{Scenario, TaskRun, TaskSetup};

fn centroid(p: &[Point3<f64>], idx: &[usize]) -> Point3<f64> {
    Point3::from(idx.iter().map(|&i| p[i].coords).sum::<Vector3<f64>>() / idx.len().max(1) as f64)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let tasks: Vec<Task> = Task::ALL.into_iter().filter(|t| args.iter().any(|a| a == t.name())).collect();
    for task in tasks {
        let setup = TaskSetup::learn(task)?;
        let g = setup.skill.geometry.as_ref().unwrap();
        let a = setup.skill.contact_areas.as_ref().unwrap();
        let feat = |o: &tristar_sim::world::SceneObject| {
            o.spec
                .features
                .iter()
                .map(|f| format!("{}@{:.3?}", f.name, f.point.coords.as_slice()))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "{task}: source tool {} contact {} pts centroid {:.3?} | features {}",
            setup.tool.spec.name,
            a.tool.len(),
            centroid(&g.tool_points, &a.tool).coords.as_slice(),
            feat(&setup.tool)
        );
        println!(
            "   source man {} contact {} pts centroid {:.3?} | features {}",
            setup.manipulandum.spec.name,
            a.manipulandum.len(),
            centroid(&g.manipulandum_points, &a.manipulandum).coords.as_slice(),
            feat(&setup.manipulandum)
        );
        for pair in 1..=3u8 {
            let path = format!("fixtures/scenarios/star2_pair{pair}.ron");
            let sc = Scenario::from_file(&path)?;
            let run = TaskRun::prepare(&sc, &setup)?;
            let sub = run.substitution.as_ref().unwrap();
            let p = &sub.plan;
            println!(
                "  pair {pair}: tool {} chosen {:?} contact {} pts centroid {:.3?} | global score {:?} | features {}",
                run.tool.spec.name,
                p.tool.chosen,
                p.tool.contact.len(),
                centroid(&sub.tool_points, &p.tool.contact).coords.as_slice(),
                p.tool.global,
                feat(&run.tool)
            );
            if let Some(m) = &p.manipulandum {
                println!(
                    "          man {} chosen {:?} contact {} pts centroid {:.3?} | features {}",
                    run.manipulandum.spec.name,
                    m.chosen,
                    m.contact.len(),
                    centroid(&sub.manipulandum_points, &m.contact).coords.as_slice(),
                    feat(&run.manipulandum)
                );
            }
        }
    }
    Ok(())
}
