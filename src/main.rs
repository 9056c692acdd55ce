//! The `keel` command line: parses flags, builds a validated configuration, calls the
//! library, prints one error with its cause, and exits with a code
//! (the table in [`EXIT_STATUS`]). The commands themselves are in `src/cli`.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

/// The exit-status table, shown at the end of `keel --help` and of every command's help.
const EXIT_STATUS: &str = "\
Exit status:
  0    success: the goal is met (carve, float, spin, stand), the carved body passes (validate, demo)
  1    internal failure (solver, surface tracking, writing the results)
  2    bad input: unreadable or invalid model, bad option or --out; nothing written
  3    infeasible request, detected before carving; nothing written
  4    validation failed: the carved body fails its physics scenario (validate, demo)
  5    carved and written, but the goal is not met (report.json \"goal_met\": false; the summary says why and what to try)
  130  interrupted (SIGINT), 143 terminated (SIGTERM): no partial result directory is left";

#[derive(Parser)]
#[command(
    name = "keel",
    version,
    about = "Carve the inside of a 3D-printable model so it floats upright, stands or spins, and prove it in simulation before printing.",
    after_help = EXIT_STATUS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Mass properties and hydrostatics of a model (optionally with a void), before printing.
    #[command(allow_negative_numbers = true)]
    Inspect(cli::InspectArgs),
    /// Write a built-in procedural shape to a mesh file.
    #[command(allow_negative_numbers = true)]
    Shapes {
        /// One of: box, sphere, ellipsoid, cylinder, cone, capsule, torus, hull, dumbbell; or a
        /// physics cross-check model of fixed size: top-rounded, top-sharp, keel-boat, narrow-figure.
        name: String,
        /// Longest dimension (mm).
        #[arg(long, default_value_t = 100.0)]
        size: f64,
        /// Resolution (subdivisions or segments; 0 = the shape's default).
        #[arg(long, default_value_t = 0)]
        resolution: u32,
        /// Output file (.obj or .stl).
        #[arg(long)]
        out: PathBuf,
    },
    /// Move the centre of mass toward a point (Eq. 2 of the paper).
    #[command(allow_negative_numbers = true)]
    Carve(cli::CarveArgs),
    /// Carve so the print floats level at a waterline (paper §4.2).
    #[command(allow_negative_numbers = true)]
    Float(cli::FloatArgs),
    /// Carve a spinning top (paper §4.3).
    #[command(allow_negative_numbers = true)]
    Spin(cli::SpinArgs),
    /// Carve so the print stands on its base (paper §4.4).
    #[command(allow_negative_numbers = true)]
    Stand(cli::StandArgs),
    /// The lowest centre of mass any carving can reach (float or stand), before carving.
    #[command(allow_negative_numbers = true)]
    Bound(cli::BoundArgs),
    /// Run the physics scenarios on a result directory (rapier3d).
    #[command(allow_negative_numbers = true)]
    Validate(cli::ValidateArgs),
    /// Draw the figures of a result directory (section, GZ curve, simulation traces; MuJoCo
    /// overlaid when validate/mujoco_check.py has run).
    Plot {
        /// A result directory written by keel float/spin/stand/carve.
        dir: PathBuf,
    },
    /// Time every optimization step beside the paper's Tables 1-3, and how the time per
    /// iteration scales with the void's vertex count; on ../shared/meshes or built-in shapes.
    #[command(allow_negative_numbers = true)]
    Bench(cli::bench::BenchArgs),
    /// The whole pipeline on built-in models: carve, validate, plot.
    Demo {
        /// Output directory.
        #[arg(long, default_value = "results/demo")]
        out: PathBuf,
        /// Carve and plot only; skip the physics validation.
        #[arg(long)]
        no_validate: bool,
    },
}

fn main() -> ExitCode {
    let args = Cli::command().mut_subcommands(|c| c.after_help(EXIT_STATUS)).get_matches();
    let args = match Cli::from_arg_matches(&args) {
        Ok(a) => a,
        Err(e) => e.exit(),
    };
    if let Err(e) = keel::apps::output::install_interrupt_cleanup() {
        eprintln!("keel: warning: cannot handle interruptions ({e}); an interrupted run may leave a staging folder");
    }
    // The command runs on a worker of the thread pool: its parallel loops then start from
    // within the pool, without handing each one over from an outside thread and waiting.
    let run = || match args.command {
        Command::Inspect(a) => cli::inspect(&a),
        Command::Shapes { name, size, resolution, out } => cli::shapes(&name, size, resolution, &out),
        Command::Carve(a) => cli::carve(&a),
        Command::Float(a) => cli::float(&a),
        Command::Spin(a) => cli::spin(&a),
        Command::Stand(a) => cli::stand(&a),
        Command::Bound(a) => cli::bound_cmd(&a),
        Command::Validate(a) => cli::validate(&a),
        Command::Plot { dir } => cli::plot(&dir),
        Command::Bench(a) => cli::bench(&a),
        Command::Demo { out, no_validate } => cli::demo(&out, !no_validate),
    };
    // (With the main thread's usual stack, not a worker's default 2 MiB.)
    let result = match rayon::ThreadPoolBuilder::new().stack_size(8 << 20).build() {
        Ok(pool) => pool.install(run),
        Err(_) => run(),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("keel: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
