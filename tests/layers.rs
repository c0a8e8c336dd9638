//! The library's layers point one way: each top-level module of `src/` may import only the
//! modules listed for it below (lower layers), and no two files import each other, directly or
//! through others. Read from the source text: every `crate::…` and `super::…` path outside
//! comments counts as an import of the file it names.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module and the modules it may import, lowest layers first.
const LAYERS: &[(&str, &[&str])] = &[
    ("error", &[]),
    ("util", &["error"]),
    ("drive", &["util", "error"]),
    ("aero", &["util", "error"]),
    ("control", &["util", "error"]),
    ("power", &["util", "error"]),
    ("sensors", &["drive", "util", "error"]),
    (
        "estimate",
        &["sensors", "control", "drive", "aero", "util", "error"],
    ),
    ("wpt", &["power", "util", "error"]),
    (
        "config",
        &[
            "wpt", "estimate", "sensors", "power", "control", "aero", "drive", "util", "error",
        ],
    ),
    (
        "sim",
        &[
            "config", "wpt", "estimate", "sensors", "power", "control", "aero", "drive", "util",
            "error",
        ],
    ),
    (
        "io",
        &[
            "sim", "config", "wpt", "estimate", "sensors", "power", "control", "aero", "drive",
            "util", "error",
        ],
    ),
    // Above the runs: a batch's observation is its vehicle's CSV columns (`io::columns`).
    (
        "batch",
        &[
            "io", "sim", "config", "wpt", "estimate", "sensors", "power", "control", "aero",
            "drive", "util", "error",
        ],
    ),
    (
        "prelude",
        &[
            "batch", "io", "sim", "config", "wpt", "estimate", "sensors", "power", "control",
            "aero", "drive", "util", "error",
        ],
    ),
];

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("src/ is readable") {
        let p = e.expect("an entry").path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file: `src/sim/vehicle/mod.rs` → `["sim", "vehicle"]`.
fn module_of(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src()).expect("under src/");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if parts.last().is_some_and(|l| l == "mod" || l == "lib") {
        parts.pop();
    }
    parts
}

/// The code of a file without comments, string literals and its `#[cfg(test)]` module (tests
/// may reach anywhere).
fn code(text: &str) -> String {
    let body = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::new();
    for line in body.lines() {
        let l = line.trim_start();
        if l.starts_with("//") {
            continue;
        }
        // Strip a trailing comment and string literals (crude, but paths never sit in them).
        let mut in_str = false;
        let mut prev = ' ';
        for (i, c) in line.char_indices() {
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            } else if !in_str && c == '/' && line[i..].starts_with("//") {
                break;
            } else if !in_str {
                out.push(c);
            }
            prev = c;
        }
        out.push('\n');
    }
    out
}

/// `code` with the paths relative to the file's own module made absolute: `self::x` and, in a
/// module file, `child::x` for each `mod child;` it declares become `crate::<here>::…`.
fn absolute(code: &str, here: &[String]) -> String {
    let prefix = if here.is_empty() {
        "crate::".to_string()
    } else {
        format!("crate::{}::", here.join("::"))
    };
    let mut names: Vec<String> = vec!["self".into()];
    for line in code.lines() {
        let l = line.trim();
        let l = l
            .strip_prefix("pub(crate) ")
            .or_else(|| l.strip_prefix("pub "))
            .unwrap_or(l);
        if let Some(rest) = l.strip_prefix("mod ")
            && let Some(name) = rest.strip_suffix(';')
        {
            names.push(name.trim().to_string());
        }
    }
    let word = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = String::with_capacity(code.len());
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    'outer: while i < chars.len() {
        let before_ok =
            i == 0 || !(word(chars[i - 1]) || chars[i - 1] == ':' || chars[i - 1] == '.');
        if before_ok {
            for n in &names {
                let pat: Vec<char> = format!("{n}::").chars().collect();
                if chars[i..].starts_with(&pat) {
                    out.push_str(&prefix);
                    if n != "self" {
                        out.push_str(n);
                        out.push_str("::");
                    }
                    i += pat.len();
                    continue 'outer;
                }
            }
        }
        out.push(chars[i]);
        i += 1;
    }
    out
}

/// The module paths a file's code names: `crate::a::b::C` → `[a, b, C]`, `super::x` resolved
/// against the file's own module; a `use crate::{a, b::c}` group yields each member.
fn imports(file: &Path, text: &str) -> Vec<Vec<String>> {
    let here = module_of(file);
    let is_mod_file = file
        .file_name()
        .is_some_and(|f| f == "mod.rs" || f == "lib.rs");
    let code = absolute(&code(text), &here);
    let mut out = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    let word = |c: char| c.is_alphanumeric() || c == '_';
    let mut i = 0;
    while i < bytes.len() {
        let rest: String = bytes[i..bytes.len().min(i + 8)].iter().collect();
        let starts = (rest.starts_with("crate::") || rest.starts_with("super::"))
            && (i == 0 || !word(bytes[i - 1]));
        if !starts {
            i += 1;
            continue;
        }
        let mut path: Vec<String> = Vec::new();
        let mut base: Vec<String> = if rest.starts_with("crate::") {
            i += "crate::".len();
            Vec::new()
        } else {
            // `super` of a file `a/b.rs` is `a`; of `a/b/mod.rs` it is `a` too.
            let mut b = here.clone();
            if !is_mod_file || !b.is_empty() {
                b.pop();
            }
            i += "super::".len();
            while bytes[i..].iter().collect::<String>().starts_with("super::") {
                b.pop();
                i += "super::".len();
            }
            b
        };
        // Read segments a::b::c, or a group {…}.
        loop {
            if i < bytes.len() && bytes[i] == '{' {
                let close = bytes[i..]
                    .iter()
                    .position(|&c| c == '}')
                    .map_or(bytes.len(), |p| i + p);
                let group: String = bytes[i + 1..close].iter().collect();
                for member in group.split(',') {
                    let segs: Vec<String> = member
                        .trim()
                        .split("::")
                        .map(|s| s.split_whitespace().next().unwrap_or("").to_string())
                        .filter(|s| !s.is_empty() && s != "self" && s != "*")
                        .collect();
                    let mut p = base.clone();
                    p.extend(path.iter().cloned());
                    p.extend(segs);
                    out.push(p);
                }
                i = close;
                path.clear();
                base.clear();
                break;
            }
            let start = i;
            while i < bytes.len() && word(bytes[i]) {
                i += 1;
            }
            if start == i {
                break;
            }
            path.push(bytes[start..i].iter().collect());
            if bytes[i..].iter().take(2).collect::<String>() == "::" {
                i += 2;
            } else {
                break;
            }
        }
        if !path.is_empty() || !base.is_empty() {
            base.extend(path);
            out.push(base);
        }
    }
    out
}

