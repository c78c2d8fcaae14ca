//! `cargo run --release -p packaging [-- --only TruckPlant|RolloverController] [--out DIR]`:
//! builds the FMU shared libraries and writes `target/fmu/<modelIdentifier>.fmu`.

use std::process::ExitCode;

fn main() -> ExitCode {
    let opts = match packaging::parse_args(std::env::args().skip(1)) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let specs = match packaging::select(packaging::fmus::all(), opts.only.as_deref()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("packaging: {e}");
            return ExitCode::from(2);
        }
    };
    let ws = packaging::Workspace::from_env();
    match packaging::run(&ws, &specs, &opts) {
        Ok(written) => {
            for w in written {
                println!(
                    "wrote {} ({} bytes, GUID {})",
                    w.path.display(),
                    w.size,
                    w.guid
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("packaging: {e}");
            ExitCode::FAILURE
        }
    }
}
