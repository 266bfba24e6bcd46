//! The engine's API: loading errors with lines, export, ports and the
//! blackboard, ticking modes, observers.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hrc_bt::{
    Callback, Error, JsonLinesLogger, NodeCtx, PortSpec, Registry, StatefulAction, Status,
    TickTrace, TimingStats, Value,
};

/// The error message of building `body` as the main tree.
/// The load error and its causes, as a program prints them.
fn load_err(reg: &Registry, body: &str) -> String {
    let e = reg.create_tree_from_text(&xml(body), None).unwrap_err();
    let mut text = e.to_string();
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

fn xml(body: &str) -> String {
    format!("<root BTCPP_format=\"4\"><BehaviorTree ID=\"Main\">{body}</BehaviorTree></root>")
}

#[test]
fn malformed_xml_names_line_and_column() {
    let e = Registry::new()
        .create_tree_from_text("<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"M\">\n<Sequence>\n</BehaviorTree></root>", None)
        .unwrap_err();
    match e {
        Error::MalformedXml { line, .. } => assert_eq!(line, 4),
        other => panic!("{other}"),
    }
}

#[test]
fn unknown_nodes_bad_attributes_and_shapes_name_the_line_and_element() {
    let reg = Registry::new();
    let text = "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"M\">\n    <Sequence>\n      <Jump/>\n    </Sequence>\n  </BehaviorTree>\n</root>";
    match reg.create_tree_from_text(text, None).unwrap_err() {
        Error::Element {
            line,
            element,
            message,
        } => {
            assert_eq!((line, element.as_str()), (4, "Jump"));
            assert!(message.contains("unknown node type"), "{message}");
        }
        other => panic!("{other}"),
    }
    let text = "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"M\">\n<Repeat num_cycles=\"three\"><AlwaysSuccess/></Repeat>\n</BehaviorTree></root>";
    let e = reg
        .create_tree_from_text(text, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 3") && e.contains("<Repeat>") && e.contains("num_cycles"),
        "{e}"
    );
    let e = load_err(&reg, "<Sequence speed=\"3\"><AlwaysSuccess/></Sequence>");
    assert!(e.contains("[speed]"), "{e}");
    let e = load_err(
        &reg,
        "<Inverter><AlwaysSuccess/><AlwaysSuccess/></Inverter>",
    );
    assert!(e.contains("exactly 1 child"), "{e}");
    let e = load_err(&reg, "<Sequence/>");
    assert!(e.contains("at least 1 child"), "{e}");
    let e = load_err(&reg, "<AlwaysSuccess _skipIf=\"x ==\"/>");
    assert!(e.contains("_skipIf"), "{e}");
    let e = reg.create_tree_from_text("<root BTCPP_format=\"3\"><BehaviorTree ID=\"M\"><AlwaysSuccess/></BehaviorTree></root>", None).unwrap_err().to_string();
    assert!(e.contains("version 4"), "{e}");
    let e = reg
        .create_tree_from_text(&xml("<AlwaysSuccess/>"), Some("Other"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("Other") && e.contains("Main"), "{e}");
    let e = load_err(&reg, "<SubTree ID=\"Main\"/>");
    assert!(e.contains("recursion"), "{e}");
}

#[test]
fn mistyped_ports_are_errors() {
    let mut reg = Registry::new();
    reg.register_sync_fn(
        "Takes",
        vec![PortSpec::input::<f64>("x")],
        |ctx: &mut NodeCtx<'_>| {
            let x: f64 = ctx.get_input("x")?;
            Ok(if x > 1.0 {
                Status::Success
            } else {
                Status::Failure
            })
        },
    )
    .unwrap();
    reg.register_sync_fn(
        "Flag",
        vec![PortSpec::output::<bool>("flag")],
        |ctx: &mut NodeCtx<'_>| {
            ctx.set_output("flag", true)?;
            Ok(Status::Success)
        },
    )
    .unwrap();
    // The same entry declared bool and double.
    let e = load_err(
        &reg,
        "<Sequence><Flag flag=\"{v}\"/><Takes x=\"{v}\"/></Sequence>",
    );
    assert!(e.contains("type of a port shall not change"), "{e}");
    // A string entry converts when read.
    let mut tree = reg
        .create_tree_from_text(&xml("<Takes x=\"{v}\"/>"), None)
        .unwrap();
    tree.blackboard_mut().set("v", "2.5").unwrap();
    assert_eq!(tree.tick_exactly_once().unwrap(), Status::Success);
    tree.blackboard_mut().set("v", "abc").unwrap_err();
    let mut tree = reg
        .create_tree_from_text(&xml("<Takes x=\"{w}\"/>"), None)
        .unwrap();
    let e = tree.tick_exactly_once().unwrap_err().to_string();
    assert!(
        e.contains("Takes") && e.contains("'x'") && e.contains("empty"),
        "{e}"
    );
}

