//! `LMDscandata`: one scan, streamed (`sSN LMDscandata`) or polled (`sRA
//! LMDscandata`). Field order and CoLa-B widths, checked against a real
//! LMS111 recording (every byte of its payloads consumed): version u16,
//! device number u16, serial u32, device status u8 u8, telegram counter
//! u16, scan counter u16, time since start-up u32 (µs), time of transmission
//! u32 (µs), inputs u8 u8, outputs u8 u8, reserved u16, scan frequency u32
//! (1/100 Hz), measurement frequency u32 (100 Hz), encoders (u16 count, then
//! u32 position, u16 speed each), 16-bit channels (u16 count, then each:
//! 5-byte name, f32 scale, f32 offset, i32 start angle 1/10000°, u16 step
//! 1/10000°, u16 count, u16 values), 8-bit channels (the same, u8 values),
//! then position, name, comment, time and event blocks each behind a u16
//! 0/1 flag (position: 6 × f32, u8 rotation type, u8 transmit-name flag;
//! name, comment: u8 length + bytes; time: u16 year, u8 month, day, hour,
//! minute, second, u32 µs; event: 4-byte type, u32 encoder position, u32
//! time µs, i32 angle). CoLa-A has the same fields as tokens.

use super::fields::{FieldReader, FieldWriter};
use super::{ColaError, ColaProtocol};

/// Context of every `LMDscandata` error.
const CONTEXT: &str = "LMDscandata";

/// One encoder's reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Encoder {
    /// Position (ticks).
    pub position: u32,
    /// Speed (ticks/mm, as the device reports it).
    pub speed: u16,
}

/// One output channel (`DIST1`, `DIST2`, `RSSI1`, `RSSI2`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Content name, 5 characters (`DIST1`, `RSSI1`, ...).
    pub name: String,
    /// Factor applied to every raw value.
    pub scale: f32,
    /// Added after the factor.
    pub offset: f32,
    /// Bearing of the first value (1/10000 °, device convention: see
    /// [`super::ros_bearing_rad_from_device`]).
    pub start_angle_raw: i32,
    /// Angular step between values (1/10000 °, counter-clockwise).
    pub step_raw: u16,
    /// Raw values (8-bit channels' values fit in u8; they are encoded
    /// saturated at 255).
    pub values: Vec<u16>,
}

impl Channel {
    /// Start angle (rad, device convention).
    pub fn start_angle_rad_device(&self) -> f64 {
        (f64::from(self.start_angle_raw) / 10_000.0).to_radians()
    }

    /// Step between values (rad).
    pub fn step_rad(&self) -> f64 {
        (f64::from(self.step_raw) / 10_000.0).to_radians()
    }

    /// Value `i` scaled: `raw · scale + offset` (mm for DIST channels);
    /// NaN when `i` is out of range.
    pub fn value(&self, i: usize) -> f64 {
        self.values.get(i).map_or(f64::NAN, |&v| {
            f64::from(v) * f64::from(self.scale) + f64::from(self.offset)
        })
    }
}

/// The position block (the device's mounting as configured in it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmdPosition {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub rot_x: f32,
    pub rot_y: f32,
    pub rot_z: f32,
    /// 0 none, 1 pitch, 2 roll, 3 free.
    pub rotation_type: u8,
    /// Whether the name block is sent (as the device states it).
    pub transmit_name: u8,
}

/// The device clock at the scan (time block).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LmdTime {
    pub year: u16,
    pub month: u8,
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    pub second: u8,
    pub microsecond: u32,
}

/// The event block (e.g. `FDIN`, a digital input edge).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LmdEvent {
    /// Event type, 4 characters.
    pub kind: String,
    pub encoder_position: u32,
    /// Time of the event (µs since start-up).
    pub time_us: u32,
    /// Angle of the event (1/10000 °, device convention).
    pub angle_raw: i32,
}

/// One `LMDscandata` telegram, every field kept.
#[derive(Debug, Clone, PartialEq)]
pub struct LmdScan {
    pub version: u16,
    pub device_number: u16,
    pub serial_number: u32,
    /// Device status, two bytes (0 0 ok; 0 1 error; as the listing states).
    pub device_status: [u8; 2],
    pub telegram_counter: u16,
    pub scan_counter: u16,
    pub time_since_startup_us: u32,
    pub time_of_transmission_us: u32,
    pub inputs: [u8; 2],
    pub outputs: [u8; 2],
    /// Reserved (layer angle on multi-layer devices).
    pub reserved: u16,
    /// Scan frequency (Hz; sent in 1/100 Hz).
    pub scan_frequency_hz: f64,
    /// Measurement (beam) frequency (Hz; sent in units of 100 Hz).
    pub measurement_frequency_hz: f64,
    pub encoders: Vec<Encoder>,
    pub channels16: Vec<Channel>,
    pub channels8: Vec<Channel>,
    pub position: Option<LmdPosition>,
    pub name: Option<String>,
    pub comment: Option<String>,
    pub time: Option<LmdTime>,
    pub event: Option<LmdEvent>,
}

