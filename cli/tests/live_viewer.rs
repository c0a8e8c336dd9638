//! `run --connect`: with nothing listening, or with a listener that is not a viewer, the run
//! warns, goes on and writes every file; the library refuses the run before it starts.
#![cfg(feature = "rerun")]

#[path = "../../tests/common.rs"]
mod common;
mod rrd;

use std::net::TcpListener;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A port on this machine where nothing listens (bound, then released).
fn free_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

/// Runs the binary with `args`, killing it (and failing) after `limit`.
fn run_with_deadline(args: &[&str], limit: Duration) -> std::process::Output {
    let child = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(args)
        .current_dir(common::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let started = Instant::now();
    let waiter = std::thread::spawn(move || child.wait_with_output().unwrap());
    while !waiter.is_finished() {
        if started.elapsed() > limit {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!("the run did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    waiter.join().unwrap()
}

fn assert_files(out: &Path, rrd: &Path) {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["completed"], serde_json::Value::Bool(true), "{m}");
    assert!(out.join("bench/timeseries.csv").is_file());
    let counts = rrd::entity_row_counts(rrd);
    assert_eq!(
        counts.get("/signals/bench/height").copied(),
        Some(1000 / 20 + 1)
    );
}

#[test]
fn connect_where_nothing_listens_warns_and_the_run_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let (out, rrd) = (dir.path().join("out"), dir.path().join("run.rrd"));
    let url = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let o = run_with_deadline(
        &[
            "run",
            "worlds/bench_hover_pitch.toml",
            "--duration",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--record",
            rrd.to_str().unwrap(),
            "--connect",
            &url,
        ],
        Duration::from_secs(120),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains(&url) && stderr.contains("no viewer"),
        "{stderr}"
    );
    assert!(!String::from_utf8_lossy(&o.stdout).contains("streamed to"));
    assert_files(&out, &rrd);
}

#[test]
fn a_listener_that_is_not_a_viewer_does_not_stop_the_run_or_its_files() {
    // Accepts connections and closes them: the gRPC stream fails after the probe succeeded.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for s in listener.incoming() {
            drop(s);
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let (out, rrd) = (dir.path().join("out"), dir.path().join("run.rrd"));
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let o = run_with_deadline(
        &[
            "run",
            "worlds/bench_hover_pitch.toml",
            "--duration",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--record",
            rrd.to_str().unwrap(),
            "--connect",
            &url,
        ],
        Duration::from_secs(120),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_files(&out, &rrd);
}

#[test]
fn the_library_refuses_to_stream_where_no_viewer_listens_before_the_run() {
    let world = common::load("bench_hover_pitch.toml", &[("duration_s", "0.1")]);
    let dir = tempfile::tempdir().unwrap();
    let opts = dronecoil::io::run::RunOptions {
        out_dir: Some(dir.path().join("out")),
        connect: Some(format!("rerun+http://127.0.0.1:{}/proxy", free_port())),
        ..Default::default()
    };
    let e = dronecoil::io::run::run(&world, &opts).unwrap_err();
    assert!(matches!(e, dronecoil::Error::Viewer { .. }), "{e}");
    assert!(!dir.path().join("out/metrics.json").exists());
    let bad = dronecoil::io::record::probe_viewer("http://not-a-rerun-url").unwrap_err();
    assert!(bad.to_string().contains("not a viewer address"), "{bad}");
}
