//! Freyja's ROS 2 messages (`freyja_msgs/CurrentState`, `freyja_msgs/ReferenceState`) and the
//! ROS 2 types they embed, as serde structs in IDL field order, plus the CDR payload codec used
//! on the Zenoh side (4-byte encapsulation header + body, as zenoh-bridge-ros2dds carries it).
//!
//! Frames are NED: `pn, pe, pd` north/east/down, `yaw` NED heading (0 = north, clockwise).

use byteorder::{BigEndian, LittleEndian};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// Wall-clock time now (UNIX epoch), as ROS stamps it.
    pub fn now() -> Self {
        let d =
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
        // i32 seconds overflow in 2038: ROS 2 Humble has the same limit.
        Self { sec: d.as_secs() as i32, nanosec: d.subsec_nanos() }
    }

    /// Seconds since the epoch as a float.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was produced.
    pub stamp: Time,
    /// Coordinate frame name.
    pub frame_id: String,
}

/// Indices into [`CurrentState::state_vector`] (Freyja's layout).
pub mod sv {
    /// Position north, metres.
    pub const PN: usize = 0;
    /// Position east, metres.
    pub const PE: usize = 1;
    /// Position down, metres.
    pub const PD: usize = 2;
    /// Velocity north, m/s.
    pub const VN: usize = 3;
    /// Velocity east, m/s.
    pub const VE: usize = 4;
    /// Velocity down, m/s.
    pub const VD: usize = 5;
    /// NED yaw (heading), radians.
    pub const YAW: usize = 8;
    /// Time since the previous state, seconds.
    pub const DELTA_T: usize = 12;
}

/// `freyja_msgs/CurrentState`: what each robot publishes on `/<ns>/current_state`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CurrentState {
    /// Stamp and frame.
    pub header: Header,
    /// `[pn, pe, pd, vn, ve, vd, roll, pitch, yaw, rrate, prate, yrate, delta_t]`.
    pub state_vector: [f64; 13],
    /// Often left 0 by Freyja: not relied upon.
    pub state_valid: u8,
}

impl CurrentState {
    /// Horizontal position `[north, east]`.
    pub fn position(&self) -> [f64; 2] {
        [self.state_vector[sv::PN], self.state_vector[sv::PE]]
    }

    /// Horizontal velocity `[north, east]`.
    pub fn velocity(&self) -> [f64; 2] {
        [self.state_vector[sv::VN], self.state_vector[sv::VE]]
    }

    /// NED heading.
    pub fn yaw(&self) -> f64 {
        self.state_vector[sv::YAW]
    }

    /// True when every number is finite (a NaN position must not drive a reference).
    pub fn is_finite(&self) -> bool {
        self.state_vector.iter().all(|x| x.is_finite())
    }
}

/// `freyja_msgs/ReferenceState`: what each robot follows, on `/<ns>/reference_state`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReferenceState {
    /// Stamp and frame.
    pub header: Header,
    /// Reference position north, metres.
    pub pn: f64,
    /// Reference position east, metres.
    pub pe: f64,
    /// Reference position down, metres.
    pub pd: f64,
    /// Reference velocity north, m/s.
    pub vn: f64,
    /// Reference velocity east, m/s.
    pub ve: f64,
    /// Reference velocity down, m/s.
    pub vd: f64,
    /// Reference NED heading, radians.
    pub yaw: f64,
    /// Feed-forward acceleration north (kept 0).
    pub an: f64,
    /// Feed-forward acceleration east (kept 0).
    pub ae: f64,
    /// Feed-forward acceleration down (kept 0).
    pub ad: f64,
}

impl ReferenceState {
    /// Horizontal reference velocity `[north, east]`.
    pub fn velocity(&self) -> [f64; 2] {
        [self.vn, self.ve]
    }
}

// ros2-client requires its `Message` marker for typed publishers and subscriptions.
#[cfg(feature = "ros2")]
impl ros2_client::Message for CurrentState {}
#[cfg(feature = "ros2")]
impl ros2_client::Message for ReferenceState {}

/// The ROS 2 package and message names, as ros2-client wants them.
#[cfg(feature = "ros2")]
pub trait FreyjaType {
    /// Message name inside `freyja_msgs`.
    const NAME: &'static str;
    /// The ROS 2 type name for ros2-client (it derives `freyja_msgs::msg::dds_::<NAME>_`).
    fn type_name() -> ros2_client::MessageTypeName {
        ros2_client::MessageTypeName::new("freyja_msgs", Self::NAME)
    }
}

#[cfg(feature = "ros2")]
impl FreyjaType for CurrentState {
    const NAME: &'static str = "CurrentState";
}

#[cfg(feature = "ros2")]
impl FreyjaType for ReferenceState {
    const NAME: &'static str = "ReferenceState";
}

/// Encapsulation header for little-endian plain CDR (what ROS 2 sends).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a payload could not be decoded (or, rarely, encoded).
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// Fewer than 4 bytes: no encapsulation header.
    #[error("payload of {0} bytes is too short for the 4-byte CDR header")]
    TooShort(usize),
    /// An encapsulation other than plain CDR (e.g. XCDR2 or PL_CDR).
    #[error("unsupported CDR encapsulation {0:02x}{1:02x} (expected 0000 or 0001, plain CDR)")]
    Encapsulation(u8, u8),
    /// The body does not match the message layout.
    #[error("malformed CDR body: {0}")]
    Body(#[from] cdr_encoding::Error),
}

/// Serialise a message as a full payload: header `00 01 00 00` + little-endian CDR body.
pub fn to_payload<T: Serialize>(msg: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = CDR_LE_HEADER.to_vec();
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut out, msg)?;
    Ok(out)
}

/// Parse a full payload (header + body). Trailing bytes after the body (alignment padding that
/// some writers add) are accepted and ignored.
pub fn from_payload<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::TooShort(bytes.len()));
    }
    let body = &bytes[4..];
    let value = match (bytes[0], bytes[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<T, LittleEndian>(body)?.0,
        (0x00, 0x00) => cdr_encoding::from_bytes::<T, BigEndian>(body)?.0,
        (a, b) => return Err(CdrError::Encapsulation(a, b)),
    };
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roundtrip_and_truncation() {
        let msg = ReferenceState { vn: 0.3, ve: -0.1, yaw: 1.0, ..Default::default() };
        let bytes = to_payload(&msg).unwrap();
        assert_eq!(&bytes[..4], &CDR_LE_HEADER);
        assert_eq!(from_payload::<ReferenceState>(&bytes).unwrap(), msg);
        assert!(matches!(
            from_payload::<ReferenceState>(&bytes[..bytes.len() - 3]),
            Err(CdrError::Body(_))
        ));
        assert!(matches!(from_payload::<ReferenceState>(&bytes[..2]), Err(CdrError::TooShort(2))));
        let mut xcdr2 = bytes.clone();
        xcdr2[1] = 0x07;
        assert!(matches!(
            from_payload::<ReferenceState>(&xcdr2),
            Err(CdrError::Encapsulation(0, 7))
        ));
    }

    #[test]
    fn big_endian_payloads_are_read() {
        let msg = CurrentState { state_valid: 1, ..Default::default() };
        let mut be = vec![0, 0, 0, 0];
        cdr_encoding::to_writer::<_, BigEndian, _>(&mut be, &msg).unwrap();
        assert_eq!(from_payload::<CurrentState>(&be).unwrap(), msg);
    }
}
