//! Reading TOML files with errors that carry file, line and column, and locating a dotted field
//! in the source so that validation errors can name its line too.

use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use std::path::Path;

/// 1-based (line, column) of a byte offset in `src`.
pub(crate) fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |nl| offset - nl - 1) + 1;
    (line, column)
}

/// Reads `path` as UTF-8 text.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// Deserializes `src` (the contents of `path`) into `T`, mapping parse and schema errors to
/// [`Error::Toml`] with the line and column of the fault.
pub(crate) fn from_str<T: DeserializeOwned>(path: &Path, src: &str) -> Result<T> {
    toml::from_str(src).map_err(|e| {
        let (line, column) = e.span().map_or((0, 0), |s| line_col(src, s.start));
        Error::Toml {
            path: path.to_path_buf(),
            line,
            column,
            message: with_suggestion(e.message().trim()),
        }
    })
}

/// Serde's `unknown field `x`, expected one of `a`, `b`` (or `unknown variant`) with
/// `; did you mean `a`?` when one of the expected names is close to `x`.
pub(crate) fn with_suggestion(message: &str) -> String {
    let quoted = |s: &str| -> Vec<String> {
        s.split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect()
    };
    let Some(rest) = message
        .strip_prefix("unknown field ")
        .or_else(|| message.strip_prefix("unknown variant "))
    else {
        return message.to_string();
    };
    let Some((name, expected)) = rest.split_once(", expected") else {
        return message.to_string();
    };
    let (Some(name), known) = (quoted(name).into_iter().next(), quoted(expected)) else {
        return message.to_string();
    };
    format!("{message}{}", crate::error::did_you_mean(&name, &known))
}

/// Best-effort 1-based line of the key that a dotted path (`control.rate_hz`, `rotor[1].c_f`)
/// ends with. Returns `None` when the key is not written in the file (a default was used).
pub(crate) fn locate(src: &str, dotted: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(src).ok()?;
    let mut table: &DeTable = root.get_ref();
    let mut span = None;
    let parts: Vec<&str> = dotted.split('.').collect();
    for (n, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (k, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (*part, None),
        };
        let Some((k, v)) = table.get_key_value(key) else {
            break;
        };
        span = Some(k.span());
        let mut value: &DeValue = v.get_ref();
        if let (Some(i), DeValue::Array(items)) = (index, value) {
            match items.get(i) {
                Some(item) => {
                    span = Some(item.span());
                    value = item.get_ref();
                }
                None => break,
            }
        }
        match value {
            DeValue::Table(t) if n + 1 < parts.len() => table = t,
            _ => break,
        }
    }
    span.map(|s| line_col(src, s.start).0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_field_close_to_a_known_one_is_suggested() {
        let m = "unknown field `feedbak`, expected one of `rate_hz`, `feedback`";
        assert_eq!(with_suggestion(m), format!("{m}; did you mean `feedback`?"));
        let far = "unknown field `zzzzzz`, expected one of `rate_hz`, `feedback`";
        assert_eq!(with_suggestion(far), far);
        let variant = "unknown variant `estimat`, expected one of `truth`, `estimate`, `ekf`";
        assert!(with_suggestion(variant).ends_with("did you mean `estimate`?"));
        assert_eq!(with_suggestion("invalid type"), "invalid type");
    }
}
