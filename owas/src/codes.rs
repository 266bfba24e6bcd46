//! The four OWAS codes (back, arms, legs, load), the four-digit posture code and the action
//! category.
//!
//! The wording of each code follows Karhu, Kansi and Kuorinka (1977) as reproduced by
//! Louhevaara and Suurnäkki (1992).

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};

/// The body part (or load) a code describes; used in errors and summaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum BodyPart {
    /// The back (trunk), codes 1-4.
    Back,
    /// The arms, codes 1-3.
    Arms,
    /// The legs, codes 1-7.
    Legs,
    /// The load or force handled, codes 1-3.
    Load,
}

impl fmt::Display for BodyPart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Back => "back",
            Self::Arms => "arms",
            Self::Legs => "legs",
            Self::Load => "load",
        })
    }
}

/// Defines one OWAS code enum with its validated constructor, numeric code, description and
/// `Display` (the digit).
macro_rules! owas_code {
    (
        $(#[$meta:meta])*
        $name:ident, $err:expr, $max:literal,
        $( $(#[$vmeta:meta])* $variant:ident = $value:literal => $text:literal ),+ $(,)?
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u8)]
        pub enum $name {
            $( $(#[$vmeta])* $variant = $value ),+
        }

        impl $name {
            /// Every code, in ascending order.
            pub const ALL: [Self; $max] = [$(Self::$variant),+];

            /// The code from its number; out of range is an error naming the value.
            pub fn new(code: i64) -> Result<Self> {
                match code {
                    $( $value => Ok(Self::$variant), )+
                    _ => Err(($err)(code)),
                }
            }

            /// The numeric code as OWAS writes it.
            #[must_use]
            pub const fn code(self) -> u8 {
                self as u8
            }

            /// Zero-based index of the code (code - 1), for table lookups.
            #[must_use]
            pub const fn index(self) -> usize {
                self as usize - 1
            }

            /// The standard OWAS wording of this code.
            #[must_use]
            pub const fn description(self) -> &'static str {
                match self {
                    $( Self::$variant => $text ),+
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}", self.code())
            }
        }

        impl TryFrom<u8> for $name {
            type Error = Error;
            fn try_from(code: u8) -> Result<Self> {
                Self::new(i64::from(code))
            }
        }

        impl From<$name> for u8 {
            fn from(code: $name) -> u8 {
                code.code()
            }
        }

        #[cfg(feature = "serde")]
        #[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
        impl serde::Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
                s.serialize_u8(self.code())
            }
        }

        #[cfg(feature = "serde")]
        #[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
                let code = <i64 as serde::Deserialize>::deserialize(d)?;
                Self::new(code).map_err(serde::de::Error::custom)
            }
        }
    };
}

owas_code! {
    /// OWAS back (trunk) posture, codes 1-4.
    Back, |value| Error::CodeOutOfRange { part: BodyPart::Back, value, max: 4 }, 4,
    /// 1: straight.
    Straight = 1 => "straight",
    /// 2: bent forward or backward.
    Bent = 2 => "bent forward or backward",
    /// 3: twisted or bent sideways.
    Twisted = 3 => "twisted or bent sideways",
    /// 4: bent and twisted, or bent forward and sideways.
    BentAndTwisted = 4 => "bent and twisted, or bent forward and sideways",
}

owas_code! {
    /// OWAS arms posture, codes 1-3. "At or above shoulder level" means the elbow or the wrist.
    Arms, |value| Error::CodeOutOfRange { part: BodyPart::Arms, value, max: 3 }, 3,
    /// 1: both arms below shoulder level.
    BothBelow = 1 => "both arms below shoulder level",
    /// 2: one arm at or above shoulder level.
    OneAtOrAbove = 2 => "one arm at or above shoulder level",
    /// 3: both arms at or above shoulder level.
    BothAtOrAbove = 3 => "both arms at or above shoulder level",
}

owas_code! {
    /// OWAS legs posture, codes 1-7.
    Legs, |value| Error::CodeOutOfRange { part: BodyPart::Legs, value, max: 7 }, 7,
    /// 1: sitting.
    Sitting = 1 => "sitting",
    /// 2: standing on two straight legs.
    TwoStraight = 2 => "standing on two straight legs",
    /// 3: standing on one straight leg.
    OneStraight = 3 => "standing on one straight leg",
    /// 4: standing or squatting on two bent legs.
    TwoBent = 4 => "standing or squatting on two bent legs",
    /// 5: standing or squatting on one bent leg.
    OneBent = 5 => "standing or squatting on one bent leg",
    /// 6: kneeling on one or both knees.
    Kneeling = 6 => "kneeling on one or both knees",
    /// 7: walking or moving.
    Walking = 7 => "walking or moving",
}

owas_code! {
    /// OWAS load or force handled, codes 1-3; see [`Load::from_kg`].
    Load, |value| Error::CodeOutOfRange { part: BodyPart::Load, value, max: 3 }, 3,
    /// 1: 10 kg or less.
    UpTo10Kg = 1 => "10 kg or less",
    /// 2: more than 10 kg and at most 20 kg.
    UpTo20Kg = 2 => "more than 10 kg and at most 20 kg",
    /// 3: more than 20 kg.
    Over20Kg = 3 => "more than 20 kg",
}

