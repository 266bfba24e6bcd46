//! Readers for the metadata ultralytics writes into its ONNX exports.
//!
//! ultralytics stores Python literals as strings: `names` is a dict repr
//! (`{0: 'person', 1: 'bicycle'}`), `imgsz` and `kpt_shape` are list reprs
//! (`[640, 640]`, `[17, 3]`). These functions read exactly those forms and
//! reject anything else with the offending text, so a model exported by a
//! different tool fails loudly instead of getting wrong class names.

use crate::error::{Error, Result};

fn bad(key: &str, text: &str, why: &str) -> Error {
    Error::Output {
        output: format!("metadata '{key}'"),
        message: format!("{why} in {text:?}"),
    }
}

/// Parses a Python dict repr of class names, `{0: 'a', 1: "b's"}`, into a
/// list indexed by class id. The ids must be exactly `0..n` (any order).
///
/// # Errors
/// Not a dict of int keys to quoted strings, or ids with gaps or repeats.
pub fn parse_names(text: &str) -> Result<Vec<String>> {
    let key = "names";
    let chars: Vec<char> = text.trim().chars().collect();
    let mut i = 0usize;
    let at = |i: usize| chars.get(i).copied();
    let skip_ws = |i: &mut usize| {
        while at(*i).is_some_and(char::is_whitespace) {
            *i += 1;
        }
    };
    if at(0) != Some('{') {
        return Err(bad(key, text, "expected '{'"));
    }
    i += 1;
    let mut pairs: Vec<(usize, String)> = Vec::new();
    loop {
        skip_ws(&mut i);
        if at(i) == Some('}') {
            i += 1;
            break;
        }
        let start = i;
        while at(i).is_some_and(|c| c.is_ascii_digit()) {
            i += 1;
        }
        let id: usize = chars
            .get(start..i)
            .map(|s| s.iter().collect::<String>())
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad(key, text, "expected a class id"))?;
        skip_ws(&mut i);
        if at(i) != Some(':') {
            return Err(bad(key, text, "expected ':' after a class id"));
        }
        i += 1;
        skip_ws(&mut i);
        let quote = match at(i) {
            Some(q @ ('\'' | '"')) => q,
            _ => return Err(bad(key, text, "expected a quoted class name")),
        };
        i += 1;
        let mut name = String::new();
        loop {
            match at(i) {
                None => return Err(bad(key, text, "unterminated class name")),
                Some('\\') => {
                    let c = at(i + 1).ok_or_else(|| bad(key, text, "dangling '\\'"))?;
                    name.push(match c {
                        'n' => '\n',
                        't' => '\t',
                        other => other,
                    });
                    i += 2;
                }
                Some(c) if c == quote => {
                    i += 1;
                    break;
                }
                Some(c) => {
                    name.push(c);
                    i += 1;
                }
            }
        }
        pairs.push((id, name));
        skip_ws(&mut i);
        match at(i) {
            Some(',') => i += 1,
            Some('}') => {
                i += 1;
                break;
            }
            _ => return Err(bad(key, text, "expected ',' or '}'")),
        }
    }
    skip_ws(&mut i);
    if i != chars.len() {
        return Err(bad(key, text, "unexpected text after '}'"));
    }
    let mut names = vec![None; pairs.len()];
    for (id, name) in pairs {
        match names.get_mut(id) {
            Some(slot @ None) => *slot = Some(name),
            Some(Some(_)) => return Err(bad(key, text, &format!("class id {id} repeats"))),
            None => return Err(bad(key, text, &format!("class id {id} leaves a gap"))),
        }
    }
    names
        .into_iter()
        .map(|n| n.ok_or_else(|| bad(key, text, "class ids leave a gap")))
        .collect()
}

/// Parses a Python list repr of non-negative integers, `[640, 640]`.
///
/// # Errors
/// Not a bracketed, comma-separated list of integers.
pub fn parse_usize_list(key: &str, text: &str) -> Result<Vec<usize>> {
    let t = text.trim();
    let inner = t
        .strip_prefix('[')
        .and_then(|s| s.strip_suffix(']'))
        .or_else(|| t.strip_prefix('(').and_then(|s| s.strip_suffix(')')))
        .ok_or_else(|| bad(key, text, "expected a [..] list"))?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| bad(key, text, &format!("{s:?} is not a non-negative integer")))
        })
        .collect()
}
