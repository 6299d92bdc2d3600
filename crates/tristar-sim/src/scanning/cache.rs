//! Scans of shipped tools kept for the rest of the process, so that a run which scans a tool for a scan scenario
//! and again for a Star 2 scenario with `tool_models: scanned` scans it once. A scan is deterministic for its
//! tool and parameters (seed included), so the cache changes no result; it is keyed by both, held in memory only
//! (nothing is written to disk, so nothing can go stale between builds).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use super::{ScanError, ScanParams, ScanReport, scan_tool};
use crate::world::SceneObject;

type Slot = Arc<Mutex<Option<Arc<ScanReport>>>>;

fn slot(name: &str, params: &ScanParams) -> Slot {
    static SLOTS: OnceLock<Mutex<HashMap<String, Slot>>> = OnceLock::new();
    // The parameters as RON: every field, floats written exactly, so equal keys mean equal scans.
    let key = format!("{name}\n{}", ron::to_string(params).unwrap_or_else(|e| format!("unserialisable: {e}")));
    let mut slots = SLOTS.get_or_init(Default::default).lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    slots.entry(key).or_default().clone()
}

/// [`scan_tool`] of the shipped tool `name`, computed once per process for equal `params` (other tools scan in
/// parallel; a second caller of the same tool waits for the first). A failed scan is not kept.
pub fn scan_tool_cached(name: &str, params: &ScanParams) -> Result<Arc<ScanReport>, ScanError> {
    let slot = slot(name, params);
    let mut held = slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(r) = held.as_ref() {
        return Ok(r.clone());
    }
    let r = Arc::new(scan_tool(name, params)?);
    *held = Some(r.clone());
    Ok(r)
}

/// The shipped tool `tool` as the planner knows it after scanning it: the reconstructed mesh, placed in the
/// tool's frame through the scan's known grasp ([`ScanReport::t_tool_mesh`]: the placement carries the error of
/// the whole chain, axis, merge and registration), with the tool's sidecar (its features, such as the handle a
/// robot knows it holds, stay where the sidecar puts them). Cached by [`scan_tool_cached`].
pub(crate) fn scanned_model(tool: &SceneObject, params: &ScanParams) -> Result<SceneObject, ScanError> {
    let report = scan_tool_cached(&tool.spec.name, params)?;
    let mesh = report.mesh.transformed(&report.t_tool_mesh).map_err(|source| ScanError::Percept {
        tool: tool.spec.name.clone(),
        step: "placing the scanned mesh",
        source,
    })?;
    Ok(SceneObject { mesh, spec: tool.spec.clone() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_parameters_share_a_slot_and_other_seeds_do_not() {
        let p = ScanParams::default();
        let a = slot("gavel", &p);
        assert!(Arc::ptr_eq(&a, &slot("gavel", &p)));
        assert!(!Arc::ptr_eq(&a, &slot("mallet", &p)));
        assert!(!Arc::ptr_eq(&a, &slot("gavel", &ScanParams { seed: 2, ..p.clone() })));
    }
}
