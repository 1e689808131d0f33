//! Framing: round trips (whole and in random chunks), XOR, garbage,
//! truncation, bad checksums, oversize lengths, non-printable CoLa-A.

use super::framing::{frame, xor_checksum, Deframer, FramingError, FramingStats, MAX_PAYLOAD};
use super::ColaProtocol;
use proptest::prelude::*;

const BOTH: [ColaProtocol; 2] = [ColaProtocol::A, ColaProtocol::B];

/// Everything the deframer gives for `bytes` pushed in `chunk`-byte reads.
fn run(
    protocol: ColaProtocol,
    bytes: &[u8],
    chunk: usize,
) -> (Vec<Result<Vec<u8>, FramingError>>, FramingStats, usize) {
    let mut d = Deframer::new(protocol);
    let mut out = Vec::new();
    for piece in bytes.chunks(chunk.max(1)) {
        d.push(piece);
        while let Some(t) = d.next_telegram() {
            out.push(t);
        }
    }
    (out, d.stats(), d.buffered())
}

fn good(out: &[Result<Vec<u8>, FramingError>]) -> Vec<Vec<u8>> {
    out.iter().filter_map(|t| t.clone().ok()).collect()
}

#[test]
fn xor_is_the_xor_of_every_byte() {
    assert_eq!(xor_checksum(b""), 0);
    assert_eq!(xor_checksum(&[0x12, 0x34]), 0x26);
    // The real LMS111 login: `sMN SetAccessMode \x03\xf4rGD` has XOR 0xb3.
    let login = b"sMN SetAccessMode \x03\xf4\x72\x47\x44";
    assert_eq!(xor_checksum(login), 0xb3);
    let framed = frame(ColaProtocol::B, login);
    assert_eq!(framed.get(..8), Some(&[2, 2, 2, 2, 0, 0, 0, 0x17][..]));
    assert_eq!(framed.last(), Some(&0xb3));
}

#[test]
fn cola_a_frames_with_stx_and_etx() {
    assert_eq!(
        frame(ColaProtocol::A, b"sRN DeviceIdent"),
        b"\x02sRN DeviceIdent\x03"
    );
}

#[test]
fn garbage_between_telegrams_is_counted_and_the_telegrams_kept() {
    for p in BOTH {
        let mut bytes = b"noise\x03\x01".to_vec();
        bytes.extend(frame(p, b"sRN A"));
        bytes.extend(b"xyz");
        bytes.extend(frame(p, b"sRN B"));
        bytes.extend(b"tail");
        let (out, stats, buffered) = run(p, &bytes, 3);
        assert_eq!(
            good(&out),
            vec![b"sRN A".to_vec(), b"sRN B".to_vec()],
            "{p:?}"
        );
        assert_eq!(stats.telegrams, 2);
        assert_eq!(stats.garbage_bytes, 7 + 3 + 4, "{p:?}");
        assert_eq!(buffered, 0);
    }
}

#[test]
fn a_truncated_telegram_costs_only_itself() {
    for p in BOTH {
        let cut = frame(p, b"sSN LMDscandata 1 2 3 4 5 6 7 8 9");
        let mut bytes = cut.get(..cut.len() - 6).unwrap().to_vec();
        for k in 0..3 {
            bytes.extend(frame(p, format!("sRN good{k}").as_bytes()));
        }
        for chunk in [1, 5, bytes.len()] {
            let (out, stats, _) = run(p, &bytes, chunk);
            let names: Vec<Vec<u8>> = good(&out);
            assert_eq!(names.len(), 3, "{p:?} chunk {chunk}: {out:?}");
            assert_eq!(names[0], b"sRN good0");
            assert_eq!(stats.truncated + stats.bad_checksums, 1, "{p:?}: {stats:?}");
            assert_eq!(out.iter().filter(|t| t.is_err()).count(), 1);
        }
    }
}

