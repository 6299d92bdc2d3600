//! Scans shipped tools in the simulation and prints the Chamfer / Hausdorff table of `crates/tristar-percept/README.md`.
//!
//! ```text
//! cargo run -p tristar-sim --release --example scan_tools              # every tool
//! cargo run -p tristar-sim --release --example scan_tools -- gavel     # some tools
//! ```

use std::time::Instant;

use tristar_sim::scanning::{ScanParams, scan_tool, shipped_tool_names};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names = if args.is_empty() { shipped_tool_names()? } else { args };
    let params = ScanParams::default();
    println!(
        "| tool | Chamfer mm | Hausdorff mm | scan→true mm | true→scan mm | volume ratio | closed | axis a: reported → refined (° / mm) | registration (° / mm, fitness) | s |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: | --- | --- | --- | ---: |");
    let start = Instant::now();
    for name in &names {
        let t = Instant::now();
        match scan_tool(name, &params) {
            Ok(r) => {
                let a = &r.scans[0];
                println!(
                    "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} | {} | {:.2}/{:.2} → {:.2}/{:.2} | {:.2}/{:.2}, {:.2} | {:.1} |",
                    r.tool,
                    r.chamfer_mm,
                    r.hausdorff_mm,
                    r.scan_to_true_mm,
                    r.true_to_scan_mm,
                    r.volume_ratio,
                    r.closed,
                    a.axis_error_reported_deg,
                    a.axis_offset_reported_mm,
                    a.axis_error_refined_deg,
                    a.axis_offset_refined_mm,
                    r.registration_error.0,
                    r.registration_error.1,
                    r.registration_fitness,
                    t.elapsed().as_secs_f64()
                );
            }
            Err(e) => println!("| {name} | failed: {e} |"),
        }
    }
    eprintln!("total {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
