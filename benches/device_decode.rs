//! Live-lidar decoding throughput, no shared data needed: an LMS111-like
//! scan (541 beams, ±135°, 0.5°, mm) encoded with `LmdScan::from_frame`,
//! deframed and parsed in CoLa-A and CoLa-B; and a URG-04LX-like GD reply
//! (682 values, 3 characters each) made by the emulator's encoder, split and decoded with
//! `scip::parse_reply` + `scip::parse_scan`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

use dual_lidar_calib::device::cola::{
    frame, parse_reply, ColaProtocol, Deframer, LmdCounters, LmdScan, Reply,
};
use dual_lidar_calib::device::{scip, scip_cmd};
use dual_lidar_calib::scan::ScanFrame;

const TELEGRAMS: usize = 100;

/// A room-like LMS111 frame: ranges 0.5..6 m, every 37th beam no return.
fn lms_frame() -> ScanFrame {
    ScanFrame {
        stamp_s: None,
        angle_min_rad: (-135f64).to_radians(),
        angle_increment_rad: 0.5f64.to_radians(),
        range_min_m: 0.05,
        range_max_m: 20.0,
        time_increment_s: None,
        ranges_m: (0..541)
            .map(|i| {
                if i % 37 == 0 {
                    f64::NAN
                } else {
                    0.5 + 5.5 * ((i as f64) * 0.05).sin().abs()
                }
            })
            .collect(),
        intensities: None,
    }
}

/// `TELEGRAMS` framed scans with increasing counters, as one byte stream.
fn lms_stream(protocol: ColaProtocol) -> Vec<u8> {
    let frame_ = lms_frame();
    (0..TELEGRAMS)
        .flat_map(|k| {
            let counters = LmdCounters {
                serial_number: 18_090_362,
                telegram_counter: k as u16,
                scan_counter: k as u16,
                time_since_startup_us: 20_000 * k as u32,
                time_of_transmission_us: 20_000 * k as u32 + 3000,
                ..LmdCounters::default()
            };
            frame(
                protocol,
                &LmdScan::from_frame(&frame_, counters).encode(protocol),
            )
        })
        .collect()
}

fn bench_cola(c: &mut Criterion) {
    let mut group = c.benchmark_group("cola_lmdscandata");
    group.throughput(Throughput::Elements(TELEGRAMS as u64));
    for (name, protocol) in [("cola_a", ColaProtocol::A), ("cola_b", ColaProtocol::B)] {
        let stream = lms_stream(protocol);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut d = Deframer::new(protocol);
                let mut beams = 0;
                // Reads of 1460 bytes, one TCP segment each.
                for chunk in black_box(&stream).chunks(1460) {
                    d.push(chunk);
                    while let Some(Ok(payload)) = d.next_telegram() {
                        if let Ok(Reply::ScanData(scan)) = parse_reply(protocol, &payload) {
                            beams += scan.channels16.first().map_or(0, |ch| ch.values.len());
                        }
                    }
                }
                assert_eq!(beams, 541 * TELEGRAMS);
                beams
            })
        });
    }
    group.finish();
}

/// A `GD0044072501` reply of 682 values (3 characters each, 64 a line),
/// made by the emulator's encoder.
fn gd_reply() -> Vec<u8> {
    let values: Vec<u32> = (0..682u32)
        .map(|i| if i % 50 == 0 { 0 } else { 500 + (i * 7) % 4000 })
        .collect();
    scip_cmd::encode_scan("GD0044072501", "00", 123_456, &values, 3)
}

fn bench_scip(c: &mut Criterion) {
    let reply = gd_reply();
    let mut group = c.benchmark_group("scip_gd");
    group.throughput(Throughput::Elements(1));
    group.bench_function("parse_reply_and_scan", |b| {
        b.iter(|| {
            let r = scip::parse_reply(black_box(&reply)).unwrap();
            let scan = scip::parse_scan(&r).unwrap();
            assert_eq!(scan.values.len(), 682);
            scan.values.len()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_cola, bench_scip);
criterion_main!(benches);