/// Reads a u16 0/1 flag.
fn flag(r: &mut FieldReader<'_>, field: &str) -> Result<bool, ColaError> {
    match r.u16(field)? {
        0 => Ok(false),
        1 => Ok(true),
        v => Err(r.error(field, format!("flag is {v}, not 0 or 1"))),
    }
}

fn read_channels(
    r: &mut FieldReader<'_>,
    protocol: ColaProtocol,
    wide: bool,
) -> Result<Vec<Channel>, ColaError> {
    let what = if wide {
        "16-bit channels"
    } else {
        "8-bit channels"
    };
    let count = r.u16(what)?;
    let mut channels = Vec::with_capacity(usize::from(count).min(8));
    for _ in 0..count {
        let name = r.fixed_str("channel name", 5)?;
        let scale = r.f32(&format!("{name} scale"))?;
        let offset = r.f32(&format!("{name} offset"))?;
        let start_angle_raw = r.i32(&format!("{name} start angle"))?;
        let step_raw = r.u16(&format!("{name} step"))?;
        let n = usize::from(r.u16(&format!("{name} count"))?);
        let per_value = match (protocol, wide) {
            (ColaProtocol::B, true) => 2,
            (ColaProtocol::B, false) => 1,
            // At least one digit and one space a token.
            (ColaProtocol::A, _) => 1,
        };
        r.require(&format!("channel {name}"), n * per_value)?;
        let mut values = Vec::with_capacity(n);
        for _ in 0..n {
            values.push(if wide {
                r.u16(&name)?
            } else {
                u16::from(r.u8(&name)?)
            });
        }
        channels.push(Channel {
            name,
            scale,
            offset,
            start_angle_raw,
            step_raw,
            values,
        });
    }
    Ok(channels)
}

fn write_channels(w: &mut FieldWriter, channels: &[Channel], wide: bool) {
    w.u16(channels.len().min(0xFFFF) as u16);
    for c in channels.iter().take(0xFFFF) {
        let n = c.values.len().min(0xFFFF);
        w.fixed_str(&c.name, 5)
            .f32(c.scale)
            .f32(c.offset)
            .i32(c.start_angle_raw)
            .u16(c.step_raw)
            .u16(n as u16);
        for &v in c.values.iter().take(n) {
            if wide {
                w.u16(v);
            } else {
                w.u8(v.min(255) as u8);
            }
        }
    }
}

impl LmdScan {
    /// Parses the body after `sSN LMDscandata ` (or `sRA LMDscandata `); the
    /// body must be consumed exactly.
    pub fn parse(protocol: ColaProtocol, body: &[u8]) -> Result<LmdScan, ColaError> {
        let mut r = FieldReader::new(protocol, body, CONTEXT);
        let version = r.u16("version")?;
        let device_number = r.u16("device number")?;
        let serial_number = r.u32("serial number")?;
        let device_status = [r.u8("device status")?, r.u8("device status")?];
        let telegram_counter = r.u16("telegram counter")?;
        let scan_counter = r.u16("scan counter")?;
        let time_since_startup_us = r.u32("time since start-up")?;
        let time_of_transmission_us = r.u32("time of transmission")?;
        let inputs = [r.u8("inputs")?, r.u8("inputs")?];
        let outputs = [r.u8("outputs")?, r.u8("outputs")?];
        let reserved = r.u16("reserved")?;
        let scan_frequency_hz = f64::from(r.u32("scan frequency")?) / 100.0;
        let measurement_frequency_hz = f64::from(r.u32("measurement frequency")?) * 100.0;
        let n_enc = r.u16("encoder count")?;
        let mut encoders = Vec::with_capacity(usize::from(n_enc).min(8));
        for _ in 0..n_enc {
            encoders.push(Encoder {
                position: r.u32("encoder position")?,
                speed: r.u16("encoder speed")?,
            });
        }
        let channels16 = read_channels(&mut r, protocol, true)?;
        let channels8 = read_channels(&mut r, protocol, false)?;
        let position = if flag(&mut r, "position flag")? {
            Some(LmdPosition {
                x: r.f32("position x")?,
                y: r.f32("position y")?,
                z: r.f32("position z")?,
                rot_x: r.f32("rotation x")?,
                rot_y: r.f32("rotation y")?,
                rot_z: r.f32("rotation z")?,
                rotation_type: r.u8("rotation type")?,
                transmit_name: r.u8("transmit name")?,
            })
        } else {
            None
        };
        let name = if flag(&mut r, "name flag")? {
            Some(r.len_str("name", false)?)
        } else {
            None
        };
        let comment = if flag(&mut r, "comment flag")? {
            Some(r.len_str("comment", false)?)
        } else {
            None
        };
        let time = if flag(&mut r, "time flag")? {
            Some(LmdTime {
                year: r.u16("year")?,
                month: r.u8("month")?,
                day: r.u8("day")?,
                hour: r.u8("hour")?,
                minute: r.u8("minute")?,
                second: r.u8("second")?,
                microsecond: r.u32("microseconds")?,
            })
        } else {
            None
        };
        let event = if flag(&mut r, "event flag")? {
            Some(LmdEvent {
                kind: r.fixed_str("event type", 4)?,
                encoder_position: r.u32("event encoder position")?,
                time_us: r.u32("event time")?,
                angle_raw: r.i32("event angle")?,
            })
        } else {
            None
        };
        r.finish()?;
        Ok(LmdScan {
            version,
            device_number,
            serial_number,
            device_status,
            telegram_counter,
            scan_counter,
            time_since_startup_us,
            time_of_transmission_us,
            inputs,
            outputs,
            reserved,
            scan_frequency_hz,
            measurement_frequency_hz,
            encoders,
            channels16,
            channels8,
            position,
            name,
            comment,
            time,
            event,
        })
    }

