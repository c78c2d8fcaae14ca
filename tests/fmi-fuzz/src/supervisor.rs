//! The fuzzing loop: a child process runs episodes and reports on stdout; the parent
//! catches oracle failures, crashes (signals) and hangs, regenerates the failing episode,
//! shrinks it by dropping calls while it still fails the same way (each candidate replayed
//! in a fresh child), writes it to the `--out` folder (and into `regressions/` only when asked:
//! `--promote`), and goes on with the next episode.
//!
//! Child protocol (stdout lines): `EP e`, `STATS {json}` after each episode (cumulative),
//! `FAIL e {json}` (exit 1), `HANG {json}` (exit 3, from the watchdog), `END`.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use crate::api::Fmu;
use crate::exec::{Exec, Failure, Stats, STATUS_NAMES};
use crate::ops::{read_seq, write_seq, Op};
use crate::Args;

fn say(line: String) {
    println!("{line}");
    let _ = std::io::stdout().flush();
}

/// Run `ops` in this process; the first failure.
pub fn run_ops(f: &Fmu, ops: &[Op], ex: &mut Exec) -> Result<(), (usize, Failure)> {
    for (k, op) in ops.iter().enumerate() {
        crate::watchdog::OP_INDEX.store(k, std::sync::atomic::Ordering::Relaxed);
        crate::watchdog::set(Some(serde_json::to_string(op).unwrap_or_default()));
        let r = ex.run(op);
        crate::watchdog::set(None);
        r.map_err(|e| (k, e))?;
    }
    let _ = f;
    ex.cleanup().map_err(|e| (ops.len(), e))
}

/// `--child`: run episodes until `--calls` fuzzed calls are made.
pub fn child(f: &Fmu, args: &Args) -> i32 {
    let mut ex = Exec::new(f);
    ex.print_log = args.log;
    let mut e = args.start_episode;
    while ex.stats.calls < args.calls {
        say(format!("EP {e}"));
        let ops = crate::gen::episode(&f.md, args.seed, e, &args.exclude);
        if let Err((k, fl)) = run_ops(f, &ops, &mut ex) {
            say(format!(
                "FAIL {e} {}",
                serde_json::to_string(&(k, fl)).unwrap_or_default()
            ));
            return 1;
        }
        ex.stats.episodes += 1;
        say(format!(
            "STATS {}",
            serde_json::to_string(&ex.stats).unwrap_or_default()
        ));
        e += 1;
    }
    say("END".into());
    0
}

/// `--replay FILE`.
pub fn replay_in_process(f: &Fmu, file: &Path, log: bool) -> Result<i32, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let (_, ops) = read_seq(&text)?;
    let mut ex = Exec::new(f);
    ex.print_log = log;
    match run_ops(f, &ops, &mut ex) {
        Ok(()) => {
            say(format!(
                "REPLAY OK {} ops, {} calls: {}",
                ops.len(),
                ex.stats.calls,
                file.display()
            ));
            Ok(0)
        }
        Err((k, fl)) => {
            say(format!(
                "FAIL 0 {}",
                serde_json::to_string(&(k, &fl)).unwrap_or_default()
            ));
            eprintln!(
                "replay {}: op {k} ({}) failed: {}: {}",
                file.display(),
                fl.func,
                fl.kind,
                fl.msg
            );
            Ok(1)
        }
    }
}

/// How a child run ended.
#[derive(Debug, Clone)]
enum Outcome {
    Done,
    Fail {
        episode: Option<u64>,
        op: Option<usize>,
        f: Failure,
    },
}

struct ChildRun {
    outcome: Outcome,
    stats: Option<Stats>,
}

fn me() -> PathBuf {
    std::env::current_exe().unwrap_or_else(|_| PathBuf::from("fmi-fuzz"))
}

