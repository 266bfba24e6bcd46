//! The typed blackboard: entries shared by the nodes of a tree, scoped per
//! SubTree with BehaviorTree.CPP's remapping rules.
//!
//! Every SubTree instance gets its own scope. A key looked up in a scope is
//! found locally first; otherwise, when the SubTree remapped it
//! (`<SubTree ID="X" target="{goal}"/>`), it is the parent's entry under the
//! remapped name, and with `_autoremap="true"` it is the parent's entry of the
//! same name. A key starting with `@` always names the root scope's entry.
//! Keys starting with `_` are private: autoremapping never creates them in the
//! parent.
//!
//! Ports are bound to entries when the tree is built, so ticking a node reads
//! its ports by index, with no hashing and no string comparison.

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::script::Value;
use crate::status::Status;

/// Index of an entry in the tree's blackboard.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EntryId(pub(crate) u32);

/// Index of a scope (the root tree, or one SubTree instance).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ScopeId(pub(crate) u32);

impl ScopeId {
    /// The root tree's scope.
    pub const ROOT: ScopeId = ScopeId(0);
}

/// The declared type of a port or blackboard entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PortType {
    /// Not strongly typed: any value is accepted (BT.CPP's `AnyTypeAllowed`).
    Any,
    /// `bool`.
    Bool,
    /// A signed or unsigned integer.
    Int,
    /// A floating-point number.
    Double,
    /// A string.
    String,
    /// A [`Status`] (`SUCCESS`, `FAILURE`, ...), stored as a string.
    Status,
    /// A list of numbers, written `1.0;2.5;3`, stored as a string.
    Numbers,
}

impl PortType {
    /// The type name written in `<TreeNodesModel>` (`type="..."`).
    #[must_use]
    pub fn xml_name(self) -> &'static str {
        match self {
            PortType::Any => "",
            PortType::Bool => "bool",
            PortType::Int => "int",
            PortType::Double => "double",
            PortType::String => "std::string",
            PortType::Status => "BT::NodeStatus",
            PortType::Numbers => "std::vector<double>",
        }
    }

    /// Reads a `<TreeNodesModel>` type name (C++ spellings included).
    #[must_use]
    pub fn from_xml_name(name: &str) -> PortType {
        match name.trim() {
            "bool" => PortType::Bool,
            "int" | "unsigned" | "unsigned int" | "long" | "int64_t" | "uint64_t" | "int32_t"
            | "uint32_t" | "size_t" | "unsigned long" | "short" | "uint8_t" | "int8_t" => {
                PortType::Int
            }
            "double" | "float" => PortType::Double,
            "std::string"
            | "string"
            | "std::__cxx11::basic_string<char, std::char_traits<char>, std::allocator<char> >" => {
                PortType::String
            }
            "BT::NodeStatus" | "NodeStatus" => PortType::Status,
            "std::vector<double>" | "std::vector<double, std::allocator<double> >" => {
                PortType::Numbers
            }
            _ => PortType::Any,
        }
    }

    fn of_value(v: &Value) -> PortType {
        match v {
            Value::Empty => PortType::Any,
            Value::Bool(_) => PortType::Bool,
            Value::Int(_) => PortType::Int,
            Value::Double(_) => PortType::Double,
            Value::Str(_) => PortType::String,
        }
    }

    /// Whether values of this type are checked (everything but `Any`).
    #[must_use]
    pub fn is_strongly_typed(self) -> bool {
        self != PortType::Any
    }
}

/// A Rust type that can be read from a port or entry and written to one.
///
/// String conversion follows BehaviorTree.CPP's `convertFromString`: integers
/// are decimal with no sign `+` and no trailing text; booleans are
/// `true`/`false`/`TRUE`/`FALSE`/`True`/`False`/`1`/`0`; number lists are
/// separated by `;`.
pub trait PortValue: Sized {
    /// The port type declared for this Rust type.
    const TYPE: PortType;
    /// Converts a stored value (a string is parsed).
    ///
    /// # Errors
    /// A message saying why the value does not convert.
    fn from_value(value: &Value) -> Result<Self, String>;
    /// Converts to a value to store.
    fn into_value(self) -> Value;
}

/// Parses an integer the way BT.CPP's `convertFromString<int64_t>` does.
///
/// # Errors
/// When the text is not a whole decimal integer in range.
pub fn parse_int(s: &str) -> Result<i64, String> {
    let t = s;
    if t.starts_with('+') || t.is_empty() {
        return Err(format!("can't convert string [{s}] to integer"));
    }
    t.parse::<i64>()
        .map_err(|_| format!("can't convert string [{s}] to integer"))
}

