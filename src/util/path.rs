//! Paths a file names relative to its own folder, joined and cleaned lexically (`a/./b/../c` is
//! `a/c`), so that messages, summaries and metrics show `models/x.urdf`, not
//! `worlds/../models/x.urdf`.

use std::path::{Component, Path, PathBuf};

/// `rel` read from a file in `dir`: `dir/rel` without `.` components and with each `..` taken
/// back against the component before it (an absolute `rel` is itself, cleaned). Lexical, like
/// Go's `filepath.Clean`: it does not follow symbolic links.
pub(crate) fn relative_to(dir: &Path, rel: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in dir.join(rel).components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                let last = out.components().next_back();
                if matches!(last, Some(Component::Normal(_))) {
                    out.pop();
                } else if !matches!(last, Some(Component::RootDir | Component::Prefix(_))) {
                    out.push("..");
                }
            }
            c => out.push(c),
        }
    }
    if out.as_os_str().is_empty() {
        out.push(".");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_up_from_a_folder_is_cleaned() {
        let p = |d: &str, r: &str| relative_to(Path::new(d), Path::new(r));
        assert_eq!(p("worlds", "../models/q.urdf"), Path::new("models/q.urdf"));
        assert_eq!(p("./worlds", "./a/../b.toml"), Path::new("worlds/b.toml"));
        assert_eq!(p("", "../x"), Path::new("../x"));
        assert_eq!(p("a", "../../x"), Path::new("../x"));
        assert_eq!(p("/w", "../../x"), Path::new("/x"));
        assert_eq!(p("w", "/abs/../y"), Path::new("/y"));
        assert_eq!(p("w", ".."), Path::new("."));
    }
}
