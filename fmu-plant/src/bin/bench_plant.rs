//! Real-time factor of the plant: a 15 s S1 run (220 km/h wind step at 2 s, uncontrolled,
//! sensor noise on) at the default 1 ms internal step and a 0.01 s communication step,
//! median over several runs. Run with `cargo run --release -p fmu-plant --bin bench_plant`.

use fmu_plant::params::Params;
use fmu_plant::TruckPlant;
use std::time::Instant;

fn main() {
    let runs = 9;
    let t_end: f64 = 15.0;
    let h: f64 = 0.01;
    let mut p = Params::DEFAULT;
    p.wind_profile = 1;
    let mut times = Vec::with_capacity(runs);
    let mut peak: f64 = 0.0;
    for _ in 0..runs {
        let mut plant = TruckPlant::with_params(p);
        let start = Instant::now();
        if let Err(e) = plant.initialize(0.0) {
            eprintln!("initialisation failed: {e}");
            std::process::exit(1);
        }
        for _ in 0..(t_end / h).round() as usize {
            if let Err(e) = plant.step(h) {
                eprintln!("step failed: {e}");
                std::process::exit(1);
            }
            peak = peak.max(plant.y.ltr.abs());
        }
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[runs / 2];
    println!(
        "S1 15 s, internal step {} s, communication step {h} s: median wall time {:.4} s over {runs} runs \
         (min {:.4}, max {:.4}); real-time factor {:.0}x; peak |LTR| {:.3}",
        p.internal_step,
        median,
        times[0],
        times[runs - 1],
        t_end / median,
        peak
    );
}
