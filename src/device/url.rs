//! Device URLs: `sick://HOST[:PORT][?protocol=cola-a|cola-b]` (CoLa-A on
//! 2111 by default; port 2112, or `?protocol=cola-b`, is binary),
//! `hokuyo:///dev/ttyACM0[?baud=115200]` (USB CDC-ACM serial) and
//! `hokuyo+tcp://HOST[:PORT]` (Ethernet URGs, port 10940).

use super::cola::ColaProtocol;
use super::{DeviceError, DeviceKind};

/// Where a lidar is and how to speak to it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DeviceUrl {
    Sick {
        host: String,
        port: u16,
        protocol: ColaProtocol,
    },
    HokuyoSerial {
        path: String,
        baud: u32,
    },
    HokuyoTcp {
        host: String,
        port: u16,
    },
}

/// The SICK CoLa-A port.
pub const SICK_PORT: u16 = 2111;
/// The SICK CoLa-B port.
pub const SICK_BINARY_PORT: u16 = 2112;
/// The Ethernet URG port.
pub const HOKUYO_TCP_PORT: u16 = 10940;

impl DeviceUrl {
    pub fn parse(text: &str) -> Result<DeviceUrl, DeviceError> {
        let bad = |why: &str| {
            DeviceError::BadUrl(format!(
                "{text:?}: {why} (expected sick://HOST[:PORT][?protocol=cola-a|cola-b], \
                 hokuyo:///dev/ttyACM0[?baud=115200] or hokuyo+tcp://HOST[:PORT])"
            ))
        };
        let (scheme, rest) = text.split_once("://").ok_or_else(|| bad("no scheme"))?;
        let (location, query) = match rest.split_once('?') {
            Some((l, q)) => (l, Some(q)),
            None => (rest, None),
        };
        let mut params = Vec::new();
        for pair in query.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
            let (k, v) = pair
                .split_once('=')
                .ok_or_else(|| bad(&format!("query part {pair:?} is not key=value")))?;
            params.push((k.to_ascii_lowercase(), v.to_string()));
        }
        let param = |key: &str| {
            params
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.clone())
        };
        let known = |allowed: &[&str]| -> Result<(), DeviceError> {
            match params.iter().find(|(k, _)| !allowed.contains(&k.as_str())) {
                Some((k, _)) => Err(bad(&format!("unknown parameter {k:?}"))),
                None => Ok(()),
            }
        };
        let host_port = |default: u16| -> Result<(String, u16), DeviceError> {
            let location = location.trim_end_matches('/');
            if location.is_empty() {
                return Err(bad("no host"));
            }
            // [v6]:port, host:port or host.
            if let Some(v6) = location.strip_prefix('[') {
                let (host, after) = v6.split_once(']').ok_or_else(|| bad("unclosed '['"))?;
                let port = match after.strip_prefix(':') {
                    Some(p) => p
                        .parse()
                        .ok()
                        .filter(|&p: &u16| p > 0)
                        .ok_or_else(|| bad(&format!("port {p:?}")))?,
                    None => default,
                };
                return Ok((host.to_string(), port));
            }
            match location.rsplit_once(':') {
                Some((host, p)) if !host.is_empty() => {
                    let port: u16 = p.parse().map_err(|_| bad(&format!("port {p:?}")))?;
                    if port == 0 {
                        return Err(bad("port 0"));
                    }
                    Ok((host.to_string(), port))
                }
                Some(_) => Err(bad("no host")),
                None => Ok((location.to_string(), default)),
            }
        };
        match scheme.to_ascii_lowercase().as_str() {
            "sick" => {
                known(&["protocol"])?;
                let (host, port) = host_port(SICK_PORT)?;
                let protocol = match param("protocol").map(|p| p.to_ascii_lowercase()) {
                    None if port == SICK_BINARY_PORT => ColaProtocol::B,
                    None => ColaProtocol::A,
                    Some(p) if p == "cola-a" || p == "a" => ColaProtocol::A,
                    Some(p) if p == "cola-b" || p == "b" => ColaProtocol::B,
                    Some(p) => return Err(bad(&format!("protocol {p:?}: use cola-a or cola-b"))),
                };
                Ok(DeviceUrl::Sick {
                    host,
                    port,
                    protocol,
                })
            }
            "hokuyo" => {
                known(&["baud"])?;
                // `hokuyo:///dev/ttyACM0`; `hokuyo://COM3` on Windows.
                if location.is_empty() {
                    return Err(bad("no serial port path"));
                }
                let baud = match param("baud") {
                    Some(b) => b
                        .parse()
                        .ok()
                        .filter(|&b: &u32| b > 0)
                        .ok_or_else(|| bad(&format!("baud {b:?}")))?,
                    None => 115_200,
                };
                Ok(DeviceUrl::HokuyoSerial {
                    path: location.to_string(),
                    baud,
                })
            }
            "hokuyo+tcp" => {
                known(&[])?;
                let (host, port) = host_port(HOKUYO_TCP_PORT)?;
                Ok(DeviceUrl::HokuyoTcp { host, port })
            }
            other => Err(bad(&format!("unknown scheme {other:?}"))),
        }
    }

    pub fn kind(&self) -> DeviceKind {
        match self {
            DeviceUrl::Sick { .. } => DeviceKind::Sick,
            _ => DeviceKind::Hokuyo,
        }
    }

    /// The CoLa dialect (CoLa-A for non-SICK URLs, where it is unused).
    pub fn cola_protocol(&self) -> ColaProtocol {
        match self {
            DeviceUrl::Sick { protocol, .. } => *protocol,
            _ => ColaProtocol::A,
        }
    }
}

