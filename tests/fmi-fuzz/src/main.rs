//! `fmi-fuzz`: a seeded random-sequence fuzzer for the FMI 2.0 C ABI of an FMU, and a
//! lifecycle driver for valgrind.
//!
//! ```text
//! fmi-fuzz --fmu PATH --calls N --seed S     fuzz (replays regressions/ first)
//! fmi-fuzz --fmu PATH --replay FILE          run one saved sequence in this process
//! fmi-fuzz --fmu PATH --lifecycle K [--steps N]   K full lifecycles (for valgrind)
//! ```
//! PATH is an .fmu or an unpacked FMU directory. Fuzzing runs the calls in a child process
//! (this binary with `--child`) so that a crash or a hang is caught, attributed to an
//! episode, minimized and written to `--out DIR` (default: a fresh temporary folder); it is
//! copied into `regressions/` (replayed by later runs) only with `--promote` or
//! `FMI_FUZZ_PROMOTE=1`.

mod api;
mod exec;
mod gen;
mod lifecycle;
mod md;
mod ops;
mod supervisor;
mod watchdog;

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Debug, Clone)]
pub struct Args {
    pub fmu: PathBuf,
    pub calls: u64,
    pub seed: u64,
    pub replay: Option<PathBuf>,
    pub lifecycle: Option<usize>,
    pub steps: usize,
    pub child: bool,
    pub start_episode: u64,
    pub exclude: Vec<String>,
    pub call_timeout: f64,
    /// `--regressions DIR`: the committed regression sequences replayed first (read only, unless
    /// `promote`).
    pub regressions: PathBuf,
    /// `--out DIR`: where a new minimized failure is written (default: a fresh folder under the
    /// system's temporary directory, named in the output), never the source tree.
    pub out: PathBuf,
    /// `--promote` or `FMI_FUZZ_PROMOTE=1`: also copy each new minimized failure into
    /// `regressions` (so later runs replay it); off by default.
    pub promote: bool,
    pub log: bool,
    pub no_regressions: bool,
    /// `--unload`: dlclose the FMU at the end of `--lifecycle` (default: keep it mapped).
    pub unload: bool,
    /// `--threads N` for `--lifecycle`: N threads at once.
    pub threads: usize,
}

fn usage() -> ! {
    eprintln!(
        "usage: fmi-fuzz --fmu PATH [--calls N] [--seed S] [--replay FILE] [--lifecycle K [--steps N] [--threads T] [--unload]]\n\
         \x20      [--call-timeout SECS] [--regressions DIR] [--no-regressions] [--out DIR] [--promote]\n\
         \x20      [--exclude CLASS]... [--log]"
    );
    std::process::exit(2)
}

fn parse() -> Args {
    let mut a = Args {
        fmu: PathBuf::new(),
        calls: 20_000,
        seed: 1,
        replay: None,
        lifecycle: None,
        steps: 1000,
        child: false,
        start_episode: 0,
        exclude: Vec::new(),
        call_timeout: 5.0,
        regressions: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("regressions"),
        out: std::env::temp_dir().join(format!("fmi-fuzz-failures-{}", std::process::id())),
        promote: std::env::var("FMI_FUZZ_PROMOTE").is_ok_and(|v| !v.is_empty() && v != "0"),
        log: false,
        no_regressions: false,
        unload: false,
        threads: 1,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().unwrap_or_else(|| usage());
        match k.as_str() {
            "--fmu" => a.fmu = val().into(),
            "--calls" => a.calls = val().parse().unwrap_or_else(|_| usage()),
            "--seed" => a.seed = val().parse().unwrap_or_else(|_| usage()),
            "--replay" => a.replay = Some(val().into()),
            "--lifecycle" => a.lifecycle = Some(val().parse().unwrap_or_else(|_| usage())),
            "--steps" => a.steps = val().parse().unwrap_or_else(|_| usage()),
            "--child" => a.child = true,
            "--start-episode" => a.start_episode = val().parse().unwrap_or_else(|_| usage()),
            "--exclude" => a.exclude.push(val()),
            "--call-timeout" => a.call_timeout = val().parse().unwrap_or_else(|_| usage()),
            "--regressions" => a.regressions = val().into(),
            "--no-regressions" => a.no_regressions = true,
            "--out" => a.out = val().into(),
            "--promote" => a.promote = true,
            "--log" => a.log = true,
            "--unload" => a.unload = true,
            "--threads" => a.threads = val().parse().unwrap_or_else(|_| usage()),
            _ => usage(),
        }
    }
    if a.fmu.as_os_str().is_empty() {
        usage()
    }
    a
}

