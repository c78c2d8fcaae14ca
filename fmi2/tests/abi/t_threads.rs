//! Many instances in one process, from several threads at once.

use std::sync::Barrier;

use crate::harness::*;
use crate::toy::*;

fn scenario(i: usize) -> Vec<(u64, i32)> {
    let f = Fmu::initialized(&format!("thread-{i}"), 0.0);
    assert_eq!(f.set_real(&[K], &[1.0 + i as f64 * 0.5]), fmi2::ffi::fmi2OK);
    f.run(0.0, 2000)
}

#[test]
fn eight_threads_match_a_serial_run() {
    let serial: Vec<_> = (0..8).map(scenario).collect();
    let barrier = Barrier::new(8);
    let parallel: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|i| {
                let barrier = &barrier;
                s.spawn(move || {
                    barrier.wait();
                    scenario(i)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(serial, parallel);
    assert_ne!(serial[0], serial[1]); // the instances really differ
}

#[test]
fn two_instances_are_independent() {
    let a = Fmu::initialized("a", 0.0);
    let b = Fmu::initialized("b", 0.0);
    assert_eq!(a.set_real(&[U], &[3.0]), fmi2::ffi::fmi2OK);
    a.run(0.0, 3);
    assert_eq!(b.real(U), 0.0);
    assert_eq!(b.integer(STEPS), 0);
    let _ = Y;
}