/// Spawn this binary with `extra` arguments and follow its protocol.
fn spawn(dir: &Path, extra: &[String], timeout: f64, log: bool) -> Result<ChildRun, String> {
    let err_path =
        std::env::temp_dir().join(format!("fmi-fuzz-{}-child.stderr", std::process::id()));
    let err_file = std::fs::File::create(&err_path).map_err(|e| e.to_string())?;
    let mut cmd = Command::new(me());
    cmd.arg("--fmu")
        .arg(dir)
        .arg("--call-timeout")
        .arg(timeout.to_string())
        .args(extra);
    if log {
        cmd.arg("--log");
    }
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(err_file)
        .spawn()
        .map_err(|e| format!("spawn: {e}"))?;
    let out = child.stdout.take().ok_or("no stdout")?;
    let (mut ep, mut stats, mut fail) = (None, None, None);
    let mut done = false;
    for line in BufReader::new(out).lines().map_while(Result::ok) {
        if let Some(e) = line.strip_prefix("EP ") {
            ep = e.trim().parse().ok();
        } else if let Some(s) = line.strip_prefix("STATS ") {
            stats = serde_json::from_str(s).ok();
        } else if let Some(s) = line.strip_prefix("FAIL ") {
            let (e, j) = s.split_once(' ').unwrap_or(("0", s));
            if let Ok((k, f)) = serde_json::from_str::<(usize, Failure)>(j) {
                fail = Some((e.parse().ok(), Some(k), f));
            }
        } else if let Some(s) = line.strip_prefix("HANG ") {
            if let Ok((k, f)) = serde_json::from_str::<(usize, Failure)>(s) {
                fail = Some((ep, Some(k), f));
            }
        } else if line == "END" || line.starts_with("REPLAY OK") {
            done = true;
        }
    }
    let status = child.wait().map_err(|e| e.to_string())?;
    let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
    let _ = std::fs::remove_file(&err_path);
    let outcome = if let Some((episode, op, f)) = fail {
        Outcome::Fail {
            episode: episode.or(ep),
            op,
            f,
        }
    } else if status.success() && done {
        Outcome::Done
    } else {
        use std::os::unix::process::ExitStatusExt;
        let how = match (status.signal(), status.code()) {
            (Some(s), _) => format!("killed by signal {s}"),
            (_, Some(c)) => format!("exit code {c}"),
            _ => "unknown exit".into(),
        };
        let tail: String = stderr
            .chars()
            .rev()
            .take(1500)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        Outcome::Fail {
            episode: ep,
            op: None,
            f: Failure {
                kind: "crash".into(),
                func: "?".into(),
                msg: format!("process {how}; stderr tail:\n{tail}"),
            },
        }
    };
    Ok(ChildRun { outcome, stats })
}

fn same(a: &Failure, b: &Failure) -> bool {
    a.kind == b.kind && (a.func == b.func || a.kind == "crash" || a.func == "?" || b.func == "?")
}

/// Replay `ops` in a child; its failure, if any.
fn replay_child(dir: &Path, ops: &[Op], timeout: f64) -> Result<Option<Failure>, String> {
    let file = std::env::temp_dir().join(format!("fmi-fuzz-{}-candidate.txt", std::process::id()));
    std::fs::write(&file, write_seq(&[], ops)).map_err(|e| e.to_string())?;
    let r = spawn(
        dir,
        &["--replay".into(), file.display().to_string()],
        timeout,
        false,
    )?;
    let _ = std::fs::remove_file(&file);
    Ok(match r.outcome {
        Outcome::Done => None,
        Outcome::Fail { f, .. } => Some(f),
    })
}

/// Drop chunks of calls (halving the chunk size) while the sequence still fails the same way.
fn shrink(dir: &Path, ops: Vec<Op>, target: &Failure, timeout: f64) -> (Vec<Op>, Failure, usize) {
    let mut cur = ops;
    let mut best = target.clone();
    let mut tries = 0;
    let t0 = Instant::now();
    let mut chunk = cur.len().div_ceil(2).max(1);
    loop {
        let mut i = 0;
        while i < cur.len() && tries < 600 && t0.elapsed().as_secs() < 120 {
            let mut cand = cur.clone();
            let end = (i + chunk).min(cand.len());
            cand.drain(i..end);
            tries += 1;
            match replay_child(dir, &cand, timeout) {
                Ok(Some(f)) if same(&f, target) => {
                    cur = cand;
                    best = f;
                }
                _ => i += chunk,
            }
        }
        if chunk == 1 || tries >= 600 {
            break;
        }
        chunk = chunk.div_ceil(2);
    }
    (cur, best, tries)
}