#[test]
fn a_wrong_checksum_is_counted_and_the_next_telegram_kept() {
    let mut bytes = frame(ColaProtocol::B, b"sRA X \x01\x02");
    if let Some(last) = bytes.last_mut() {
        *last ^= 0x55;
    }
    bytes.extend(frame(ColaProtocol::B, b"sRA Y"));
    let (out, stats, _) = run(ColaProtocol::B, &bytes, 4);
    assert!(matches!(out[0], Err(FramingError::BadChecksum { .. })));
    assert_eq!(good(&out), vec![b"sRA Y".to_vec()]);
    assert_eq!(stats.bad_checksums, 1);
    assert_eq!(stats.truncated, 0);
}

#[test]
fn an_oversize_length_is_skipped() {
    let mut bytes = vec![2, 2, 2, 2, 0x7f, 0xff, 0xff, 0xff, 9, 9];
    bytes.extend(frame(ColaProtocol::B, b"sRA Y"));
    let (out, stats, _) = run(ColaProtocol::B, &bytes, 100);
    assert!(matches!(out[0], Err(FramingError::Oversize { .. })));
    assert_eq!(good(&out), vec![b"sRA Y".to_vec()]);
    assert_eq!(stats.oversize, 1);
}

#[test]
fn a_cola_a_telegram_without_etx_is_oversize_and_memory_stays_bounded() {
    let mut d = Deframer::new(ColaProtocol::A);
    d.push(b"\x02");
    let block = vec![b'A'; 64 * 1024];
    let mut errors = 0;
    for _ in 0..20 {
        d.push(&block);
        while let Some(t) = d.next_telegram() {
            assert!(matches!(t, Err(FramingError::Oversize { .. })));
            errors += 1;
        }
        assert!(d.buffered() <= MAX_PAYLOAD + 2 + block.len());
    }
    assert_eq!(errors, 1);
    assert_eq!(d.stats().oversize, 1);
    d.push(&frame(ColaProtocol::A, b"sRN ok"));
    assert_eq!(d.next_telegram(), Some(Ok(b"sRN ok".to_vec())));
}

#[test]
fn non_printable_cola_a_is_a_bad_telegram() {
    let mut bytes = b"\x02sRA X \x01\x03".to_vec();
    bytes.extend(frame(ColaProtocol::A, b"sRA Y"));
    let (out, stats, _) = run(ColaProtocol::A, &bytes, 2);
    assert!(matches!(
        out[0],
        Err(FramingError::NonPrintable { byte: 1, offset: 7 })
    ));
    assert_eq!(good(&out), vec![b"sRA Y".to_vec()]);
    assert_eq!(stats.bad_checksums, 1);
}

#[test]
fn a_partial_magic_at_the_end_of_a_read_is_kept() {
    let t = frame(ColaProtocol::B, b"sRA Z");
    let mut d = Deframer::new(ColaProtocol::B);
    d.push(b"junk\x02\x02");
    assert_eq!(d.next_telegram(), None);
    assert_eq!(d.buffered(), 2);
    d.push(&t[2..]);
    assert_eq!(d.next_telegram(), Some(Ok(b"sRA Z".to_vec())));
    assert_eq!(d.stats().garbage_bytes, 4);
}

fn printable_payload() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(0x20u8..=0x7e, 1..300)
}

proptest! {
    #[test]
    fn frames_round_trip_in_any_chunks(
        payloads_a in proptest::collection::vec(printable_payload(), 1..6),
        payloads_b in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..300), 1..6),
        chunk in 1usize..64,
    ) {
        for (p, payloads) in [(ColaProtocol::A, &payloads_a), (ColaProtocol::B, &payloads_b)] {
            let bytes: Vec<u8> = payloads.iter().flat_map(|x| frame(p, x)).collect();
            let (out, stats, buffered) = run(p, &bytes, chunk);
            prop_assert_eq!(&good(&out), payloads);
            prop_assert_eq!(stats.telegrams as usize, payloads.len());
            prop_assert_eq!(stats.garbage_bytes + stats.bad_checksums + stats.truncated, 0);
            prop_assert_eq!(buffered, 0);
        }
    }

    #[test]
    fn random_bytes_never_panic_and_stay_bounded(
        bytes in proptest::collection::vec(any::<u8>(), 0..2000),
        chunk in 1usize..100,
    ) {
        for p in BOTH {
            let (_, _, buffered) = run(p, &bytes, chunk);
            prop_assert!(buffered <= bytes.len());
        }
    }
}
