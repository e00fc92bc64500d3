//! The committed bindgen output (`vendor-bindings/openvdb-sys/src/bindings.rs`)
//! matches the C header: regenerates it into a temporary file with
//! `regenerate-bindings.sh` and compares. Needs the bindgen CLI at the
//! version the script pins (`cargo install bindgen-cli --version 0.73.2
//! --locked`) and libclang (Debian: libclang-dev); skips, saying why, when
//! either is absent.

use std::path::Path;
use std::process::Command;

#[test]
fn committed_bindings_match_the_header() {
    let sys = Path::new(env!("CARGO_MANIFEST_DIR")).join("vendor-bindings/openvdb-sys");
    if Command::new("bindgen").arg("--version").output().is_err() {
        eprintln!(
            "SKIPPED: no `bindgen` on PATH (cargo install bindgen-cli --version 0.73.2 --locked)"
        );
        return;
    }
    let out = std::env::temp_dir().join(format!("fh-bindings-{}.rs", std::process::id()));
    let run = Command::new("sh")
        .arg(sys.join("regenerate-bindings.sh"))
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() && stderr.contains("libclang") {
        eprintln!("SKIPPED: bindgen cannot load libclang (Debian: apt-get install libclang-dev): {stderr}");
        return;
    }
    assert!(
        run.status.success(),
        "regenerate-bindings.sh failed: {stderr}"
    );
    let fresh = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    let committed = std::fs::read_to_string(sys.join("src/bindings.rs")).unwrap();
    assert!(
        fresh.contains("pub fn fh_vdb_grid_add_leaf"),
        "unexpected bindgen output"
    );
    assert!(
        fresh == committed,
        "src/bindings.rs is stale: run vendor-bindings/openvdb-sys/regenerate-bindings.sh and commit it"
    );
    eprintln!("bindings.rs current ({} lines)", committed.lines().count());
}
