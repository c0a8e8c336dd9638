//! `--set KEY=VALUE` overrides applied to a world file's document with `toml_edit`, so that
//! the untouched lines stay where the file has them and errors still name the file's own lines.
//!
//! Keys are dotted paths. `vehicle.<name>.<rest>` addresses the `[[vehicle]]` entry whose
//! `name` is `<name>` (an unknown name is an error that lists the known ones); every other key
//! addresses the world's own tables. Values are parsed as TOML (`0.95`, `"estimate"`,
//! `[1, 2]`, `{ spacing_m = [3.0, 3.0], columns = 3 }`), falling back to a bare string.

use crate::error::{Error, Result};
use std::path::Path;
use toml_edit::{DocumentMut, Item, Table, Value};

/// Parses an override's value as TOML, or takes it as a string.
pub(crate) fn parse_value(raw: &str) -> Value {
    format!("v = {raw}")
        .parse::<DocumentMut>()
        .ok()
        .and_then(|d| d.get("v").and_then(|i| i.as_value()).cloned())
        .unwrap_or_else(|| Value::from(raw))
}

/// Applies `overrides` to `src` (the text of `path`) and returns the new text.
pub(crate) fn apply(path: &Path, src: &str, overrides: &[(String, String)]) -> Result<String> {
    let mut doc: DocumentMut = src.parse().map_err(|e: toml_edit::TomlError| {
        let (line, column) = e
            .span()
            .map_or((0, 0), |s| crate::util::toml::line_col(src, s.start));
        Error::Toml {
            path: path.to_path_buf(),
            line,
            column,
            message: e.message().trim().to_string(),
        }
    })?;
    for (key, raw) in overrides {
        apply_one(path, &mut doc, key, raw)?;
    }
    Ok(doc.to_string())
}

fn apply_one(path: &Path, doc: &mut DocumentMut, key: &str, raw: &str) -> Result<()> {
    let bad = |m: String| Error::invalid(path, key.to_string(), m);
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(bad("empty key segment".into()));
    }
    let (mut table, rest): (&mut Table, &[&str]) = if parts[0] == "vehicle" && parts.len() >= 3 {
        let name = parts[1];
        let Some(entries) = doc
            .get_mut("vehicle")
            .and_then(|i| i.as_array_of_tables_mut())
        else {
            return Err(bad("the world has no [[vehicle]] entries".into()));
        };
        let known: Vec<String> = entries
            .iter()
            .filter_map(|t| t.get("name").and_then(|n| n.as_str()).map(String::from))
            .collect();
        let Some(entry) = entries
            .iter_mut()
            .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name))
        else {
            return Err(Error::UnknownName {
                path: path.to_path_buf(),
                kind: "vehicle",
                name: name.to_string(),
                known,
            });
        };
        (entry, &parts[2..])
    } else {
        (doc.as_table_mut(), &parts[..])
    };
    for part in &rest[..rest.len() - 1] {
        let item = table
            .entry(part)
            .or_insert_with(|| Item::Table(Table::new()));
        if let Some(inline) = item.as_inline_table() {
            *item = Item::Table(inline.clone().into_table());
        }
        table = match item.as_table_mut() {
            Some(t) => t,
            None => return Err(bad(format!("`{part}` is not a table"))),
        };
    }
    let last = rest[rest.len() - 1];
    let value = parse_value(raw);
    match table.get_mut(last).and_then(|i| i.as_value_mut()) {
        // Keep the key's position and its trailing comment.
        Some(v) => {
            let decor = v.decor().clone();
            *v = value;
            *v.decor_mut() = decor;
        }
        None => {
            table.insert(last, Item::Value(value));
        }
    }
    Ok(())
}

/// Why the world refuses the override of `key`, from the error it gives, without the file's
/// line (which the override did not write).
pub(crate) fn reason(key: &str, e: Error) -> String {
    match e {
        Error::Toml { message, .. } => message,
        Error::Invalid { field, message, .. } if field == key => message,
        Error::Invalid { field, message, .. } => format!("`{field}`: {message}"),
        Error::UnknownName {
            kind, name, known, ..
        } => format!(
            "unknown {kind} `{name}` (known: {}){}",
            known.join(", "),
            crate::error::did_you_mean(&name, &known)
        ),
        e => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "duration_s = 1.0\n\n[[vehicle]]\nname = \"quad\"\nmodel = \"m.urdf\"\n\n[vehicle.control]\nrate_hz = 1000 # kHz\n\n[[vehicle]]\nname = \"other\"\nmodel = \"m.urdf\"\n";

    #[test]
    fn a_vehicle_is_addressed_by_name_and_lines_are_kept() {
        let out = apply(
            Path::new("w.toml"),
            SRC,
            &[
                ("vehicle.quad.control.rate_hz".into(), "500".into()),
                ("vehicle.other.count".into(), "3".into()),
                ("seed".into(), "4".into()),
            ],
        )
        .unwrap();
        let t: toml::Table = toml::from_str(&out).unwrap();
        let v = t["vehicle"].as_array().unwrap();
        assert_eq!(v[0]["control"]["rate_hz"].as_integer(), Some(500));
        assert_eq!(v[1]["count"].as_integer(), Some(3));
        assert_eq!(t["seed"].as_integer(), Some(4));
        // The overridden key keeps its place and its comment; untouched lines stay as written.
        assert!(out.lines().any(|l| l == "rate_hz = 500 # kHz"), "{out}");
        assert!(
            out.contains("[vehicle.control]\nrate_hz = 500 # kHz\n"),
            "{out}"
        );
    }

    #[test]
    fn an_unknown_vehicle_is_an_error_naming_the_known_ones() {
        let e = apply(
            Path::new("w.toml"),
            SRC,
            &[("vehicle.nope.count".into(), "2".into())],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("nope") && e.contains("quad, other"), "{e}");
    }

    #[test]
    fn inline_tables_are_values() {
        let out = apply(
            Path::new("w.toml"),
            SRC,
            &[(
                "vehicle.quad.grid".into(),
                "{ spacing_m = [30.0, 30.0], columns = 3 }".into(),
            )],
        )
        .unwrap();
        let t: toml::Table = toml::from_str(&out).unwrap();
        assert_eq!(
            t["vehicle"][0]["grid"]["columns"].as_integer(),
            Some(3),
            "{out}"
        );
    }
}
