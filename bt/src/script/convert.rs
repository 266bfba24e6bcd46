//! Conversions between values, as BehaviorTree.CPP's `Any` and
//! `convertFromString<T>` do them.

use std::borrow::Cow;
use std::fmt;

use super::value::{Env, ScriptError, Value, ValueKind};

/// An error message; most are fixed texts.
pub(super) type Msg = Cow<'static, str>;

/// `f32::EPSILON`, the tolerance of `==` / `!=` between numbers.
pub(super) const EQ_EPSILON: f64 = f32::EPSILON as f64;

/// 2^63 as a double, the first value past `i64::MAX`.
const TWO_POW_63: f64 = 9_223_372_036_854_775_808.0;

pub(super) const ERR_EMPTY_CAST: &str = "Any::cast failed because it is empty";
pub(super) const ERR_STRING_TO_NUMBER: &str = "Any failed string to number conversion";
const ERR_NEGATIVE: &str = "Value is negative and can't be converted to unsigned";
const ERR_IMPLICIT_BOOL: &str = "Implicit casting to bool is not allowed";
const ERR_STRING_TO_BOOL: &str =
    "[Any::convert]: no known safe conversion between [std::string] and [bool]";
pub(super) const ERR_FLOAT_TO_INT: &str = "Invalid floating point to integer conversion";

/// Parses the number at the start of `s` like C++ `std::stod`, which is what
/// BehaviorTree.CPP uses to read a string as a double: leading whitespace is
/// skipped, then an optional sign and a decimal number (`12`, `1.5`, `.5`,
/// `5.`, `1e3`), a hexadecimal one (`0x1F`, `0x1p3`), `inf` / `infinity` or
/// `nan` (any case) is read, and whatever follows is ignored (`"3abc"` is 3).
/// `None` when there is no number, or when it is out of range (overflowing to
/// infinity or underflowing to zero or a subnormal, where `stod` throws).
pub fn string_to_double(s: &str) -> Option<f64> {
    let b = s.as_bytes();
    let mut i = 0;
    while b
        .get(i)
        .is_some_and(|c| matches!(c, b' ' | b'\t' | b'\n' | 0x0b | 0x0c | b'\r'))
    {
        i += 1;
    }
    let start = i;
    let negative = match b.get(i) {
        Some(b'-') => {
            i += 1;
            true
        }
        Some(b'+') => {
            i += 1;
            false
        }
        _ => false,
    };
    let sign = if negative { -1.0 } else { 1.0 };
    let rest = b.get(i..).unwrap_or(&[]);
    if starts_with_ignore_case(rest, b"inf") {
        return Some(sign * f64::INFINITY);
    }
    if starts_with_ignore_case(rest, b"nan") {
        return Some(if negative { -f64::NAN } else { f64::NAN });
    }
    if rest.first() == Some(&b'0')
        && matches!(rest.get(1), Some(b'x' | b'X'))
        && (rest.get(2).is_some_and(u8::is_ascii_hexdigit)
            || (rest.get(2) == Some(&b'.') && rest.get(3).is_some_and(u8::is_ascii_hexdigit)))
    {
        return parse_hex_float(rest.get(2..).unwrap_or(&[])).map(|v| sign * v);
    }
    // Decimal: digits [. digits] [e [sign] digits], with at least one digit.
    let mut j = i;
    let mut digits = 0usize;
    let mut nonzero = false;
    while let Some(c) = b.get(j).filter(|c| c.is_ascii_digit()) {
        nonzero |= *c != b'0';
        digits += 1;
        j += 1;
    }
    if b.get(j) == Some(&b'.') {
        j += 1;
        while let Some(c) = b.get(j).filter(|c| c.is_ascii_digit()) {
            nonzero |= *c != b'0';
            digits += 1;
            j += 1;
        }
    }
    if digits == 0 {
        return None;
    }
    if matches!(b.get(j), Some(b'e' | b'E')) {
        let mut k = j + 1;
        if matches!(b.get(k), Some(b'+' | b'-')) {
            k += 1;
        }
        if b.get(k).is_some_and(u8::is_ascii_digit) {
            while b.get(k).is_some_and(u8::is_ascii_digit) {
                k += 1;
            }
            j = k;
        }
    }
    let text = s.get(start..j)?;
    let value: f64 = text.parse().ok()?;
    in_range(value, nonzero)
}

