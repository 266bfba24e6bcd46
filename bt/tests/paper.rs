//! The paper's role-allocation tree and its reactive variant: a robot action
//! runs while the operator's fatigue drops; only the reactive tree halts it.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use hrc_bt::paper::{self, ROLE_ALLOCATION_REACTIVE_XML, ROLE_ALLOCATION_XML};
use hrc_bt::{Status, TickTrace, Tree, Value};

/// A robot driver that finishes every command two ticks after it was issued.
struct Driver {
    command: String,
    age: u32,
}

impl Driver {
    fn step(&mut self, tree: &mut Tree) {
        let cmd = match tree.blackboard().get_value("robot_command") {
            Some(Value::Str(s)) => s.clone(),
            _ => String::new(),
        };
        if cmd != self.command {
            self.command = cmd;
            self.age = 0;
        } else {
            self.age += 1;
        }
        if self.age >= 1 && !self.command.is_empty() && self.command != "Stop" {
            tree.blackboard_mut()
                .set("robot_feedback", format!("{}:done", self.command))
                .unwrap();
        }
    }
}

fn setup(xml: &str) -> (Tree, usize) {
    let reg = paper::registry().unwrap();
    let mut tree = reg.create_tree_from_text(xml, None).unwrap();
    let bb = tree.blackboard_mut();
    bb.set("robot_pose", "0.5;0;0.3").unwrap();
    bb.set("home_pose", "0;0;0").unwrap();
    bb.set("home_tolerance_m", 0.05).unwrap();
    bb.set("human_sequence_completed", true).unwrap();
    bb.set("fatigue_level", 0.8).unwrap();
    bb.set("parcel_weight_kg", 6.5).unwrap();
    bb.set("human_distance_m", 1.2).unwrap();
    bb.set("robot_feedback", "").unwrap();
    bb.set("fatigue_threshold", 0.6).unwrap();
    bb.set("weight_limit_kg", 16.0).unwrap();
    bb.set("safety_distance_m", 0.5).unwrap();
    let t = tree.add_observer(TickTrace::new());
    (tree, t)
}

/// Runs until LiftParcel is running, drops the fatigue, ticks three more times.
fn fatigue_drops_during_lift(xml: &str) -> (Tree, usize, Vec<Status>) {
    let (mut tree, t) = setup(xml);
    let lift = tree.find("LiftParcel").unwrap();
    let mut driver = Driver {
        command: String::new(),
        age: 0,
    };
    let mut roots = Vec::new();
    for _ in 0..40 {
        roots.push(tree.tick_exactly_once().unwrap());
        driver.step(&mut tree);
        if tree.status(lift) == Status::Running {
            break;
        }
    }
    assert_eq!(tree.status(lift), Status::Running, "LiftParcel never ran");
    tree.blackboard_mut().set("fatigue_level", 0.2).unwrap();
    for _ in 0..1 {
        roots.push(tree.tick_exactly_once().unwrap());
    }
    (tree, t, roots)
}

#[test]
fn the_papers_tree_keeps_lifting_when_the_operator_recovers() {
    let (tree, t, roots) = fatigue_drops_during_lift(ROLE_ALLOCATION_XML);
    let lift = tree.find("LiftParcel").unwrap();
    assert_eq!(tree.status(lift), Status::Running);
    assert_eq!(*roots.last().unwrap(), Status::Running);
    let trace = tree.observer::<TickTrace>(t).unwrap();
    assert!(
        !trace
            .events
            .iter()
            .any(|e| e.name == "LiftParcel" && e.to == Status::Idle)
    );
    assert_eq!(
        tree.blackboard().get::<String>("robot_command").unwrap(),
        "LiftParcel"
    );
}