/// Parses a number the way BT.CPP's `convertFromString<double>` does.
///
/// # Errors
/// When the text is not a number.
pub fn parse_double(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("can't convert string [{s}] to double"))
}

/// Parses a boolean the way BT.CPP's `convertFromString<bool>` does.
///
/// # Errors
/// When the text is not one of the accepted spellings.
pub fn parse_bool(s: &str) -> Result<bool, String> {
    match s {
        "true" | "TRUE" | "True" | "1" => Ok(true),
        "false" | "FALSE" | "False" | "0" => Ok(false),
        _ => Err(format!("can't convert string [{s}] to bool")),
    }
}

fn value_type_name(v: &Value) -> &'static str {
    match v {
        Value::Empty => "empty",
        Value::Bool(_) => "bool",
        Value::Int(_) => "int",
        Value::Double(_) => "double",
        Value::Str(_) => "string",
    }
}

impl PortValue for bool {
    const TYPE: PortType = PortType::Bool;
    fn from_value(value: &Value) -> Result<Self, String> {
        match value {
            Value::Bool(b) => Ok(*b),
            Value::Int(0) => Ok(false),
            Value::Int(1) => Ok(true),
            Value::Str(s) => parse_bool(s),
            other => Err(format!("a {} is not a bool", value_type_name(other))),
        }
    }
    fn into_value(self) -> Value {
        Value::Bool(self)
    }
}

impl PortValue for i64 {
    const TYPE: PortType = PortType::Int;
    fn from_value(value: &Value) -> Result<Self, String> {
        match value {
            Value::Int(i) => Ok(*i),
            Value::Bool(b) => Ok(i64::from(*b)),
            #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
            Value::Double(d) if d.fract() == 0.0 && d.abs() < 9.007_199_254_740_992e15 => {
                Ok(*d as i64)
            }
            Value::Double(d) => Err(format!("the double {d} is not an integer")),
            Value::Str(s) => parse_int(s),
            Value::Empty => Err("the entry is empty".to_owned()),
        }
    }
    fn into_value(self) -> Value {
        Value::Int(self)
    }
}

macro_rules! int_port_value {
    ($($t:ty),*) => {$(
        impl PortValue for $t {
            const TYPE: PortType = PortType::Int;
            fn from_value(value: &Value) -> Result<Self, String> {
                let i = i64::from_value(value)?;
                <$t>::try_from(i).map_err(|_| format!("{i} is out of range for {}", stringify!($t)))
            }
            fn into_value(self) -> Value {
                #[allow(clippy::cast_possible_wrap)]
                Value::Int(self as i64)
            }
        }
    )*};
}
int_port_value!(i32, u32, u64, usize, i16, u16, u8);

impl PortValue for f64 {
    const TYPE: PortType = PortType::Double;
    fn from_value(value: &Value) -> Result<Self, String> {
        match value {
            Value::Double(d) => Ok(*d),
            #[allow(clippy::cast_precision_loss)]
            Value::Int(i) => Ok(*i as f64),
            Value::Str(s) => parse_double(s),
            other => Err(format!("a {} is not a number", value_type_name(other))),
        }
    }
    fn into_value(self) -> Value {
        Value::Double(self)
    }
}

impl PortValue for f32 {
    const TYPE: PortType = PortType::Double;
    fn from_value(value: &Value) -> Result<Self, String> {
        #[allow(clippy::cast_possible_truncation)]
        f64::from_value(value).map(|d| d as f32)
    }
    fn into_value(self) -> Value {
        Value::Double(f64::from(self))
    }
}

impl PortValue for String {
    const TYPE: PortType = PortType::String;
    fn from_value(value: &Value) -> Result<Self, String> {
        match value {
            Value::Str(s) => Ok(s.clone()),
            Value::Int(i) => Ok(i.to_string()),
            Value::Double(d) => Ok(d.to_string()),
            Value::Bool(b) => Ok(b.to_string()),
            Value::Empty => Err("the entry is empty".to_owned()),
        }
    }
    fn into_value(self) -> Value {
        Value::Str(self)
    }
}

impl PortValue for Status {
    const TYPE: PortType = PortType::Status;
    fn from_value(value: &Value) -> Result<Self, String> {
        match value {
            Value::Str(s) => s.parse::<Status>().map_err(|e| e.to_string()),
            other => Err(format!("a {} is not a node status", value_type_name(other))),
        }
    }
    fn into_value(self) -> Value {
        Value::Str(self.as_str().to_owned())
    }
}

