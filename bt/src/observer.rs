//! Observers: status-change callbacks with timestamps, a tick trace,
//! per-node timing statistics and a JSON-lines file logger.
//!
//! Attach them with [`Tree::add_observer`](crate::Tree::add_observer). The
//! tick loop only reads the clock while at least one observer is attached.

use std::collections::HashMap;
use std::io::Write;
use std::time::Duration;

use crate::node::NodeId;
use crate::status::Status;

/// One status change of one node.
#[derive(Clone, Copy, Debug)]
pub struct StatusChange<'a> {
    /// The node.
    pub node: NodeId,
    /// Its name (the `name` attribute, else its ID).
    pub name: &'a str,
    /// Its registration ID.
    pub registration_id: &'a str,
    /// The status before.
    pub from: Status,
    /// The status after.
    pub to: Status,
    /// Time since the first observer was attached.
    pub timestamp: Duration,
}

/// Something that watches a tree tick.
pub trait Observer: std::any::Any + Send {
    /// A node changed status (changes to IDLE included).
    fn on_status_change(&mut self, change: &StatusChange<'_>);
    /// A root tick starts (`tick` counts from 1).
    fn on_tick_start(&mut self, _tick: u64) {}
    /// A root tick ended with `status`.
    fn on_tick_end(&mut self, _tick: u64, _status: Status) {}
    /// Whether this observer wants [`Observer::on_tick_duration`] (the tree
    /// then times every node's tick).
    fn wants_timing(&self) -> bool {
        false
    }
    /// How long one tick of one node took (children included).
    fn on_tick_duration(&mut self, _node: NodeId, _duration: Duration) {}
}

/// Calls a closure on every status change.
pub struct Callback<F>(pub F);

impl<F: FnMut(&StatusChange<'_>) + Send + 'static> Observer for Callback<F> {
    fn on_status_change(&mut self, change: &StatusChange<'_>) {
        (self.0)(change);
    }
}

/// One recorded status change.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceEvent {
    /// The root tick it happened in (from 1).
    pub tick: u64,
    /// The node.
    pub node: NodeId,
    /// The node's name.
    pub name: String,
    /// Status before.
    pub from: Status,
    /// Status after.
    pub to: Status,
    /// Time since the observer was attached.
    pub timestamp: Duration,
}

/// Records every status change, tick by tick.
#[derive(Clone, Debug, Default)]
pub struct TickTrace {
    tick: u64,
    /// The changes, in order.
    pub events: Vec<TraceEvent>,
    /// Each root tick's result, in order.
    pub roots: Vec<Status>,
}

impl TickTrace {
    /// An empty trace.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The trace as text, one line per change (`tick K: NAME FROM -> TO`),
    /// skipping changes to IDLE unless `idle`.
    #[must_use]
    pub fn lines(&self, idle: bool) -> Vec<String> {
        self.events
            .iter()
            .filter(|e| idle || e.to != Status::Idle)
            .map(|e| format!("tick {}: {} {} -> {}", e.tick, e.name, e.from, e.to))
            .collect()
    }
}

impl Observer for TickTrace {
    fn on_status_change(&mut self, c: &StatusChange<'_>) {
        self.events.push(TraceEvent {
            tick: self.tick,
            node: c.node,
            name: c.name.to_owned(),
            from: c.from,
            to: c.to,
            timestamp: c.timestamp,
        });
    }
    fn on_tick_start(&mut self, tick: u64) {
        self.tick = tick;
    }
    fn on_tick_end(&mut self, _tick: u64, status: Status) {
        self.roots.push(status);
    }
}

/// Per-node statistics (BT.CPP's `TreeObserver::NodeStatistics`, plus timing).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeStats {
    /// Status changes that were not to IDLE.
    pub transitions: u64,
    /// Changes to SUCCESS.
    pub success: u64,
    /// Changes to FAILURE.
    pub failure: u64,
    /// Changes to IDLE after SUCCESS or FAILURE or RUNNING.
    pub resets: u64,
    /// Ticks of the node.
    pub ticks: u64,
    /// Total time in the node's tick, children included.
    pub total: Duration,
    /// Shortest tick.
    pub min: Option<Duration>,
    /// Longest tick.
    pub max: Duration,
    /// The last status it changed to.
    pub last: Status,
}