/// `stod` reports `ERANGE` as an error: overflow to infinity, and underflow
/// to zero or to a subnormal number.
fn in_range(value: f64, nonzero_digits: bool) -> Option<f64> {
    if value.is_infinite() || (nonzero_digits && (value == 0.0 || value.is_subnormal())) {
        None
    } else {
        Some(value)
    }
}

fn starts_with_ignore_case(s: &[u8], prefix: &[u8]) -> bool {
    s.get(..prefix.len())
        .is_some_and(|head| head.eq_ignore_ascii_case(prefix))
}

/// The value of `hex[.hex][p[sign]dec]` (after `0x`).
fn parse_hex_float(b: &[u8]) -> Option<f64> {
    let mut mantissa: u64 = 0;
    let mut exponent: i64 = 0;
    let mut sticky = false;
    let mut nonzero = false;
    let mut i = 0;
    let mut seen_point = false;
    loop {
        match b.get(i) {
            Some(b'.') if !seen_point => seen_point = true,
            Some(c) if c.is_ascii_hexdigit() => {
                let digit = u64::from(hex_digit(*c));
                nonzero |= digit != 0;
                if mantissa >> 60 == 0 {
                    mantissa = (mantissa << 4) | digit;
                    if seen_point {
                        exponent -= 4;
                    }
                } else {
                    sticky |= digit != 0;
                    if !seen_point {
                        exponent += 4;
                    }
                }
            }
            _ => break,
        }
        i += 1;
    }
    if matches!(b.get(i), Some(b'p' | b'P')) {
        let mut k = i + 1;
        let negative = match b.get(k) {
            Some(b'-') => {
                k += 1;
                true
            }
            Some(b'+') => {
                k += 1;
                false
            }
            _ => false,
        };
        if b.get(k).is_some_and(u8::is_ascii_digit) {
            let mut e: i64 = 0;
            while let Some(c) = b.get(k).filter(|c| c.is_ascii_digit()) {
                e = e.saturating_mul(10).saturating_add(i64::from(*c - b'0'));
                k += 1;
            }
            exponent = exponent.saturating_add(if negative { -e } else { e });
        }
    }
    if sticky {
        mantissa |= 1;
    }
    // u64 -> f64 rounds to nearest; scaling by a power of two is exact unless
    // the result leaves the normal range, which is an error anyway.
    #[allow(clippy::cast_precision_loss)]
    let mut value = mantissa as f64;
    let mut e = exponent.clamp(-2200, 2200);
    while e > 0 {
        let step = e.min(1000);
        value *= 2f64.powi(step as i32);
        e -= step;
    }
    while e < 0 {
        let step = (-e).min(1000);
        value /= 2f64.powi(step as i32);
        e += step;
    }
    in_range(value, nonzero)
}

fn hex_digit(c: u8) -> u8 {
    match c {
        b'0'..=b'9' => c - b'0',
        b'a'..=b'f' => c - b'a' + 10,
        b'A'..=b'F' => c - b'A' + 10,
        _ => 0,
    }
}

/// Converts a string to a number the way BehaviorTree.CPP does when a script
/// compares a string with a number (`x == 3` where `x` holds `"3"`), or
/// assigns a string to a free numeric entry: `"true"` is 1, `"false"` is 0,
/// the name of a registered enum is its value, anything else is read with
/// [`string_to_double`](super::string_to_double) (so `" 3"`, `"3abc"`, `"0x1F"`, `"1e3"` work, and
/// `"abc"`, `""`, `"True"` are errors).
///
/// BehaviorTree.CPP does not convert a string entry when it is read: `x + 1`
/// with `x` holding `"3"` is an error ("Operation not permitted"), and
/// `x ? a : b` reads `x` with [`string_to_double`](super::string_to_double) only.
///
/// # Errors
///
/// [`ScriptError::Eval`] ("Any failed string to number conversion") when the
/// string is none of these.
pub fn string_to_number(s: &str, env: &dyn Env) -> Result<f64, ScriptError> {
    string_to_number_impl(s, env).map_err(|m| ScriptError::Eval {
        message: m.into_owned(),
    })
}