impl PortValue for Vec<f64> {
    const TYPE: PortType = PortType::Numbers;
    fn from_value(value: &Value) -> Result<Self, String> {
        match value {
            Value::Str(s) => s.split(';').map(parse_double).collect(),
            Value::Double(d) => Ok(vec![*d]),
            #[allow(clippy::cast_precision_loss)]
            Value::Int(i) => Ok(vec![*i as f64]),
            other => Err(format!(
                "a {} is not a list of numbers",
                value_type_name(other)
            )),
        }
    }
    fn into_value(self) -> Value {
        let parts: Vec<String> = self.iter().map(f64::to_string).collect();
        Value::Str(parts.join(";"))
    }
}

/// `{key}` → `key` (spaces around allowed): the blackboard entry a port or
/// attribute value points to; `None` when the value is not a pointer
/// (BT.CPP's `TreeNode::stripBlackboardPointer`).
#[must_use]
pub fn strip_pointer(s: &str) -> Option<&str> {
    let t = s.trim_matches(' ');
    if t.len() >= 3 && t.starts_with('{') && t.ends_with('}') {
        t.get(1..t.len() - 1)
    } else {
        None
    }
}

/// Parses a string into a value of the given port type (BT.CPP's
/// `PortInfo::parseString`). `Any` and `String` keep the string.
///
/// # Errors
/// When the string does not convert.
pub fn parse_as(ty: PortType, s: &str) -> Result<Value, String> {
    Ok(match ty {
        PortType::Any | PortType::String | PortType::Numbers => {
            if ty == PortType::Numbers {
                Vec::<f64>::from_value(&Value::Str(s.to_owned()))?;
            }
            Value::Str(s.to_owned())
        }
        PortType::Status => {
            s.parse::<Status>().map_err(|e| e.to_string())?;
            Value::Str(s.to_owned())
        }
        PortType::Bool => Value::Bool(parse_bool(s)?),
        PortType::Int => Value::Int(parse_int(s)?),
        PortType::Double => Value::Double(parse_double(s)?),
    })
}

#[derive(Clone, Debug)]
struct Entry {
    key: String,
    value: Value,
    ty: PortType,
    /// Incremented on every write (BT.CPP's `sequence_id`).
    sequence: u64,
}

#[derive(Clone, Debug, Default)]
struct Scope {
    parent: Option<ScopeId>,
    local: HashMap<String, EntryId>,
    remap: HashMap<String, String>,
    autoremap: bool,
}

/// The blackboard of one tree: every scope and every entry.
#[derive(Clone, Debug)]
pub struct Blackboard {
    entries: Vec<Entry>,
    scopes: Vec<Scope>,
}

impl Default for Blackboard {
    fn default() -> Self {
        Self::new()
    }
}

impl Blackboard {
    /// An empty blackboard with only the root scope.
    #[must_use]
    pub fn new() -> Self {
        Self {
            entries: Vec::new(),
            scopes: vec![Scope::default()],
        }
    }

    /// Adds a SubTree scope under `parent`.
    pub(crate) fn add_scope(&mut self, parent: ScopeId, autoremap: bool) -> ScopeId {
        let id = ScopeId(u32::try_from(self.scopes.len()).unwrap_or(u32::MAX));
        self.scopes.push(Scope {
            parent: Some(parent),
            autoremap,
            ..Scope::default()
        });
        id
    }

    /// Remaps `internal` in `scope` to `external` in its parent.
    pub(crate) fn add_remap(&mut self, scope: ScopeId, internal: &str, external: &str) {
        if let Some(s) = self.scopes.get_mut(scope.0 as usize) {
            s.remap.insert(internal.to_owned(), external.to_owned());
        }
    }

    fn scope(&self, scope: ScopeId) -> Option<&Scope> {
        self.scopes.get(scope.0 as usize)
    }

    /// Finds the entry `key` names in `scope`, following remapping.
    #[must_use]
    pub fn lookup_in(&self, scope: ScopeId, key: &str) -> Option<EntryId> {
        if let Some(rest) = key.strip_prefix('@') {
            return self.lookup_in(ScopeId::ROOT, rest);
        }
        let s = self.scope(scope)?;
        if let Some(&id) = s.local.get(key) {
            return Some(id);
        }
        let parent = s.parent?;
        if let Some(ext) = s.remap.get(key) {
            return self.lookup_in(parent, ext);
        }
        if s.autoremap {
            return self.lookup_in(parent, key);
        }
        None
    }

