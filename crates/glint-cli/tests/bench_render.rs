//! `glint bench render`: one line per timed run, then the median and the best run, each
//! computed from the runs' own figures.

mod common;
use common::*;
use std::process::Command;

/// The three figures of a `run`, `median` or `best` line.
fn figures(line: &str) -> [f64; 3] {
    let after = line.split_once(": ").map_or(line, |(_, r)| r);
    // A run line starts with its times ("1.2 s wall, 1.2 s CPU: ..."); skip past them.
    let after = after.rsplit_once("CPU: ").map_or(after, |(_, r)| r);
    let v: Vec<f64> = after
        .split(", ")
        .map(|f| f.split(' ').next().unwrap().parse().unwrap())
        .collect();
    [v[0], v[1], v[2]]
}

#[test]
fn bench_render_reports_every_run_its_median_and_its_best() {
    let scene = shared_data("bench/cornell-256/scene.pbrt");
    let out = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(["bench", "render", scene.to_str().unwrap()])
        .args(["--spp", "1", "--threads", "1", "--repeat", "3"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let runs: Vec<[f64; 3]> = text
        .lines()
        .filter(|l| l.starts_with("run "))
        .map(figures)
        .collect();
    assert_eq!(runs.len(), 3, "{text}");
    let line = |prefix: &str| {
        let l = text.lines().find(|l| l.starts_with(prefix));
        figures(l.unwrap_or_else(|| panic!("no {prefix} line in {text}")))
    };
    let (median, best) = (line("median:"), line("best:"));
    for k in 0..3 {
        let mut col: Vec<f64> = runs.iter().map(|r| r[k]).collect();
        col.sort_by(f64::total_cmp);
        // Figures are printed to three decimals.
        assert!((median[k] - col[1]).abs() < 1.5e-3, "{text}");
        assert!((best[k] - col[2]).abs() < 1.5e-3, "{text}");
        assert!(col[0] > 0.0, "{text}");
    }
}