/// The file a module path lands in: the longest prefix that is a file of the crate.
fn file_of(path: &[String], modules: &BTreeMap<Vec<String>, PathBuf>) -> Option<PathBuf> {
    (1..=path.len())
        .rev()
        .find_map(|n| modules.get(&path[..n]).cloned())
}

#[test]
fn each_module_imports_only_lower_layers() {
    let allowed: BTreeMap<&str, BTreeSet<&str>> = LAYERS
        .iter()
        .map(|(m, deps)| (*m, deps.iter().copied().collect()))
        .collect();
    let mut all = Vec::new();
    files(&src(), &mut all);
    let mut wrong = Vec::new();
    for f in &all {
        let m = module_of(f);
        let Some(top) = m.first() else { continue };
        let text = std::fs::read_to_string(f).expect("readable");
        let Some(ok) = allowed.get(top.as_str()) else {
            wrong.push(format!(
                "{}: top-level module `{top}` has no layer in tests/layers.rs",
                f.display()
            ));
            continue;
        };
        for p in imports(f, &text) {
            let Some(target) = p.first() else { continue };
            if target != top
                && allowed.contains_key(target.as_str())
                && !ok.contains(target.as_str())
            {
                wrong.push(format!(
                    "{}: `{top}` imports `{}`, a higher layer",
                    f.display(),
                    p.join("::")
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the layers:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn no_two_files_import_each_other() {
    let mut all = Vec::new();
    files(&src(), &mut all);
    let modules: BTreeMap<Vec<String>, PathBuf> =
        all.iter().map(|f| (module_of(f), f.clone())).collect();
    let mut edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for f in &all {
        let text = std::fs::read_to_string(f).expect("readable");
        let e = edges.entry(f.clone()).or_default();
        for p in imports(f, &text) {
            if let Some(t) = file_of(&p, &modules)
                && &t != f
            {
                e.insert(t);
            }
        }
    }
    // A cycle is a path back to a file through its imports (depth-first search).
    let mut cycles = Vec::new();
    let mut state: BTreeMap<PathBuf, u8> = BTreeMap::new();
    fn visit(
        f: &PathBuf,
        edges: &BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        state: &mut BTreeMap<PathBuf, u8>,
        stack: &mut Vec<PathBuf>,
        cycles: &mut Vec<String>,
    ) {
        state.insert(f.clone(), 1);
        stack.push(f.clone());
        for t in edges.get(f).into_iter().flatten() {
            match state.get(t).copied().unwrap_or(0) {
                0 => visit(t, edges, state, stack, cycles),
                1 => {
                    let from = stack.iter().position(|s| s == t).unwrap_or(0);
                    let names: Vec<String> = stack[from..]
                        .iter()
                        .chain(std::iter::once(t))
                        .map(|p| p.strip_prefix(src()).unwrap_or(p).display().to_string())
                        .collect();
                    cycles.push(names.join(" → "));
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(f.clone(), 2);
    }
    for f in edges.keys() {
        if state.get(f).copied().unwrap_or(0) == 0 {
            visit(f, &edges, &mut state, &mut Vec::new(), &mut cycles);
        }
    }
    assert!(
        cycles.is_empty(),
        "import cycles between files:\n{}",
        cycles.join("\n")
    );
}

#[test]
fn the_import_reader_sees_paths_groups_and_super() {
    let f = src().join("sim").join("vehicle").join("bench.rs");
    let got = imports(
        &f,
        "use crate::wpt::{link::Pads, coil};\nuse super::rotors::Rotors;\n// crate::io::x\nlet s = \"crate::io\";\nfn f() { crate::aero::ge(1.0) }\nmod part;\nuse part::X;\nuse self::Y;\n",
    );
    let want: Vec<Vec<String>> = [
        vec!["wpt", "link", "Pads"],
        vec!["wpt", "coil"],
        vec!["sim", "vehicle", "rotors", "Rotors"],
        vec!["aero", "ge"],
        vec!["sim", "vehicle", "bench", "part", "X"],
        vec!["sim", "vehicle", "bench", "Y"],
    ]
    .iter()
    .map(|v| v.iter().map(|s| s.to_string()).collect())
    .collect();
    assert_eq!(got, want);
}