    /// Finds or creates the entry `key` names in `scope` (BT.CPP's
    /// `createEntry`), declaring its type.
    ///
    /// # Errors
    /// When the entry exists with another strong type.
    pub(crate) fn declare_in(
        &mut self,
        scope: ScopeId,
        key: &str,
        ty: PortType,
    ) -> Result<EntryId> {
        if let Some(rest) = key.strip_prefix('@') {
            return self.declare_in(ScopeId::ROOT, rest, ty);
        }
        let (local, remap, autoremap, parent) = match self.scope(scope) {
            Some(s) => (
                s.local.get(key).copied(),
                s.remap.get(key).cloned(),
                s.autoremap,
                s.parent,
            ),
            None => return Err(self.err(key, "unknown scope")),
        };
        if let Some(id) = local {
            let prev = self
                .entries
                .get(id.0 as usize)
                .map_or(PortType::Any, |e| e.ty);
            if prev.is_strongly_typed() && ty.is_strongly_typed() && prev != ty {
                // BT.CPP lets a string entry feed any typed port (convertFromString).
                if prev != PortType::String {
                    return Err(self.err(
                        key,
                        &format!(
                            "once declared, the type of a port shall not change: previously \
                             declared type [{}], current type [{}]",
                            prev.xml_name(),
                            ty.xml_name()
                        ),
                    ));
                }
            }
            if !prev.is_strongly_typed()
                && ty.is_strongly_typed()
                && let Some(e) = self.entries.get_mut(id.0 as usize)
                && e.value == Value::Empty
            {
                e.ty = ty;
            }
            return Ok(id);
        }
        if let Some(parent) = parent {
            if let Some(ext) = remap {
                return self.declare_in(parent, &ext, ty);
            }
            if autoremap && !key.starts_with('_') {
                return self.declare_in(parent, key, ty);
            }
        }
        let id = EntryId(u32::try_from(self.entries.len()).unwrap_or(u32::MAX));
        self.entries.push(Entry {
            key: key.to_owned(),
            value: Value::Empty,
            ty,
            sequence: 0,
        });
        if let Some(s) = self.scopes.get_mut(scope.0 as usize) {
            s.local.insert(key.to_owned(), id);
        }
        Ok(id)
    }

    /// Creates (or finds) an entry local to `scope`, ignoring remapping: the
    /// constant attributes of a `<SubTree>` are stored this way.
    pub(crate) fn declare_local(&mut self, scope: ScopeId, key: &str) -> Result<EntryId> {
        if let Some(&id) = self.scope(scope).and_then(|s| s.local.get(key)) {
            return Ok(id);
        }
        let id = EntryId(u32::try_from(self.entries.len()).unwrap_or(u32::MAX));
        self.entries.push(Entry {
            key: key.to_owned(),
            value: Value::Empty,
            ty: PortType::Any,
            sequence: 0,
        });
        match self.scopes.get_mut(scope.0 as usize) {
            Some(s) => {
                s.local.insert(key.to_owned(), id);
                Ok(id)
            }
            None => Err(self.err(key, "unknown scope")),
        }
    }

    fn err(&self, key: &str, message: &str) -> Error {
        Error::Blackboard {
            key: key.to_owned(),
            message: message.to_owned(),
        }
    }

    /// The value of an entry.
    #[must_use]
    pub fn value(&self, id: EntryId) -> &Value {
        static EMPTY: Value = Value::Empty;
        self.entries.get(id.0 as usize).map_or(&EMPTY, |e| &e.value)
    }

    /// How many times the entry has been written.
    #[must_use]
    pub fn sequence(&self, id: EntryId) -> u64 {
        self.entries.get(id.0 as usize).map_or(0, |e| e.sequence)
    }

    /// The entry's key in the scope that owns it.
    #[must_use]
    pub fn key(&self, id: EntryId) -> &str {
        self.entries
            .get(id.0 as usize)
            .map_or("", |e| e.key.as_str())
    }

    /// The entry's declared type.
    #[must_use]
    pub fn entry_type(&self, id: EntryId) -> PortType {
        self.entries
            .get(id.0 as usize)
            .map_or(PortType::Any, |e| e.ty)
    }

