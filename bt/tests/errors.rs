//! Error reports: a wrapped error's text appears once in the whole chain.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::error::Error as _;

use hrc_bt::{Error, Registry, TreeDocument};

/// The error and its sources, joined as a `{:#}`-style report does.
fn chain(e: &Error) -> Vec<String> {
    let mut out = vec![e.to_string()];
    let mut source = e.source();
    while let Some(s) = source {
        out.push(s.to_string());
        source = s.source();
    }
    out
}

fn assert_no_repeat(parts: &[String]) {
    for (k, part) in parts.iter().enumerate().skip(1) {
        for outer in &parts[..k] {
            assert!(!outer.contains(part.as_str()), "{outer:?} repeats {part:?}");
        }
    }
}

#[test]
fn a_script_error_is_reported_once() {
    let xml = r#"<root BTCPP_format="4"><BehaviorTree ID="M">
        <Script code="x := missing + 1"/>
    </BehaviorTree></root>"#;
    let mut tree = Registry::new().create_tree_from_text(xml, None).unwrap();
    let e = tree.tick_exactly_once().unwrap_err();
    assert!(matches!(e, Error::Script { .. }), "{e:?}");
    let parts = chain(&e);
    assert_eq!(parts.len(), 2, "{parts:?}");
    assert!(parts[1].contains("missing"), "{parts:?}");
    assert_no_repeat(&parts);
}

#[test]
fn an_io_error_is_reported_once() {
    let e = TreeDocument::from_file("/no/such/tree.xml").unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    let parts = chain(&e);
    assert_eq!(parts.len(), 2, "{parts:?}");
    assert!(parts[0].contains("/no/such/tree.xml"), "{parts:?}");
    assert_no_repeat(&parts);
}
