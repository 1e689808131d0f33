//! CoLa commands (client → device: `sRN` read, `sWN` write, `sMN` method,
//! `sEN` event on/off) and replies (device → client: `sRA`, `sWA`, `sAN`,
//! `sEA`, `sSN` event data, `sFA` error), both directions encoded and
//! parsed so that a driver and an emulator share them. A payload is `kind
//! name`, then (if there are fields) a space and the fields; `sFA` has no
//! name, only its error code (CoLa-A `sFA 2`, CoLa-B `sFA ` + u16).

use super::fields::{FieldReader, FieldWriter};
use super::lmd::LmdScan;
use super::{ColaError, ColaProtocol};

/// The password of the "authorised client" level (3) on LMS1xx / TiM.
pub const AUTHORISED_CLIENT_PASSWORD: u32 = 0xF472_4744;

/// A request to the device.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    /// `sMN SetAccessMode level password` (log in).
    SetAccessMode { level: u8, password: u32 },
    /// `sRN name` (read a variable).
    ReadVariable(String),
    /// `sWN name body` (write a variable; `body` encoded as the protocol is).
    WriteVariable { name: String, body: Vec<u8> },
    /// `sEN name 1|0` (start / stop an event stream).
    EnableEvent { name: String, on: bool },
    /// `sMN name` (a method without arguments: `LMCstartmeas`, `Run`).
    Method(String),
    /// Anything else (a method with arguments, an unknown kind), kept raw.
    Other {
        kind: String,
        name: String,
        body: Vec<u8>,
    },
}

impl Command {
    /// Log in as authorised client: `sMN SetAccessMode 03 F4724744`.
    pub fn login() -> Command {
        Command::SetAccessMode {
            level: 3,
            password: AUTHORISED_CLIENT_PASSWORD,
        }
    }

    /// `sEN LMDscandata 1`: stream every scan.
    pub fn start_stream() -> Command {
        Command::EnableEvent {
            name: "LMDscandata".into(),
            on: true,
        }
    }

    /// `sEN LMDscandata 0`: stop the stream.
    pub fn stop_stream() -> Command {
        Command::EnableEvent {
            name: "LMDscandata".into(),
            on: false,
        }
    }

    /// `sRN LMDscandata`: poll one scan.
    pub fn poll_scan() -> Command {
        Command::ReadVariable("LMDscandata".into())
    }

    /// `sRN DeviceIdent`: type name and version.
    pub fn device_ident() -> Command {
        Command::ReadVariable("DeviceIdent".into())
    }

    /// `sRN SerialNumber`.
    pub fn serial_number() -> Command {
        Command::ReadVariable("SerialNumber".into())
    }

    /// `sRN FirmwareVersion`.
    pub fn firmware_version() -> Command {
        Command::ReadVariable("FirmwareVersion".into())
    }

    /// `sRN LMPscancfg`: scan frequency and sectors.
    pub fn scan_config() -> Command {
        Command::ReadVariable("LMPscancfg".into())
    }

    /// `sRN SCdevicestate`: 0 busy, 1 ready, 2 error.
    pub fn device_state() -> Command {
        Command::ReadVariable("SCdevicestate".into())
    }

    /// `sMN LMCstartmeas`: start measuring (laser and motor on).
    pub fn start_measurement() -> Command {
        Command::Method("LMCstartmeas".into())
    }

    /// `sMN Run`: leave the authorised level, apply the settings.
    pub fn run() -> Command {
        Command::Method("Run".into())
    }

