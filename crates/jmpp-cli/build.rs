//! Tells the tests whether the development recordings (`../shared/data/real/`, beside the
//! repository, never part of it) are present: with `cfg(shared_real_data)` the tests that read
//! them run; without it they are reported as ignored, with the reason, instead of passing
//! without checking anything.

use std::path::Path;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(shared_real_data)");
    println!("cargo::rerun-if-changed=build.rs");
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let real = Path::new(&manifest).join("../../../shared/data/real");
    // Rebuild when the folder (or, while it is absent, the nearest of its parents that exists
    // inside `shared/`) changes, so that data put in place later are seen.
    for watched in [&real, &real.join(".."), &real.join("../..")] {
        if watched.is_dir() {
            println!("cargo::rerun-if-changed={}", watched.display());
            break;
        }
    }
    if real.join("drone.csv").is_file() {
        println!("cargo::rustc-cfg=shared_real_data");
    }
}
