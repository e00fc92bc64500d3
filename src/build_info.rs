//! What this binary was built from, stamped by `build.rs`.
//!
//! ```
//! assert!(firehair::build_info::long_version().contains("OpenVDB"));
//! ```

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// Git commit of the build (`-dirty` with uncommitted changes).
pub const GIT_COMMIT: &str = env!("FIREHAIR_GIT_COMMIT");
/// OpenVDB version of the headers the shim was compiled against.
pub const OPENVDB_VERSION: &str = env!("FIREHAIR_OPENVDB_VERSION");
/// Cargo build profile.
pub const PROFILE: &str = env!("FIREHAIR_BUILD_PROFILE");
/// Target triple.
pub const TARGET: &str = env!("FIREHAIR_TARGET");

/// Multi-line text for `--version`.
pub fn long_version() -> String {
    format!("{VERSION} (commit {GIT_COMMIT}, {PROFILE}, {TARGET})\nOpenVDB {OPENVDB_VERSION}")
}