/// Upper bound (inclusive) of load code 1, in kilograms (OWAS: "10 kg or less").
pub const LOAD_CODE_1_MAX_KG: f64 = 10.0;
/// Upper bound (inclusive) of load code 2, in kilograms (OWAS: "10-20 kg"); heavier is code 3.
pub const LOAD_CODE_2_MAX_KG: f64 = 20.0;

impl Load {
    /// The load code for a mass in kilograms: `<= 10` is 1, `<= 20` is 2, `> 20` is 3.
    ///
    /// The boundaries are inclusive on the lighter side, as OWAS states them ("10 kg or less",
    /// "more than 20 kg"): exactly 10.0 kg is code 1 and exactly 20.0 kg is code 2. A negative
    /// or non-finite mass is [`Error::InvalidLoad`].
    pub fn from_kg(load_kg: f64) -> Result<Self> {
        if !load_kg.is_finite() || load_kg < 0.0 {
            Err(Error::InvalidLoad { load_kg })
        } else if load_kg <= LOAD_CODE_1_MAX_KG {
            Ok(Self::UpTo10Kg)
        } else if load_kg <= LOAD_CODE_2_MAX_KG {
            Ok(Self::UpTo20Kg)
        } else {
            Ok(Self::Over20Kg)
        }
    }
}

owas_code! {
    /// OWAS action category, 1-4: how urgently the posture needs corrective measures.
    ActionCategory, |value| Error::CategoryOutOfRange { value }, 4,
    /// 1: normal posture without harmful effect; no action required.
    NoAction = 1 => "no action required: normal posture without harmful effect",
    /// 2: some harmful effect; corrective actions required in the near future.
    NearFuture = 2 => "corrective actions required in the near future: posture has some harmful effect",
    /// 3: distinctly harmful effect; corrective actions as soon as possible.
    AsSoonAsPossible = 3 => "corrective actions as soon as possible: posture has a distinctly harmful effect",
    /// 4: extremely harmful effect; corrective actions immediately.
    Immediately = 4 => "corrective actions immediately: posture has an extremely harmful effect",
}

/// A complete OWAS observation: the four codes, written as four digits ("2141" is back 2,
/// arms 1, legs 4, load 1).
///
/// ```
/// use hrc_owas::{PostureCode, ActionCategory};
/// let code: PostureCode = "2141".parse()?;
/// assert_eq!(code.to_string(), "2141");
/// assert_eq!(code.action_category(), ActionCategory::AsSoonAsPossible);
/// # Ok::<(), hrc_owas::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PostureCode {
    /// Back posture.
    pub back: Back,
    /// Arms posture.
    pub arms: Arms,
    /// Legs posture.
    pub legs: Legs,
    /// Load handled.
    pub load: Load,
}

impl PostureCode {
    /// A posture code from its four parts.
    #[must_use]
    pub const fn new(back: Back, arms: Arms, legs: Legs, load: Load) -> Self {
        Self {
            back,
            arms,
            legs,
            load,
        }
    }

    /// A posture code from four numbers, each validated.
    pub fn from_digits(back: i64, arms: i64, legs: i64, load: i64) -> Result<Self> {
        Ok(Self::new(
            Back::new(back)?,
            Arms::new(arms)?,
            Legs::new(legs)?,
            Load::new(load)?,
        ))
    }

    /// Every one of the 4 x 3 x 7 x 3 = 252 codes, back slowest and load fastest.
    pub fn all() -> impl Iterator<Item = Self> {
        Back::ALL.into_iter().flat_map(|back| {
            Arms::ALL.into_iter().flat_map(move |arms| {
                Legs::ALL.into_iter().flat_map(move |legs| {
                    Load::ALL
                        .into_iter()
                        .map(move |load| Self::new(back, arms, legs, load))
                })
            })
        })
    }

    /// The action category from the standard OWAS table ([`crate::table`]).
    #[must_use]
    pub fn action_category(self) -> ActionCategory {
        crate::table::action_category(self)
    }
}

impl fmt::Display for PostureCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}{}{}", self.back, self.arms, self.legs, self.load)
    }
}

impl FromStr for PostureCode {
    type Err = Error;

    /// Parses exactly four ASCII digits, back-arms-legs-load, surrounding whitespace ignored.
    fn from_str(text: &str) -> Result<Self> {
        let invalid = |reason| Error::InvalidPostureCode {
            text: text.to_owned(),
            reason,
        };
        let digits = text.trim().as_bytes();
        let [b, a, l, w] = digits else {
            return Err(invalid(
                "expected exactly four digits (back, arms, legs, load)",
            ));
        };
        let digit = |c: &u8| {
            if c.is_ascii_digit() {
                Ok(i64::from(c - b'0'))
            } else {
                Err(invalid("expected only the digits 0-9"))
            }
        };
        Self::from_digits(digit(b)?, digit(a)?, digit(l)?, digit(w)?)
    }
}