pub(super) fn string_to_number_impl(s: &str, env: &dyn Env) -> Result<f64, Msg> {
    match s {
        "true" => return Ok(1.0),
        "false" => return Ok(0.0),
        _ => {}
    }
    if let Some(v) = env.enum_value(s) {
        return Ok(i64_to_f64_lossy(v));
    }
    string_to_double(s).ok_or(Cow::Borrowed(ERR_STRING_TO_NUMBER))
}

/// Converts a string into a value of `kind` as BehaviorTree.CPP's
/// `convertFromString<T>` does for a typed port or entry (this is what a
/// script's `x := '5'` does when `x` is a typed entry, and what a node reading
/// a typed input port from an entry holding a string gets):
///
/// * `Int`: an optional `-` and decimal digits at the very start (no leading
///   space or `+`); what follows is ignored (`"7.5"` is 7, `"0x1F"` is 0);
/// * `Double`: [`string_to_double`](super::string_to_double);
/// * `Bool`: `true` / `TRUE` / `True` / `1` or `false` / `FALSE` / `False` / `0`;
/// * `Str`: the string itself.
///
/// # Errors
///
/// [`ScriptError::Eval`] with BehaviorTree.CPP's message when the string
/// does not convert (or, for `Int`, does not fit an `i64`).
pub fn convert_from_string(s: &str, kind: ValueKind) -> Result<Value, ScriptError> {
    convert_from_string_impl(s, kind).map_err(|m| ScriptError::Eval {
        message: m.into_owned(),
    })
}

pub(super) fn convert_from_string_impl(s: &str, kind: ValueKind) -> Result<Value, Msg> {
    match kind {
        ValueKind::Str => Ok(Value::Str(s.to_owned())),
        ValueKind::Double => string_to_double(s)
            .map(Value::Double)
            .ok_or(Cow::Borrowed("stod")),
        ValueKind::Bool => match s {
            "true" | "TRUE" | "True" | "1" => Ok(Value::Bool(true)),
            "false" | "FALSE" | "False" | "0" => Ok(Value::Bool(false)),
            _ => Err(Cow::Borrowed(
                "convertFromString(): invalid bool conversion",
            )),
        },
        ValueKind::Int => parse_int_prefix(s).map(Value::Int),
    }
}

/// `std::from_chars` for `i64`.
fn parse_int_prefix(s: &str) -> Result<i64, Msg> {
    let b = s.as_bytes();
    let (negative, digits_start) = if b.first() == Some(&b'-') {
        (true, 1)
    } else {
        (false, 0)
    };
    let mut end = digits_start;
    while b.get(end).is_some_and(u8::is_ascii_digit) {
        end += 1;
    }
    if end == digits_start {
        return Err(Cow::Owned(format!("Can't convert string [{s}] to integer")));
    }
    let mut value: i64 = 0;
    for c in b.get(digits_start..end).unwrap_or(&[]) {
        let digit = i64::from(*c - b'0');
        let next = value.checked_mul(10).and_then(|v| {
            if negative {
                v.checked_sub(digit)
            } else {
                v.checked_add(digit)
            }
        });
        match next {
            Some(v) => value = v,
            None => {
                return Err(Cow::Owned(format!(
                    "Value out of bound when converting [{s}] to integer"
                )));
            }
        }
    }
    Ok(value)
}