/// Unpack (if needed) and open the FMU; the temporary directory is removed at exit by the
/// caller through the returned guard.
pub struct Unpacked {
    pub dir: PathBuf,
    temp: Option<PathBuf>,
}

impl Drop for Unpacked {
    fn drop(&mut self) {
        if let Some(t) = &self.temp {
            let _ = std::fs::remove_dir_all(t);
        }
    }
}

pub fn unpack(path: &std::path::Path) -> Result<Unpacked, String> {
    if path.is_dir() {
        return Ok(Unpacked {
            dir: path.to_path_buf(),
            temp: None,
        });
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let t = std::env::temp_dir().join(format!("fmi-fuzz-{}-{stem}", std::process::id()));
    let dir = api::unpack(path, &t)?;
    Ok(Unpacked { dir, temp: Some(t) })
}

fn main() {
    let args = parse();
    let code = match run(&args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("fmi-fuzz: {e}");
            2
        }
    };
    let _ = std::io::stdout().flush();
    std::process::exit(code);
}

fn run(args: &Args) -> Result<i32, String> {
    let un = unpack(&args.fmu)?;
    if let Some(k) = args.lifecycle {
        let f = api::Fmu::open(&un.dir)?;
        let t0 = std::time::Instant::now();
        let n = args.threads.max(1);
        // n threads at once, each with its own instances (the FMU has no global mutable state)
        let results: Vec<Result<(u64, u64), String>> = if n == 1 {
            // on the main thread: no thread of the fuzzer's own in valgrind's report
            vec![lifecycle::run(&f, k, args.steps)]
        } else {
            std::thread::scope(|s| {
                let hs: Vec<_> = (0..n)
                    .map(|_| s.spawn(|| lifecycle::run(&f, k, args.steps)))
                    .collect();
                hs.into_iter()
                    .map(|h| h.join().unwrap_or_else(|_| Err("thread panicked".into())))
                    .collect()
            })
        };
        let mut sums = Vec::new();
        let mut calls = 0;
        for r in results {
            let (c, sum) = r?;
            calls += c;
            sums.push(sum);
        }
        if sums.iter().any(|x| *x != sums[0]) {
            return Err(format!("threads disagree: output checksums {sums:08x?}"));
        }
        println!(
            "lifecycle {}: {n} thread(s) x {k} iterations x {} steps, {calls} calls, all fmi2OK, output checksum {:08x}, {:.1} s",
            f.md.model_identifier,
            args.steps,
            sums[0],
            t0.elapsed().as_secs_f64()
        );
        // Keep the library mapped: valgrind's leak report (at exit) can then name the FMU's
        // functions; the dlopen handle shows as "still reachable" (the loader's, not a leak).
        if args.unload {
            drop(f);
        } else {
            std::mem::forget(f);
        }
        return Ok(0);
    }
    if args.child || args.replay.is_some() {
        let f = api::Fmu::open(&un.dir)?;
        watchdog::start(Duration::from_secs_f64(args.call_timeout));
        return Ok(if let Some(file) = &args.replay {
            supervisor::replay_in_process(&f, file, args.log)?
        } else {
            supervisor::child(&f, args)
        });
    }
    supervisor::parent(args, &un.dir)
}
