//! The node types users write: synchronous actions, stateful asynchronous
//! actions and conditions, with their ports.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use crate::blackboard::{Blackboard, EntryId, PortType, PortValue, ScopeId};
use crate::error::{Error, Result};
use crate::script::Value;
use crate::status::Status;

/// Index of a node in its tree. The root is `NodeId(0)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

impl NodeId {
    pub(crate) fn ix(self) -> usize {
        self.0 as usize
    }
}

/// The wake-up signal shared by a tree and its asynchronous actions
/// (BT.CPP's `WakeUpSignal`).
#[derive(Debug, Default)]
pub(crate) struct WakeSignal {
    flag: AtomicBool,
    lock: Mutex<()>,
    cv: Condvar,
}

impl WakeSignal {
    /// Sets the signal and wakes a sleeping `tick_while_running`.
    pub(crate) fn emit(&self) {
        self.flag.store(true, Ordering::Release);
        if let Ok(_guard) = self.lock.lock() {
            self.cv.notify_all();
        }
    }

    /// Reads and clears the signal (no lock).
    pub(crate) fn take(&self) -> bool {
        self.flag.swap(false, Ordering::AcqRel)
    }

    /// Waits up to `timeout` for the signal; clears it; true when it came.
    pub(crate) fn wait_for(&self, timeout: Duration) -> bool {
        if self.take() {
            return true;
        }
        if let Ok(guard) = self.lock.lock() {
            let _unused = self
                .cv
                .wait_timeout_while(guard, timeout, |()| !self.flag.load(Ordering::Acquire));
        }
        self.take()
    }
}

/// Whether `name` may be a port name (BT.CPP's `IsAllowedPortName`): it
/// starts with a letter and is neither `name` nor `ID`, or it is `_autoremap`.
#[must_use]
pub fn is_allowed_port_name(name: &str) -> bool {
    if name == "_autoremap" {
        return true;
    }
    let Some(first) = name.chars().next() else {
        return false;
    };
    if !first.is_ascii_alphabetic() {
        return false;
    }
    name != "name" && name != "ID"
}

/// Which way data flows through a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PortDirection {
    /// The node reads it.
    Input,
    /// The node writes it.
    Output,
    /// Both.
    InOut,
}

impl PortDirection {
    /// The `<TreeNodesModel>` element name: `input_port`, `output_port`, `inout_port`.
    #[must_use]
    pub fn xml_name(self) -> &'static str {
        match self {
            PortDirection::Input => "input_port",
            PortDirection::Output => "output_port",
            PortDirection::InOut => "inout_port",
        }
    }
}

/// A port a node type declares (BT.CPP's `PortInfo` in `providedPorts()`).
#[derive(Clone, Debug, PartialEq)]
pub struct PortSpec {
    /// The attribute name in the XML.
    pub name: String,
    /// Input, output or both.
    pub direction: PortDirection,
    /// The declared type.
    pub ty: PortType,
    /// The default used when the XML does not set the port (a literal or a
    /// `{key}`).
    pub default: Option<String>,
    /// What the port is for (exported into `<TreeNodesModel>`).
    pub description: String,
}

impl PortSpec {
    /// An input port of type `T`.
    #[must_use]
    pub fn input<T: PortValue>(name: &str) -> Self {
        Self::new(name, PortDirection::Input, T::TYPE)
    }

    /// An output port of type `T`.
    #[must_use]
    pub fn output<T: PortValue>(name: &str) -> Self {
        Self::new(name, PortDirection::Output, T::TYPE)
    }

    /// A port with explicit direction and type.
    #[must_use]
    pub fn new(name: &str, direction: PortDirection, ty: PortType) -> Self {
        Self {
            name: name.to_owned(),
            direction,
            ty,
            default: None,
            description: String::new(),
        }
    }

    /// With a default value.
    #[must_use]
    pub fn with_default(mut self, default: impl Into<String>) -> Self {
        self.default = Some(default.into());
        self
    }

    /// With a description.
    #[must_use]
    pub fn with_description(mut self, description: impl Into<String>) -> Self {
        self.description = description.into();
        self
    }
}

/// How a port of a node instance is bound once the tree is built.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Binding {
    /// A literal string from the XML (or the port's default).
    Literal(Value),
    /// A blackboard entry (`{key}`).
    Entry(EntryId),
}

/// A bound port of a node instance.
#[derive(Clone, Debug)]
pub(crate) struct Port {
    pub(crate) name: Box<str>,
    pub(crate) direction: PortDirection,
    pub(crate) ty: PortType,
    pub(crate) binding: Binding,
    /// The attribute text, kept for export.
    pub(crate) raw: Box<str>,
}

/// What a user node sees while it is ticked or halted: its ports and the
/// blackboard.
pub struct NodeCtx<'a> {
    pub(crate) name: &'a str,
    pub(crate) ports: &'a [Port],
    pub(crate) blackboard: &'a mut Blackboard,
    pub(crate) scope: ScopeId,
    pub(crate) wake: &'a Arc<WakeSignal>,
}

