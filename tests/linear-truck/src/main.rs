//! `cargo run --release -p linear-truck --bin package_linear_truck -- OUT_DIR`: writes
//! `OUT_DIR/LinearTruck.fmu` from the freshly built `liblinear_truck.so` (the test FMU of the
//! controller fit; not one of the shipped FMUs).

use std::path::PathBuf;
use std::process::ExitCode;

use fmi2::Model;

fn main() -> ExitCode {
    let Some(out) = std::env::args().nth(1).map(PathBuf::from) else {
        eprintln!("usage: package_linear_truck OUT_DIR");
        return ExitCode::from(2);
    };
    // the workspace root is two levels up from this crate (tests/linear-truck)
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) if !t.is_empty() => PathBuf::from(t),
        _ => root.join("target"),
    };
    let so = target.join("release").join("liblinear_truck.so");
    let md = linear_truck::LinearTruck::model_description();
    match packaging::write_fmu(&md, &so, &out) {
        Ok(w) => {
            println!("wrote {}", w.path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("package_linear_truck: {e}");
            ExitCode::FAILURE
        }
    }
}