    /// The payload `sSN LMDscandata ...` (not framed).
    pub fn encode(&self, protocol: ColaProtocol) -> Vec<u8> {
        self.encode_as(protocol, "sSN")
    }

    /// The payload with `kind` (`sSN` streamed, `sRA` polled) before the name.
    pub fn encode_as(&self, protocol: ColaProtocol, kind: &str) -> Vec<u8> {
        let mut w = FieldWriter::new(protocol, kind, CONTEXT);
        w.u16(self.version)
            .u16(self.device_number)
            .u32(self.serial_number)
            .u8(self.device_status[0])
            .u8(self.device_status[1])
            .u16(self.telegram_counter)
            .u16(self.scan_counter)
            .u32(self.time_since_startup_us)
            .u32(self.time_of_transmission_us)
            .u8(self.inputs[0])
            .u8(self.inputs[1])
            .u8(self.outputs[0])
            .u8(self.outputs[1])
            .u16(self.reserved)
            .u32(to_u32(self.scan_frequency_hz * 100.0))
            .u32(to_u32(self.measurement_frequency_hz / 100.0))
            .u16(self.encoders.len().min(0xFFFF) as u16);
        for e in self.encoders.iter().take(0xFFFF) {
            w.u32(e.position).u16(e.speed);
        }
        write_channels(&mut w, &self.channels16, true);
        write_channels(&mut w, &self.channels8, false);
        w.u16(u16::from(self.position.is_some()));
        if let Some(p) = &self.position {
            w.f32(p.x)
                .f32(p.y)
                .f32(p.z)
                .f32(p.rot_x)
                .f32(p.rot_y)
                .f32(p.rot_z)
                .u8(p.rotation_type)
                .u8(p.transmit_name);
        }
        for text in [&self.name, &self.comment] {
            w.u16(u16::from(text.is_some()));
            if let Some(text) = text {
                w.len_str(text, false);
            }
        }
        w.u16(u16::from(self.time.is_some()));
        if let Some(t) = &self.time {
            w.u16(t.year)
                .u8(t.month)
                .u8(t.day)
                .u8(t.hour)
                .u8(t.minute)
                .u8(t.second)
                .u32(t.microsecond);
        }
        w.u16(u16::from(self.event.is_some()));
        if let Some(e) = &self.event {
            w.fixed_str(&e.kind, 4)
                .u32(e.encoder_position)
                .u32(e.time_us)
                .i32(e.angle_raw);
        }
        w.finish()
    }

    /// The channel called `name` (16-bit ones first), if the scan has it.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels16
            .iter()
            .chain(&self.channels8)
            .find(|c| c.name == name)
    }
}

/// A non-negative value rounded into u32 (saturating; NaN gives 0).
fn to_u32(v: f64) -> u32 {
    if v.is_finite() && v > 0.0 {
        v.round().min(f64::from(u32::MAX)) as u32
    } else {
        0
    }
}
