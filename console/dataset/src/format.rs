//! The file format: header lines, metadata, and one transition per CSV row.

use serde::{Deserialize, Serialize};

/// First line of every dataset file.
pub const MAGIC: &str = "# murmur-dataset 1";
/// The format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// The column header line.
pub const COLUMNS: &str =
    "t,p_north,p_east,v_north,v_east,action,next_p_north,next_p_east,next_v_north,next_v_east";
pub(crate) const META_PREFIX: &str = "# meta ";
pub(crate) const SESSION_PREFIX: &str = "# session ";

/// Settings every row of a file shares (appending requires the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Always [`FORMAT_VERSION`] for files this build writes.
    pub format_version: u32,
    /// Transition rate: `s'` is recorded `1 / rate_hz` seconds after `s`.
    pub rate_hz: f64,
    /// Side of the square arena centred on the origin, metres.
    pub arena_size: f64,
    /// Action names in index order.
    pub actions: Vec<String>,
    /// Speed of every moving action, m/s.
    pub action_speed: f64,
}

impl Meta {
    /// The metadata for this build's action set.
    pub fn current(rate_hz: f64, arena_size: f64) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            rate_hz,
            arena_size,
            actions: crate::actions::NAMES.iter().map(|s| s.to_string()).collect(),
            action_speed: crate::actions::SPEED,
        }
    }

    /// Why `other` cannot be appended to a file with this metadata, if it cannot.
    pub fn incompatibility(&self, other: &Meta) -> Option<String> {
        if self.format_version != other.format_version {
            return Some(format!(
                "format version {} vs {}",
                self.format_version, other.format_version
            ));
        }
        if self.rate_hz != other.rate_hz {
            return Some(format!(
                "the file is at {} Hz, this collection at {} Hz",
                self.rate_hz, other.rate_hz
            ));
        }
        if self.arena_size != other.arena_size {
            return Some(format!(
                "arena {} m in the file, {} m now",
                self.arena_size, other.arena_size
            ));
        }
        if self.actions != other.actions || self.action_speed != other.action_speed {
            return Some("the action set differs".into());
        }
        None
    }
}

/// One collection run: where the data came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Session {
    /// `sim` for the simulated robot, or the robot link's name.
    pub source: String,
    /// Wall-clock start, seconds since the Unix epoch.
    pub started_unix_s: u64,
    /// The random seed of the action sequence (and of the simulated robot's noise).
    pub seed: u64,
    /// The robot's description (the simulated robot's full config).
    pub robot: serde_json::Value,
}

/// One `<s, a, s'>` tuple. States are `[p_north, p_east, v_north, v_east]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Time of `s` since the session started, seconds.
    pub t: f64,
    /// State before the action.
    pub s: [f64; 4],
    /// The action really executed.
    pub a: u8,
    /// State `1 / rate_hz` seconds later.
    pub next: [f64; 4],
}

impl Transition {
    /// The CSV row, newline included.
    pub fn to_line(&self) -> String {
        let [a, b, c, d] = self.s;
        let [e, f, g, h] = self.next;
        format!(
            "{:.3},{a:.5},{b:.5},{c:.5},{d:.5},{},{e:.5},{f:.5},{g:.5},{h:.5}\n",
            self.t, self.a
        )
    }

    /// Parse a CSV row (without its newline).
    pub fn parse(line: &str) -> Result<Self, String> {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != 10 {
            return Err(format!("expected 10 comma-separated fields, found {}", fields.len()));
        }
        let num = |i: usize| -> Result<f64, String> {
            let v: f64 = fields[i].trim().parse().map_err(|_| {
                format!("field {} ({}) is not a number: {:?}", i + 1, column(i), fields[i])
            })?;
            if !v.is_finite() {
                return Err(format!("field {} ({}) is not finite", i + 1, column(i)));
            }
            let (limit, unit) = physical_limit(i);
            if v.abs() > limit {
                return Err(format!(
                    "field {} ({}) = {v:?} is past what a ground robot records (at most {limit} {unit})",
                    i + 1,
                    column(i)
                ));
            }
            Ok(v)
        };
        let a: u8 = fields[5]
            .trim()
            .parse()
            .map_err(|_| format!("action {:?} is not an action index", fields[5]))?;
        if usize::from(a) >= crate::actions::COUNT {
            return Err(format!("action {a} is outside 0..{}", crate::actions::COUNT));
        }
        Ok(Self {
            t: num(0)?,
            s: [num(1)?, num(2)?, num(3)?, num(4)?],
            a,
            next: [num(6)?, num(7)?, num(8)?, num(9)?],
        })
    }
}

/// The largest magnitude field `i` may hold: a position within 10 km of the origin, a
/// velocity of at most 10 m/s, a time stamp within a year. A row past them is a corrupt
/// file or a unit mix-up, and training on it diverges far from the row that caused it.
fn physical_limit(i: usize) -> (f64, &'static str) {
    match i {
        0 => (366.0 * 86_400.0, "s"),
        1 | 2 | 6 | 7 => (10_000.0, "m"),
        _ => (10.0, "m/s"),
    }
}

/// Check the header's numbers: a rate of 0 would make every robot stand still in
/// evaluation, and a rate or arena past these is no recording of a ground robot.
pub(crate) fn check_meta(meta: &Meta) -> Result<(), String> {
    if !(0.01..=1000.0).contains(&meta.rate_hz) {
        return Err(format!("rate_hz = {:?} must be 0.01 to 1000", meta.rate_hz));
    }
    if !(meta.arena_size > 0.0 && meta.arena_size <= 10_000.0) {
        return Err(format!(
            "arena_size = {:?} must be more than 0 and at most 10000 m",
            meta.arena_size
        ));
    }
    if !(meta.action_speed > 0.0 && meta.action_speed <= 10.0) {
        return Err(format!(
            "action_speed = {:?} must be more than 0 and at most 10 m/s",
            meta.action_speed
        ));
    }
    Ok(())
}

fn column(i: usize) -> &'static str {
    COLUMNS.split(',').nth(i).unwrap_or("?")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_roundtrip_and_bad_rows_are_explained() {
        let t = Transition { t: 3.0, s: [0.1, -0.2, 0.3, 0.0], a: 4, next: [0.2, -0.1, 0.2, 0.2] };
        let line = t.to_line();
        assert_eq!(Transition::parse(line.trim_end()).unwrap(), t);
        assert!(Transition::parse("1,2,3").unwrap_err().contains("10"));
        let e = Transition::parse("0,0,0,0,0,9,0,0,0,0").unwrap_err();
        assert!(e.contains("action 9"), "{e}");
        let e = Transition::parse("0,x,0,0,0,1,0,0,0,0").unwrap_err();
        assert!(e.contains("p_north"), "{e}");
        let e = Transition::parse("0,1e300,0,0,0,1,0,0,0,0").unwrap_err();
        assert!(e.contains("p_north") && e.contains("at most 10000 m"), "{e}");
        let e = Transition::parse("0,0,0,0,0,1,0,0,0,55").unwrap_err();
        assert!(e.contains("next_v_east") && e.contains("10 m/s"), "{e}");
    }

    #[test]
    fn a_header_with_a_rate_of_zero_is_refused() {
        let ok = Meta::current(1.0, 3.8);
        assert!(check_meta(&ok).is_ok());
        let e = check_meta(&Meta { rate_hz: 0.0, ..ok.clone() }).unwrap_err();
        assert!(e.contains("rate_hz = 0.0"), "{e}");
        assert!(check_meta(&Meta { arena_size: f64::NAN, ..ok }).is_err());
    }
}
