//! FMU state: get/set, serialize/deserialize, bit-for-bit replay, corrupted bytes.

use std::ptr::null_mut;

use fmi2::cabi::*;
use fmi2::ffi::*;

use crate::harness::*;
use crate::toy::*;

fn get_state(f: &Fmu) -> fmi2FMUstate {
    let mut s: fmi2FMUstate = null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, fmi2OK);
    assert!(!s.is_null());
    s
}

fn serialize(f: &Fmu, s: fmi2FMUstate) -> Vec<u8> {
    let mut n = 0usize;
    unsafe {
        assert_eq!(fmi2SerializedFMUstateSize(f.c, s, &mut n), fmi2OK);
        let mut buf = vec![0u8; n];
        assert_eq!(
            fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr() as *mut fmi2Byte, n),
            fmi2OK
        );
        buf
    }
}

fn deserialize(f: &Fmu, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
    let mut s: fmi2FMUstate = null_mut();
    let st = unsafe {
        fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut s)
    };
    (st, s)
}

fn free(f: &Fmu, mut s: fmi2FMUstate) {
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, fmi2OK);
    assert!(s.is_null());
}

#[test]
fn get_set_replays_bit_for_bit() {
    let f = Fmu::initialized("replay", 0.0);
    f.run(0.0, 50);
    let t_mid = f.time();
    let s = get_state(&f);
    let a = f.run(t_mid, 80);
    let t_end = f.time();
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, fmi2OK);
    assert_eq!(f.time(), t_mid); // the layer's time is part of the state
    let b = f.run(t_mid, 80);
    assert_eq!(a, b);
    assert_eq!(f.time().to_bits(), t_end.to_bits());
    // reuse: GetFMUstate into an existing state overwrites it (same pointer)
    let mut s2 = s;
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s2) }, fmi2OK);
    assert_eq!(s2, s);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s2) }, fmi2OK);
    assert_eq!(f.time(), t_end);
    free(&f, s);
    // freeing a NULL state is fine; NULL state pointers are refused
    let mut nul: fmi2FMUstate = null_mut();
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut nul) }, fmi2OK);
    f.expect_error(unsafe { fmi2FreeFMUstate(f.c, null_mut()) }, &["NULL"]);
    f.expect_error(unsafe { fmi2GetFMUstate(f.c, null_mut()) }, &["NULL"]);
    f.expect_error(unsafe { fmi2SetFMUstate(f.c, null_mut()) }, &["NULL"]);
}

#[test]
fn serialize_round_trip_into_another_instance_is_bit_for_bit() {
    let f = Fmu::initialized("ser-a", 0.0);
    assert_eq!(f.set_real(&[K], &[-3.25]), fmi2OK);
    f.run(0.0, 33);
    let t_mid = f.time();
    let s = get_state(&f);
    let bytes = serialize(&f, s);
    assert_eq!(&bytes[..8], b"RSFMI2ST");
    let a = f.run(t_mid, 60);

    let g = Fmu::new("ser-b"); // a different instance, still instantiated
    let (st, s2) = deserialize(&g, &bytes);
    assert_eq!(st, fmi2OK, "{:?}", g.msgs());
    assert_eq!(unsafe { fmi2SetFMUstate(g.c, s2) }, fmi2OK);
    assert_eq!(g.real(K), -3.25);
    assert_eq!(g.time(), t_mid);
    assert_eq!(g.run(t_mid, 60), a); // stepComplete restored with the state
                                     // a re-serialized deserialized state gives the same bytes
    assert_eq!(serialize(&g, s2), bytes);
    free(&g, s2);
    free(&f, s);
}

#[test]
fn small_buffer_is_refused() {
    let f = Fmu::initialized("buf", 0.0);
    let s = get_state(&f);
    let n = serialize(&f, s).len();
    let mut buf = vec![0u8; n - 1];
    f.expect_error(
        unsafe { fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr() as *mut fmi2Byte, n - 1) },
        &["too small", &format!("{n}")],
    );
    free(&f, s);
}

