//! Scans of tools kept for the rest of the process, so that a run which scans a tool for a scan scenario
//! and again for a Star 2 scenario with `tool_models: scanned` scans it once. A scan is deterministic for its
//! tool and parameters (seed included), so the cache changes no result; it is keyed by both, held in memory only
//! (nothing is written to disk, so nothing can go stale between builds).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use super::{ScanError, ScanParams, ScanReport, scan_object};
use crate::world::SceneObject;

type Slot = Arc<Mutex<Option<Arc<ScanReport>>>>;

fn slot(tool: &SceneObject, params: &ScanParams) -> Slot {
    static SLOTS: OnceLock<Mutex<HashMap<String, Slot>>> = OnceLock::new();
    // The tool by name and file, the parameters as RON: every field, floats written exactly, so equal keys mean
    // equal scans.
    let key = format!(
        "{}\n{:?}\n{}",
        tool.spec.name,
        tool.mesh_file,
        ron::to_string(params).unwrap_or_else(|e| format!("unserialisable: {e}"))
    );
    let mut slots = SLOTS.get_or_init(Default::default).lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    slots.entry(key).or_default().clone()
}

/// `scan_object` of `tool`, computed once per process for equal `params` (other tools scan in parallel; a
/// second caller of the same tool waits for the first). A failed scan is not kept.
pub fn scan_object_cached(tool: &SceneObject, params: &ScanParams) -> Result<Arc<ScanReport>, ScanError> {
    let slot = slot(tool, params);
    let mut held = slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(r) = held.as_ref() {
        return Ok(r.clone());
    }
    let r = Arc::new(scan_object(tool, params)?);
    *held = Some(r.clone());
    Ok(r)
}

/// The tool `tool` as the planner knows it after scanning it: the reconstructed mesh, placed in the
/// tool's frame through the scan's known grasp ([`ScanReport::t_tool_mesh`]: the placement carries the error of
/// the whole chain, axis, merge and registration), with the tool's sidecar (its features, such as the handle a
/// robot knows it holds, stay where the sidecar puts them). Cached by [`scan_object_cached`].
pub(crate) fn scanned_model(tool: &SceneObject, params: &ScanParams) -> Result<SceneObject, ScanError> {
    let report = scan_object_cached(tool, params)?;
    let mesh = report.mesh.transformed(&report.t_tool_mesh).map_err(|source| ScanError::Percept {
        tool: tool.spec.name.clone(),
        step: "placing the scanned mesh",
        source,
    })?;
    Ok(SceneObject { mesh, spec: tool.spec.clone(), mesh_file: None })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_parameters_share_a_slot_and_other_seeds_do_not() {
        let p = ScanParams::default();
        let shipped = crate::Shipped::source_tree().unwrap();
        let (gavel, mallet) = (shipped.object("gavel").unwrap(), shipped.object("mallet").unwrap());
        let a = slot(&gavel, &p);
        assert!(Arc::ptr_eq(&a, &slot(&gavel, &p)));
        assert!(!Arc::ptr_eq(&a, &slot(&mallet, &p)));
        assert!(!Arc::ptr_eq(&a, &slot(&gavel, &ScanParams { seed: 2, ..p.clone() })));
        let elsewhere = SceneObject { mesh_file: None, ..gavel.clone() };
        assert!(!Arc::ptr_eq(&a, &slot(&elsewhere, &p)));
    }
}
