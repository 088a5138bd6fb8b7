//! The addresses `sixdof run` takes on its command line: the home position (`--home
//! LAT,LON,ALT_M`) and the ground station (`--gcs udp:HOST:PORT`), parsed into values or
//! refused with the forms that are supported.
//!
//! May use: nothing else in the crate.

use std::net::{IpAddr, SocketAddr, ToSocketAddrs};

/// Parse `LAT,LON,ALT_M`.
pub fn parse_home(s: &str) -> Result<(f64, f64, f64), String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("expected LAT,LON,ALT_M (three numbers), got `{s}`: {e}"))?;
    match v[..] {
        [lat, lon, alt] if lat.is_finite() && lon.is_finite() && alt.is_finite() => {
            if !(-90.0..=90.0).contains(&lat) || !(-180.0..=360.0).contains(&lon) {
                return Err(format!(
                    "latitude must be in -90..90 and longitude in -180..360, got `{s}`"
                ));
            }
            Ok((lat, lon, alt))
        }
        _ => Err(format!(
            "expected LAT,LON,ALT_M (three finite numbers), got `{s}`"
        )),
    }
}

/// The `--gcs` forms, for messages.
pub(super) const GCS_FORMS: &str = "udp:HOST:PORT or HOST:PORT (e.g. udp:127.0.0.1:14550)";

/// Parse `--gcs`: `udp:HOST:PORT` or `HOST:PORT`, the host an IP address (IPv6 in
/// brackets) or a name. The link is MAVLink over UDP, as QGroundControl and MAVProxy listen
/// by default; any other scheme (`tcp:`, MAVProxy's `udpin:`/`udpout:`, a URL) is refused
/// with the forms that are supported, as is a port that is not 1..65535.
pub fn parse_gcs(s: &str) -> Result<SocketAddr, String> {
    let rest = s.strip_prefix("udp:").unwrap_or(s);
    if rest.contains("//") {
        return Err(format!("`{s}`: not a URL; give {GCS_FORMS}"));
    }
    let Some((host, port)) = rest.rsplit_once(':') else {
        return Err(format!("`{s}`: expected {GCS_FORMS}"));
    };
    let scheme = host
        .split_once(':')
        .map(|(scheme, _)| scheme)
        .filter(|scheme| !host.starts_with('[') && !scheme.is_empty());
    if let Some(scheme) = scheme {
        let why = if scheme == "tcp" {
            "the ground-station link is UDP only (MAVLink over UDP, what QGroundControl and \
             MAVProxy listen on)"
                .to_string()
        } else {
            format!("`{scheme}:` is not a scheme of --gcs")
        };
        return Err(format!("`{s}`: {why}; give {GCS_FORMS}"));
    }
    let port: u16 = match port.parse() {
        Ok(p) if p > 0 => p,
        _ => {
            return Err(format!(
                "`{s}`: the port `{port}` is not 1..65535; give {GCS_FORMS}"
            ));
        }
    };
    if host.is_empty() {
        return Err(format!("`{s}`: no host; give {GCS_FORMS}"));
    }
    let unbracketed = host.trim_start_matches('[').trim_end_matches(']');
    if let Ok(ip) = unbracketed.parse::<IpAddr>() {
        return Ok(SocketAddr::new(ip, port));
    }
    (host, port)
        .to_socket_addrs()
        .map_err(|e| format!("`{s}`: cannot resolve the host `{host}` ({e}); give {GCS_FORMS}"))?
        .next()
        .ok_or_else(|| format!("`{s}`: the host `{host}` has no address"))
}
