//! Navdata: the AR.Drone's telemetry over UDP 5554. Little-endian: header 0x55667788,
//! drone state, sequence, vision flag, then options `{u16 tag, u16 size, data}`, the last
//! being the checksum (tag 0xFFFF, size 8, the sum of every byte before it). The demo
//! option (tag 0) carries the flight state, battery, attitude, altitude and velocity.

/// The packet header.
pub(crate) const HEADER: u32 = 0x5566_7788;
/// The demo option's tag.
pub(crate) const TAG_DEMO: u16 = 0;
/// The checksum option's tag.
pub(crate) const TAG_CHECKSUM: u16 = 0xFFFF;
/// The demo option's size, header included.
pub(crate) const DEMO_SIZE: u16 = 148;
/// The shortest demo option this reads: its tag and size, then the nine fields used
/// (state, battery, three angles, altitude, three speeds).
const DEMO_MIN: u16 = 4 + 9 * 4;

/// Drone-state bit 0: flying.
pub const STATE_FLYING: u32 = 1 << 0;
/// Drone-state bit 6: the last configuration was acknowledged.
pub const STATE_COMMAND_ACK: u32 = 1 << 6;
/// Drone-state bit 10: only the demo option is sent.
pub const STATE_NAVDATA_DEMO: u32 = 1 << 10;
/// Drone-state bit 11: bootstrap mode (waiting for the demo configuration).
pub const STATE_BOOTSTRAP: u32 = 1 << 11;
/// Drone-state bit 15: battery too low to fly.
pub const STATE_LOW_BATTERY: u32 = 1 << 15;
/// Drone-state bit 30: the communication watchdog fired.
pub const STATE_WATCHDOG: u32 = 1 << 30;
/// Drone-state bit 31: emergency.
pub const STATE_EMERGENCY: u32 = 1 << 31;

/// The major control states of the demo option (upper 16 bits of ctrl_state).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CtrlState {
    /// 2.
    Landed,
    /// 3.
    Flying,
    /// 4.
    Hovering,
    /// 6.
    TakingOff,
    /// 8.
    Landing,
    /// Any other value (0 default, 1 init, 5 test, 7 goto fix, 9 looping).
    Other(u16),
}

impl CtrlState {
    /// From the major state number.
    pub fn from_major(v: u16) -> CtrlState {
        match v {
            2 => CtrlState::Landed,
            3 => CtrlState::Flying,
            4 => CtrlState::Hovering,
            6 => CtrlState::TakingOff,
            8 => CtrlState::Landing,
            o => CtrlState::Other(o),
        }
    }

    /// The major state number.
    pub fn major(self) -> u16 {
        match self {
            CtrlState::Landed => 2,
            CtrlState::Flying => 3,
            CtrlState::Hovering => 4,
            CtrlState::TakingOff => 6,
            CtrlState::Landing => 8,
            CtrlState::Other(v) => v,
        }
    }
}

/// The demo option's fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demo {
    /// The control state.
    pub ctrl_state: CtrlState,
    /// Battery, percent.
    pub battery: u32,
    /// Pitch (theta), millidegrees.
    pub theta: f32,
    /// Roll (phi), millidegrees.
    pub phi: f32,
    /// Yaw (psi), millidegrees.
    pub psi: f32,
    /// Altitude, mm.
    pub altitude_mm: i32,
    /// Velocity x, y, z, mm/s (body frame: x forward, y right... as the drone reports).
    pub v_mm_s: [f32; 3],
}

/// One navdata packet.
#[derive(Debug, Clone, PartialEq)]
pub struct Navdata {
    /// The drone-state bits.
    pub state: u32,
    /// The packet's sequence number.
    pub sequence: u32,
    /// The demo option, if present.
    pub demo: Option<Demo>,
}

/// Why a packet was dropped.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NavdataError {
    /// Shorter than its header or an option says.
    #[error("truncated navdata packet ({0} bytes)")]
    Truncated(usize),
    /// Not 0x55667788.
    #[error("not navdata (header {0:#010x})")]
    Header(u32),
    /// The checksum option disagrees with the bytes.
    #[error("navdata checksum {found:#x}, computed {computed:#x}")]
    Checksum {
        /// In the packet.
        found: u32,
        /// Summed here.
        computed: u32,
    },
    /// No checksum option.
    #[error("navdata packet without a checksum")]
    NoChecksum,
    /// The demo option holds an angle or a speed that is not a finite number.
    #[error("navdata demo option with a value that is not a finite number")]
    NotFinite,
    /// An option whose size is impossible.
    #[error("navdata option {tag} has size {size}")]
    OptionSize {
        /// Its tag.
        tag: u16,
        /// Its size.
        size: u16,
    },
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_bits(u32_at(b, i))
}

/// The sum of the bytes, as the checksum option computes it.
pub fn checksum(bytes: &[u8]) -> u32 {
    bytes.iter().fold(0u32, |s, b| s.wrapping_add(*b as u32))
}