#[test]
fn the_reactive_tree_halts_the_lift_and_stops_the_robot() {
    let (tree, t, roots) = fatigue_drops_during_lift(ROLE_ALLOCATION_REACTIVE_XML);
    let lift = tree.find("LiftParcel").unwrap();
    assert_eq!(tree.status(lift), Status::Idle);
    assert_eq!(*roots.last().unwrap(), Status::Failure);
    assert_eq!(
        tree.blackboard().get::<String>("robot_command").unwrap(),
        "Stop"
    );
    let trace = tree.observer::<TickTrace>(t).unwrap();
    let last_tick = trace.events.last().unwrap().tick;
    let lines: Vec<String> = trace
        .events
        .iter()
        .filter(|e| e.tick == last_tick)
        .map(|e| format!("{} {} -> {}", e.name, e.from, e.to))
        .collect();
    assert_eq!(
        lines,
        [
            "CheckBiomechanicsFatigue IDLE -> FAILURE",
            "CheckBiomechanicsFatigue FAILURE -> IDLE",
            "MoveToParcel SUCCESS -> IDLE",
            "MoveArmToGrasp SUCCESS -> IDLE",
            "CorrectGrip SUCCESS -> IDLE",
            "GraspParcel SUCCESS -> IDLE",
            "LiftParcel RUNNING -> IDLE",
            "NoWalkWithParcelSequence RUNNING -> IDLE",
            "ActionSequenceFallback RUNNING -> IDLE",
            "GuardedActions RUNNING -> FAILURE",
            "GoHoming SUCCESS -> IDLE",
            "CheckHumanSequenceCompleted SUCCESS -> IDLE",
            "GuardedActions FAILURE -> IDLE",
            "MainSequence RUNNING -> FAILURE",
            "MainSequence FAILURE -> IDLE",
            "ROOT RUNNING -> FAILURE",
            "ROOT FAILURE -> IDLE",
        ]
    );
}

#[test]
fn a_full_episode_succeeds_and_a_heavy_parcel_is_left_to_the_human() {
    for xml in [ROLE_ALLOCATION_XML, ROLE_ALLOCATION_REACTIVE_XML] {
        let (mut tree, _) = setup(xml);
        let mut driver = Driver {
            command: String::new(),
            age: 0,
        };
        let mut last = Status::Idle;
        for _ in 0..40 {
            last = tree.tick_exactly_once().unwrap();
            if last != Status::Running {
                break;
            }
            driver.step(&mut tree);
        }
        assert_eq!(last, Status::Success);
        assert_eq!(
            tree.blackboard().get::<String>("robot_command").unwrap(),
            "ReleaseParcel"
        );

        let (mut tree, _) = setup(xml);
        tree.blackboard_mut().set("parcel_weight_kg", 23.0).unwrap();
        // At home: GoHoming succeeds at once, so the weight is checked in the first tick.
        tree.blackboard_mut().set("robot_pose", "0.01;0;0").unwrap();
        let s = tree.tick_exactly_once().unwrap();
        assert_eq!(s, Status::Failure, "a 23 kg parcel is over the 16 kg limit");
    }
}

#[test]
fn missing_inputs_are_errors_that_name_the_node_and_port() {
    let reg = paper::registry().unwrap();
    let mut tree = reg
        .create_tree_from_text(ROLE_ALLOCATION_XML, None)
        .unwrap();
    tree.blackboard_mut().set("robot_pose", "0;0;0").unwrap();
    tree.blackboard_mut().set("home_pose", "0;0;0").unwrap();
    tree.blackboard_mut().set("home_tolerance_m", 0.05).unwrap();
    tree.blackboard_mut()
        .set("human_sequence_completed", true)
        .unwrap();
    let e = tree.tick_exactly_once().unwrap_err().to_string();
    assert!(
        e.contains("CheckBiomechanicsFatigue") && e.contains("fatigue_level"),
        "{e}"
    );
}

/// The traces documented in the README are what the dry run prints.
#[test]
fn the_documented_traces_are_current() {
    use hrc_bt::dryrun::{DryRun, LeafScript, Options};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("trees");
    let script = std::fs::read_to_string(dir.join("fatigue_drops.script")).unwrap();
    for (xml, trace) in [
        (ROLE_ALLOCATION_XML, "role_allocation.fatigue_drops.trace"),
        (
            ROLE_ALLOCATION_REACTIVE_XML,
            "role_allocation_reactive.fatigue_drops.trace",
        ),
    ] {
        let options = Options {
            transitions: true,
            ..Options::default()
        };
        let run = DryRun::new(xml, LeafScript::parse(&script).unwrap(), options).unwrap();
        let got = run.run().unwrap().join("\n") + "\n";
        assert_eq!(
            got,
            std::fs::read_to_string(dir.join(trace)).unwrap(),
            "{trace}"
        );
    }
    let readme = std::fs::read_to_string(dir.join("../README.md")).unwrap();
    assert!(readme.contains("halt LiftParcel"));
}
