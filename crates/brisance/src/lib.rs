//! brisance: blast loading on structures with particle gas (CPM and PBM), DEM soil and
//! explicit shells. This crate is the engine; the `brisance` command and the Python
//! package are thin layers over it.

pub mod case;
pub mod couple;
pub mod dem;
pub mod driver;
pub mod fixed;
pub mod gas;
pub mod geometry;
pub mod grid;
pub mod model;
pub mod output;
pub mod parallel;
pub mod part;
pub mod repose;
pub mod rigid;
pub mod rng;
pub mod sense;
pub mod shell;
pub mod sim;
pub mod units;
pub mod vtk;

pub use case::{load_file, load_str, Case, CaseError, Overrides};
pub use driver::Driver;
pub use sim::{RunError, Sim};

/// The git commit this engine was built from (`-modified`: with uncommitted changes to the
/// engine; `unknown`: not built from a git checkout), as `build.rs` found it. Written into
/// every `summary.json` and resolved case.
pub const COMMIT: &str = env!("BRISANCE_COMMIT");

/// Version and commit, as `brisance --version` prints them.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("BRISANCE_COMMIT"),
    ")"
);
