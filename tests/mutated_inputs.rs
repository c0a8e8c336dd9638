//! Property test over mutated shipped files: every world, model (URDF and sidecar), coil and
//! vehicle file, and `--set` values, mutated by a seeded mutator (numbers swapped for extreme or
//! non-numbers, lines deleted, duplicated or swapped, structural characters inserted, files
//! truncated), gives success or an error that names the file and a line — never a panic.
//! Worlds that load are also built and stepped, so values that parse but are extreme reach the
//! physics. The mutator draws from ChaCha8, so a failure repeats from its case number.

mod common;

use dronecoil::config::model::Model;
use dronecoil::power::vehicle_file::SizingVehicle;
use dronecoil::sim::Simulation;
use dronecoil::wpt::coil::Coil;
use dronecoil::{Error, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// Mutations per shipped file (80 for each world, model, coil and vehicle file, plus the
/// `--set` values: the test prints the total).
const PER_FILE: usize = 80;
const SET_CASES: usize = 240;

const EXTREMES: [&str; 14] = [
    "0", "-1", "1e309", "-1e309", "nan", "inf", "-0.0", "1e-300", "99999999", "\"x\"", "[]", "{}",
    "true", "0.5e",
];
const INSERTS: [&str; 12] = [
    "[",
    "]",
    "=",
    "\"",
    "\n",
    "{",
    "<",
    ">",
    "/>",
    "#",
    ",",
    "[[vehicle]]\n",
];

fn mutate(src: &str, rng: &mut ChaCha8Rng) -> String {
    let lines: Vec<&str> = src.lines().collect();
    let n = lines.len().max(1);
    match rng.random_range(0..7u32) {
        // A number replaced by an extreme or by something that is not a number.
        0 | 1 => {
            let spots: Vec<(usize, usize)> = number_spans(src);
            if spots.is_empty() {
                return src.to_string();
            }
            let (a, b) = spots[rng.random_range(0..spots.len())];
            let with = EXTREMES[rng.random_range(0..EXTREMES.len())];
            format!("{}{with}{}", &src[..a], &src[b..])
        }
        2 => {
            let k = rng.random_range(0..n);
            join(
                lines
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, l)| *l),
            )
        }
        3 => {
            let k = rng.random_range(0..n);
            let mut v = lines.clone();
            if k < v.len() {
                v.insert(k, lines[k]);
            }
            join(v.into_iter())
        }
        4 => {
            let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
            let mut v = lines.clone();
            if a < v.len() && b < v.len() {
                v.swap(a, b);
            }
            join(v.into_iter())
        }
        5 => {
            let at = char_boundary(src, rng.random_range(0..=src.len()));
            let what = INSERTS[rng.random_range(0..INSERTS.len())];
            format!("{}{what}{}", &src[..at], &src[at..])
        }
        _ => src[..char_boundary(src, rng.random_range(0..=src.len()))].to_string(),
    }
}

fn join<'a>(lines: impl Iterator<Item = &'a str>) -> String {
    lines.collect::<Vec<_>>().join("\n") + "\n"
}

