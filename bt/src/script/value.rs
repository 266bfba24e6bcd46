//! The values of scripts and the blackboard, the environment a script runs against, and
//! script errors: plain data, which the converter, parser and evaluator build on. (The
//! conversions of `Value` live in `convert.rs`.)

use std::collections::HashMap;

/// The type a typed blackboard entry (a port) holds; see `convert_from_string`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueKind {
    /// `bool`
    Bool,
    /// `i64`
    Int,
    /// `f64`
    Double,
    /// `String`
    Str,
}

impl ValueKind {
    /// The name used in error messages, as `Value::type_name`.
    pub fn name(self) -> &'static str {
        match self {
            ValueKind::Bool => "bool",
            ValueKind::Int => "int",
            ValueKind::Double => "double",
            ValueKind::Str => "string",
        }
    }
}

/// A value in a script or on the blackboard.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Value {
    /// No value: an entry that exists but was never written.
    #[default]
    Empty,
    /// A boolean; BehaviorTree.CPP treats it as the number 0 or 1 in scripts.
    Bool(bool),
    /// A signed 64-bit integer.
    Int(i64),
    /// A double-precision real.
    Double(f64),
    /// A string.
    Str(String),
}

impl From<bool> for Value {
    fn from(v: bool) -> Self {
        Value::Bool(v)
    }
}

impl From<i64> for Value {
    fn from(v: i64) -> Self {
        Value::Int(v)
    }
}

impl From<i32> for Value {
    fn from(v: i32) -> Self {
        Value::Int(i64::from(v))
    }
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Double(v)
    }
}

impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value::Str(v.to_owned())
    }
}

impl From<String> for Value {
    fn from(v: String) -> Self {
        Value::Str(v)
    }
}

/// What a script can see: the blackboard and the registered enums.
pub trait Env {
    /// The current value of a blackboard entry, None when no entry of that name exists.
    fn get(&self, key: &str) -> Option<Value>;

    /// Store a value into an entry (creating it if missing). Type checks are the script's job, done before calling.
    fn set(&mut self, key: &str, value: Value) -> Result<(), String>;

    /// The integer value of a registered scripting enum (e.g. RED -> 0), None when unknown.
    fn enum_value(&self, name: &str) -> Option<i64>;

    /// Whether an entry of that name exists (it may hold [`Value::Empty`]).
    /// The default asks [`Env::get`]; override it to avoid cloning the value.
    fn contains(&self, key: &str) -> bool {
        self.get(key).is_some()
    }

    /// The declared type of a typed entry, `None` for a free one.
    ///
    /// A typed entry is one made for a port with a declared type (like
    /// BehaviorTree.CPP's `Blackboard::set<T>` or a typed port, which carry a
    /// `convertFromString<T>` converter); a free entry is one made by a
    /// script's `:=` or holding a string set from outside.  It only matters
    /// when a script assigns a string to an entry that does not hold a string:
    /// a typed entry converts it to its declared type with
    /// [`convert_from_string`](super::convert_from_string) (also when the entry is still empty); a free
    /// numeric entry reads it like a comparison does ([`string_to_number`](super::string_to_number))
    /// and becomes a [`Value::Double`]; a free empty entry stores the string.
    /// The default is `None` (every entry free).
    fn entry_kind(&self, key: &str) -> Option<ValueKind> {
        let _ = key;
        None
    }
}

/// A simple [`Env`] backed by hash maps, for tests and small users.
///
/// It is a single (root) blackboard, so a key written `@key` in a script is
/// the same entry as `key`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapEnv {
    /// The blackboard entries.
    pub vars: HashMap<String, Value>,
    /// The registered scripting enums (name -> value).
    pub enums: HashMap<String, i64>,
    /// The declared types of the typed entries (see [`Env::entry_kind`]).
    pub typed: HashMap<String, ValueKind>,
}

impl MapEnv {
    /// An empty environment.
    pub fn new() -> Self {
        Self::default()
    }

    /// Builder: adds (or replaces) an entry.
    pub fn with(mut self, key: &str, value: impl Into<Value>) -> Self {
        self.vars.insert(Self::strip(key).to_owned(), value.into());
        self
    }

    /// Builder: adds (or replaces) a typed entry whose declared type is
    /// that of `value` (see [`Env::entry_kind`]); an empty value makes a free
    /// entry.
    pub fn with_typed(mut self, key: &str, value: impl Into<Value>) -> Self {
        let key = Self::strip(key).to_owned();
        let value = value.into();
        match value.kind() {
            Some(kind) => self.typed.insert(key.clone(), kind),
            None => self.typed.remove(&key),
        };
        self.vars.insert(key, value);
        self
    }

    /// Builder: declares the type of an entry, which may not exist yet
    /// (like a port declared with a type but never written).
    pub fn with_kind(mut self, key: &str, kind: ValueKind) -> Self {
        self.typed.insert(Self::strip(key).to_owned(), kind);
        self
    }

    /// Builder: registers a scripting enum value.
    pub fn with_enum(mut self, name: &str, value: i64) -> Self {
        self.enums.insert(name.to_owned(), value);
        self
    }

    /// The value of an entry (`@key` and `key` are the same entry).
    pub fn value(&self, key: &str) -> Option<&Value> {
        self.vars.get(Self::strip(key))
    }

    fn strip(key: &str) -> &str {
        key.strip_prefix('@').unwrap_or(key)
    }
}

impl Env for MapEnv {
    fn get(&self, key: &str) -> Option<Value> {
        self.vars.get(Self::strip(key)).cloned()
    }

    fn set(&mut self, key: &str, value: Value) -> Result<(), String> {
        let key = Self::strip(key);
        if let Some(slot) = self.vars.get_mut(key) {
            *slot = value;
        } else {
            self.vars.insert(key.to_owned(), value);
        }
        Ok(())
    }

    fn enum_value(&self, name: &str) -> Option<i64> {
        self.enums.get(name).copied()
    }

    fn contains(&self, key: &str) -> bool {
        self.vars.contains_key(Self::strip(key))
    }

    fn entry_kind(&self, key: &str) -> Option<ValueKind> {
        self.typed.get(Self::strip(key)).copied()
    }
}

/// An error from parsing or running a script.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScriptError {
    /// The script is not valid; found by [`Script::parse`](super::Script::parse).
    #[error("script parse error at byte {position}: {message}")]
    Parse {
        /// Byte offset in the source where the problem was found.
        position: usize,
        /// What is wrong (BehaviorTree.CPP's wording where it has one).
        message: String,
    },
    /// The script failed while running.
    #[error("script error: {message}")]
    Eval {
        /// What went wrong, in BehaviorTree.CPP's words, followed by where
        /// (`(at byte N)`, the byte offset of the operator or name at fault).
        message: String,
    },
}

impl ScriptError {
    /// The message, without the kind or position prefix of `Display`.
    pub fn message(&self) -> &str {
        match self {
            ScriptError::Parse { message, .. } | ScriptError::Eval { message } => message,
        }
    }
}
