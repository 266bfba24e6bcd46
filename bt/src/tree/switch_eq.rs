//! Switch's case comparison (BT.CPP's `details::CheckStringEquality`).

use std::collections::HashMap;

/// BT.CPP's `details::CheckStringEquality` for Switch cases: equal strings,
/// or equal integers (enum names resolve), or reals within `f32::EPSILON`.
#[must_use]
pub fn check_string_equality(v1: &str, v2: &str, enums: &HashMap<String, i64>) -> bool {
    if v1 == v2 {
        return true;
    }
    let to_int = |s: &str| -> Option<i64> {
        if let Some(v) = enums.get(s) {
            return Some(*v);
        }
        prefix_int(s)
    };
    if let (Some(a), Some(b)) = (to_int(v1), to_int(v2))
        && a == b
    {
        return true;
    }
    if let (Some(a), Some(b)) = (prefix_real(v1), prefix_real(v2))
        && (a - b).abs() <= f64::from(f32::EPSILON)
    {
        return true;
    }
    false
}

/// Parses the longest integer prefix, as `std::from_chars` does.
fn prefix_int(s: &str) -> Option<i64> {
    let b = s.as_bytes();
    let mut end = usize::from(b.first() == Some(&b'-'));
    while b.get(end).is_some_and(u8::is_ascii_digit) {
        end += 1;
    }
    s.get(..end)?.parse().ok()
}

/// Parses the longest real prefix, as `std::from_chars` does.
fn prefix_real(s: &str) -> Option<f64> {
    (1..=s.len())
        .rev()
        .find_map(|end| s.get(..end).and_then(|p| p.parse::<f64>().ok()))
        .filter(|_| !s.starts_with('+') && !s.starts_with(' '))
}