/// `i64 as f64` for values known to be small enough.
#[allow(clippy::cast_precision_loss)]
pub(super) fn i64_to_f64_lossy(v: i64) -> f64 {
    v as f64
}

/// The largest integer magnitude `Any::cast<double>()` accepts, 2^53 - 1
/// (BehaviorTree.CPP refuses 2^53 itself, although a double holds it).
const MAX_EXACT_INT: u64 = (1 << f64::MANTISSA_DIGITS) - 1;

/// `Any::cast<double>()` of an integer: magnitude up to 2^53 - 1, or an error.
pub(super) fn int_to_double(v: i64) -> Result<f64, Msg> {
    if v.unsigned_abs() <= MAX_EXACT_INT {
        Ok(i64_to_f64_lossy(v))
    } else {
        Err(Cow::Owned(format!(
            "Loss of precision when converting a large integer number to floating point:{v}"
        )))
    }
}

/// `Any::cast<int64_t>()` of a double: only integral values in range.
pub(super) fn double_to_int(d: f64) -> Option<i64> {
    if d.is_nan() || !(-TWO_POW_63..=TWO_POW_63).contains(&d) || d.fract() != 0.0 {
        return None;
    }
    Some(truncate_like_x86(d))
}

/// C++ `static_cast<int64_t>(double)` on x86-64: truncation towards zero,
/// with `i64::MIN` for NaN and for values out of range.
#[allow(clippy::cast_possible_truncation)]
pub(super) fn truncate_like_x86(d: f64) -> i64 {
    if d.is_nan() || !(-TWO_POW_63..TWO_POW_63).contains(&d) {
        i64::MIN
    } else {
        d as i64
    }
}

/// `Any::cast<double>()` of a number (`Bool` is 0 or 1).
pub(super) fn number_to_double(v: &Value) -> Result<f64, Msg> {
    match v {
        Value::Double(d) => Ok(*d),
        Value::Int(i) => int_to_double(*i),
        Value::Bool(b) => Ok(if *b { 1.0 } else { 0.0 }),
        Value::Str(s) => string_to_double(s).ok_or(Cow::Borrowed(ERR_STRING_TO_NUMBER)),
        Value::Empty => Err(Cow::Borrowed(ERR_EMPTY_CAST)),
    }
}

/// `Any::cast<double>()` of any value.
pub(super) fn cast_double(v: &Value) -> Result<f64, Msg> {
    number_to_double(v)
}

/// `Any::cast<int64_t>()` of a number, `None` when not integral.
pub(super) fn number_to_int(v: &Value) -> Option<i64> {
    match v {
        Value::Int(i) => Some(*i),
        Value::Bool(b) => Some(i64::from(*b)),
        Value::Double(d) => double_to_int(*d),
        Value::Str(_) | Value::Empty => None,
    }
}

/// `Any::cast<bool>()`.
pub(super) fn cast_bool(v: &Value) -> Result<bool, Msg> {
    match v {
        Value::Bool(b) => Ok(*b),
        Value::Int(i) => match *i {
            0 => Ok(false),
            1 => Ok(true),
            i if i < 0 => Err(Cow::Borrowed(ERR_NEGATIVE)),
            _ => Err(Cow::Borrowed(ERR_IMPLICIT_BOOL)),
        },
        Value::Double(d) => {
            if *d < 0.0 {
                Err(Cow::Borrowed(ERR_NEGATIVE))
            } else {
                Ok(*d != 0.0)
            }
        }
        Value::Str(_) => Err(Cow::Borrowed(ERR_STRING_TO_BOOL)),
        Value::Empty => Err(Cow::Borrowed(ERR_EMPTY_CAST)),
    }
}

/// Writes a double like C++ `std::to_string(double)`, i.e. `printf("%f")`.
pub(super) fn write_double(f: &mut impl fmt::Write, d: f64) -> fmt::Result {
    if d.is_nan() {
        f.write_str(if d.is_sign_negative() { "-nan" } else { "nan" })
    } else if d.is_infinite() {
        f.write_str(if d < 0.0 { "-inf" } else { "inf" })
    } else {
        write!(f, "{d:.6}")
    }
}

