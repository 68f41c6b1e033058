//! `glint`: the command-line renderer. A thin layer over the `glint` and `glint-io` crates.

mod bench;
mod info;
mod render;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "glint", version, about = "glint: a physically based renderer for pbrt-v4 scenes", long_about = None)]
#[command(propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to an image (.exr, .png or .pfm, chosen by extension).
    Render(render::RenderArgs),
    /// Describe a scene: camera, film, geometry, lights and the acceleration structure.
    Info(info::InfoArgs),
    /// Measure throughput.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

fn main() -> ExitCode {
    // Like other Unix filters (and ripgrep), die quietly when the reader of our output goes
    // away (`glint info x.pbrt | head`) instead of panicking on the failed write.
    #[cfg(unix)]
    // SAFETY: setting a signal disposition to the default before any threads exist.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render::run(a),
        Command::Info(a) => info::run(a),
        Command::Bench(c) => bench::run(c),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
