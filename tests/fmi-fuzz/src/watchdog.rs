//! A hang detector: one thread that ends the process (exit code 3, a `HANG` line on stdout)
//! when a single fuzzed call runs longer than the timeout.

use std::io::Write;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

static CURRENT: Mutex<Option<(Instant, String)>> = Mutex::new(None);
/// Index of the running op in its sequence.
pub static OP_INDEX: AtomicUsize = AtomicUsize::new(0);

/// Exit code of a process ended by the watchdog.
pub const HANG_EXIT: i32 = 3;

pub fn start(timeout: Duration) {
    std::thread::spawn(move || loop {
        std::thread::sleep(Duration::from_millis(50));
        let cur = CURRENT.lock().map(|g| g.clone()).unwrap_or(None);
        if let Some((t0, what)) = cur {
            if t0.elapsed() > timeout {
                let f = crate::exec::Failure {
                    kind: "hang".into(),
                    func: what.split('"').nth(3).unwrap_or("?").to_string(),
                    msg: format!(
                        "call did not return within {:.1} s: {what}",
                        timeout.as_secs_f64()
                    ),
                };
                let k = OP_INDEX.load(Ordering::Relaxed);
                eprintln!("fmi-fuzz: HANG: op {k} {}", f.msg);
                println!(
                    "HANG {}",
                    serde_json::to_string(&(k, f)).unwrap_or_default()
                );
                let _ = std::io::stdout().flush();
                std::process::exit(HANG_EXIT);
            }
        }
    });
}

/// The op now running (`None`: between calls).
pub fn set(what: Option<String>) {
    if let Ok(mut g) = CURRENT.lock() {
        *g = what.map(|w| (Instant::now(), w));
    }
}