#[test]
fn export_round_trips() {
    let mut reg = Registry::new();
    hrc_bt::paper::register(&mut reg).unwrap();
    let text = "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">
      <BehaviorTree ID=\"Main\">
        <Sequence name=\"top\">
          <SubTree ID=\"Sub\" goal=\"{target}\" _autoremap=\"false\"/>
          <Repeat num_cycles=\"2\" _skipIf=\"skip == 1\"><AlwaysSuccess name=\"tick&amp;\"/></Repeat>
        </Sequence>
      </BehaviorTree>
      <BehaviorTree ID=\"Sub\"><CheckParcelWeight parcel_weight_kg=\"{goal}\" weight_limit_kg=\"16\"/></BehaviorTree>
    </root>";
    let tree = reg.create_tree_from_text(text, None).unwrap();
    let out = tree.to_xml();
    assert!(out.contains("<SubTree ID=\"Sub\""), "{out}");
    assert!(out.contains("_skipIf=\"skip == 1\""), "{out}");
    assert!(
        out.contains("<Condition ID=\"CheckParcelWeight\">"),
        "{out}"
    );
    let again = reg.create_tree_from_text(&out, None).unwrap();
    assert_eq!(again.to_xml(), out);
    assert_eq!(again.node_count(), tree.node_count());
    for id in tree.node_ids() {
        assert_eq!(tree.name(id), again.name(id));
        assert_eq!(tree.registration_id(id), again.registration_id(id));
    }
}

#[test]
fn subtree_remapping_and_autoremap() {
    let mut reg = Registry::new();
    reg.register_sync_fn(
        "Write",
        vec![PortSpec::output::<i64>("out")],
        |ctx: &mut NodeCtx<'_>| {
            ctx.set_output("out", 7i64)?;
            Ok(Status::Success)
        },
    )
    .unwrap();
    let text = "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">
      <BehaviorTree ID=\"Main\"><Sequence>
        <SubTree ID=\"Sub\" out=\"{result}\"/>
        <SubTree ID=\"Auto\" _autoremap=\"true\"/>
        <SubTree ID=\"Sealed\"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID=\"Sub\"><Write out=\"{out}\"/></BehaviorTree>
      <BehaviorTree ID=\"Auto\"><Write out=\"{auto_value}\"/></BehaviorTree>
      <BehaviorTree ID=\"Sealed\"><Write out=\"{sealed}\"/></BehaviorTree>
    </root>";
    let mut tree = reg.create_tree_from_text(text, None).unwrap();
    assert_eq!(tree.tick_exactly_once().unwrap(), Status::Success);
    assert_eq!(tree.blackboard().get::<i64>("result").unwrap(), 7);
    assert_eq!(tree.blackboard().get::<i64>("auto_value").unwrap(), 7);
    assert!(tree.blackboard().get_value("sealed").is_none());
    assert_eq!(tree.subtrees().len(), 4);
    assert_eq!(tree.subtrees()[1].tree_id, "Sub");
}

#[test]
fn tick_once_reticks_on_wake_up_and_exactly_once_does_not() {
    let body = "<Repeat num_cycles=\"3\"><AlwaysSuccess/></Repeat>";
    let reg = Registry::new();
    let mut t = reg.create_tree_from_text(&xml(body), None).unwrap();
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Running);
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Running);
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Success);
    let mut t = reg.create_tree_from_text(&xml(body), None).unwrap();
    assert_eq!(t.tick_once().unwrap(), Status::Success);
}

