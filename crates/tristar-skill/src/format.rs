//! RON reading and writing with a format version: an unknown version is refused with a clear message before the
//! rest of the file is interpreted (docs/ARCHITECTURE.md, "Serialization").

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::FormatError;

/// The format version that this build writes and reads, for demonstrations, task configurations and skills.
pub const FORMAT_VERSION: u32 = 1;

/// Reads a versioned value: first the `version` field alone (so a future format is refused by its version, not by
/// whatever field it added), then the whole value.
pub(crate) fn from_ron<T: DeserializeOwned>(text: &str, what: &'static str) -> Result<T, FormatError> {
    let value: ron::Value = ron::from_str(text).map_err(|e| FormatError::Parse { what, message: e.to_string() })?;
    let version = match &value {
        ron::Value::Map(map) => map.get(&ron::Value::String("version".into())).cloned(),
        _ => None,
    };
    let found = match version {
        None => return Err(FormatError::MissingVersion { what, supported: FORMAT_VERSION }),
        Some(ron::Value::Number(n)) => n.into_f64(),
        Some(other) => {
            let found = ron::to_string(&other).unwrap_or_else(|_| format!("{other:?}"));
            return Err(FormatError::InvalidVersion { what, found, supported: FORMAT_VERSION });
        }
    };
    if found != f64::from(FORMAT_VERSION) {
        if found.fract() == 0.0 && found >= 0.0 && found < u64::MAX as f64 {
            return Err(FormatError::UnsupportedVersion { what, found: found as u64, supported: FORMAT_VERSION });
        }
        return Err(FormatError::InvalidVersion { what, found: found.to_string(), supported: FORMAT_VERSION });
    }
    ron::from_str(text).map_err(|e| FormatError::Parse { what, message: e.to_string() })
}

/// Writes a value as pretty RON.
pub(crate) fn to_ron<T: Serialize>(value: &T, what: &'static str) -> Result<String, FormatError> {
    ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default())
        .map_err(|e| FormatError::Write { what, message: e.to_string() })
}