    /// The payload (not framed).
    pub fn encode(&self, protocol: ColaProtocol) -> Vec<u8> {
        match self {
            Command::SetAccessMode { level, password } => {
                let mut w = FieldWriter::new(protocol, "sMN", "SetAccessMode");
                w.token_or(&format!("{level:02X}"), &[*level])
                    .token_or(&format!("{password:08X}"), &password.to_be_bytes());
                w.finish()
            }
            Command::ReadVariable(name) => FieldWriter::new(protocol, "sRN", name).finish(),
            Command::WriteVariable { name, body } => {
                let mut w = FieldWriter::new(protocol, "sWN", name);
                w.raw(body);
                w.finish()
            }
            Command::EnableEvent { name, on } => {
                let mut w = FieldWriter::new(protocol, "sEN", name);
                w.u8(u8::from(*on));
                w.finish()
            }
            Command::Method(name) => FieldWriter::new(protocol, "sMN", name).finish(),
            Command::Other { kind, name, body } => {
                let mut w = FieldWriter::new(protocol, kind, name);
                w.raw(body);
                w.finish()
            }
        }
    }
}

/// `sRA DeviceIdent`: the device type and its version.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceIdent {
    pub name: String,
    pub version: String,
}

/// One sector of `LMPscancfg` (device angle convention, see
/// [`super::ros_bearing_rad_from_device`]: 0 right, 90° ahead).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sector {
    pub resolution_rad: f64,
    pub start_rad_device: f64,
    pub stop_rad_device: f64,
}

/// `sRA LMPscancfg`: scan frequency, active sector count, the sectors sent
/// (devices send 4, the inactive ones zero).
#[derive(Debug, Clone, PartialEq)]
pub struct ScanConfig {
    pub frequency_hz: f64,
    pub active_sectors: u16,
    pub sectors: Vec<Sector>,
}

/// A message from the device.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    DeviceIdent(DeviceIdent),
    SerialNumber(String),
    FirmwareVersion(String),
    ScanConfig(ScanConfig),
    /// `sAN SetAccessMode 1|0`.
    AccessMode {
        granted: bool,
    },
    /// `sEA name 1|0`.
    EventAck {
        name: String,
        on: bool,
    },
    /// `sAN name body` (any other method; body raw as encoded).
    MethodAck {
        name: String,
        body: Vec<u8>,
    },
    /// `sSN LMDscandata` (stream) or `sRA LMDscandata` (poll).
    ScanData(Box<LmdScan>),
    /// `sFA code` (see [`sfa_meaning`]).
    DeviceError {
        code: u16,
    },
    /// Anything else (`sWA`, other variables), its body raw as encoded.
    Other {
        kind: String,
        name: String,
        body: Vec<u8>,
    },
}

/// Splits a payload into kind, name and body (the bytes after the space
/// that follows the name). `sFA` has an empty name.
pub fn split_header(payload: &[u8]) -> Result<(String, String, &[u8]), ColaError> {
    let bad = |why: &str| {
        let shown: String =
            String::from_utf8_lossy(payload.get(..payload.len().min(24)).unwrap_or_default())
                .chars()
                .map(|c| {
                    if c.is_ascii_graphic() || c == ' ' {
                        c
                    } else {
                        '.'
                    }
                })
                .collect();
        ColaError::Header(format!("{why}: {shown:?}"))
    };
    let kind = payload
        .get(..3)
        .ok_or_else(|| bad("shorter than a command"))?;
    if !kind.iter().all(u8::is_ascii_alphabetic) {
        return Err(bad("command is not three letters"));
    }
    let kind = String::from_utf8_lossy(kind).into_owned();
    let rest = payload.get(3..).unwrap_or_default();
    let rest = match rest.split_first() {
        None => return Ok((kind, String::new(), rest)),
        Some((b' ', rest)) => rest,
        Some(_) => return Err(bad("no space after the command")),
    };
    if kind == "sFA" {
        return Ok((kind, String::new(), rest));
    }
    let len = rest.iter().position(|&b| b == b' ').unwrap_or(rest.len());
    let name = rest.get(..len).unwrap_or_default();
    if name.is_empty() || !name.iter().all(u8::is_ascii_graphic) {
        return Err(bad("no name after the command"));
    }
    let body = rest.get(len + 1..).unwrap_or_default();
    Ok((kind, String::from_utf8_lossy(name).into_owned(), body))
}

