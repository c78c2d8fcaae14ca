//! Shared helpers for the physics tests.
#![allow(dead_code)]

pub mod linear;

use fmu_plant::params::Params;
use fmu_plant::TruckPlant;

/// Parameters with the sensor noise off (exact measurements).
pub fn quiet() -> Params {
    let mut p = Params::DEFAULT;
    p.noise_power_roll_rate = 0.0;
    p.noise_power_roll_angle = 0.0;
    p.noise_mean_roll_rate = 0.0;
    p.noise_mean_roll_angle = 0.0;
    p
}

/// Run a plant for `t_end` seconds at communication step `h`; `each` is called after every
/// step (and once at t = 0).
pub fn run(p: Params, t_end: f64, h: f64, mut each: impl FnMut(&mut TruckPlant)) -> TruckPlant {
    let mut plant = TruckPlant::with_params(p);
    plant.initialize(0.0).unwrap();
    each(&mut plant);
    let n = (t_end / h).round() as usize;
    for _ in 0..n {
        plant.step(h).unwrap();
        each(&mut plant);
    }
    plant
}

/// Peak |LTR| and time with a wheel lifted over a run.
pub fn peak_ltr(p: Params, t_end: f64) -> (f64, f64, TruckPlant) {
    let mut peak: f64 = 0.0;
    let mut lift = 0.0;
    let h = 0.01;
    let plant = run(p, t_end, h, |pl| {
        peak = peak.max(pl.y.ltr.abs());
        if pl.y.wheel_lift {
            lift += h;
        }
    });
    (peak, lift, plant)
}