/// Appends `Any::cast<std::string>()` of a number or string to `out`.
pub(super) fn append_string(out: &mut String, v: &Value) {
    use fmt::Write as _;
    // Writing into a String cannot fail.
    let _ = match v {
        Value::Str(s) => {
            out.push_str(s);
            Ok(())
        }
        Value::Int(i) => write!(out, "{i}"),
        Value::Bool(b) => {
            out.push(if *b { '1' } else { '0' });
            Ok(())
        }
        Value::Double(d) => write_double(out, *d),
        Value::Empty => Ok(()),
    };
}

impl Value {
    /// Whether this is a number for the scripting language: `Int`, `Double` or
    /// `Bool` (BehaviorTree.CPP stores booleans as integers).
    pub fn is_number(&self) -> bool {
        matches!(self, Value::Int(_) | Value::Double(_) | Value::Bool(_))
    }

    /// Whether this is a [`Value::Str`].
    pub fn is_string(&self) -> bool {
        matches!(self, Value::Str(_))
    }

    /// Whether this is [`Value::Empty`].
    pub fn is_empty(&self) -> bool {
        matches!(self, Value::Empty)
    }

    /// The name of the value's type, as used in error messages:
    /// `"empty"`, `"bool"`, `"int"`, `"double"` or `"string"`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Empty => "empty",
            Value::Bool(_) => "bool",
            Value::Int(_) => "int",
            Value::Double(_) => "double",
            Value::Str(_) => "string",
        }
    }

    /// The [`ValueKind`] of this value, `None` for [`Value::Empty`].
    pub fn kind(&self) -> Option<ValueKind> {
        match self {
            Value::Empty => None,
            Value::Bool(_) => Some(ValueKind::Bool),
            Value::Int(_) => Some(ValueKind::Int),
            Value::Double(_) => Some(ValueKind::Double),
            Value::Str(_) => Some(ValueKind::Str),
        }
    }

    /// Converts to `bool` exactly as BehaviorTree.CPP's `Any::cast<bool>()`,
    /// which is what `ScriptCondition` and the pre-conditions use: `Bool` as
    /// is; `Int` 0 or 1 only; `Double` non-negative (`0.0` is false, anything
    /// else, NaN included, is true); strings and negative numbers are errors.
    ///
    /// # Errors
    ///
    /// [`ScriptError::Eval`] with BehaviorTree.CPP's message for a value that
    /// does not convert (`2`, `-1`, `-0.5`, any string, `Empty`).
    pub fn to_bool(&self) -> Result<bool, ScriptError> {
        cast_bool(self).map_err(|message| ScriptError::Eval {
            message: message.into_owned(),
        })
    }

    /// Converts to `f64` as BehaviorTree.CPP's `Any::cast<double>()`: numbers
    /// (an integer beyond 2^53 that a double cannot hold exactly is an error),
    /// and strings parsed like C's `strtod` (see [`string_to_double`](super::string_to_double)).
    ///
    /// # Errors
    ///
    /// [`ScriptError::Eval`] for an integer of magnitude 2^53 or more, a
    /// string with no number at its start, and `Empty`.
    pub fn to_f64(&self) -> Result<f64, ScriptError> {
        cast_double(self).map_err(|message| ScriptError::Eval {
            message: message.into_owned(),
        })
    }
}

/// Formats like BehaviorTree.CPP's `Any::cast<std::string>()`: integers in
/// decimal, booleans as `1` / `0`, reals like C++ `std::to_string`
/// (`"%f"`: `1.500000`, `inf`, `nan`), strings as they are, `Empty` as nothing.
impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Empty => Ok(()),
            Value::Bool(b) => f.write_str(if *b { "1" } else { "0" }),
            Value::Int(i) => write!(f, "{i}"),
            Value::Double(d) => write_double(f, *d),
            Value::Str(s) => f.write_str(s),
        }
    }
}