impl std::fmt::Display for DeviceUrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let host = |h: &str| {
            if h.contains(':') {
                format!("[{h}]")
            } else {
                h.to_string()
            }
        };
        match self {
            DeviceUrl::Sick {
                host: h,
                port,
                protocol,
            } => {
                let p = match protocol {
                    ColaProtocol::A => "cola-a",
                    ColaProtocol::B => "cola-b",
                };
                write!(f, "sick://{}:{port}?protocol={p}", host(h))
            }
            DeviceUrl::HokuyoSerial { path, baud } => write!(f, "hokuyo://{path}?baud={baud}"),
            DeviceUrl::HokuyoTcp { host: h, port } => write!(f, "hokuyo+tcp://{}:{port}", host(h)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_s_urls_parse() {
        assert_eq!(
            DeviceUrl::parse("sick://192.168.0.1").unwrap(),
            DeviceUrl::Sick {
                host: "192.168.0.1".into(),
                port: 2111,
                protocol: ColaProtocol::A
            }
        );
        assert_eq!(
            DeviceUrl::parse("sick://lms:2112").unwrap().cola_protocol(),
            ColaProtocol::B
        );
        assert_eq!(
            DeviceUrl::parse("sick://lms?protocol=cola-b").unwrap(),
            DeviceUrl::Sick {
                host: "lms".into(),
                port: 2111,
                protocol: ColaProtocol::B
            }
        );
        assert_eq!(
            DeviceUrl::parse("hokuyo:///dev/ttyACM0").unwrap(),
            DeviceUrl::HokuyoSerial {
                path: "/dev/ttyACM0".into(),
                baud: 115_200
            }
        );
        assert_eq!(
            DeviceUrl::parse("hokuyo+tcp://[::1]:9999").unwrap(),
            DeviceUrl::HokuyoTcp {
                host: "::1".into(),
                port: 9999
            }
        );
        for url in [
            "sick://h:2111?protocol=cola-a",
            "hokuyo:///dev/ttyUSB1?baud=19200",
            "hokuyo+tcp://[::1]:10940",
        ] {
            let parsed = DeviceUrl::parse(url).unwrap();
            assert_eq!(parsed.to_string(), url);
            assert_eq!(DeviceUrl::parse(&parsed.to_string()).unwrap(), parsed);
        }
    }

    #[test]
    fn bad_urls_say_what_is_wrong() {
        for (url, why) in [
            ("192.168.0.1", "no scheme"),
            ("lidar://x", "unknown scheme"),
            ("sick://", "no host"),
            ("sick://h:99999", "port"),
            ("sick://h?protocol=cola-c", "cola-c"),
            ("sick://h?speed=1", "unknown parameter"),
            ("hokuyo://", "no serial port"),
            ("hokuyo:///dev/x?baud=fast", "baud"),
            ("hokuyo:///dev/x?baud=0", "baud"),
            ("sick://[::1]:0", "port"),
        ] {
            let e = DeviceUrl::parse(url).unwrap_err().to_string();
            assert!(e.contains(why), "{url}: {e}");
        }
    }
}
