//! `keel bench`: timings per optimization step in the layout of the paper's Tables 1-3,
//! on ../shared/meshes when present (or a directory given), else on built-in shapes.

use super::load_model;
use keel::apps::{run, CarveOptions, CarveOutcome};
use keel::error::Result;
use keel::mesh::TriMesh;
use std::path::{Path, PathBuf};

/// One benchmark case, with the paper's total time (s) for its closest model (Tables 1-3).
struct Case {
    name: String,
    app: &'static str,
    mesh: TriMesh,
    thickness: f64,
    draft: f64,
    paper: Option<(&'static str, f64)>,
}

fn cases(dir: Option<&Path>) -> Result<Vec<Case>> {
    let default = PathBuf::from("../shared/meshes");
    let dir = dir.map(Path::to_path_buf).unwrap_or(default);
    let mut out = Vec::new();
    type Wanted = (&'static str, &'static str, f64, f64, Option<(&'static str, f64)>);
    let wanted: [Wanted; 5] = [
        ("blub", "float", 1.0, 30.0, Some(("fish", 84.3))),
        ("elephant", "spin", 1.0, 0.0, Some(("elephant", 49.9))),
        ("teapot", "spin", 1.5, 0.0, Some(("teapot", 38.4))),
        ("bunny", "stand", 1.5, 0.0, Some(("dinosaur", 135.2))),
        ("spot", "stand", 1.5, 0.0, None),
    ];
    for (name, app, thickness, draft, paper) in wanted {
        let p = dir.join(format!("{name}.obj"));
        if p.exists() {
            out.push(Case { name: name.into(), app, mesh: load_model(&p)?, thickness, draft, paper });
        }
    }
    if out.is_empty() {
        for (name, app, draft) in [("hull", "float", 8.0), ("ellipsoid", "spin", 0.0), ("box", "stand", 0.0)] {
            if let Some(mesh) = keel::mesh::shapes::by_name(name, 100.0, 0) {
                out.push(Case { name: name.into(), app, mesh, thickness: 1.0, draft, paper: None });
            }
        }
    }
    Ok(out)
}

/// The same application runs as the commands (with their checks), reports dropped.
fn run(case: &Case, void_vertices: usize) -> Result<CarveOutcome> {
    let opts = CarveOptions { thickness: case.thickness, void_vertices, ..Default::default() };
    let input = keel::apps::report::Input { model: case.name.clone(), ..Default::default() };
    let app = match case.app {
        "float" => run::run_float(&case.mesh, case.draft, keel::units::WATER_DENSITY, &opts, input)?,
        "spin" => run::run_spin(&case.mesh, None, &opts, input)?,
        _ => {
            let plan = run::plan_stand(&case.mesh, 0.5, None, &opts)?;
            super::print_notes(&plan.notes);
            run::run_stand(&case.mesh, &plan, &opts, input)?
        }
    };
    Ok(app.carve)
}

pub fn bench(dir: Option<&Path>, void_vertices: usize) -> Result<u8> {
    println!(
        "| model | app | input V/T | void V start/end | setup s | steps (iterations/s) | total s | s/iteration | tracking % | LP % | distance % | paper (model, s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for case in cases(dir)? {
        match run(&case, void_vertices) {
            Ok(out) => {
                let steps: Vec<String> =
                    out.steps.iter().map(|s| format!("{}/{:.1}", s.iterations, s.seconds)).collect();
                let (mut tr, mut lp, mut di, mut wall) = (0.0, 0.0, 0.0, 0.0);
                for r in &out.trace {
                    tr += r.tracking_seconds;
                    lp += r.lp_seconds;
                    di += r.distance_seconds;
                    wall += r.wall_seconds;
                }
                let pct = |x: f64| 100.0 * x / out.seconds.max(1e-9);
                let paper =
                    case.paper.map(|(m, t)| format!("{m} {t} ({:.1}×)", t / out.seconds)).unwrap_or_else(|| "-".into());
                println!(
                    "| {} | {} | {}/{} | {}/{} | {:.2} | {} | {:.1} | {:.3} | {:.0} | {:.0} | {:.0} | {} |",
                    case.name,
                    case.app,
                    case.mesh.vertex_count(),
                    case.mesh.triangle_count(),
                    out.initial_void_vertices,
                    out.void.vertex_count(),
                    out.setup_seconds,
                    steps.join(", "),
                    out.seconds,
                    wall / out.trace.len().max(1) as f64,
                    pct(tr),
                    pct(lp),
                    pct(di),
                    paper
                );
            }
            Err(e) => println!(
                "| {} | {} | {}/{} | failed: {e} |",
                case.name,
                case.app,
                case.mesh.vertex_count(),
                case.mesh.triangle_count()
            ),
        }
    }
    Ok(0)
}
