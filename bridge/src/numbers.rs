//! Bounds for the numbers a user types on a command line (durations, rates), shared by
//! `murmur-bridge` and `murmur`: refused with the range before anything is allocated, opened
//! or moved. The upper bounds keep every value representable as a `Duration` (1e300 s
//! panics) and name what a fleet can use.

/// The longest duration a command line takes, s (a week).
pub const MAX_SECONDS: f64 = 7.0 * 86_400.0;
/// The highest rate a command line takes, Hz.
pub const MAX_RATE_HZ: f64 = 1000.0;

/// A number of seconds within `0..=MAX_SECONDS` (0: no waiting).
pub fn seconds(text: &str) -> Result<f64, String> {
    in_range(text, 0.0, MAX_SECONDS, "s")
}

/// The lowest rate a command line takes, Hz (a period of 100 s).
pub const MIN_RATE_HZ: f64 = 0.01;

/// A rate within `MIN_RATE_HZ..=MAX_RATE_HZ`.
pub fn rate_hz(text: &str) -> Result<f64, String> {
    in_range(text, MIN_RATE_HZ, MAX_RATE_HZ, "Hz")
}

/// A number of minutes whose seconds are within `0..=MAX_SECONDS`.
pub fn minutes(text: &str) -> Result<f64, String> {
    in_range(text, 0.0, MAX_SECONDS / 60.0, "min")
}

/// A number of days, at most `MAX_DAYS` (a century).
pub fn days(text: &str) -> Result<f64, String> {
    in_range(text, 0.0, MAX_DAYS, "days")
}

/// See [`days`].
pub const MAX_DAYS: f64 = 36_525.0;

/// A share within `0..=1`.
pub fn share(text: &str) -> Result<f64, String> {
    in_range(text, 0.0, 1.0, "")
}

/// A clearance or distance within `0..=10` m (0: off).
pub fn clearance_m(text: &str) -> Result<f64, String> {
    in_range(text, 0.0, 10.0, "m")
}

/// The most robots one fleet, simulation or command addresses.
pub const MAX_ROBOTS: usize = 1000;

/// A robot count within `1..=MAX_ROBOTS`.
pub fn robots(text: &str) -> Result<usize, String> {
    let n: usize = text.trim().parse().map_err(|_| format!("`{text}` is not a robot count"))?;
    if (1..=MAX_ROBOTS).contains(&n) {
        return Ok(n);
    }
    Err(format!("{n} robots is out of range: use 1 to {MAX_ROBOTS}"))
}

fn in_range(text: &str, low: f64, high: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = text.trim().parse().map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() && (low..=high).contains(&v) {
        return Ok(v);
    }
    let unit = if unit.is_empty() { String::new() } else { format!(" {unit}") };
    Err(format!("{text}{unit} is out of range: use {low} to {high}{unit}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_range_numbers_pass_and_the_rest_name_the_range() {
        assert_eq!(seconds("2.5"), Ok(2.5));
        assert_eq!(seconds("0"), Ok(0.0));
        assert_eq!(rate_hz("50"), Ok(50.0));
        assert_eq!(days("30"), Ok(30.0));
        for bad in ["1e300", "inf", "nan", "-1", "x", ""] {
            assert!(seconds(bad).is_err(), "{bad}");
            assert!(days(bad).is_err(), "{bad}");
        }
        for bad in ["0", "1e-300", "1e6", "inf"] {
            assert!(rate_hz(bad).is_err(), "{bad}");
        }
        let e = seconds("1e300").unwrap_err();
        assert!(e.contains("use 0 to 604800 s"), "{e}");
        assert_eq!(robots("5"), Ok(5));
        for bad in ["0", "1001", "10000000000", "-1", "2.5"] {
            assert!(robots(bad).is_err(), "{bad}");
        }
        let e = rate_hz("1e-300").unwrap_err();
        assert!(e.contains("use 0.01 to 1000 Hz"), "{e}");
    }
}
