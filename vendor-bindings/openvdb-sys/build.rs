//! Compiles the C++ shim (one translation unit over OpenVDB's headers) and
//! links Debian's OpenVDB 10. There is no pkg-config file for it, so the
//! link line is written out: `-lopenvdb -ltbb -lImath-3_1`.

fn main() {
    println!("cargo:rerun-if-changed=shim/firehair_vdb.cpp");
    println!("cargo:rerun-if-changed=shim/layout_check.hpp");
    println!("cargo:rerun-if-changed=shim/archive_writer.hpp");
    println!("cargo:rerun-if-changed=shim/window_buf.hpp");
    println!("cargo:rerun-if-changed=include/firehair_vdb.h");
    cc::Build::new()
        .cpp(true)
        .std("c++17")
        .include("include")
        .file("shim/firehair_vdb.cpp")
        .flag_if_supported("-Wall")
        .compile("firehair_vdb");
    for lib in ["openvdb", "tbb", "Imath-3_1"] {
        println!("cargo:rustc-link-lib={lib}");
    }
}