struct Worker {
    started: Option<Instant>,
    flag: Arc<AtomicUsize>,
}
impl StatefulAction for Worker {
    fn on_start(&mut self, ctx: &mut NodeCtx<'_>) -> hrc_bt::Result<Status> {
        self.started = Some(Instant::now());
        let waker = ctx.waker();
        let flag = Arc::clone(&self.flag);
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(30));
            flag.store(1, Ordering::SeqCst);
            waker.wake();
        });
        Ok(Status::Running)
    }
    fn on_running(&mut self, _: &mut NodeCtx<'_>) -> hrc_bt::Result<Status> {
        Ok(if self.flag.load(Ordering::SeqCst) == 1 {
            Status::Success
        } else {
            Status::Running
        })
    }
}

#[test]
fn tick_while_running_sleep_is_interrupted_by_an_async_action() {
    let mut reg = Registry::new();
    reg.register_stateful("Work", vec![], |_| Worker {
        started: None,
        flag: Arc::new(AtomicUsize::new(0)),
    })
    .unwrap();
    let mut t = reg.create_tree_from_text(&xml("<Work/>"), None).unwrap();
    let t0 = Instant::now();
    assert_eq!(
        t.tick_while_running(Duration::from_secs(5)).unwrap(),
        Status::Success
    );
    let dt = t0.elapsed();
    assert!(
        dt < Duration::from_secs(2),
        "the wake-up did not interrupt the 5 s sleep ({dt:?})"
    );
}

#[test]
fn sleep_and_timeout_use_their_timers() {
    let reg = Registry::new();
    let mut t = reg
        .create_tree_from_text(&xml("<Sleep msec=\"40\"/>"), None)
        .unwrap();
    let t0 = Instant::now();
    assert_eq!(
        t.tick_while_running(Duration::from_secs(5)).unwrap(),
        Status::Success
    );
    let dt = t0.elapsed();
    assert!(
        dt >= Duration::from_millis(40) && dt < Duration::from_secs(2),
        "{dt:?}"
    );
    let mut t = reg
        .create_tree_from_text(
            &xml("<Timeout msec=\"30\"><Sleep msec=\"10000\"/></Timeout>"),
            None,
        )
        .unwrap();
    let t0 = Instant::now();
    assert_eq!(
        t.tick_while_running(Duration::from_secs(5)).unwrap(),
        Status::Failure
    );
    assert!(t0.elapsed() < Duration::from_secs(2));
    let sleep = t.find("Sleep").unwrap();
    assert_eq!(t.status(sleep), Status::Idle);
}

#[test]
fn observers_see_every_change_with_timestamps_and_timing() {
    let reg = Registry::new();
    let mut t = reg
        .create_tree_from_text(&xml("<Sequence name=\"s\"><AlwaysSuccess name=\"a\"/><Inverter><AlwaysSuccess name=\"b\"/></Inverter></Sequence>"), None)
        .unwrap();
    let seen = Arc::new(Mutex::new(Vec::new()));
    let s2 = Arc::clone(&seen);
    t.add_observer(Callback(move |c: &hrc_bt::StatusChange<'_>| {
        s2.lock()
            .unwrap()
            .push((c.name.to_owned(), c.from, c.to, c.timestamp));
    }));
    let trace = t.add_observer(TickTrace::new());
    let stats = t.add_observer(TimingStats::new());
    let log = t.add_observer(JsonLinesLogger::new(Vec::<u8>::new()));
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Failure);
    let seen = seen.lock().unwrap();
    assert_eq!(seen[0].0, "s");
    assert!(seen.windows(2).all(|w| w[0].3 <= w[1].3));
    let tr = t.observer::<TickTrace>(trace).unwrap();
    assert_eq!(
        tr.lines(false),
        [
            "tick 1: s IDLE -> RUNNING",
            "tick 1: a IDLE -> SUCCESS",
            "tick 1: Inverter IDLE -> RUNNING",
            "tick 1: b IDLE -> SUCCESS",
            "tick 1: Inverter RUNNING -> FAILURE",
            "tick 1: s RUNNING -> FAILURE",
        ]
    );
    assert_eq!(tr.roots, [Status::Failure]);
    let st = t.observer::<TimingStats>(stats).unwrap();
    let s = st.get(t.root()).unwrap();
    assert_eq!((s.ticks, s.failure, s.success), (1, 1, 0));
    assert!(s.total >= s.max && s.max > Duration::ZERO);
    let inv = t.find("Inverter").unwrap();
    assert!(st.get(inv).unwrap().total <= s.total);
    let mut logs = t.clear_observers();
    let logger = logs.remove(log);
    let any: Box<dyn std::any::Any> = logger;
    let logger = any.downcast::<JsonLinesLogger<Vec<u8>>>().unwrap();
    let text = String::from_utf8(logger.into_inner().unwrap()).unwrap();
    let first = text.lines().next().unwrap();
    assert!(
        first.contains("\"name\":\"s\"")
            && first.contains("\"from\":\"IDLE\"")
            && first.contains("\"to\":\"RUNNING\"")
            && first.contains("\"tick\":1"),
        "{first}"
    );
    assert_eq!(text.lines().count(), seen.len());
}

