//! Telegrams in and out of a byte stream. CoLa-A: STX, printable ASCII,
//! ETX. CoLa-B: `02 02 02 02`, u32 big-endian payload length, payload, XOR
//! of the payload bytes. The [`Deframer`] takes bytes as they arrive (a read
//! may hold part of a telegram or several), skips garbage to the next start,
//! and resynchronises after a bad telegram one byte after its start, so a
//! telegram cut short costs only itself.

use super::ColaProtocol;

/// CoLa-A start of text.
pub const STX: u8 = 0x02;
/// CoLa-A end of text.
pub const ETX: u8 = 0x03;
/// CoLa-B start of a telegram.
pub const MAGIC: [u8; 4] = [0x02; 4];
/// The largest payload accepted (bytes): above it a telegram is `oversize`.
pub const MAX_PAYLOAD: usize = 1 << 20;

/// The XOR of all bytes (CoLa-B's checksum over the payload).
pub fn xor_checksum(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0, |x, &b| x ^ b)
}

/// One telegram carrying `payload`: `STX payload ETX` (CoLa-A) or
/// `magic, length, payload, XOR` (CoLa-B).
pub fn frame(protocol: ColaProtocol, payload: &[u8]) -> Vec<u8> {
    match protocol {
        ColaProtocol::A => {
            let mut out = Vec::with_capacity(payload.len() + 2);
            out.push(STX);
            out.extend_from_slice(payload);
            out.push(ETX);
            out
        }
        ColaProtocol::B => {
            let mut out = Vec::with_capacity(payload.len() + 9);
            out.extend_from_slice(&MAGIC);
            out.extend_from_slice(&(payload.len() as u32).to_be_bytes());
            out.extend_from_slice(payload);
            out.push(xor_checksum(payload));
            out
        }
    }
}

/// What the deframer has seen so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FramingStats {
    /// Good telegrams handed out.
    pub telegrams: u64,
    /// Bytes skipped while looking for a telegram start.
    pub garbage_bytes: u64,
    /// Bad telegrams: a wrong XOR (CoLa-B) or a non-printable byte (CoLa-A).
    pub bad_checksums: u64,
    /// Telegrams cut short: a new start inside them (CoLa-A: STX before
    /// ETX; CoLa-B: a wrong XOR with a magic inside the claimed payload).
    pub truncated: u64,
    /// Telegrams longer than [`MAX_PAYLOAD`].
    pub oversize: u64,
}

/// Why a telegram was dropped (each one is counted in [`FramingStats`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FramingError {
    #[error("telegram cut short after {bytes} bytes: a new start came before its end")]
    Truncated { bytes: usize },
    #[error("telegram checksum 0x{found:02x}, expected 0x{expected:02x} ({length} byte payload)")]
    BadChecksum {
        found: u8,
        expected: u8,
        length: usize,
    },
    #[error("telegram of {length} bytes is longer than the {cap} byte limit")]
    Oversize { length: usize, cap: usize },
    #[error("CoLa-A telegram has byte 0x{byte:02x} at {offset}: not printable ASCII")]
    NonPrintable { byte: u8, offset: usize },
}

/// A streaming, resynchronising telegram splitter. Memory is bounded: once
/// [`Deframer::next_telegram`] has returned `None`, at most one partial
/// telegram (≤ [`MAX_PAYLOAD`] + 9 bytes) stays buffered. CoLa-B: a
/// telegram cut short is only found out when the bytes its length claims
/// have arrived (its XOR is then checked), so the telegrams after it are
/// handed out once the stream has carried on that far.
#[derive(Debug, Clone)]
pub struct Deframer {
    protocol: ColaProtocol,
    buf: Vec<u8>,
    /// Start of the unconsumed bytes in `buf`.
    start: usize,
    /// CoLa-A: how far past `start` the current telegram was already scanned.
    scanned: usize,
    stats: FramingStats,
}

