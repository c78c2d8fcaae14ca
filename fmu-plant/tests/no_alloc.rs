//! No heap allocation in the plant's step after initialization: the allocations of the stepping
//! thread (counted by fmi2's global allocator, `fmi2::allocator::count_allocations`) around
//! `fmi2::Model::do_step`, the call behind
//! `fmi2DoStep`, with the inputs set through `set_real` every step as an importer does, in
//! S1 (wind step), S2 (sine wind on the random bank), S3 (10 deg bank, driver pulse) and with
//! the external `road_bank` input changing every step (the rear-axle history grows to its
//! working length). Any allocation per step would show as a count proportional to the steps.

use fmi2::allocator::count_allocations;
use fmi2::{LogLevel, Logger, Model};
use fmu_plant::variables::value_reference;
use fmu_plant::TruckPlant;

struct Quiet;
impl Logger for Quiet {
    fn log(&mut self, _level: LogLevel, _msg: &str) {}
}

fn vr(name: &str) -> u32 {
    value_reference(name).unwrap_or_else(|| panic!("no variable {name}"))
}

/// Steps one scenario for `t_end` seconds at 0.01 s; returns the allocations counted in the
/// stepping loop (inputs set and outputs read every step, as an importer does).
fn allocations(reals: &[(&str, f64)], ints: &[(&str, i32)], bank_input: bool, t_end: f64) -> usize {
    let info = fmi2::InstanceInfo {
        instance_name: "plant".into(),
        resource_location: String::new(),
    };
    let mut m = TruckPlant::new(&info);
    for (n, v) in reals {
        m.set_real(vr(n), *v).unwrap();
    }
    for (n, v) in ints {
        m.set_integer(vr(n), *v).unwrap();
    }
    m.exit_initialization(0.0, &mut Quiet).unwrap();
    let (df, bank, ltr) = (vr("delta_f"), vr("road_bank"), vr("LTR"));
    let h = 0.01;
    let n = (t_end / h).round() as usize;
    let (peak, count) = count_allocations(|| {
        let mut peak: f64 = 0.0;
        for k in 0..n {
            let t = k as f64 * h;
            m.set_real(df, 0.01 * (0.7 * t).sin()).unwrap();
            if bank_input {
                m.set_real(bank, 0.03 * (1.3 * t).sin()).unwrap();
            }
            m.do_step(t, h, &mut Quiet).unwrap();
            peak = peak.max(m.get_real(ltr).unwrap_or(f64::NAN).abs());
        }
        peak
    });
    assert!(peak.is_finite() && peak > 0.0);
    count
}

/// A scenario: name, Real and Integer parameters, whether the external bank input moves.
type Case<'a> = (&'a str, Vec<(&'a str, f64)>, Vec<(&'a str, i32)>, bool);

#[test]
fn plant_steps_without_heap_allocation() {
    let deg = 1f64.to_radians();
    let cases: [Case; 4] = [
        (
            "S1",
            vec![("wind_t0", 2.0)],
            vec![("wind_profile", 1)],
            false,
        ),
        (
            "S2",
            vec![("wind_t0", 2.0), ("bank_t0", 2.0), ("bank_mean", 2.0 * deg)],
            vec![("wind_profile", 2), ("bank_profile", 2)],
            false,
        ),
        (
            "S3",
            vec![("bank_mean", 10.0 * deg), ("driver_t0", 2.0)],
            vec![("bank_profile", 1), ("driver_profile", 1)],
            false,
        ),
        ("bank input", vec![], vec![], true),
    ];
    for (name, reals, ints, bank_input) in cases {
        let n = allocations(&reals, &ints, bank_input, 15.0);
        println!("{name}: {n} allocations in 1500 steps");
        assert_eq!(n, 0, "{name}: {n} heap allocations while stepping");
    }
}