#[test]
fn halt_tree_halts_running_actions() {
    let halted = Arc::new(AtomicUsize::new(0));
    struct Long(Arc<AtomicUsize>);
    impl StatefulAction for Long {
        fn on_start(&mut self, _: &mut NodeCtx<'_>) -> hrc_bt::Result<Status> {
            Ok(Status::Running)
        }
        fn on_running(&mut self, _: &mut NodeCtx<'_>) -> hrc_bt::Result<Status> {
            Ok(Status::Running)
        }
        fn on_halted(&mut self, _: &mut NodeCtx<'_>) {
            self.0.fetch_add(1, Ordering::SeqCst);
        }
    }
    let mut reg = Registry::new();
    let h = Arc::clone(&halted);
    reg.register_stateful("Long", vec![], move |_| Long(Arc::clone(&h)))
        .unwrap();
    let mut t = reg
        .create_tree_from_text(&xml("<Sequence><Long/></Sequence>"), None)
        .unwrap();
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Running);
    t.halt_tree().unwrap();
    assert_eq!(halted.load(Ordering::SeqCst), 1);
    assert!(t.node_ids().all(|id| t.status(id) == Status::Idle));
}

#[test]
fn the_blackboard_keeps_types() {
    let mut bb = hrc_bt::Blackboard::new();
    bb.set("w", 2.5).unwrap();
    bb.set("w", 3i64).unwrap();
    assert_eq!(bb.get::<f64>("w").unwrap(), 3.0);
    bb.set("w", "4.5").unwrap();
    assert_eq!(bb.get_value("w"), Some(&Value::Double(4.5)));
    let e = bb.set("w", true).unwrap_err().to_string();
    assert!(e.contains("'w'"), "{e}");
    bb.set("s", "hello").unwrap();
    assert_eq!(bb.get::<String>("s").unwrap(), "hello");
    assert!(bb.get::<i64>("s").is_err());
    assert_eq!(bb.keys(), ["s", "w"]);
}

#[test]
fn registering_twice_or_bad_enums_is_an_error() {
    let mut reg = Registry::new();
    assert!(
        reg.register_sync_fn("Sequence", vec![], |_: &mut NodeCtx<'_>| Ok(
            Status::Success
        ))
        .is_err()
    );
    reg.register_enum("RED", 0).unwrap();
    reg.register_enum("RED", 0).unwrap();
    assert!(reg.register_enum("RED", 1).is_err());
}

#[test]
fn the_node_model_exports_for_groot2_and_loads_back() {
    let reg = hrc_bt::paper::registry().unwrap();
    let xml = reg.tree_nodes_model_xml(false);
    assert!(
        xml.contains("<Condition ID=\"CheckParcelWeight\">"),
        "{xml}"
    );
    assert!(
        xml.contains("<input_port name=\"weight_limit_kg\" type=\"double\" default=\"16.0\"/>"),
        "{xml}"
    );
    assert!(!xml.contains("ID=\"Sequence\""));
    let doc = hrc_bt::TreeDocument::parse(&xml).unwrap();
    let m = &doc.models()["GoHoming"];
    assert_eq!(m.kind, hrc_bt::NodeKind::Action);
    assert_eq!(m.ports.len(), reg.manifest("GoHoming").unwrap().ports.len());
    assert!(
        reg.tree_nodes_model_xml(true)
            .contains("<Control ID=\"Parallel\">")
    );
}