impl Deframer {
    /// A deframer for `protocol`, empty.
    pub fn new(protocol: ColaProtocol) -> Self {
        Deframer {
            protocol,
            buf: Vec::new(),
            start: 0,
            scanned: 0,
            stats: FramingStats::default(),
        }
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 && self.start * 2 >= self.buf.len() {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// The counters so far.
    pub fn stats(&self) -> FramingStats {
        self.stats
    }

    /// Bytes held, not yet handed out or skipped.
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.start
    }

    fn pending(&self) -> &[u8] {
        self.buf.get(self.start..).unwrap_or_default()
    }

    fn advance(&mut self, n: usize) {
        self.start = (self.start + n).min(self.buf.len());
        self.scanned = 0;
        if self.start == self.buf.len() {
            self.buf.clear();
            self.start = 0;
        }
    }

    fn skip_garbage(&mut self, n: usize) {
        self.stats.garbage_bytes += n as u64;
        self.advance(n);
    }

    /// The next complete telegram's payload, or a framing error (counted);
    /// `None` when more bytes are needed.
    pub fn next_telegram(&mut self) -> Option<Result<Vec<u8>, FramingError>> {
        match self.protocol {
            ColaProtocol::A => self.next_a(),
            ColaProtocol::B => self.next_b(),
        }
    }

    fn next_a(&mut self) -> Option<Result<Vec<u8>, FramingError>> {
        match self.pending().iter().position(|&b| b == STX) {
            None => {
                let n = self.buffered();
                self.skip_garbage(n);
                return None;
            }
            Some(0) => {}
            Some(k) => self.skip_garbage(k),
        }
        let from = self.scanned.max(1);
        let pending = self.pending();
        let found = pending
            .iter()
            .enumerate()
            .skip(from)
            .find(|&(_, &b)| !(0x20..=0x7E).contains(&b))
            .map(|(i, &b)| (i, b));
        match found {
            Some((i, ETX)) if i - 1 > MAX_PAYLOAD => {
                self.stats.oversize += 1;
                self.advance(1);
                Some(Err(FramingError::Oversize {
                    length: i - 1,
                    cap: MAX_PAYLOAD,
                }))
            }
            Some((i, ETX)) => {
                let payload = pending.get(1..i).unwrap_or_default().to_vec();
                self.stats.telegrams += 1;
                self.advance(i + 1);
                Some(Ok(payload))
            }
            Some((i, STX)) => {
                self.stats.truncated += 1;
                self.advance(i);
                Some(Err(FramingError::Truncated { bytes: i }))
            }
            Some((i, byte)) => {
                self.stats.bad_checksums += 1;
                self.advance(1);
                Some(Err(FramingError::NonPrintable { byte, offset: i }))
            }
            None if pending.len() > MAX_PAYLOAD + 1 => {
                let length = pending.len() - 1;
                self.stats.oversize += 1;
                self.advance(1);
                Some(Err(FramingError::Oversize {
                    length,
                    cap: MAX_PAYLOAD,
                }))
            }
            None => {
                let len = pending.len();
                self.scanned = len;
                None
            }
        }
    }

    fn next_b(&mut self) -> Option<Result<Vec<u8>, FramingError>> {
        let pending = self.pending();
        match pending.windows(4).position(|w| w == MAGIC) {
            Some(0) => {}
            Some(k) => self.skip_garbage(k),
            None => {
                // Keep a tail of 0x02 that may start a magic.
                let tail = pending
                    .iter()
                    .rev()
                    .take(3)
                    .take_while(|&&b| b == 0x02)
                    .count();
                let n = pending.len() - tail;
                self.skip_garbage(n);
                return None;
            }
        }
        let pending = self.pending();
        let header: [u8; 4] = pending.get(4..8)?.try_into().ok()?;
        let length = u32::from_be_bytes(header) as usize;
        if length > MAX_PAYLOAD {
            self.stats.oversize += 1;
            self.advance(1);
            return Some(Err(FramingError::Oversize {
                length,
                cap: MAX_PAYLOAD,
            }));
        }
        let payload = pending.get(8..8 + length)?;
        let &found = pending.get(8 + length)?;
        let expected = xor_checksum(payload);
        if found != expected {
            let cut = payload.windows(4).any(|w| w == MAGIC);
            if cut {
                self.stats.truncated += 1;
            } else {
                self.stats.bad_checksums += 1;
            }
            self.advance(1);
            return Some(Err(if cut {
                FramingError::Truncated {
                    bytes: 8 + length + 1,
                }
            } else {
                FramingError::BadChecksum {
                    found,
                    expected,
                    length,
                }
            }));
        }
        let payload = payload.to_vec();
        self.stats.telegrams += 1;
        self.advance(8 + length + 1);
        Some(Ok(payload))
    }
}
