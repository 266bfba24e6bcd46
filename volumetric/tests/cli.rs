//! The `volumetric` program: render a scene, measure it, and the error messages.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::path::Path;
use std::process::{Command, Output};

fn volumetric(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_volumetric"))
        .args(args)
        .output()
        .unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn dir(name: &str) -> std::path::PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn render_then_estimate() {
    let d = dir("render_then_estimate");
    let ds = d.to_str().unwrap();
    let truth = json(&volumetric(&[
        "render",
        "--out",
        ds,
        "--size",
        "0.5,0.35,0.3",
        "--distance",
        "1.4",
        "--tilt-deg",
        "30",
        "--yaw-deg",
        "15",
        "--seed",
        "5",
    ]));
    assert_eq!(truth["volume_cm3"].as_f64().unwrap().round(), 52500.0);
    assert!((truth["weight_kg"].as_f64().unwrap() - 8.75).abs() < 1e-9);
    for f in ["depth.png", "mask.png", "intrinsics.json", "truth.json"] {
        assert!(d.join(f).is_file(), "{f}");
    }
    let depth = d.join("depth.png");
    let mask = d.join("mask.png");
    let intr = d.join("intrinsics.json");
    let (depth, mask, intr) = (
        depth.to_str().unwrap(),
        mask.to_str().unwrap(),
        intr.to_str().unwrap(),
    );
    let out = volumetric(&[
        "estimate",
        "--depth",
        depth,
        "--mask",
        mask,
        "--intrinsics",
        intr,
    ]);
    let e = json(&out);
    // The keys, in the documented order.
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    let mut keys: Vec<(usize, &str)> = e
        .as_object()
        .unwrap()
        .keys()
        .map(|k| (text.find(&format!("\"{k}\"")).unwrap(), k.as_str()))
        .collect();
    keys.sort();
    let keys: Vec<&str> = keys.into_iter().map(|(_, k)| k).collect();
    assert_eq!(
        keys,
        [
            "length_m",
            "width_m",
            "height_m",
            "footprint_m2",
            "volume_m3",
            "volume_cm3",
            "weight_kg",
            "weight_uncertainty_kg",
            "valid_pixels"
        ]
    );
    // One line of JSON.
    assert_eq!(String::from_utf8(out.stdout).unwrap().lines().count(), 1);
    let w = e["weight_kg"].as_f64().unwrap();
    assert!((w - 8.75).abs() / 8.75 < 0.03, "{e}");
    assert!(e["weight_uncertainty_kg"].as_f64().unwrap() > 0.0);
    assert!((e["volume_cm3"].as_f64().unwrap() / 5000.0 - w * 6000.0 / 5000.0).abs() < 1e-9);

    // The factor and paper mode.
    let e5 = json(&volumetric(&[
        "estimate",
        "--depth",
        depth,
        "--mask",
        mask,
        "--intrinsics",
        intr,
        "--factor",
        "5000",
    ]));
    assert!((e5["weight_kg"].as_f64().unwrap() - w * 6000.0 / 5000.0).abs() < 1e-9);
    let dmax = truth["dmax_m"].as_f64().unwrap().to_string();
    let p = json(&volumetric(&[
        "estimate",
        "--depth",
        depth,
        "--mask",
        mask,
        "--intrinsics",
        intr,
        "--mode",
        "paper",
        "--dmax",
        &dmax,
    ]));
    assert!(p["weight_kg"].as_f64().unwrap() > 0.0);
    // A depth scale in tenths of a millimetre changes every length tenfold.
    let tenth = json(&volumetric(&[
        "estimate",
        "--depth",
        depth,
        "--mask",
        mask,
        "--intrinsics",
        intr,
        "--depth-scale",
        "0.0001",
    ]));
    assert!(
        (tenth["height_m"].as_f64().unwrap() * 10.0 - e["height_m"].as_f64().unwrap()).abs() < 1e-3
    );
}

#[test]
fn bad_input_names_the_file_and_fails() {
    let d = dir("bad_input");
    let ds = d.to_str().unwrap();
    json(&volumetric(&["render", "--out", ds, "--no-noise"]));
    let p = |f: &str| d.join(f).to_str().unwrap().to_owned();
    let fails = |args: &[&str], needle: &str| {
        let out = volumetric(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        assert!(out.stdout.is_empty());
    };
    let (depth, mask, intr) = (p("depth.png"), p("mask.png"), p("intrinsics.json"));
    // The mask given as depth.
    fails(
        &[
            "estimate",
            "--depth",
            &mask,
            "--mask",
            &mask,
            "--intrinsics",
            &intr,
        ],
        "mask.png: is L8; expected a 16-bit grey PNG",
    );
    // A missing file.
    fails(
        &[
            "estimate",
            "--depth",
            &p("nope.png"),
            "--mask",
            &mask,
            "--intrinsics",
            &intr,
        ],
        "nope.png: ",
    );
    // Not a PNG.
    fails(
        &[
            "estimate",
            "--depth",
            &intr,
            "--mask",
            &mask,
            "--intrinsics",
            &intr,
        ],
        "intrinsics.json: ",
    );
    // Intrinsics: a missing field, an unknown model, a bad focal length, the wrong size.
    std::fs::write(d.join("a.json"), r#"{"width":640}"#).unwrap();
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &p("a.json"),
        ],
        "a.json: missing field `height`",
    );
    std::fs::write(
        d.join("b.json"),
        r#"{"width":640,"height":480,"ppx":1,"ppy":1,"fx":600,"fy":600,"model":"fisheye"}"#,
    )
    .unwrap();
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &p("b.json"),
        ],
        "b.json: unknown variant `fisheye`",
    );
    std::fs::write(
        d.join("c.json"),
        r#"{"width":640,"height":480,"ppx":1,"ppy":1,"fx":-1,"fy":600}"#,
    )
    .unwrap();
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &p("c.json"),
        ],
        "c.json: invalid intrinsics: fx = -1",
    );
    std::fs::write(
        d.join("e.json"),
        r#"{"width":320,"height":240,"ppx":1,"ppy":1,"fx":600,"fy":600}"#,
    )
    .unwrap();
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &p("e.json"),
        ],
        "e.json: describes 320 x 240 images but",
    );
    // A mask of another size, an empty mask.
    image::GrayImage::new(10, 10)
        .save(d.join("small.png"))
        .unwrap();
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &p("small.png"),
            "--intrinsics",
            &intr,
        ],
        "small.png: is 10 x 10 but",
    );
    image::GrayImage::new(640, 480)
        .save(d.join("empty.png"))
        .unwrap();
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &p("empty.png"),
            "--intrinsics",
            &intr,
        ],
        "the mask selects no pixel",
    );
    // Options.
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &intr,
            "--mode",
            "guess",
        ],
        "--mode: ",
    );
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &intr,
            "--mode",
            "paper",
        ],
        "Dmax",
    );
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &intr,
            "--factor=-3",
        ],
        "factor_cm3_per_kg",
    );
    fails(
        &[
            "estimate",
            "--depth",
            &depth,
            "--mask",
            &mask,
            "--intrinsics",
            &intr,
            "--depth-scale",
            "0",
        ],
        "--depth-scale",
    );
    fails(
        &["render", "--out", ds, "--size", "0.1,0.2"],
        "--size needs three numbers",
    );
}