fn char_boundary(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Byte spans of the numbers in `s`.
fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_');
        if starts {
            let a = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut j = i;
            while j < b.len()
                && (b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                j += 1;
            }
            out.push((a, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    World,
    Model,
    Coil,
    Vehicle,
}

/// Loads (and for worlds without coils, builds and steps) `target` as a `kind` file.
fn exercise(kind: Kind, target: &Path, world_for_model: &Path) -> Result<(), Error> {
    match kind {
        Kind::World => {
            let w = World::load(target)?;
            step_briefly(&w)
        }
        Kind::Model => {
            Model::load(target)?;
            // The model inside a world that flies it.
            let w = World::load(world_for_model)?;
            step_briefly(&w)
        }
        Kind::Coil => Coil::load(target).map(|_| ()),
        Kind::Vehicle => {
            let v = SizingVehicle::load(target)?;
            let _ = dronecoil::power::sizing::report(&v);
            Ok(())
        }
    }
}

fn step_briefly(w: &World) -> Result<(), Error> {
    if w.spec.coil.is_some() || w.vehicles.len() > 8 {
        return Ok(()); // the pose tables and the fleets take longer than a property test may
    }
    let mut sim = Simulation::new(w)?;
    for _ in 0..20 {
        sim.step()?;
    }
    Ok(())
}

/// An error must name a file of the tree and the line at fault; a run that diverges names
/// the time, body and quantity instead, and a fault in a `--set` names the `--set`.
fn well_formed(e: &Error, tree: &Path) -> Result<(), String> {
    let msg = e.to_string();
    if matches!(e, Error::Diverged { .. }) {
        return Ok(());
    }
    if let Error::Override { path, key, .. } = e {
        // An override's error names the override as given (the file did not write it).
        return if path.starts_with(tree) && msg.contains(&format!("override `{key}=")) {
            Ok(())
        } else {
            Err(format!("does not name the file and the override: {msg}"))
        };
    }
    let tree = tree.display().to_string();
    let Some(at) = msg.find(&tree) else {
        return Err(format!("does not name a file of the tree: {msg}"));
    };
    let rest = &msg[at..];
    let path_end = rest.find(": ").unwrap_or(rest.len());
    let path = &rest[..path_end];
    let has_line = path.rsplit_once(':').is_some_and(|(_, l)| {
        l.split(':')
            .next()
            .is_some_and(|d| d.parse::<usize>().is_ok())
    });
    if has_line || matches!(e, Error::Io { .. }) {
        Ok(())
    } else {
        Err(format!("names no line: {msg}"))
    }
}

#[test]
fn mutated_shipped_files_give_success_or_a_file_line_error_never_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path();
    copy_tree(&common::root().join("models"), &tree.join("models"));
    copy_tree(&common::root().join("worlds"), &tree.join("worlds"));
    let mut targets: Vec<(Kind, PathBuf)> = Vec::new();
    let mut add = |kind: Kind, dir: &str, ext: &str| {
        let mut v: Vec<PathBuf> = std::fs::read_dir(tree.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == ext))
            .collect();
        v.sort();
        targets.extend(v.into_iter().map(|p| (kind, p)));
    };
    add(Kind::World, "worlds", "toml");
    add(Kind::Model, "models", "urdf");
    add(Kind::Model, "models", "toml");
    add(Kind::Coil, "models/coils", "toml");
    add(Kind::Vehicle, "models/vehicles", "toml");
    assert!(targets.len() >= 28, "{} files", targets.len());
    let world_for = |model: &Path| {
        let stem = model.file_stem().unwrap().to_string_lossy().to_string();
        let w = match stem.as_str() {
            "bench_2dof" => "bench_hover_pitch",
            "f550" => "hex_hover",
            _ => "quad_patrol",
        };
        tree.join("worlds").join(format!("{w}.toml"))
    };
    let mut rng = ChaCha8Rng::seed_from_u64(20261214);
    let (mut inputs, mut accepted) = (0usize, 0usize);
    let mut bad: Vec<String> = Vec::new();
    for (kind, target) in &targets {
        // A model's sidecar is read through its URDF.
        let load_path = match kind {
            Kind::Model => target.with_extension("urdf"),
            _ => target.clone(),
        };
        let original = std::fs::read_to_string(target).unwrap();
        for case in 0..PER_FILE {
            let text = mutate(&original, &mut rng);
            std::fs::write(target, &text).unwrap();
            inputs += 1;
            let r = catch_unwind(AssertUnwindSafe(|| {
                exercise(*kind, &load_path, &world_for(&load_path))
            }));
            match r {
                Err(_) => bad.push(format!(
                    "{} case {case}: PANIC on\n{text}",
                    target.display()
                )),
                Ok(Ok(())) => accepted += 1,
                Ok(Err(e)) => {
                    if let Err(why) = well_formed(&e, tree) {
                        bad.push(format!("{} case {case}: {why}", target.display()));
                    }
                }
            }
        }
        std::fs::write(target, &original).unwrap();
    }
    // `--set` values: extreme and malformed values for keys of a world.
    let world = tree.join("worlds/quad_hover_pad.toml");
    let keys = [
        "dt_s",
        "duration_s",
        "seed",
        "gravity_m_s2",
        "vehicle.quad.start.position_m",
        "vehicle.quad.control.position_pole_rad_s",
        "vehicle.quad.sensor.noise_std_a",
        "vehicle.quad.count",
        "vehicle.quad.grid",
        "vehicle.nobody.count",
        "coil.coupling_rate_hz",
        "output.decimation",
    ];
    let values = [
        "0",
        "-1",
        "1e309",
        "nan",
        "inf",
        "\"x\"",
        "[]",
        "{}",
        "[1.0, 2.0]",
        "{ spacing_m = [1.0], columns = 0 }",
        "3",
        "0.5e",
        "true",
        "[[1]]",
        "1e-300",
        "18446744073709551616",
    ];
    for _ in 0..SET_CASES {
        let k = keys[rng.random_range(0..keys.len())];
        let v = values[rng.random_range(0..values.len())];
        inputs += 1;
        let ov = [(k.to_string(), v.to_string())];
        let r = catch_unwind(AssertUnwindSafe(|| {
            World::load_with_overrides(&world, &ov).map(|_| ())
        }));
        match r {
            Err(_) => bad.push(format!("--set {k}={v}: PANIC")),
            Ok(Ok(())) => accepted += 1,
            Ok(Err(e)) => {
                if let Err(why) = well_formed(&e, tree) {
                    bad.push(format!("--set {k}={v}: {why}"));
                }
            }
        }
    }
    println!(
        "{inputs} mutated inputs, {accepted} accepted, {} bad",
        bad.len()
    );
    assert!(inputs >= 2000);
    assert!(
        bad.is_empty(),
        "{} of {inputs} inputs:\n{}",
        bad.len(),
        bad.join("\n")
    );
}
