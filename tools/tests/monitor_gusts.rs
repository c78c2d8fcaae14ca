//! No false alarm of the safety monitor in the strongest crosswind the controller is specified
//! for: a step gust at the 300 km/h top of the critical-crosswind study's bracket, at 60 and
//! 90 km/h, with the paper's sensor noise. The gust is a real event: the specific force steps by
//! about 9 m/s^2 in one sample and the truck slides sideways (yaw rate above a / v_x). Before the
//! allowances were derived from that gust, the monitor read it as a lateral-acceleration jump or
//! range fault, or (through a friction bound on the yaw rate) as a yaw-rate fault, and switched the
//! controller off when it was needed most: the critical crosswind of the LQC and MPC fell by up to
//! 50 km/h at 60-90 km/h.

use fmu_plant::TruckPlant;
use rollover_tools::cosim::{paper_sensor_noise, run, s1_disturbances, Setup, Value};

#[test]
fn a_300_kmh_gust_raises_no_sensor_fault() {
    for (name, c) in [("LQC", 1), ("MPC", 2)] {
        for vx_kmh in [60.0, 90.0] {
            let mut plant = s1_disturbances();
            plant.extend(paper_sensor_noise());
            plant.push(("vx0", Value::Real(vx_kmh / 3.6)));
            plant.push(("wind_v0", Value::Real(300.0 / 3.6)));
            let setup = Setup {
                plant,
                ctrl: vec![("controller", Value::Int(c))],
                h: 0.01,
                t_end: 6.0,
                y_ref: |_| 0.0,
            };
            let tr = run::<TruckPlant>(&setup).unwrap();
            let faults: Vec<&String> = tr
                .log
                .iter()
                .filter(|l| l.contains("sensor fault"))
                .collect();
            let peak = tr.plant("LTR").iter().fold(0.0f64, |a, b| a.max(b.abs()));
            eprintln!(
                "{name} at {vx_kmh} km/h, 300 km/h gust: peak |LTR| {peak:.3}, {} fault messages",
                faults.len()
            );
            assert!(faults.is_empty(), "{name} at {vx_kmh} km/h: {faults:?}");
            // the log is captured: the monitor's activation message is in it
            assert!(
                tr.log.iter().any(|l| l.contains("controller active")),
                "{name}: no monitor messages in the log: {:?}",
                tr.log
            );
        }
    }
}