#[test]
fn corrupted_truncated_and_foreign_bytes_are_rejected_and_change_nothing() {
    let f = Fmu::initialized("corrupt", 0.0);
    f.run(0.0, 10);
    let t_saved = f.time();
    let s = get_state(&f);
    let good = serialize(&f, s);
    f.run(f.time(), 5);
    let (y, t) = (f.real(Y), f.time());
    // every single flipped bit, anywhere, is detected
    for i in 0..good.len() {
        for bit in [0u8, 3, 7] {
            let mut b = good.clone();
            b[i] ^= 1 << bit;
            let (st, p) = deserialize(&f, &b);
            assert_eq!(st, fmi2Error, "byte {i} bit {bit} accepted");
            assert!(p.is_null());
        }
    }
    f.clear();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("too short", good[..10].to_vec()),
        ("truncated", good[..good.len() - 1].to_vec()),
        ("extended", [good.clone(), vec![0]].concat()),
        (
            "bad magic",
            [b"XXXXXXXX".to_vec(), good[8..].to_vec()].concat(),
        ),
        ("too short", vec![]),
        // one byte short of the smallest frame (28-byte header, 4-byte CRC), and shorter than
        // the header itself: refused as too short, never read past the end
        ("too short", good[..31].to_vec()),
        ("too short", good[..24].to_vec()),
    ];
    for (what, b) in cases {
        let (st, p) = deserialize(&f, &b);
        f.expect_error(st, &[what]);
        assert!(p.is_null());
    }
    // a foreign FMU: another GUID hash with a valid CRC
    let mut foreign = good.clone();
    foreign[12] ^= 0xff;
    let body = foreign.len() - 4;
    let crc = crc32fast::hash(&foreign[..body]);
    foreign[body..].copy_from_slice(&crc.to_le_bytes());
    let (st, _) = deserialize(&f, &foreign);
    f.expect_error(st, &["another FMU"]);
    // another format version with a valid CRC
    let mut version = good.clone();
    version[8] = 2;
    let crc = crc32fast::hash(&version[..body]);
    version[body..].copy_from_slice(&crc.to_le_bytes());
    let (st, _) = deserialize(&f, &version);
    f.expect_error(st, &["version 2"]);
    // a valid frame around a payload that does not decode
    let mut garbage = good[..28].to_vec();
    garbage[20..28].copy_from_slice(&3u64.to_le_bytes());
    garbage.extend_from_slice(&[0xff, 0xff, 0xff]);
    let crc = crc32fast::hash(&garbage);
    garbage.extend_from_slice(&crc.to_le_bytes());
    let (st, _) = deserialize(&f, &garbage);
    f.expect_error(st, &["does not decode"]);
    // a valid frame whose state holds a non-finite time (the payload starts with the machine
    // state, one postcard byte, then the time as 8 little-endian bytes)
    let mut bad_time = good.clone();
    let at = 28 + 1;
    assert_eq!(
        f64::from_le_bytes(bad_time[at..at + 8].try_into().unwrap()),
        t_saved,
        "the payload layout changed: the time is not where this test looks for it"
    );
    bad_time[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let crc = crc32fast::hash(&bad_time[..body]);
    bad_time[body..].copy_from_slice(&crc.to_le_bytes());
    let (st, p) = deserialize(&f, &bad_time);
    f.expect_error(st, &["invalid time"]);
    assert!(p.is_null());
    // the smallest frame (32 bytes: an empty payload, a valid CRC) is long enough: it is its
    // payload that does not decode
    let mut empty = good[..28].to_vec();
    empty[20..28].copy_from_slice(&0u64.to_le_bytes());
    let crc = crc32fast::hash(&empty);
    empty.extend_from_slice(&crc.to_le_bytes());
    assert_eq!(empty.len(), 32);
    let (st, _) = deserialize(&f, &empty);
    f.expect_error(st, &["does not decode"]);
    // NULL bytes
    let mut p: fmi2FMUstate = null_mut();
    f.expect_error(
        unsafe { fmi2DeSerializeFMUstate(f.c, std::ptr::null(), 10, &mut p) },
        &["NULL"],
    );
    // the instance is untouched and still works
    assert_eq!((f.real(Y), f.time()), (y, t));
    assert_eq!(f.step(t, 0.1), fmi2OK);
    // and the good bytes still restore
    let (st, p) = deserialize(&f, &good);
    assert_eq!(st, fmi2OK);
    free(&f, p);
    free(&f, s);
}

#[test]
fn state_from_instantiated_restores_instantiated() {
    let f = Fmu::new("early");
    let s = get_state(&f);
    f.init(0.0);
    f.run(0.0, 5);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, fmi2OK);
    f.expect_error(f.step(0.0, 0.1), &["Instantiated"]);
    free(&f, s);
}