impl NodeCtx<'_> {
    /// The instance's name (its `name` attribute, else its ID).
    #[must_use]
    pub fn name(&self) -> &str {
        self.name
    }

    fn port(&self, port: &str) -> Result<&Port> {
        self.ports
            .iter()
            .find(|p| &*p.name == port)
            .ok_or_else(|| Error::Port {
                node: self.name.to_owned(),
                port: port.to_owned(),
                message:
                    "the port is not declared by the node type, or was not set in the XML and has \
                      no default"
                        .to_owned(),
            })
    }

    /// Whether the port is set (in the XML or by a default).
    #[must_use]
    pub fn has_input(&self, port: &str) -> bool {
        self.ports.iter().any(|p| &*p.name == port)
    }

    /// Reads an input port as `T`: a literal is parsed, an entry converted.
    ///
    /// # Errors
    /// When the port is unset, its entry is empty, or the value does not
    /// convert to `T`.
    pub fn get_input<T: PortValue>(&self, port: &str) -> Result<T> {
        let p = self.port(port)?;
        let value = match &p.binding {
            Binding::Literal(v) => v,
            Binding::Entry(id) => {
                let v = self.blackboard.value(*id);
                if *v == Value::Empty {
                    return Err(Error::Port {
                        node: self.name.to_owned(),
                        port: port.to_owned(),
                        message: format!(
                            "the blackboard entry [{}] is empty",
                            self.blackboard.key(*id)
                        ),
                    });
                }
                v
            }
        };
        T::from_value(value).map_err(|message| Error::Port {
            node: self.name.to_owned(),
            port: port.to_owned(),
            message,
        })
    }

    /// Reads an input port, `None` when it is unset or empty.
    ///
    /// # Errors
    /// When the port is set but does not convert to `T`.
    pub fn get_input_opt<T: PortValue>(&self, port: &str) -> Result<Option<T>> {
        match self.ports.iter().find(|p| &*p.name == port) {
            None => Ok(None),
            Some(p) => match &p.binding {
                Binding::Entry(id) if *self.blackboard.value(*id) == Value::Empty => Ok(None),
                _ => self.get_input(port).map(Some),
            },
        }
    }

    /// Writes an output port (which must be bound to a `{key}`).
    ///
    /// # Errors
    /// When the port is unset, bound to a literal, or the value does not fit
    /// the entry's type.
    pub fn set_output<T: PortValue>(&mut self, port: &str, value: T) -> Result<()> {
        let p = self.port(port)?;
        match &p.binding {
            Binding::Entry(id) => {
                let id = *id;
                self.blackboard.write(id, value.into_value())
            }
            Binding::Literal(_) => Err(Error::Port {
                node: self.name.to_owned(),
                port: port.to_owned(),
                message: "an output port must be a blackboard pointer like {key}".to_owned(),
            }),
        }
    }

    /// The whole blackboard, for nodes that need more than their ports.
    pub fn blackboard(&mut self) -> &mut Blackboard {
        self.blackboard
    }

    /// The scope of the subtree this node belongs to.
    #[must_use]
    pub fn scope(&self) -> ScopeId {
        self.scope
    }

    /// A handle another thread can use to wake the tree from
    /// `tick_while_running`'s sleep (and, in `tick_once`, to ask for an
    /// immediate re-tick).
    #[must_use]
    pub fn waker(&self) -> Waker {
        Waker(Arc::clone(self.wake))
    }
}

/// Wakes a tree that is sleeping in `tick_while_running`; cheap to clone and
/// `Send`.
#[derive(Clone, Debug)]
pub struct Waker(pub(crate) Arc<WakeSignal>);

impl Waker {
    /// Emits the wake-up signal (BT.CPP's `emitWakeUpSignal`).
    pub fn wake(&self) {
        self.0.emit();
    }
}

/// A synchronous action (BT.CPP's `SyncActionNode`): it finishes within its
/// tick and must not return `Running`.
pub trait SyncAction: Send {
    /// Does the work.
    ///
    /// # Errors
    /// Any error stops the tick and is returned to the caller of the tick.
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status>;
}

/// A stateful asynchronous action (BT.CPP's `StatefulActionNode`).
pub trait StatefulAction: Send {
    /// Called on the first tick (the node was idle).
    ///
    /// # Errors
    /// Any error stops the tick.
    fn on_start(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status>;
    /// Called on the following ticks while it returns `Running`.
    ///
    /// # Errors
    /// Any error stops the tick.
    fn on_running(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status>;
    /// Called when a running action is halted.
    fn on_halted(&mut self, _ctx: &mut NodeCtx<'_>) {}
}

/// A condition (BT.CPP's `ConditionNode`): checks and returns `Success` or
/// `Failure`.
pub trait Condition: Send {
    /// Checks.
    ///
    /// # Errors
    /// Any error stops the tick.
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status>;
}

/// A closure as a synchronous action.
pub(crate) struct FnSync<F>(pub(crate) F);
impl<F: FnMut(&mut NodeCtx<'_>) -> Result<Status> + Send> SyncAction for FnSync<F> {
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        (self.0)(ctx)
    }
}

/// A closure as a condition.
pub(crate) struct FnCondition<F>(pub(crate) F);
impl<F: FnMut(&mut NodeCtx<'_>) -> Result<Status> + Send> Condition for FnCondition<F> {
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        (self.0)(ctx)
    }
}

/// The user part of a leaf in the tree.
pub(crate) enum UserNode {
    Sync(Box<dyn SyncAction>),
    Stateful(Box<dyn StatefulAction>),
    Condition(Box<dyn Condition>),
}
