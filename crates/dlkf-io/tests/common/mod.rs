//! The BROAD trials the tests read (D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD — A
//! Benchmark for Robust Inertial Orientation Estimation", Data 6(7):72, 2021,
//! doi:10.3390/data6070072, CC BY 4.0).

use std::path::{Path, PathBuf};

/// The shipped trials' folder.
pub fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../dlkf-cli/data/broad")
}

/// The 11-trial subset's folder (beside the repository, absent in a user's clone).
pub fn subset() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/broad")
}

/// The `.csv.gz` trials of `dir`, sorted (none when it does not exist).
pub fn trials(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.retain(|p| p.to_string_lossy().ends_with(".csv.gz"));
    files.sort();
    files
}