#[test]
fn a_groot2_file_loads_and_dry_runs() {
    use hrc_bt::dryrun::{DryRun, LeafScript, Options};
    let xml = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/groot2_pick.xml"
    ))
    .unwrap();
    let script = LeafScript::parse("IsGrasped : F\nGrasp : R S\nbb parcel box_7\n").unwrap();
    let run = DryRun::new(&xml, script, Options::default()).unwrap();
    assert_eq!(run.tree().node_count(), 6);
    assert_eq!(
        run.run().unwrap(),
        [
            "tick 1",
            "leaf IsGrasped FAILURE",
            "leaf Grasp RUNNING",
            "root 1 RUNNING",
            "tick 2",
            "leaf Grasp SUCCESS",
            "root 2 SUCCESS"
        ]
    );
    // The SubTree model makes `target` mandatory.
    let broken = xml.replace("target=\"{parcel}\"", "");
    let e = DryRun::new(&broken, LeafScript::default(), Options::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mandatory port") && e.contains("target") && e.contains("line 6"),
        "{e}"
    );
}

#[test]
fn scripts_parse_when_the_tree_is_built() {
    let reg = Registry::new();
    let text = "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"M\">\n<Sequence>\n<Script code=\"x := \"/>\n</Sequence>\n</BehaviorTree></root>";
    match reg.create_tree_from_text(text, None).unwrap_err() {
        Error::Element {
            line,
            element,
            message,
        } => {
            assert_eq!((line, element.as_str()), (4, "Script"));
            assert!(message.contains("x := "), "{message}");
        }
        other => panic!("{other}"),
    }
    // An empty Script does nothing; an empty ScriptCondition fails when ticked.
    let mut t = reg
        .create_tree_from_text(&xml("<Script code=\"\"/>"), None)
        .unwrap();
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Success);
    let mut t = reg
        .create_tree_from_text(&xml("<ScriptCondition code=\"\"/>"), None)
        .unwrap();
    assert!(t.tick_exactly_once().is_err());
    // Enums registered with the registry are visible to scripts.
    let mut reg = Registry::new();
    reg.register_enums([("RED", 0), ("GREEN", 1)]).unwrap();
    let mut t = reg
        .create_tree_from_text(&xml("<Sequence><Script code=\"c := GREEN\"/><ScriptCondition code=\"c == 1\"/></Sequence>"), None)
        .unwrap();
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Success);
}

#[test]
fn a_tree_can_move_to_another_thread() {
    fn send<T: Send>(_: &T) {}
    let t = Registry::new()
        .create_tree_from_text(&xml("<AlwaysSuccess/>"), None)
        .unwrap();
    send(&t);
    let handle = std::thread::spawn(move || {
        let mut t = t;
        t.tick_exactly_once().unwrap()
    });
    assert_eq!(handle.join().unwrap(), Status::Success);
}

#[test]
fn the_dry_run_bench_ticks_exactly_n_times() {
    use hrc_bt::dryrun::{DryRun, LeafScript, Options};
    let script = LeafScript::parse("bb @50 m 1\n").unwrap();
    let body = "<Sequence><RunOnce><Script code=\"n := 0\"/></RunOnce><Script code=\"n += 1\"/></Sequence>";
    let mut run = DryRun::new(&xml(body), script, Options::default()).unwrap();
    let (nodes, ns) = run.bench(100).unwrap();
    assert_eq!(nodes, 4);
    assert!(ns > 0.0);
    assert_eq!(run.tree().blackboard().get::<f64>("n").unwrap(), 100.0);
    assert_eq!(run.tree().blackboard().get::<String>("m").unwrap(), "1");
}

#[test]
fn delay_waits_then_ticks_its_child() {
    let reg = Registry::new();
    let mut t = reg
        .create_tree_from_text(
            &xml("<Delay delay_msec=\"30\"><AlwaysSuccess/></Delay>"),
            None,
        )
        .unwrap();
    assert_eq!(t.tick_exactly_once().unwrap(), Status::Running);
    let t0 = Instant::now();
    assert_eq!(
        t.tick_while_running(Duration::from_secs(5)).unwrap(),
        Status::Success
    );
    let dt = t0.elapsed();
    assert!(
        dt >= Duration::from_millis(20) && dt < Duration::from_secs(2),
        "{dt:?}"
    );
}
