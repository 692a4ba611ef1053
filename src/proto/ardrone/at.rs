//! AT commands: the AR.Drone's control language. ASCII, `AT*NAME=<seq>[,arg...]\r`,
//! several to a datagram but none split, at most 1024 bytes a datagram. Floats travel as
//! their IEEE-754 bits read as a signed 32-bit integer.

use crate::drone::Stick;

/// The bits the SDK advises setting in every `AT*REF` (18, 20, 22, 24 and 28).
pub(crate) const REF_BASE: u32 = 0x1154_0000;
/// `AT*REF` bit 9: take off (1) or land (0).
pub const REF_TAKEOFF_BIT: u32 = 1 << 9;
/// `AT*REF` bit 8: the emergency toggle.
pub const REF_EMERGENCY_BIT: u32 = 1 << 8;
/// The largest datagram the drone reads.
pub(crate) const MAX_DATAGRAM: usize = 1024;

/// A float as the AT protocol sends it: its bits as a signed 32-bit integer.
pub(crate) fn float_arg(v: f32) -> i32 {
    v.to_bits() as i32
}

/// The float an AT integer argument carries.
pub(crate) fn arg_float(v: i32) -> f32 {
    f32::from_bits(v as u32)
}

/// One AT command.
#[derive(Debug, Clone, PartialEq)]
pub enum At {
    /// Take off, land or toggle emergency: the `AT*REF` value.
    Ref(u32),
    /// Progressive command (`flag` bit 0 set) or hover (flag 0): roll, pitch, gaz, yaw in
    /// [-1, 1]; roll + right, pitch - forward, gaz + up, yaw + clockwise.
    Pcmd {
        /// 1: use the arguments; 0: hover.
        flag: i32,
        /// Roll.
        roll: f32,
        /// Pitch.
        pitch: f32,
        /// Vertical speed.
        gaz: f32,
        /// Yaw rate.
        yaw: f32,
    },
    /// Flat trim (on the ground).
    Ftrim,
    /// Set a configuration key.
    Config(String, String),
    /// Reset the communication watchdog.
    Comwdg,
    /// Control mode (5, 0: acknowledge a configuration).
    Ctrl(i32, i32),
}

impl At {
    /// The `AT*REF` value for landing (and for normal flight after take-off).
    pub fn land() -> At {
        At::Ref(REF_BASE)
    }

    /// The `AT*REF` value for take-off.
    pub fn takeoff() -> At {
        At::Ref(REF_BASE | REF_TAKEOFF_BIT)
    }

    /// The `AT*REF` value that toggles emergency.
    pub fn emergency() -> At {
        At::Ref(REF_BASE | REF_EMERGENCY_BIT)
    }

    /// The `AT*PCMD` that flies `stick` (the hover flag for a centred stick). The
    /// drone's pitch is positive nose up, the stick's forward.
    pub fn pcmd(stick: Stick) -> At {
        if stick.is_hover() {
            return At::Pcmd {
                flag: 0,
                roll: 0.0,
                pitch: 0.0,
                gaz: 0.0,
                yaw: 0.0,
            };
        }
        At::Pcmd {
            flag: 1,
            roll: stick.roll as f32,
            pitch: -stick.pitch as f32,
            gaz: stick.throttle as f32,
            yaw: stick.yaw as f32,
        }
    }

    /// The stick an `AT*PCMD` flies (the drone's reading of `pcmd`); `None` for any
    /// other command.
    pub fn stick(&self) -> Option<Stick> {
        let At::Pcmd {
            flag,
            roll,
            pitch,
            gaz,
            yaw,
        } = *self
        else {
            return None;
        };
        Some(if flag & 1 == 0 {
            Stick::HOVER
        } else {
            Stick {
                throttle: gaz as f64,
                roll: roll as f64,
                yaw: yaw as f64,
                pitch: -pitch as f64,
            }
        })
    }

    /// The command text with sequence number `seq`.
    pub fn encode(&self, seq: u32) -> String {
        match self {
            At::Ref(v) => format!("AT*REF={seq},{v}\r"),
            At::Pcmd {
                flag,
                roll,
                pitch,
                gaz,
                yaw,
            } => format!(
                "AT*PCMD={seq},{flag},{},{},{},{}\r",
                float_arg(*roll),
                float_arg(*pitch),
                float_arg(*gaz),
                float_arg(*yaw)
            ),
            At::Ftrim => format!("AT*FTRIM={seq}\r"),
            At::Config(k, v) => format!("AT*CONFIG={seq},\"{k}\",\"{v}\"\r"),
            At::Comwdg => format!("AT*COMWDG={seq}\r"),
            At::Ctrl(a, b) => format!("AT*CTRL={seq},{a},{b}\r"),
        }
    }
}

/// Why a datagram's command was not understood.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AtError {
    /// Not `AT*NAME=...`.
    #[error("not an AT command: {0:?}")]
    Syntax(String),
    /// An argument that is not a number where one is needed.
    #[error("bad argument in {0:?}")]
    Argument(String),
}

/// Parses the commands of one datagram (the emulator's side): each with its sequence
/// number. Commands it does not know are returned as errors and the rest still parse.
pub fn parse(datagram: &[u8]) -> Vec<Result<(u32, At), AtError>> {
    let text = String::from_utf8_lossy(datagram);
    text.split('\r')
        .filter(|c| !c.trim().is_empty())
        .map(parse_one)
        .collect()
}