impl NodeStats {
    /// Mean tick time.
    #[must_use]
    pub fn mean(&self) -> Duration {
        if self.ticks == 0 {
            Duration::ZERO
        } else {
            self.total / u32::try_from(self.ticks).unwrap_or(u32::MAX)
        }
    }
}

/// Counts transitions and times every node's tick.
#[derive(Clone, Debug, Default)]
pub struct TimingStats {
    /// Statistics by node.
    pub nodes: HashMap<NodeId, NodeStats>,
}

impl TimingStats {
    /// Empty statistics.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The statistics of one node.
    #[must_use]
    pub fn get(&self, node: NodeId) -> Option<&NodeStats> {
        self.nodes.get(&node)
    }
}

impl Observer for TimingStats {
    fn on_status_change(&mut self, c: &StatusChange<'_>) {
        let s = self.nodes.entry(c.node).or_default();
        match c.to {
            Status::Idle => s.resets += 1,
            Status::Success => {
                s.success += 1;
                s.transitions += 1;
            }
            Status::Failure => {
                s.failure += 1;
                s.transitions += 1;
            }
            _ => s.transitions += 1,
        }
        s.last = c.to;
    }
    fn wants_timing(&self) -> bool {
        true
    }
    fn on_tick_duration(&mut self, node: NodeId, d: Duration) {
        let s = self.nodes.entry(node).or_default();
        s.ticks += 1;
        s.total += d;
        s.max = s.max.max(d);
        s.min = Some(s.min.map_or(d, |m| m.min(d)));
    }
}

/// Writes one JSON object per status change to a writer (a file, usually):
/// `{"t_us":12,"tick":1,"uid":3,"name":"LiftParcel","id":"LiftParcel","from":"IDLE","to":"RUNNING"}`.
///
/// Write errors are counted, not propagated (an observer cannot fail a tick);
/// check [`JsonLinesLogger::write_errors`].
pub struct JsonLinesLogger<W: Write + Send> {
    out: W,
    tick: u64,
    write_errors: u64,
}

impl<W: Write + Send> JsonLinesLogger<W> {
    /// Logs into `out`.
    pub fn new(out: W) -> Self {
        Self {
            out,
            tick: 0,
            write_errors: 0,
        }
    }

    /// How many lines failed to write.
    #[must_use]
    pub fn write_errors(&self) -> u64 {
        self.write_errors
    }

    /// Flushes and returns the writer.
    ///
    /// # Errors
    /// The flush failed.
    pub fn into_inner(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

impl JsonLinesLogger<std::io::BufWriter<std::fs::File>> {
    /// Logs into a new file at `path`.
    ///
    /// # Errors
    /// The file could not be created.
    pub fn create(path: impl AsRef<std::path::Path>) -> crate::Result<Self> {
        let path = path.as_ref();
        let f = std::fs::File::create(path).map_err(|source| crate::Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Ok(Self::new(std::io::BufWriter::new(f)))
    }
}

/// Escapes a string for JSON.
pub(crate) fn json_string(s: &str) -> String {
    let mut o = String::with_capacity(s.len() + 2);
    o.push('"');
    for ch in s.chars() {
        match ch {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            '\r' => o.push_str("\\r"),
            '\t' => o.push_str("\\t"),
            c if (c as u32) < 0x20 => o.push_str(&format!("\\u{:04x}", c as u32)),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

impl<W: Write + Send + 'static> Observer for JsonLinesLogger<W> {
    fn on_status_change(&mut self, c: &StatusChange<'_>) {
        let line = format!(
            "{{\"t_us\":{},\"tick\":{},\"uid\":{},\"name\":{},\"id\":{},\"from\":\"{}\",\"to\":\"{}\"}}\n",
            c.timestamp.as_micros(),
            self.tick,
            c.node.0,
            json_string(c.name),
            json_string(c.registration_id),
            c.from,
            c.to
        );
        if self.out.write_all(line.as_bytes()).is_err() {
            self.write_errors += 1;
        }
    }
    fn on_tick_start(&mut self, tick: u64) {
        self.tick = tick;
    }
    fn on_tick_end(&mut self, _tick: u64, _status: Status) {
        if self.out.flush().is_err() {
            self.write_errors += 1;
        }
    }
}
