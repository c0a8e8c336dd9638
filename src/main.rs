//! The `dronecoil` command line: a thin layer over the library that reports errors with anyhow.

use anyhow::Context;
use clap::{Parser, Subcommand};
use dronecoil::model::Model;
use dronecoil::run::{RunOptions, run};
use dronecoil::world::World;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "dronecoil",
    version,
    about = "Drones flying close to wireless-charging coils"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a world headless and write metrics.json and timeseries.csv.
    Run {
        /// The world file.
        world: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "runs/out")]
        out: PathBuf,
        /// Write a Rerun recording here.
        #[arg(long)]
        record: Option<PathBuf>,
        /// Override the world's duration, s.
        #[arg(long)]
        duration: Option<f64>,
        /// Override the world's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override any world key by its dotted path: `--set control.rate_hz=500`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Validate a world and its model without running it.
    Check {
        /// The world file.
        world: PathBuf,
    },
}

fn parse_set(items: &[String]) -> anyhow::Result<Vec<(String, String)>> {
    items
        .iter()
        .map(|s| {
            s.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .with_context(|| format!("--set `{s}`: expected KEY=VALUE"))
        })
        .collect()
}

fn load(world: &std::path::Path, overrides: &[(String, String)]) -> anyhow::Result<(World, Model)> {
    let w = World::load_with_overrides(world, overrides)?;
    let m = Model::load(&w.model_path())?;
    Ok((w, m))
}

fn real_main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            world,
            out,
            record,
            duration,
            seed,
            set,
        } => {
            let mut overrides = parse_set(&set)?;
            if let Some(d) = duration {
                overrides.push(("duration_s".into(), d.to_string()));
            }
            if let Some(s) = seed {
                overrides.push(("seed".into(), s.to_string()));
            }
            let (w, m) = load(&world, &overrides)?;
            let opts = RunOptions {
                out_dir: Some(out.clone()),
                record: record.clone(),
                progress: std::io::stderr().is_terminal(),
            };
            let outcome = run(&w, &m, &opts)?;
            println!("{}", world.display());
            print!("{}", outcome.metrics.summary());
            println!(
                "  wrote {}/metrics.json, {}/timeseries.csv",
                out.display(),
                out.display()
            );
            if let Some(r) = &record {
                println!("  wrote {}", r.display());
            }
            if let Some(e) = outcome.error {
                return Err(e).context(format!("{}: run stopped", world.display()));
            }
        }
        Command::Check { world } => {
            let (w, m) = load(&world, &[])?;
            // Building the simulation checks names and the rapier model as well.
            dronecoil::sim::Simulation::new(&w, &m)?;
            println!(
                "{}: ok ({} rotors, model {}, moving mass {:.3} kg)",
                world.display(),
                m.rotors.len(),
                m.urdf_path.display(),
                m.moving_mass_kg()
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