fn parse_one(cmd: &str) -> Result<(u32, At), AtError> {
    let cmd = cmd.trim_matches(['\n', ' ']);
    let rest = cmd
        .strip_prefix("AT*")
        .ok_or_else(|| AtError::Syntax(cmd.to_string()))?;
    let (name, args) = rest
        .split_once('=')
        .ok_or_else(|| AtError::Syntax(cmd.to_string()))?;
    let parts: Vec<&str> = args.split(',').collect();
    let bad = || AtError::Argument(cmd.to_string());
    let int = |i: usize| -> Result<i64, AtError> {
        parts
            .get(i)
            .ok_or_else(bad)?
            .trim()
            .parse::<i64>()
            .map_err(|_| bad())
    };
    let seq = u32::try_from(int(0)?).map_err(|_| bad())?;
    let at = match name {
        "REF" => At::Ref(u32::try_from(int(1)?).map_err(|_| bad())?),
        "PCMD" | "PCMD_MAG" => {
            let f = |i| {
                int(i)
                    .and_then(|v| i32::try_from(v).map_err(|_| bad()))
                    .map(arg_float)
            };
            At::Pcmd {
                flag: i32::try_from(int(1)?).map_err(|_| bad())?,
                roll: f(2)?,
                pitch: f(3)?,
                gaz: f(4)?,
                yaw: f(5)?,
            }
        }
        "FTRIM" => At::Ftrim,
        "COMWDG" => At::Comwdg,
        "CTRL" => At::Ctrl(
            i32::try_from(int(1)?).map_err(|_| bad())?,
            i32::try_from(int(2).unwrap_or(0)).map_err(|_| bad())?,
        ),
        "CONFIG" => {
            let unq = |s: &str| s.trim().trim_matches('"').to_string();
            let (k, v) = (parts.get(1).ok_or_else(bad)?, parts.get(2).ok_or_else(bad)?);
            At::Config(unq(k), unq(v))
        }
        _ => return Err(AtError::Syntax(cmd.to_string())),
    };
    Ok((seq, at))
}

/// Numbers commands and packs them into datagrams of at most 1024 bytes.
#[derive(Debug, Default)]
pub struct Sequencer {
    next: u32,
}

impl Sequencer {
    /// Starts at 1 (which resets the drone's counter).
    pub fn new() -> Sequencer {
        Sequencer { next: 1 }
    }

    /// The datagrams carrying `cmds`, each command with the next sequence number.
    pub fn pack(&mut self, cmds: &[At]) -> Vec<Vec<u8>> {
        let mut out: Vec<Vec<u8>> = Vec::new();
        let mut cur = Vec::new();
        for c in cmds {
            let text = c.encode(self.next);
            self.next = self.next.wrapping_add(1).max(1);
            if cur.len() + text.len() > MAX_DATAGRAM && !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            cur.extend_from_slice(text.as_bytes());
        }
        if !cur.is_empty() {
            out.push(cur);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn published_float_vector() {
        assert_eq!(float_arg(-0.8), -1085485875);
        assert_eq!(float_arg(0.0), 0);
        assert_eq!(arg_float(-1085485875), -0.8);
    }

    #[test]
    fn published_ref_values() {
        assert_eq!(At::land(), At::Ref(290717696));
        assert_eq!(At::takeoff(), At::Ref(290718208));
        assert_eq!(At::emergency(), At::Ref(290717952));
        assert_eq!(At::takeoff().encode(7), "AT*REF=7,290718208\r");
    }

    #[test]
    fn commands_round_trip_and_garbage_is_an_error() {
        let cmds = [
            At::Pcmd {
                flag: 1,
                roll: 0.25,
                pitch: -0.8,
                gaz: 0.0,
                yaw: 1.0,
            },
            At::Config("general:navdata_demo".into(), "TRUE".into()),
            At::Ctrl(5, 0),
            At::Comwdg,
            At::Ftrim,
            At::land(),
        ];
        let mut seq = Sequencer::new();
        let grams = seq.pack(&cmds);
        assert_eq!(grams.len(), 1);
        let parsed: Vec<_> = parse(&grams[0]).into_iter().map(|r| r.unwrap()).collect();
        assert_eq!(parsed.len(), cmds.len());
        for (i, (s, at)) in parsed.iter().enumerate() {
            assert_eq!(*s, i as u32 + 1);
            assert_eq!(at, &cmds[i]);
        }
        let mixed = parse(b"AT*REF=9,290718208\rHELLO\rAT*PCMD=10,1,x,0,0,0\r");
        assert!(mixed[0].is_ok());
        assert!(matches!(mixed[1], Err(AtError::Syntax(_))));
        assert!(matches!(mixed[2], Err(AtError::Argument(_))));
    }

    #[test]
    fn datagrams_never_exceed_1024_bytes_nor_split_a_command() {
        let cmds: Vec<At> = (0..100)
            .map(|_| At::Config("video:bitrate".into(), "4000".into()))
            .collect();
        let grams = Sequencer::new().pack(&cmds);
        assert!(grams.len() > 1);
        let mut n = 0;
        for g in &grams {
            assert!(g.len() <= MAX_DATAGRAM);
            assert!(g.ends_with(b"\r"));
            n += parse(g).len();
        }
        assert_eq!(n, 100);
    }

    #[test]
    fn a_stick_goes_out_as_pcmd_and_comes_back_as_the_same_stick() {
        let stick = Stick {
            throttle: 0.25,
            roll: -0.5,
            yaw: 0.75,
            pitch: 1.0,
        };
        let pcmd = At::pcmd(stick);
        // Forward is nose down: the drone's pitch is negative.
        assert!(matches!(pcmd, At::Pcmd { flag: 1, pitch, .. } if pitch == -1.0));
        assert_eq!(pcmd.stick(), Some(stick));
        assert!(matches!(At::pcmd(Stick::HOVER), At::Pcmd { flag: 0, .. }));
        assert_eq!(At::pcmd(Stick::HOVER).stick(), Some(Stick::HOVER));
        assert_eq!(At::Ftrim.stick(), None);
    }
}
