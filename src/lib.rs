//! keel: carve the inside of a 3D-printable model so that it floats upright at a
//! chosen waterline, stands on its base, or spins as a top, and check the result
//! with hydrostatics and rigid-body simulation before printing.
//!
//! Units: millimetres for lengths, kg for masses, kg/m³ for densities; z is up.

pub mod apps;
pub mod carve;
pub mod error;
pub mod hydro;
pub mod mass;
pub mod mesh;
pub mod plot;
pub mod report;
pub mod sim;
pub mod track;
pub mod units;

pub use error::{KeelError, MeshDefect, Result};
pub use mass::{MassProperties, Moments};
pub use mesh::TriMesh;
