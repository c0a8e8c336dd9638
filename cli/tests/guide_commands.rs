//! The README's and the guide's `console` blocks run as snapshot tests (trycmd, the crate clap
//! uses): each `$ dronecoil …` line runs from the repository's root and must print what the
//! block shows below it (`[..]` elides the rest of a line — wall-clock timings — and a `...`
//! line elides lines), so a printed figure that goes stale fails CI. Blocks written `sh` or
//! `text` are not run (builds, long runs, outputs that depend on the machine).
//!
//! After a change that moves a figure on purpose, `TRYCMD=overwrite cargo test --release
//! --locked -p dronecoil-cli --test guide_commands` rewrites the blocks with what the commands
//! print now (keeping the elisions that still match); read the diff before committing it.

#[path = "../../tests/common.rs"]
mod common;

#[test]
fn the_guides_console_blocks_print_what_they_show() {
    let root = common::root()
        .canonicalize()
        .expect("the repository's root");
    // Every command of the blocks runs from the root (`worlds/…`, `runs/…`), as the guide says.
    std::env::set_current_dir(&root).expect("the repository's root");
    trycmd::TestCases::new()
        .register_bin(
            "dronecoil",
            std::path::PathBuf::from(env!("CARGO_BIN_EXE_dronecoil")),
        )
        .case("README.md")
        .case("docs/guide/src/*.md")
        .run();
}