fn bool_field(r: &mut FieldReader<'_>, field: &str) -> Result<bool, ColaError> {
    match r.u8(field)? {
        0 => Ok(false),
        1 => Ok(true),
        v => Err(r.error(field, format!("{v} is not 0 or 1"))),
    }
}

/// Parses one reply payload (unframed).
pub fn parse_reply(protocol: ColaProtocol, payload: &[u8]) -> Result<Reply, ColaError> {
    let (kind, name, body) = split_header(payload)?;
    let context = format!("{kind} {name}");
    let mut r = FieldReader::new(protocol, body, &context);
    let reply = match (kind.as_str(), name.as_str()) {
        ("sSN" | "sRA", "LMDscandata") => {
            return Ok(Reply::ScanData(Box::new(LmdScan::parse(protocol, body)?)))
        }
        ("sRA", "DeviceIdent") => Reply::DeviceIdent(DeviceIdent {
            name: r.len_str("name", true)?,
            version: r.len_str("version", true)?,
        }),
        ("sRA", "SerialNumber") => Reply::SerialNumber(r.len_str("serial number", true)?),
        ("sRA", "FirmwareVersion") => Reply::FirmwareVersion(r.len_str("version", true)?),
        ("sRA", "LMPscancfg") => {
            let frequency_hz = f64::from(r.u32("scan frequency")?) / 100.0;
            let active_sectors = r.u16("sector count")?;
            let mut sectors = Vec::new();
            while r.remaining() > 0 && sectors.len() < 64 {
                let res = r.u32("angular resolution")?;
                let start = r.i32("start angle")?;
                let stop = r.i32("stop angle")?;
                sectors.push(Sector {
                    resolution_rad: raw_to_rad(f64::from(res)),
                    start_rad_device: raw_to_rad(f64::from(start)),
                    stop_rad_device: raw_to_rad(f64::from(stop)),
                });
            }
            Reply::ScanConfig(ScanConfig {
                frequency_hz,
                active_sectors,
                sectors,
            })
        }
        ("sAN", "SetAccessMode") => Reply::AccessMode {
            granted: bool_field(&mut r, "granted")?,
        },
        ("sEA", _) => Reply::EventAck {
            on: bool_field(&mut r, "on")?,
            name,
        },
        ("sAN", _) => {
            let body = r.rest().to_vec();
            return Ok(Reply::MethodAck { name, body });
        }
        ("sFA", _) => {
            let code = match (protocol, body.len()) {
                (ColaProtocol::B, 1) => u16::from(r.u8("error code")?),
                _ => r.u16("error code")?,
            };
            Reply::DeviceError { code }
        }
        _ => {
            let body = body.to_vec();
            return Ok(Reply::Other { kind, name, body });
        }
    };
    r.finish()?;
    Ok(reply)
}

/// Parses one command payload (unframed), as a device or emulator sees it.
pub fn parse_command(protocol: ColaProtocol, payload: &[u8]) -> Result<Command, ColaError> {
    let (kind, name, body) = split_header(payload)?;
    let context = format!("{kind} {name}");
    let mut r = FieldReader::new(protocol, body, &context);
    let command = match kind.as_str() {
        "sMN" if name == "SetAccessMode" => Command::SetAccessMode {
            level: r.u8("level")?,
            password: r.u32("password")?,
        },
        "sMN" if body.is_empty() => Command::Method(name),
        "sRN" if body.is_empty() => Command::ReadVariable(name),
        "sWN" => {
            let body = body.to_vec();
            return Ok(Command::WriteVariable { name, body });
        }
        "sEN" => Command::EnableEvent {
            on: bool_field(&mut r, "on")?,
            name,
        },
        _ => {
            let body = body.to_vec();
            return Ok(Command::Other { kind, name, body });
        }
    };
    r.finish()?;
    Ok(command)
}

/// 1/10000 ° to rad.
fn raw_to_rad(raw: f64) -> f64 {
    (raw / 10_000.0).to_radians()
}

