//! SICK CoLa (Command Language), the two encodings the LMS1xx / TiM / LMS5xx
//! speak on TCP port 2111, kept apart from any transport so they are tested
//! on recorded bytes.
//!
//! - **CoLa-A**: STX (0x02), printable ASCII, ETX (0x03). Tokens are
//!   separated by one space; numbers are uppercase hex without prefix (signed
//!   values two's complement in their field width, floats as the 8 hex digits
//!   of their IEEE-754 bits); a token starting with `+` or `-` is decimal.
//! - **CoLa-B**: `02 02 02 02`, payload length (u32 big-endian), payload, one
//!   byte XOR of the payload. The payload starts with the ASCII command and
//!   name (`sRA DeviceIdent`), then a space and big-endian binary fields.
//!
//! `framing`: telegrams in and out of a byte stream (resynchronising).
//! `fields`: the field reader and writer for both encodings. `message`: the
//! commands (`sRN`, `sWN`, `sMN`, `sEN`) and replies (`sRA`, `sWA`, `sAN`,
//! `sEA`, `sSN`, `sFA`). `lmd`, `lmd_frame`: the `LMDscandata` telegram and its
//! mapping to the core's [`crate::scan::ScanFrame`]. See SICKAG/sick_scan_xd
//! (`sick_lmd_scandata_parser.cpp`, `sick_generic_radar.cpp`, `SopasBase.cpp`)
//! and SICK's LMS1xx telegram listing.

pub mod fields;
pub mod framing;
pub mod lmd;
pub mod lmd_frame;
pub mod message;

#[cfg(test)]
mod fields_tests;
#[cfg(test)]
mod framing_tests;
#[cfg(test)]
mod lmd_tests;
#[cfg(test)]
mod message_tests;

pub use fields::{FieldReader, FieldWriter};
pub use framing::{frame, xor_checksum, Deframer, FramingError, FramingStats, MAX_PAYLOAD};
pub use lmd::{Channel, Encoder, LmdEvent, LmdPosition, LmdScan, LmdTime};
pub use lmd_frame::{device_rad_from_ros_bearing, ros_bearing_rad_from_device, LmdCounters};
pub use message::{
    parse_command, parse_reply, sfa_meaning, Command, DeviceIdent, Reply, ScanConfig, Sector,
};

/// Which CoLa encoding a connection speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColaProtocol {
    /// ASCII: STX, space-separated hex tokens, ETX.
    A,
    /// Binary: magic, length, big-endian fields, XOR checksum.
    B,
}

/// What is wrong with a telegram's contents (one line: what and where).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ColaError {
    /// The payload ended before a field.
    #[error("{context}: short telegram: {left} bytes left, {field} needs {needed}")]
    Short {
        context: String,
        field: String,
        left: usize,
        needed: usize,
    },
    /// Bytes remain after the last field the telegram should have.
    #[error("{context}: trailing bytes: {count} after the last field")]
    Trailing { context: String, count: usize },
    /// A field is there but its value is not acceptable.
    #[error("{context}: field {field}: {problem}")]
    Field {
        context: String,
        field: String,
        problem: String,
    },
    /// The payload does not start with a command and a name.
    #[error("not a CoLa telegram: {0}")]
    Header(String),
    /// A telegram that parses but cannot be used (e.g. a scan without DIST1).
    #[error("{context}: {problem}")]
    Invalid { context: String, problem: String },
}