/// Parses one packet; checks its checksum.
pub fn parse(b: &[u8]) -> Result<Navdata, NavdataError> {
    if b.len() < 16 {
        return Err(NavdataError::Truncated(b.len()));
    }
    let header = u32_at(b, 0);
    if header != HEADER {
        return Err(NavdataError::Header(header));
    }
    let mut nav = Navdata {
        state: u32_at(b, 4),
        sequence: u32_at(b, 8),
        demo: None,
    };
    let mut i = 16;
    loop {
        if i + 4 > b.len() {
            return Err(if i == b.len() {
                NavdataError::NoChecksum
            } else {
                NavdataError::Truncated(b.len())
            });
        }
        let (tag, size) = (u16_at(b, i), u16_at(b, i + 2));
        if size < 4 {
            return Err(NavdataError::OptionSize { tag, size });
        }
        if i + size as usize > b.len() {
            return Err(NavdataError::Truncated(b.len()));
        }
        if tag == TAG_CHECKSUM {
            if size != 8 {
                return Err(NavdataError::OptionSize { tag, size });
            }
            let found = u32_at(b, i + 4);
            let computed = checksum(&b[..i]);
            if found != computed {
                return Err(NavdataError::Checksum { found, computed });
            }
            return Ok(nav);
        }
        if tag == TAG_DEMO {
            if size < DEMO_MIN {
                return Err(NavdataError::OptionSize { tag, size });
            }
            let d = i + 4;
            let floats = [8, 12, 16, 24, 28, 32].map(|o| f32_at(b, d + o));
            if floats.iter().any(|f| !f.is_finite()) {
                return Err(NavdataError::NotFinite);
            }
            nav.demo = Some(Demo {
                ctrl_state: CtrlState::from_major((u32_at(b, d) >> 16) as u16),
                battery: u32_at(b, d + 4),
                theta: f32_at(b, d + 8),
                phi: f32_at(b, d + 12),
                psi: f32_at(b, d + 16),
                altitude_mm: u32_at(b, d + 20) as i32,
                v_mm_s: [f32_at(b, d + 24), f32_at(b, d + 28), f32_at(b, d + 32)],
            });
        }
        i += size as usize;
    }
}

/// Builds a packet (the emulator's side, and the tests'): demo option, then checksum.
pub fn build(nav: &Navdata) -> Vec<u8> {
    let mut b = Vec::with_capacity(16 + DEMO_SIZE as usize + 8);
    b.extend_from_slice(&HEADER.to_le_bytes());
    b.extend_from_slice(&nav.state.to_le_bytes());
    b.extend_from_slice(&nav.sequence.to_le_bytes());
    b.extend_from_slice(&0u32.to_le_bytes());
    if let Some(d) = &nav.demo {
        b.extend_from_slice(&TAG_DEMO.to_le_bytes());
        b.extend_from_slice(&DEMO_SIZE.to_le_bytes());
        let start = b.len();
        b.extend_from_slice(&((d.ctrl_state.major() as u32) << 16).to_le_bytes());
        b.extend_from_slice(&d.battery.to_le_bytes());
        for v in [d.theta, d.phi, d.psi] {
            b.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        b.extend_from_slice(&d.altitude_mm.to_le_bytes());
        for v in d.v_mm_s {
            b.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        // The rest of the demo option (frame index, detection matrices...) as zeros.
        b.resize(start + DEMO_SIZE as usize - 4, 0);
    }
    let sum = checksum(&b);
    b.extend_from_slice(&TAG_CHECKSUM.to_le_bytes());
    b.extend_from_slice(&8u16.to_le_bytes());
    b.extend_from_slice(&sum.to_le_bytes());
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Navdata {
        Navdata {
            state: STATE_FLYING | STATE_NAVDATA_DEMO,
            sequence: 42,
            demo: Some(Demo {
                ctrl_state: CtrlState::Hovering,
                battery: 87,
                theta: -1500.0,
                phi: 250.0,
                psi: 90_000.0,
                altitude_mm: 1520,
                v_mm_s: [100.0, -20.0, 0.0],
            }),
        }
    }

    #[test]
    fn a_packet_with_a_known_checksum_parses_to_its_fields() {
        let b = build(&sample());
        assert_eq!(b.len(), 16 + 148 + 8);
        // The checksum is the byte sum of everything before its option.
        let sum = u32_at(&b, b.len() - 4);
        assert_eq!(sum, checksum(&b[..b.len() - 8]));
        let nav = parse(&b).unwrap();
        assert_eq!(nav, sample());
        assert_eq!(nav.demo.unwrap().ctrl_state, CtrlState::Hovering);
    }

    #[test]
    fn bad_checksum_truncation_and_garbage_are_rejected() {
        let mut b = build(&sample());
        b[20] ^= 0x01;
        assert!(matches!(parse(&b), Err(NavdataError::Checksum { .. })));
        let b = build(&sample());
        assert!(matches!(parse(&b[..60]), Err(NavdataError::Truncated(_))));
        assert!(matches!(parse(&b[..10]), Err(NavdataError::Truncated(10))));
        assert!(matches!(parse(&[0u8; 32]), Err(NavdataError::Header(0))));
        let mut zero = build(&sample());
        zero[18] = 0;
        zero[19] = 0;
        assert!(matches!(parse(&zero), Err(NavdataError::OptionSize { .. })));
        assert_eq!(parse(&b[..16 + 148]), Err(NavdataError::NoChecksum));
    }

    #[test]
    fn a_demo_option_too_short_for_its_fields_is_rejected_not_read_past() {
        // Found by `cargo fuzz run navdata`: a 36-byte demo option at the end of the
        // packet made the speeds be read past the end (a panic on the navdata thread).
        let crash: [u8; 53] = [
            136, 119, 102, 85, 64, 4, 0, 0, 1, 0, 0, 0, 0, 64, 0, 0, 0, 0, 37, 0, 0, 0, 2, 0, 136,
            119, 102, 85, 64, 85, 64, 4, 0, 0, 11, 0, 0, 0, 0, 0, 0, 0, 0, 0, 148, 0, 0, 0, 2, 0,
            51, 252, 136,
        ];
        assert!(matches!(
            parse(&crash),
            Err(NavdataError::OptionSize { tag: 0, size: 37 })
        ));
        let mut short = build(&sample());
        short[18] = 39;
        assert!(matches!(
            parse(&short),
            Err(NavdataError::OptionSize { tag: 0, size: 39 })
        ));
    }
}