/// The fuzzing run of `--fmu PATH --calls N --seed S`.
pub fn parent(args: &Args, dir: &Path) -> Result<i32, String> {
    let f = Fmu::open(dir)?;
    let id = f.md.model_identifier.clone();
    drop(f);
    let md = {
        let xml =
            std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| e.to_string())?;
        crate::md::Md::parse(&xml)?
    };
    let t0 = Instant::now();
    let mut exclude = args.exclude.clone();
    let mut failures: Vec<(String, Failure)> = Vec::new();
    // 1. the regressions
    let (mut replayed, mut still_failing) = (0, 0);
    // regressions whose header has a `known-bug: <reason>` line: reported, not failures
    let mut known_open: Vec<String> = Vec::new();
    if !args.no_regressions {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&args.regressions)
            .map(|d| {
                d.flatten()
                    .map(|e| e.path())
                    .filter(|p| p.extension().is_some_and(|x| x == "txt"))
                    .collect()
            })
            .unwrap_or_default();
        files.sort();
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap_or_default();
            let Ok((header, ops)) = read_seq(&text) else {
                return Err(format!("{}: not a replayable sequence", file.display()));
            };
            if !header.iter().any(|h| h.trim() == format!("fmu: {id}")) {
                continue;
            }
            replayed += 1;
            let known = header
                .iter()
                .find_map(|h| h.strip_prefix("known-bug:").map(|s| s.trim().to_string()));
            let r = spawn(
                dir,
                &["--replay".into(), file.display().to_string()],
                args.call_timeout.min(3.0),
                false,
            )?;
            match (r.outcome, known) {
                (Outcome::Done, None) => say(format!("regression passes: {}", file.display())),
                (Outcome::Done, Some(_)) => say(format!(
                    "KNOWN BUG NO LONGER REPRODUCES (remove its known-bug line): {}",
                    file.display()
                )),
                (Outcome::Fail { f, .. }, Some(why)) => {
                    known_open.push(format!(
                        "{}: {} in {} ({why})",
                        file.display(),
                        f.kind,
                        f.func
                    ));
                    say(format!(
                        "known bug still open: {}: {} in {}: {why}",
                        file.display(),
                        f.kind,
                        f.func
                    ));
                    exclude.extend(crate::ops::exclusion_classes(&ops));
                }
                (Outcome::Fail { f, .. }, None) => {
                    still_failing += 1;
                    say(format!(
                        "REGRESSION STILL FAILS: {}: {} in {}: {}",
                        file.display(),
                        f.kind,
                        f.func,
                        f.msg
                    ));
                    exclude.extend(crate::ops::exclusion_classes(&ops));
                    failures.push((file.display().to_string(), f));
                }
            }
        }
    }
    let t_reg = t0.elapsed().as_secs_f64();
    // 2. fuzzing
    let mut total = Stats::default();
    let mut start = 0u64;
    let mut new_failures = 0;
    let mut shrink_runs = 0;
    while total.calls < args.calls && new_failures < 8 {
        let mut extra: Vec<String> = vec![
            "--child".into(),
            "--seed".into(),
            args.seed.to_string(),
            "--calls".into(),
            (args.calls - total.calls).to_string(),
            "--start-episode".into(),
            start.to_string(),
        ];
        for x in &exclude {
            extra.push("--exclude".into());
            extra.push(x.clone());
        }
        let r = spawn(dir, &extra, args.call_timeout, args.log)?;
        if let Some(s) = &r.stats {
            total.add(s);
        }
        match r.outcome {
            Outcome::Done => break,
            Outcome::Fail { episode, op, f } => {
                let e = episode.unwrap_or(start);
                new_failures += 1;
                let mut ops = crate::gen::episode(&md, args.seed, e, &exclude);
                if let Some(k) = op {
                    ops.truncate(k + 1);
                }
                say(format!(
                    "FAILURE in episode {e} (seed {}): {} in {}: {}",
                    args.seed, f.kind, f.func, f.msg
                ));
                let (min, mf, tries) = shrink(dir, ops.clone(), &f, args.call_timeout.min(3.0));
                shrink_runs += tries;
                let last = min.last().cloned();
                let func = last.as_ref().map_or("?", |o| o.function());
                let header = vec![
                    "fmi-fuzz regression (replay: fmi-fuzz --fmu FMU --replay THIS_FILE)"
                        .to_string(),
                    format!("fmu: {id}"),
                    format!(
                        "found with: --seed {} episode {e} (excluded classes: {:?})",
                        args.seed, exclude
                    ),
                    format!(
                        "failure: {} in {}: {}",
                        mf.kind,
                        mf.func,
                        mf.msg.replace('\n', " | ")
                    ),
                    format!(
                        "minimized from {} to {} calls in {tries} replays",
                        ops.len(),
                        min.len()
                    ),
                ];
                let name = format!(
                    "{id}-{}-{}-s{}e{e}.txt",
                    mf.kind,
                    func.trim_start_matches("fmi2"),
                    args.seed
                );
                let name = name.replace(['/', ' ', ':'], "_");
                let path = args.out.join(&name);
                let _ = std::fs::create_dir_all(&args.out);
                std::fs::write(&path, write_seq(&header, &min))
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                say(format!(
                    "minimized sequence ({} calls), written to {}:",
                    min.len(),
                    path.display()
                ));
                if args.promote {
                    let kept = args.regressions.join(&name);
                    let _ = std::fs::create_dir_all(&args.regressions);
                    std::fs::write(&kept, write_seq(&header, &min))
                        .map_err(|e| format!("{}: {e}", kept.display()))?;
                    say(format!(
                        "promoted to {} (replayed by later runs)",
                        kept.display()
                    ));
                } else {
                    say(format!(
                        "not promoted: to keep it as a regression, copy it to {} (or rerun with --promote / FMI_FUZZ_PROMOTE=1)",
                        args.regressions.display()
                    ));
                }
                for o in &min {
                    say(format!(
                        "    {}",
                        serde_json::to_string(o).unwrap_or_default()
                    ));
                }
                exclude.extend(crate::ops::exclusion_classes(&min));
                say(format!("excluded from further generation: {exclude:?}"));
                failures.push((path.display().to_string(), mf));
                start = e + 1;
            }
        }
    }
    // 3. totals
    let dt = t0.elapsed().as_secs_f64();
    let t = total.totals();
    say(format!(
        "fmi-fuzz {id}: seed {}, {} calls (+{} oracle calls) in {} episodes, {} instances, {} log messages, {:.1} s (regressions {:.1} s, {} shrink replays)",
        args.seed, total.calls, total.oracle_calls, total.episodes, total.instances, total.log_messages, dt, t_reg, shrink_runs
    ));
    say(format!(
        "statuses: {}",
        STATUS_NAMES
            .iter()
            .zip(t)
            .map(|(n, c)| format!("{n} {c}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    for (k, v) in &total.hist {
        let parts: Vec<String> = STATUS_NAMES
            .iter()
            .zip(v)
            .filter(|(_, c)| **c > 0)
            .map(|(n, c)| format!("{n} {c}"))
            .collect();
        say(format!("    {k:<34} {}", parts.join(", ")));
    }
    let crashes = failures.iter().filter(|(_, f)| f.kind == "crash").count();
    let hangs = failures.iter().filter(|(_, f)| f.kind == "hang").count();
    say(format!(
        "regressions replayed: {replayed} (still failing: {still_failing}); new failures: {new_failures}; crashes: {crashes}, hangs: {hangs}, oracle violations: {}",
        failures.len() - crashes - hangs
    ));
    for (p, f) in &failures {
        say(format!(
            "    {}: {} in {}: {}",
            p,
            f.kind,
            f.func,
            f.msg.lines().next().unwrap_or("")
        ));
    }
    if !known_open.is_empty() {
        say(format!(
            "known bugs still open ({}, not counted as failures):",
            known_open.len()
        ));
        for k in &known_open {
            say(format!("    {k}"));
        }
    }
    say(format!(
        "SUMMARY {}",
        serde_json::json!({
            "fmu": id, "seed": args.seed, "calls": total.calls, "oracle_calls": total.oracle_calls,
            "episodes": total.episodes, "instances": total.instances, "statuses": t,
            "regressions_replayed": replayed, "regressions_failing": still_failing,
            "new_failures": new_failures, "crashes": crashes, "hangs": hangs, "histogram": total.hist, "known_bugs_open": known_open,
            "failures": failures.iter().map(|(p, f)| serde_json::json!({"file": p, "kind": f.kind, "func": f.func, "msg": f.msg})).collect::<Vec<_>>(),
            "seconds": dt,
        })
    ));
    Ok(if failures.is_empty() { 0 } else { 1 })
}