    /// Writes a value into an entry with BehaviorTree.CPP's type rules: an
    /// untyped entry takes the value's type; a typed entry accepts a value of
    /// its type, a string that converts to it, or a number that converts
    /// without loss.
    ///
    /// # Errors
    /// When the value does not fit the entry's type.
    pub fn write(&mut self, id: EntryId, value: Value) -> Result<()> {
        let Some(e) = self.entries.get_mut(id.0 as usize) else {
            return Err(Error::Blackboard {
                key: format!("#{}", id.0),
                message: "no such entry".into(),
            });
        };
        let vt = PortType::of_value(&value);
        let stored = if !e.ty.is_strongly_typed() || e.ty == vt || value == Value::Empty {
            if !e.ty.is_strongly_typed() && vt.is_strongly_typed() && e.sequence > 0 {
                e.ty = vt;
            }
            value
        } else if let Value::Str(s) = &value {
            match parse_as(e.ty, s) {
                Ok(v) => v,
                Err(msg) => {
                    return Err(Error::Blackboard {
                        key: e.key.clone(),
                        message: msg,
                    });
                }
            }
        } else {
            match (e.ty, &value) {
                #[allow(clippy::cast_precision_loss)]
                (PortType::Double, Value::Int(i)) => Value::Double(*i as f64),
                #[allow(clippy::cast_possible_truncation)]
                (PortType::Int, Value::Double(d)) if d.fract() == 0.0 => Value::Int(*d as i64),
                (PortType::Bool, Value::Int(i)) if *i == 0 || *i == 1 => Value::Bool(*i == 1),
                (PortType::Int, Value::Bool(b)) => Value::Int(i64::from(*b)),
                (PortType::String | PortType::Status | PortType::Numbers, v)
                    if e.ty == PortType::String =>
                {
                    Value::Str(match v {
                        Value::Int(i) => i.to_string(),
                        Value::Double(d) => d.to_string(),
                        Value::Bool(b) => b.to_string(),
                        _ => String::new(),
                    })
                }
                _ => {
                    return Err(Error::Blackboard {
                        key: e.key.clone(),
                        message: format!(
                            "once declared, the type of a port shall not change: previously \
                             declared type [{}], current type [{}]",
                            e.ty.xml_name(),
                            vt.xml_name()
                        ),
                    });
                }
            }
        };
        e.value = stored;
        e.sequence += 1;
        Ok(())
    }

    /// Sets `key` in the root scope, creating the entry if needed.
    ///
    /// # Errors
    /// When the value does not fit the entry's declared type.
    pub fn set(&mut self, key: &str, value: impl Into<Value>) -> Result<()> {
        self.set_in(ScopeId::ROOT, key, value.into())
    }

    /// Sets `key` in `scope`, creating the entry if needed (BT.CPP's
    /// `Blackboard::set`: a string creates an untyped entry).
    ///
    /// # Errors
    /// When the value does not fit the entry's declared type.
    pub fn set_in(&mut self, scope: ScopeId, key: &str, value: Value) -> Result<()> {
        let id = match self.lookup_in(scope, key) {
            Some(id) => id,
            None => {
                let ty = match &value {
                    Value::Str(_) | Value::Empty => PortType::Any,
                    v => PortType::of_value(v),
                };
                self.declare_in(scope, key, ty)?
            }
        };
        self.write(id, value)
    }

    /// The entry `key` names in the root scope.
    #[must_use]
    pub fn entry_id(&self, key: &str) -> Option<EntryId> {
        self.lookup_in(ScopeId::ROOT, key)
    }

    /// The raw value of `key` in the root scope.
    #[must_use]
    pub fn get_value(&self, key: &str) -> Option<&Value> {
        self.entry_id(key).map(|id| self.value(id))
    }

    /// Reads `key` from the root scope as `T`, converting strings.
    ///
    /// # Errors
    /// When there is no such entry, it is empty, or it does not convert.
    pub fn get<T: PortValue>(&self, key: &str) -> Result<T> {
        let id = self
            .entry_id(key)
            .ok_or_else(|| self.err(key, "no such entry in the root blackboard"))?;
        T::from_value(self.value(id)).map_err(|m| self.err(key, &m))
    }

    /// The keys of the root scope, sorted.
    #[must_use]
    pub fn keys(&self) -> Vec<&str> {
        let mut keys: Vec<&str> = self
            .scopes
            .first()
            .map(|s| s.local.keys().map(String::as_str).collect())
            .unwrap_or_default();
        keys.sort_unstable();
        keys
    }

    /// Removes `key` from `scope` (BT.CPP's `unset`): the entry is emptied and
    /// forgotten by the scope that owns it.
    pub fn unset_in(&mut self, scope: ScopeId, key: &str) {
        if let Some(s) = self.scopes.get_mut(scope.0 as usize)
            && let Some(id) = s.local.remove(key)
            && let Some(e) = self.entries.get_mut(id.0 as usize)
        {
            e.value = Value::Empty;
        }
    }
}
