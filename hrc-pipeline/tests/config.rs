#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
//! The configuration and scenario files: the example `hrc.toml`, the option tables and the
//! defaults block of `docs/configuration.md`, the tables and the example of
//! `docs/scenarios.md`, and the errors bad files give.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde_json::Value;

use hrc_pipeline::Error;
use hrc_pipeline::config::{Config, RobotConfig, RunMode, SourceConfig, TreeChoice};
use hrc_pipeline::launch::expected_frames;
use hrc_pipeline::owas::Layout;
use hrc_pipeline::robot::sim::{SimRobot, SimRobotLimits};
use hrc_pipeline::source::sim::Workcell;
use hrc_pipeline::source::sim::scenario::{BUILTIN, Scenario};

// ---------------------------------------------------------------------------------------------
// Helpers.

/// A path relative to the crate's folder.
fn crate_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn read(rel: &str) -> String {
    let path = crate_path(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn configuration_md() -> String {
    read("../docs/configuration.md")
}

fn scenarios_md() -> String {
    read("../docs/scenarios.md")
}

/// The first ```toml block after the line `heading`.
fn toml_block_after(doc: &str, heading: &str) -> String {
    let mut lines = doc.lines().skip_while(|l| l.trim() != heading);
    assert!(lines.next().is_some(), "no heading '{heading}'");
    let mut lines = lines.skip_while(|l| l.trim() != "```toml");
    assert!(lines.next().is_some(), "no ```toml block after '{heading}'");
    let block: Vec<&str> = lines.take_while(|l| l.trim() != "```").collect();
    block.join("\n") + "\n"
}

/// A commented-out assignment (`# key = value`) made live; other lines unchanged. This is how
/// the files show the options without a default value.
fn uncomment_options(text: &str) -> String {
    text.lines()
        .map(|line| {
            let Some(rest) = line.trim_start().strip_prefix("# ") else {
                return line.to_owned();
            };
            let key: String = rest
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if !key.is_empty() && rest[key.len()..].starts_with(" = ") {
                rest.to_owned()
            } else {
                line.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// The dotted paths of every leaf of a JSON object (arrays and nulls are leaves).
fn leaves(v: &Value, prefix: &str, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Object(map) => {
            for (k, v) in map {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(v, &path, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.clone());
        }
    }
}

/// Every option of the configuration with its default value (`null`: none).
fn default_options() -> BTreeMap<String, Value> {
    let mut out = BTreeMap::new();
    leaves(
        &serde_json::to_value(Config::default()).unwrap(),
        "",
        &mut out,
    );
    out
}

/// The key paths of a TOML text.
fn toml_keys(text: &str) -> BTreeSet<String> {
    let v: Value = toml::from_str(text).unwrap();
    let mut out = BTreeMap::new();
    leaves(&v, "", &mut out);
    out.into_keys().collect()
}

/// A table row of a documentation page: the key path and its default cell.
#[derive(Debug)]
struct Row {
    path: String,
    default: String,
}

/// The section a heading names: `` `[owas.posture]` `` is `owas.posture`, `` `[[tasks]]`
/// with `kind = "pick"` `` is `tasks.pick`, "Top level" is the top level; other headings
/// name none.
fn heading_section(line: &str) -> Option<String> {
    let text = line.trim_start_matches('#').trim();
    let between = |s: &str, open: &str, close: &str| {
        let start = s.find(open)? + open.len();
        let len = s[start..].find(close)?;
        Some(s[start..start + len].to_owned())
    };
    let mut name = if let Some(n) = between(text, "`[[", "]]`") {
        n
    } else if let Some(n) = between(text, "`[", "]`") {
        n
    } else if text.eq_ignore_ascii_case("top level") {
        return Some(String::new());
    } else {
        return None;
    };
    if let Some(kind) = between(text, "kind = \"", "\"") {
        name = format!("{name}.{kind}");
    }
    Some(name)
}

/// The option rows of every table under a section heading, outside code blocks: the first
/// cell is the key in backticks, the third its default.
fn doc_rows(doc: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    let mut section: Option<String> = None;
    let mut fenced = false;
    for line in doc.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        if line.starts_with('#') {
            section = heading_section(line);
            continue;
        }
        let Some(section) = &section else {
            continue;
        };
        if !line.starts_with("| `") {
            continue;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        assert!(cells.len() >= 5, "short table row: {line}");
        let key = cells[1].trim_matches('`');
        let path = if section.is_empty() {
            key.to_owned()
        } else {
            format!("{section}.{key}")
        };
        rows.push(Row {
            path,
            default: cells[3].to_owned(),
        });
    }
    rows
}

/// The value a default cell states: `none ...` is null, otherwise the first literal in
/// backticks, read as TOML.
fn cell_value(cell: &str) -> Option<Value> {
    if cell.starts_with("none") {
        return Some(Value::Null);
    }
    let start = cell.find('`')? + 1;
    let len = cell[start..].find('`')?;
    let literal = &cell[start..start + len];
    let v: Value = toml::from_str(&format!("v = {literal}"))
        .unwrap_or_else(|e| panic!("default `{literal}` is not a TOML value: {e}"));
    v.get("v").cloned()
}

/// JSON values equal, numbers compared as f64 (TOML `1.0` and the code's `1.0`).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b))
        }
        _ => a == b,
    }
}

fn config_error(text: &str) -> (String, String) {
    match Config::from_toml("test.toml", text) {
        Err(Error::Config { name, message }) => (name, message),
        Err(Error::Toml {
            kind: "configuration",
            name,
            source,
        }) => (name, source.to_string()),
        Err(Error::Invalid { what, source }) => (
            what.strip_prefix("configuration ")
                .unwrap_or(&what)
                .to_owned(),
            source.to_string(),
        ),
        Err(other) => panic!("{text:?}: not a configuration error: {other}"),
        Ok(c) => panic!("{text:?}: accepted: {c:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// The example configuration.

#[test]
fn example_file_is_the_default_in_fast_mode_with_progress() {
    let loaded = Config::load(&crate_path("hrc.toml")).unwrap().into_inner();
    // The file's only deliberate changes: fast mode and the progress bar, which is what
    // `hrc demo --fast` sets on top of the defaults.
    let mut expected = Config::default();
    expected.run.mode = RunMode::Fast;
    expected.run.progress = true;
    assert_eq!(loaded, expected);
    let SourceConfig::Sim(sim) = &loaded.source else {
        panic!("{:?}", loaded.source)
    };
    assert_eq!(sim.scenario, "paper");
    assert_eq!(loaded.run.out, PathBuf::from("hrc-report"));
}

#[test]
fn example_file_lists_every_option() {
    let text = read("hrc.toml");
    let live = uncomment_options(&text);
    let all: BTreeSet<String> = default_options().into_keys().collect();
    assert_eq!(
        toml_keys(&live),
        all,
        "hrc.toml does not list exactly the options"
    );
    // The commented-out options are real, optional keys of the right type.
    let c: Config = toml::from_str(&live).unwrap();
    assert!(c.source.seconds().is_some());
    assert!(c.volumetric.dmax_m.is_some());
    assert!(c.decision.weight_limit_kg.is_some());
    assert!(c.robot.home_m().is_some() && c.robot.container_m().is_some());
}

// ---------------------------------------------------------------------------------------------
// docs/configuration.md.

#[test]
fn documented_defaults_block_is_the_default() {
    let doc = configuration_md();
    let block = toml_block_after(&doc, "## All options with their defaults");
    let parsed = Config::from_toml("configuration.md", &block).unwrap();
    assert_eq!(parsed.into_inner(), Config::default());
    let live = uncomment_options(&block);
    let all: BTreeSet<String> = default_options().into_keys().collect();
    assert_eq!(
        toml_keys(&live),
        all,
        "the block does not list exactly the options"
    );
    let _: Config = toml::from_str(&live).unwrap();
}

#[test]
fn documented_tables_list_every_option_with_its_default() {
    let doc = configuration_md();
    let rows = doc_rows(&doc);
    let defaults = default_options();
    let documented: BTreeSet<String> = rows.iter().map(|r| r.path.clone()).collect();
    let all: BTreeSet<String> = defaults.keys().cloned().collect();
    let unknown: Vec<_> = documented.difference(&all).collect();
    let missing: Vec<_> = all.difference(&documented).collect();
    assert!(
        unknown.is_empty(),
        "documented keys that do not exist: {unknown:?}"
    );
    assert!(
        missing.is_empty(),
        "options without a table row: {missing:?}"
    );
    assert_eq!(
        rows.len(),
        documented.len(),
        "an option is documented twice"
    );
    for row in &rows {
        let stated = cell_value(&row.default)
            .unwrap_or_else(|| panic!("{}: no default in '{}'", row.path, row.default));
        let actual = &defaults[&row.path];
        assert!(
            same(&stated, actual),
            "{}: documented default {stated}, code {actual}",
            row.path
        );
    }
}

/// The recording example parses, lists exactly a recording's keys, and states the defaults.
#[test]
fn documented_recording_block_lists_a_recordings_keys() {
    let doc = configuration_md();
    let block = toml_block_after(&doc, "A recording's source table:");
    let live = uncomment_options(&block);
    let c: Config = toml::from_str(&live).unwrap();
    let mut expected = BTreeMap::new();
    leaves(
        &serde_json::json!({ "source": serde_json::to_value(&c.source).unwrap() }),
        "",
        &mut expected,
    );
    assert_eq!(toml_keys(&live), expected.into_keys().collect());
    let stated: Config = toml::from_str(&block).unwrap();
    let SourceConfig::Recording(r) = stated.source else {
        panic!("{:?}", stated.source)
    };
    assert_eq!(
        r.models,
        hrc_pipeline::config::ModelsConfig::with_pose(PathBuf::from("models/yolo11n-pose.onnx"))
    );
    assert_eq!(r.seconds, None);
}

/// docs/recording.md's configuration is one `hrc run` reads: a recording with its models.
#[test]
fn recording_md_configuration_parses() {
    let doc = read("../docs/recording.md");
    let start = doc.find("```toml\n").unwrap() + "```toml\n".len();
    let block = &doc[start..start + doc[start..].find("```").unwrap()];
    let c: Config = toml::from_str(block).unwrap();
    let SourceConfig::Recording(r) = &c.source else {
        panic!("{:?}", c.source)
    };
    assert_eq!(r.path, PathBuf::from("session"));
    assert_eq!(r.models.pose, PathBuf::from("models/yolo11n-pose.onnx"));
    assert!(r.models.segmentation.is_some() && r.models.slowonly.is_some());
    assert_eq!(c.run.mode, RunMode::Fast);
}

#[test]
fn documented_radians_are_the_stated_degrees() {
    let p = Config::default().owas.posture;
    assert_eq!(p.trunk_flexion_bent_rad, 0.349_065_850_398_865_9);
    assert!((p.trunk_flexion_bent_rad.to_degrees() - 20.0).abs() < 1e-12);
    assert!((p.knee_flexion_bent_rad.to_degrees() - 30.0).abs() < 1e-12);
    assert!((p.sitting_max_thigh_angle_rad.to_degrees() - 25.0).abs() < 1e-12);
    let RobotConfig::Sim(robot) = Config::default().robot;
    let l = robot.limits;
    assert!((l.shoulder_joint_speed_radps.to_degrees() - 120.0).abs() < 1e-12);
    assert!((l.elbow_joint_speed_radps.to_degrees() - 180.0).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Configuration errors.

#[test]
fn empty_file_is_the_default() {
    assert_eq!(
        Config::from_toml("empty", "").unwrap().into_inner(),
        Config::default()
    );
}

#[test]
fn unknown_keys_are_errors_naming_them() {
    for (text, key) in [
        ("[fatigue]\nthreshhold = 0.7\n", "threshhold"),
        ("[robots]\nkind = \"sim\"\n", "robots"),
        ("[owas.posture]\ntrunk_bent_rad = 0.3\n", "trunk_bent_rad"),
        (
            "[robot]\nkind = \"sim\"\n[robot.limits]\nspeed_mps = 0.3\n",
            "speed_mps",
        ),
        ("seed = 3\n", "seed"),
    ] {
        let (name, message) = config_error(text);
        assert_eq!(name, "test.toml");
        assert!(
            message.contains(key),
            "{text:?}: '{message}' does not name {key}"
        );
    }
}

#[test]
fn out_of_range_values_name_the_option() {
    for (text, option, detail) in [
        ("[fatigue]\nthreshold = 1.5\n", "fatigue.threshold", "1.5"),
        ("[fatigue]\nhold_s = -1.0\n", "fatigue.hold_s", "-1"),
        ("[decision]\ntick_hz = 0\n", "decision.tick_hz", "> 0"),
        (
            "[decision]\nstale_after_s = 0.0\n",
            "decision.stale_after_s",
            "> 0",
        ),
        (
            "[decision]\nweight_limit_kg = -2.0\n",
            "decision.weight_limit_kg",
            "-2",
        ),
        (
            "[decision]\nhuman_memory_s = -0.1\n",
            "decision.human_memory_s",
            ">= 0",
        ),
        (
            "[grasp]\ncontact_m = 0.2\nnear_m = 0.15\n",
            "grasp",
            "contact_m <= near_m",
        ),
        ("[grasp]\ndwell_s = 0.0\n", "grasp.dwell_s", "> 0"),
        (
            "[grasp]\ntarget_radius_m = 0.0\n",
            "grasp.target_radius_m",
            "> 0",
        ),
        ("[grasp]\njump_m = -0.5\n", "grasp.jump_m", "> 0"),
        (
            "[source]\nkind = \"sim\"\nseconds = 0.0\n",
            "source.seconds",
            "> 0",
        ),
        (
            "[tracking]\nlost_after_s = -1.0\n",
            "tracking.lost_after_s",
            "> 0",
        ),
        (
            "[skeleton]\nmax_gap_s = 3.0\n",
            "skeleton.max_gap_s",
            "[0, 2]",
        ),
        ("[run]\ncamera_queue = 0\n", "run", ">= 1"),
        ("[volumetric]\ndmax_m = -1.0\n", "volumetric.dmax_m", "> 0"),
        (
            "[volumetric]\nfactor_cm3_per_kg = 0.0\n",
            "volumetric.factor_cm3_per_kg",
            "> 0",
        ),
        (
            "[robot]\nkind = \"sim\"\nhome_m = [inf, 0.0, 1.0]\n",
            "robot.home_m",
            "must be finite",
        ),
        (
            "[robot]\nkind = \"sim\"\ncontainer_m = [0.0, nan, 0.8]\n",
            "robot.container_m",
            "must be finite",
        ),
        // The robot's limits are checked with the rest, named `robot.limits.NAME`.
        (
            "[robot]\nkind = \"sim\"\n[robot.limits]\ntool_speed_mps = 0.0\n",
            "robot.limits.tool_speed_mps",
            "> 0",
        ),
        (
            "[robot]\nkind = \"sim\"\n[robot.limits]\npayload_kg = -16.0\n",
            "robot.limits.payload_kg",
            "> 0",
        ),
        (
            "[robot]\nkind = \"sim\"\n[robot.limits]\nmount_height_m = -0.1\n",
            "robot.limits.mount_height_m",
            ">= 0",
        ),
        (
            "[robot]\nkind = \"sim\"\n[robot.limits]\nbase_offset_m = [nan, 0.0]\n",
            "robot.limits.base_offset_m",
            "must be finite",
        ),
        // A recording's models are checked with the rest (build with `onnx`; without it the
        // source kind is refused first).
        #[cfg(feature = "onnx")]
        (
            "[source]\nkind = \"recording\"\npath = \"session\"\n[source.models]\npose = \"p.onnx\"\nmin_score = 1.5\n",
            "source.models.min_score",
            "[0, 1]",
        ),
    ] {
        let (name, message) = config_error(text);
        assert_eq!(name, option, "{text:?}: {message}");
        assert!(
            message.contains(detail),
            "{text:?}: '{message}' lacks '{detail}'"
        );
        let shown = Error::Config {
            name: name.clone(),
            message,
        }
        .to_string();
        assert!(shown.starts_with(&format!("configuration {option}: ")));
    }
}

/// Every choice of implementation is a tagged enum: an unknown kind or value is refused when
/// the file is parsed, naming the key and the allowed values; a missing required key is
/// named too.
#[test]
fn unknown_kinds_are_parse_errors_naming_the_allowed_values() {
    for (text, key, allowed) in [
        (
            "[source]\nkind = \"realsense\"\n",
            "kind",
            &["realsense", "`sim`", "`recording`"][..],
        ),
        (
            "[source]\nkind = \"sim\"\nlayout = \"openpose\"\n",
            "layout",
            &["openpose", "`coco17`", "`body25`", "`mediapipe33`"],
        ),
        (
            "[tracking]\nmodel = \"x\"\n",
            "model",
            &["`quaternion`", "`paper`", "`paper-normalised`"],
        ),
        (
            "[decision]\ntree = \"reactiv\"\n",
            "tree",
            &["reactiv", "`reactive`", "`paper`", "`xml`"],
        ),
        ("[robot]\nkind = \"ur16e\"\n", "kind", &["ur16e", "`sim`"]),
        (
            "[source]\nkind = \"recording\"\n",
            "source.path",
            &["needs its directory"],
        ),
        (
            "[source]\nkind = \"recording\"\npath = \"session\"\n",
            "source.models",
            &["needs its models"],
        ),
        (
            "[source]\nkind = \"recording\"\npath = \"s\"\n[source.models]\nslowonly = \"a.onnx\"\n",
            "[source.models]",
            &["missing field `pose`"],
        ),
        (
            "[source]\npath = \"session\"\n",
            "source.path",
            &["a 'sim' source has no path"],
        ),
        (
            "[source]\nkind = \"recording\"\nseed = 3\npath = \"s\"\n",
            "source.seed",
            &["a 'recording' source has no seed"],
        ),
        (
            "[source]\nscene = \"paper\"\n",
            "scene",
            &["unknown field `scene`", "`scenario`"],
        ),
        (
            "[models]\npose = \"p.onnx\"\n",
            "models",
            &["unknown field `models`"],
        ),
    ] {
        let (name, message) = config_error(text);
        assert_eq!(name, "test.toml", "{text:?}: {message}");
        // toml shows the line of the offending key.
        assert!(
            message.contains(key),
            "{text:?}: '{message}' does not show {key}"
        );
        for a in allowed {
            assert!(message.contains(a), "{text:?}: '{message}' lacks {a}");
        }
    }
}

#[test]
fn tree_is_reactive_paper_or_an_xml_file() {
    let tree = |text: &str| Config::from_toml("t", text).unwrap().decision.tree.clone();
    assert_eq!(tree("[decision]\ntree = \"paper\"\n"), TreeChoice::Paper);
    assert_eq!(
        tree("[decision]\ntree = { xml = \"trees/mine.xml\" }\n"),
        TreeChoice::Xml(PathBuf::from("trees/mine.xml"))
    );
    assert_eq!(TreeChoice::Xml(PathBuf::from("t.xml")).name(), "t.xml");
}

#[test]
fn recording_source_needs_the_onnx_feature() {
    let text =
        "[source]\nkind = \"recording\"\npath = \"session\"\n[source.models]\npose = \"p.onnx\"\n";
    if cfg!(feature = "onnx") {
        let c = Config::from_toml("t", text).unwrap();
        let SourceConfig::Recording(r) = &c.source else {
            panic!("{:?}", c.source)
        };
        assert_eq!(r.path, PathBuf::from("session"));
        assert_eq!(r.models.pose, PathBuf::from("p.onnx"));
        assert_eq!(r.models.min_score, 0.25);
    } else {
        let (name, message) = config_error(text);
        assert_eq!(name, "source.kind");
        assert!(message.contains("--features onnx"), "{message}");
    }
}

#[test]
fn enumerations_are_lowercase_strings() {
    let c = Config::from_toml(
        "t",
        "[run]\nmode = \"fast\"\n[fatigue]\nrule = \"sustained\"\n[volumetric]\nmode = \"paper\"\n",
    )
    .unwrap();
    assert_eq!(c.run.mode, RunMode::Fast);
    let (_, message) = config_error("[run]\nmode = \"Fast\"\n");
    assert!(message.contains("Fast"), "{message}");
    let (_, message) = config_error("[owas]\nrisk_min_category = 5\n");
    assert!(message.contains('5'), "{message}");
}

#[test]
fn owas_values_are_checked_by_hrc_owas() {
    // `Error::Config` named `owas`, with hrc-owas's error text as the message.
    for (text, message) in [
        (
            "[owas]\nsmoothing_window = 0\n",
            "invalid configuration: smoothing_window = 0 (must be >= 1)",
        ),
        (
            "[owas.walking]\nmin_history_s = 2.0\n",
            "invalid configuration: walking.min_history_s = 2 (must not exceed walking.window_s)",
        ),
        (
            "[owas.posture]\ntrunk_twist_rad = 4.0\n",
            "invalid configuration: trunk_twist_rad = 4 (must be in (0, pi])",
        ),
        (
            "[owas.posture]\nmin_joint_confidence = 1.5\n",
            "invalid configuration: min_joint_confidence = 1.5 (must be in [0, 1])",
        ),
    ] {
        let (name, got) = config_error(text);
        assert_eq!(name, "owas", "{text:?}: {got}");
        assert_eq!(got, message, "{text:?}");
        let shown = Error::Config { name, message: got }.to_string();
        assert_eq!(shown, format!("configuration owas: {message}"));
    }
}

#[test]
fn robot_limits_are_checked_by_validate_and_by_the_robot() {
    // Config::validate checks them (SimRobotLimits::validate), naming `robot.limits.NAME` ...
    let (name, message) =
        config_error("[robot]\nkind = \"sim\"\n[robot.limits]\ntool_speed_mps = 0.0\n");
    assert_eq!(name, "robot.limits.tool_speed_mps");
    assert_eq!(message, "0: must be finite and > 0");
    // ... and the simulated robot checks them again when it is built.
    let limits = SimRobotLimits {
        gripper_s: -1.0,
        ..SimRobotLimits::default()
    };
    assert!(limits.validate().is_err());
    match SimRobot::new([0.0, 0.0, 1.0], limits) {
        Err(Error::Config { name, .. }) => assert_eq!(name, "robot.limits.gripper_s"),
        other => panic!("{other:?}"),
    }
    let limits = SimRobotLimits {
        base_offset_m: [f64::NAN, 0.0],
        ..SimRobotLimits::default()
    };
    match SimRobot::new([0.0, 0.0, 1.0], limits) {
        Err(Error::Config { name, .. }) => assert_eq!(name, "robot.limits.base_offset_m"),
        other => panic!("{other:?}"),
    }
    match SimRobot::new([f64::INFINITY, 0.0, 1.0], SimRobotLimits::default()) {
        Err(Error::Config { name, .. }) => assert_eq!(name, "robot.home_m"),
        other => panic!("{other:?}"),
    }
    // The payload is the configuration's only: 16 kg, also the tree's default weight limit.
    let c = Config::default();
    assert_eq!(c.robot.payload_kg(), 16.0);
    assert_eq!(c.decision.weight_limit_kg, None);
}

// ---------------------------------------------------------------------------------------------
// Scenarios.

/// A valid scenario with `extra` inserted before the tasks and `tasks` as its task list.
fn scenario_text(extra: &str, tasks: &str) -> String {
    format!(
        "name = \"t\"\n{extra}\n[camera]\neye_m = [1.6, -0.9, 2.3]\ntarget_m = [0.0, 0.9, 0.2]\n\n\
         [[parcels]]\nname = \"box\"\nsize_m = [0.4, 0.3, 0.25]\n\n{tasks}"
    )
}

const PICK: &str =
    "[[tasks]]\nkind = \"pick\"\nparcel = \"box\"\nat_m = [0.0, 0.9]\nplace_m = [1.0, 0.5]\n";

fn scenario_error(text: &str) -> String {
    match Scenario::from_toml("t.toml", text) {
        Err(Error::Scenario { name, message }) => {
            assert_eq!(name, "t.toml");
            message
        }
        Err(Error::Toml {
            kind: "scenario",
            name,
            source,
        }) => {
            assert_eq!(name, "t.toml");
            source.to_string()
        }
        Err(other) => panic!("not a scenario error: {other}"),
        Ok(s) => panic!("accepted: {s:?}"),
    }
}

#[test]
fn every_builtin_scenario_loads_and_builds() {
    // (name, trials, grasps, timeline seconds, frames) as docs/scenarios.md states them.
    let expected = [
        ("paper", 40, 30, 372.7, 11_182),
        ("warehouse", 20, 15, 173.9, 5_219),
        ("faults", 2, 2, 17.5, 481),
    ];
    assert_eq!(BUILTIN.len(), expected.len());
    let doc = scenarios_md();
    for ((name, text), (n, trials, grasps, seconds, frames)) in BUILTIN.iter().zip(expected) {
        assert_eq!(*name, n);
        let s = Scenario::builtin(name).unwrap();
        assert_eq!(s.name, *name);
        assert_eq!(s, Scenario::from_toml(name, text).unwrap());
        let file = crate_path(&format!("scenarios/{name}.toml"));
        assert_eq!(s, Scenario::load(file.to_str().unwrap()).unwrap());
        assert_eq!(s, Scenario::load(name).unwrap());
        let cell = Workcell::new(s, 1, Layout::Coco17).unwrap();
        assert_eq!(cell.trials().len(), trials, "{name}");
        assert_eq!(cell.trials().iter().filter(|t| t.grasp).count(), grasps);
        assert_eq!(cell.parcels().len(), trials);
        assert!(
            (cell.timeline_s() - seconds).abs() < 0.05,
            "{name}: {} s",
            cell.timeline_s()
        );
        // The frames one pass delivers (blacked-out frames excluded), which is also the
        // progress bar's total.
        assert_eq!(cell.frame_count(), frames, "{name}");
        let config = Config {
            source: SourceConfig::sim(name, 1, None),
            ..Config::default()
        };
        assert_eq!(
            expected_frames(&config.validate().unwrap()).unwrap(),
            Some(frames),
            "{name}"
        );
        assert!(
            doc.contains(&format!("### `{name}`")),
            "{name} is not documented"
        );
    }
    let message = match Scenario::builtin("nope") {
        Err(Error::Scenario { message, .. }) => message,
        other => panic!("{other:?}"),
    };
    assert!(message.contains("paper, warehouse, faults"), "{message}");
    // A misspelt name is neither a built-in scenario nor a file.
    let message = match Scenario::load("papr") {
        Err(Error::Scenario { message, .. }) => message,
        other => panic!("{other:?}"),
    };
    assert!(
        message.contains("neither a built-in scenario (paper, warehouse, faults) nor a file"),
        "{message}"
    );
}

#[test]
fn base_scenario_of_these_tests_is_valid() {
    let s = Scenario::from_toml("t.toml", &scenario_text("", PICK)).unwrap();
    assert_eq!(s.camera_hz, 30.0);
    assert_eq!(s.repeat, 1);
    assert!(s.faults.is_empty());
}

#[test]
fn scenario_errors_name_the_problem() {
    let reach = |hover: &str| {
        format!(
            "[[tasks]]\nkind = \"reach\"\nparcel = \"box\"\nat_m = [0.0, 0.9]\nhover_m = {hover}\n"
        )
    };
    let ghost = PICK.replace("\"box\"", "\"ghost\"");
    let blackout = "[[faults]]\nkind = \"camera_blackout\"\nstart_s = 1.0\nduration_s = -1.0\n";
    for (text, detail) in [
        (
            scenario_text("", &format!("{PICK}\n{ghost}")),
            "task 2: no parcel type named 'ghost'",
        ),
        (
            scenario_text("repeat = 0", PICK),
            "repeat = 0: must be >= 1",
        ),
        (scenario_text("", &reach("0.05")), "hover_m = 0.05"),
        (
            scenario_text("", &format!("{PICK}\n{blackout}")),
            "fault duration_s = -1",
        ),
        (scenario_text("camera_hz = 0.0", PICK), "camera_hz = 0"),
        (scenario_text("", ""), "tasks"),
        (
            scenario_text("", &PICK.replace("place_m", "hold_s = 11.0\nplace_m")),
            "hold_s = 11",
        ),
        (
            scenario_text(
                "",
                &PICK.replace("place_m", "place_height_m = 2.5\nplace_m"),
            ),
            "place_height_m = 2.5",
        ),
        (
            scenario_text("", "[[tasks]]\nkind = \"idle\"\nseconds = 0.0\n"),
            "task 1 seconds",
        ),
        (
            scenario_text("[operator]\njoint_dropout = 1.5\n", PICK),
            "operator.joint_dropout",
        ),
        (
            scenario_text("[operator]\nwalk_speed = 1.0\n", PICK),
            "walk_speed",
        ),
        (scenario_text("", "[[tasks]]\nkind = \"jump\"\n"), "jump"),
        (
            scenario_text(
                "",
                &PICK.replace("place_m", "place_at_m = [0.0, 0.0]\nplace_m"),
            ),
            "place_at_m",
        ),
        // The payload is the configuration's (`robot.limits.payload_kg`), not the scenario's.
        (
            scenario_text("[robot]\npayload_kg = 16.0\n", PICK),
            "unknown field `payload_kg`",
        ),
        (
            scenario_text("", PICK).replace(
                "[[parcels]]",
                "[[parcels]]\nname = \"box\"\nsize_m = [0.5, 0.4, 0.3]\n\n[[parcels]]",
            ),
            "two parcel types are named 'box'",
        ),
    ] {
        let message = scenario_error(&text);
        assert!(
            message.contains(detail),
            "'{message}' lacks '{detail}'\n{text}"
        );
    }
    // The camera must look somewhere.
    let text = scenario_text("", PICK)
        .replace("target_m = [0.0, 0.9, 0.2]", "target_m = [1.6, -0.9, 2.3]");
    assert!(scenario_error(&text).contains("camera.eye_m equals camera.target_m"));
}

// ---------------------------------------------------------------------------------------------
// docs/scenarios.md.

/// The key paths of a scenario's JSON, as the page's tables name them: top-level scalars,
/// `camera.*`, `operator.*`, `robot.*`, `parcels.*`, `tasks.KIND.*`, `faults.KIND.*`.
fn scenario_keys(s: &Scenario) -> BTreeMap<String, Value> {
    let v = serde_json::to_value(s).unwrap();
    let mut out = BTreeMap::new();
    for (k, v) in v.as_object().unwrap() {
        match v {
            Value::Object(map) => {
                for (f, x) in map {
                    out.insert(format!("{k}.{f}"), x.clone());
                }
            }
            Value::Array(items) if items.iter().all(Value::is_object) && !items.is_empty() => {
                for item in items {
                    let map = item.as_object().unwrap();
                    let section = match map.get("kind").and_then(Value::as_str) {
                        Some(kind) => format!("{k}.{kind}"),
                        None => k.clone(),
                    };
                    for (f, x) in map {
                        out.insert(format!("{section}.{f}"), x.clone());
                    }
                }
            }
            other => {
                out.insert(k.clone(), other.clone());
            }
        }
    }
    out
}

#[test]
fn documented_example_scenario_runs_and_uses_every_key() {
    let doc = scenarios_md();
    let block = toml_block_after(&doc, "## A complete example");
    let s = Scenario::from_toml("scenarios.md", &block).unwrap();
    let cell = Workcell::new(s.clone(), 7, Layout::Coco17).unwrap();
    assert_eq!(cell.trials().len(), 2);
    let rows = doc_rows(&doc);
    let documented: BTreeSet<String> = rows.iter().map(|r| r.path.clone()).collect();
    assert_eq!(rows.len(), documented.len(), "a key is documented twice");
    let used: BTreeSet<String> = scenario_keys(&s).into_keys().collect();
    assert_eq!(documented, used, "the tables and the example disagree");
}

#[test]
fn documented_scenario_defaults_are_the_code_defaults() {
    // A scenario that leaves every optional key out.
    let text = scenario_text(
        "",
        &format!(
            "{PICK}\n[[tasks]]\nkind = \"reach\"\nparcel = \"box\"\nat_m = [0.0, 0.9]\n\n\
             [[tasks]]\nkind = \"idle\"\nseconds = 1.0\n\n[[tasks]]\nkind = \"walk\"\nto_m = [0.0, 0.0]\n\n\
             [[faults]]\nkind = \"camera_blackout\"\nstart_s = 1.0\nduration_s = 1.0\n"
        ),
    );
    let s = Scenario::from_toml("defaults", &text).unwrap();
    let mut actual = scenario_keys(&s);
    // Neither `[operator]` nor `[robot]` is given, so they are the defaults; `description`
    // defaults to "".
    actual.insert("description".into(), Value::String(String::new()));
    let rows = doc_rows(&scenarios_md());
    assert!(!rows.is_empty());
    for row in rows {
        if row.default.starts_with("required") {
            continue;
        }
        let stated = cell_value(&row.default)
            .unwrap_or_else(|| panic!("{}: no default in '{}'", row.path, row.default));
        let value = actual
            .get(&row.path)
            .unwrap_or_else(|| panic!("{}: not a key", row.path));
        assert!(
            same(&stated, value),
            "{}: documented default {stated}, code {value}",
            row.path
        );
    }
}
