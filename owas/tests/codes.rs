//! Code types: validation, parsing and display, load boundaries.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly

use hrc_owas::{ActionCategory, Arms, Back, BodyPart, Error, Legs, Load, PostureCode};

#[test]
fn out_of_range_codes_name_the_value() {
    assert_eq!(
        Back::new(5),
        Err(Error::CodeOutOfRange {
            part: BodyPart::Back,
            value: 5,
            max: 4
        })
    );
    assert_eq!(
        Arms::new(0),
        Err(Error::CodeOutOfRange {
            part: BodyPart::Arms,
            value: 0,
            max: 3
        })
    );
    assert_eq!(
        Legs::new(8),
        Err(Error::CodeOutOfRange {
            part: BodyPart::Legs,
            value: 8,
            max: 7
        })
    );
    assert_eq!(
        Load::new(-1),
        Err(Error::CodeOutOfRange {
            part: BodyPart::Load,
            value: -1,
            max: 3
        })
    );
    assert_eq!(
        ActionCategory::new(9),
        Err(Error::CategoryOutOfRange { value: 9 })
    );
    let message = Legs::new(8).map_err(|e| e.to_string());
    assert_eq!(
        message,
        Err("legs code 8 is out of range (valid: 1..=7)".to_owned())
    );
}

#[test]
fn posture_code_parses_and_displays() -> hrc_owas::Result<()> {
    let code: PostureCode = "2141".parse()?;
    assert_eq!(
        code,
        PostureCode::new(Back::Bent, Arms::BothBelow, Legs::TwoBent, Load::UpTo10Kg)
    );
    assert_eq!(code.to_string(), "2141");
    assert_eq!(" 4373\n".parse::<PostureCode>()?.to_string(), "4373");
    Ok(())
}

#[test]
fn malformed_posture_codes_are_errors() {
    for bad in [
        "",
        "214",
        "21411",
        "2a41",
        "5141",
        "2041",
        "2181",
        "2144",
        "２１４１",
    ] {
        let err = bad.parse::<PostureCode>();
        assert!(err.is_err(), "{bad:?} parsed");
    }
    assert_eq!(
        "2181".parse::<PostureCode>(),
        Err(Error::CodeOutOfRange {
            part: BodyPart::Legs,
            value: 8,
            max: 7
        })
    );
}

#[test]
fn load_boundaries_are_inclusive_on_the_lighter_side() {
    assert_eq!(Load::from_kg(0.0), Ok(Load::UpTo10Kg));
    assert_eq!(Load::from_kg(10.0), Ok(Load::UpTo10Kg));
    assert_eq!(Load::from_kg(10.000_001), Ok(Load::UpTo20Kg));
    assert_eq!(Load::from_kg(20.0), Ok(Load::UpTo20Kg));
    assert_eq!(Load::from_kg(20.000_001), Ok(Load::Over20Kg));
    assert_eq!(
        Load::from_kg(-0.5),
        Err(Error::InvalidLoad { load_kg: -0.5 })
    );
    assert!(Load::from_kg(f64::NAN).is_err());
    assert!(Load::from_kg(f64::INFINITY).is_err());
}

#[test]
fn there_are_252_distinct_codes() {
    let all: std::collections::BTreeSet<_> = PostureCode::all().map(|c| c.to_string()).collect();
    assert_eq!(all.len(), 252);
    assert_eq!(all.first().map(String::as_str), Some("1111"));
    assert_eq!(all.last().map(String::as_str), Some("4373"));
}

#[test]
fn categories_have_their_standard_meaning() {
    assert!(
        ActionCategory::NoAction
            .description()
            .starts_with("no action required")
    );
    assert!(
        ActionCategory::Immediately
            .description()
            .contains("immediately")
    );
    assert_eq!(
        Legs::Kneeling.description(),
        "kneeling on one or both knees"
    );
    assert_eq!(ActionCategory::ALL.map(ActionCategory::code), [1, 2, 3, 4]);
}