/// rad to 1/10000 ° (not rounded).
fn rad_to_raw(rad: f64) -> f64 {
    rad.to_degrees() * 10_000.0
}

/// Rounded into u32, saturating (NaN gives 0).
fn clamp_u32(v: f64) -> u32 {
    if v.is_finite() {
        v.round().clamp(0.0, f64::from(u32::MAX)) as u32
    } else {
        0
    }
}

/// Rounded into i32, saturating (NaN gives 0).
fn clamp_i32(v: f64) -> i32 {
    if v.is_finite() {
        v.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    } else {
        0
    }
}

impl Reply {
    /// The payload a device sends (not framed); [`parse_reply`] gives the
    /// reply back (`ScanData` is sent as `sSN`).
    pub fn encode(&self, protocol: ColaProtocol) -> Vec<u8> {
        let p = protocol;
        match self {
            Reply::DeviceIdent(id) => {
                let mut w = FieldWriter::new(p, "sRA", "DeviceIdent");
                w.len_str(&id.name, true).len_str(&id.version, true);
                w.finish()
            }
            Reply::SerialNumber(s) => {
                let mut w = FieldWriter::new(p, "sRA", "SerialNumber");
                w.len_str(s, true);
                w.finish()
            }
            Reply::FirmwareVersion(s) => {
                let mut w = FieldWriter::new(p, "sRA", "FirmwareVersion");
                w.len_str(s, true);
                w.finish()
            }
            Reply::ScanConfig(c) => {
                let mut w = FieldWriter::new(p, "sRA", "LMPscancfg");
                w.u32(clamp_u32(c.frequency_hz * 100.0))
                    .u16(c.active_sectors);
                for s in &c.sectors {
                    w.u32(clamp_u32(rad_to_raw(s.resolution_rad)))
                        .i32(clamp_i32(rad_to_raw(s.start_rad_device)))
                        .i32(clamp_i32(rad_to_raw(s.stop_rad_device)));
                }
                w.finish()
            }
            Reply::AccessMode { granted } => {
                let mut w = FieldWriter::new(p, "sAN", "SetAccessMode");
                w.u8(u8::from(*granted));
                w.finish()
            }
            Reply::EventAck { name, on } => {
                let mut w = FieldWriter::new(p, "sEA", name);
                w.u8(u8::from(*on));
                w.finish()
            }
            Reply::MethodAck { name, body } => {
                let mut w = FieldWriter::new(p, "sAN", name);
                w.raw(body);
                w.finish()
            }
            Reply::ScanData(scan) => scan.encode(p),
            Reply::DeviceError { code } => {
                let mut w = FieldWriter::new(p, "sFA", "");
                w.u16(*code);
                w.finish()
            }
            Reply::Other { kind, name, body } => {
                let mut w = FieldWriter::new(p, kind, name);
                w.raw(body);
                w.finish()
            }
        }
    }
}

/// A SICK `sFA` error code in words (after SopasBase.cpp in sick_scan_xd).
pub fn sfa_meaning(code: u16) -> &'static str {
    match code {
        0 => "no error",
        1 => "method access denied (log in first)",
        2 => "unknown method index",
        3 => "unknown variable index",
        4 => "local condition failed (e.g. value out of range)",
        5 => "invalid data",
        6 => "unknown error",
        7 => "buffer overflow",
        8 => "buffer underflow",
        9 => "unknown type",
        10 => "variable write access denied",
        11 => "unknown command for nameserver",
        12 => "unknown CoLa command",
        13 => "method server busy",
        14 => "flex array or string out of bounds",
        15 => "unknown event index",
        16 => "CoLa-A value overflow",
        17 => "CoLa-A invalid character",
        18 => "OSAI: no message",
        19 => "OSAI: no answer message",
        20 => "internal error",
        21 => "hub address corrupted",
        22 => "hub address decoding",
        23 => "hub address exceeded",
        24 => "hub address: blank expected",
        25 => "asynchronous methods are suppressed",
        32 => "complex arrays not supported",
        _ => "unknown SOPAS error code",
    }
}
