//! The BehaviorTree.CPP 4.x scripting language.
//!
//! Scripts are what the `Script` and `ScriptCondition` nodes run, and what the
//! `_skipIf`, `_failureIf`, `_successIf`, `_while` pre-conditions and the
//! `_onSuccess`, `_onFailure`, `_onHalted`, `_post` post-conditions contain.
//! This module is a re-implementation of BehaviorTree.CPP 4.8's scripting,
//! including its quirks, checked against the C++ library:
//!
//! * **Literals**: integers (`42`, `+7`, `0x1F`), reals (`1.5`, `1e3`,
//!   `2.5E-1`), strings in single or double quotes (no escapes, ASCII only),
//!   `true` / `false`.  A number directly followed by `.`, a letter or `_` is an
//!   error (so `3..'a'` must be written `3 .. 'a'`).
//! * **Names** are blackboard keys (`@key` names the root blackboard) or
//!   registered enum names (an enum wins over a blackboard entry and reads as a
//!   real).  A name may not start with `true` or `false`.
//! * **Operators**, loosest first: assignment `:=` `=` `+=` `-=` `*=` `/=`
//!   (not chainable), ternary `?:` (not chainable), logic `&&` `||` (one
//!   level, left to right, both sides always evaluated), comparisons `==` `!=`
//!   `<` `<=` `>` `>=` (chainable: `1 < x < 3`), then one of three operator
//!   *groups*: math (`+ -`, then `* /`, then prefix `-`), bits (`| ^`, then
//!   `&`, then prefix `~ !`) or strings (`..`).  Operators of different groups
//!   cannot be mixed in one expression, even across a comparison or `&&`
//!   (`-x < 0 && !y` is an error; parenthesise).  As in BehaviorTree.CPP, a
//!   chain of `+`/`-` or of `*`/`/` groups to the *right*: `8-4-2` is `6`.
//!   There are no `and` / `or` / `not` keywords.
//! * **Statements** are separated by `;` (no trailing `;`); a newline is only
//!   whitespace.  The value of a script is the value of its last statement.
//! * **Values**: arithmetic, comparisons, logic and bit operations all produce
//!   [`Value::Double`] (`3/2` is `1.5`, `1+2` is `3.0`, `1 < 2` is `1.0`); a
//!   literal keeps its type.  A string compared to a number is converted to a
//!   number (see [`string_to_number`]); a string never takes part in
//!   arithmetic (`'3' + 1` is an error), but `'a' + 'b'` and `..` concatenate.
//!   Assigning to an existing entry keeps the entry's type (assigning `1.5` to
//!   an integer entry is an error, `2.0` stores `2`).  An integer whose
//!   magnitude is 2^53 or more cannot take part in arithmetic or comparisons.
//! * **Limits**: at most 256 operators per expression (as in lexy; the inside
//!   of parentheses counts apart); unlike BehaviorTree.CPP, nesting deeper
//!   than about 300 levels is refused rather than exhausting the stack.
//!
//! Parse once with [`Script::parse`], then [`Script::eval`] /
//! [`Script::eval_bool`] every tick against an [`Env`].

use std::collections::HashMap;
use std::fmt;

mod convert;
mod eval;
mod lexer;
mod parser;

#[cfg(test)]
mod tests;

pub use convert::{ValueKind, convert_from_string, string_to_double, string_to_number};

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

impl Value {
    /// Whether this is a number for the scripting language: `Int`, `Double` or
    /// `Bool` (BehaviorTree.CPP stores booleans as integers).
    pub fn is_number(&self) -> bool {
        matches!(self, Value::Int(_) | Value::Double(_) | Value::Bool(_))
    }

    /// Whether this is a [`Value::Str`].
    pub fn is_string(&self) -> bool {
        matches!(self, Value::Str(_))
    }

    /// Whether this is [`Value::Empty`].
    pub fn is_empty(&self) -> bool {
        matches!(self, Value::Empty)
    }

    /// The name of the value's type, as used in error messages:
    /// `"empty"`, `"bool"`, `"int"`, `"double"` or `"string"`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Empty => "empty",
            Value::Bool(_) => "bool",
            Value::Int(_) => "int",
            Value::Double(_) => "double",
            Value::Str(_) => "string",
        }
    }

    /// The [`ValueKind`] of this value, `None` for [`Value::Empty`].
    pub fn kind(&self) -> Option<ValueKind> {
        match self {
            Value::Empty => None,
            Value::Bool(_) => Some(ValueKind::Bool),
            Value::Int(_) => Some(ValueKind::Int),
            Value::Double(_) => Some(ValueKind::Double),
            Value::Str(_) => Some(ValueKind::Str),
        }
    }

    /// Converts to `bool` exactly as BehaviorTree.CPP's `Any::cast<bool>()`,
    /// which is what `ScriptCondition` and the pre-conditions use: `Bool` as
    /// is; `Int` 0 or 1 only; `Double` non-negative (`0.0` is false, anything
    /// else, NaN included, is true); strings and negative numbers are errors.
    ///
    /// # Errors
    ///
    /// [`ScriptError::Eval`] with BehaviorTree.CPP's message for a value that
    /// does not convert (`2`, `-1`, `-0.5`, any string, `Empty`).
    pub fn to_bool(&self) -> Result<bool, ScriptError> {
        convert::cast_bool(self).map_err(|message| ScriptError::Eval {
            message: message.into_owned(),
        })
    }

    /// Converts to `f64` as BehaviorTree.CPP's `Any::cast<double>()`: numbers
    /// (an integer beyond 2^53 that a double cannot hold exactly is an error),
    /// and strings parsed like C's `strtod` (see [`string_to_double`]).
    ///
    /// # Errors
    ///
    /// [`ScriptError::Eval`] for an integer of magnitude 2^53 or more, a
    /// string with no number at its start, and `Empty`.
    pub fn to_f64(&self) -> Result<f64, ScriptError> {
        convert::cast_double(self).map_err(|message| ScriptError::Eval {
            message: message.into_owned(),
        })
    }
}

/// Formats like BehaviorTree.CPP's `Any::cast<std::string>()`: integers in
/// decimal, booleans as `1` / `0`, reals like C++ `std::to_string`
/// (`"%f"`: `1.500000`, `inf`, `nan`), strings as they are, `Empty` as nothing.
impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Empty => Ok(()),
            Value::Bool(b) => f.write_str(if *b { "1" } else { "0" }),
            Value::Int(i) => write!(f, "{i}"),
            Value::Double(d) => convert::write_double(f, *d),
            Value::Str(s) => f.write_str(s),
        }
    }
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
    /// [`convert_from_string`] (also when the entry is still empty); a free
    /// numeric entry reads it like a comparison does ([`string_to_number`])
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
    /// The script is not valid; found by [`Script::parse`].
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

/// A parsed script, ready to run many times (parse once at tree load, evaluate every tick; evaluation must not re-parse and should allocate as little as possible).
#[derive(Clone, Debug)]
pub struct Script {
    source: Box<str>,
    statements: Box<[parser::Statement]>,
}

impl Script {
    /// Parses a script.
    ///
    /// As BehaviorTree.CPP's `ParseScript`, a script with no statement (empty
    /// or blank) is an error, `"Empty Script"`.  (BehaviorTree.CPP's `Script`
    /// node skips an empty `code` entirely, while `ScriptCondition` fails on
    /// it; that is the node's business.)
    ///
    /// # Errors
    ///
    /// [`ScriptError::Parse`] with the byte offset of the first problem.
    pub fn parse(source: &str) -> Result<Script, ScriptError> {
        let statements = parser::parse(source).map_err(|e| ScriptError::Parse {
            position: e.pos,
            message: e.msg.into_owned(),
        })?;
        Ok(Script {
            source: source.into(),
            statements: statements.into_boxed_slice(),
        })
    }

    /// Runs every statement in order and returns the value of the last one.
    ///
    /// Assignments write into `env` as they run, so a failing statement leaves
    /// the effects of the statements before it (and `x := <failing>` leaves
    /// `x` created but empty, as in BehaviorTree.CPP).
    ///
    /// # Errors
    ///
    /// [`ScriptError::Eval`] when a statement fails (an unknown name, an
    /// operation on the wrong types, an impossible conversion, an error from
    /// [`Env::set`]); the message ends with `(at byte N)`.
    pub fn eval(&self, env: &mut dyn Env) -> Result<Value, ScriptError> {
        let Some((last, init)) = self.statements.split_last() else {
            return Ok(Value::Empty);
        };
        for statement in init {
            eval::eval(&statement.expr, env).map_err(ScriptError::from)?;
        }
        Ok(eval::eval(&last.expr, env)
            .map_err(ScriptError::from)?
            .into_owned())
    }

    /// For conditions: evaluate and convert to bool as BT.CPP does for ScriptCondition / _skipIf etc.
    ///
    /// That is [`Value::to_bool`] of the script's value: `1`, `1.0`, `0.5`,
    /// `true` and comparisons that hold are true; `0`, `0.0`, `false` false;
    /// `2`, `-1`, `-0.5`, any string and an empty value are errors.
    ///
    /// # Errors
    ///
    /// As [`Script::eval`], and [`ScriptError::Eval`] when the value is not
    /// a boolean for BehaviorTree.CPP.
    pub fn eval_bool(&self, env: &mut dyn Env) -> Result<bool, ScriptError> {
        let value = self.eval(env)?;
        convert::cast_bool(&value).map_err(|message| {
            let position = self.statements.last().map_or(0, |s| s.pos);
            ScriptError::Eval {
                message: format!("{message} (at byte {position})"),
            }
        })
    }

    /// The source text the script was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }
}

impl From<eval::EvalError> for ScriptError {
    fn from(e: eval::EvalError) -> Self {
        ScriptError::Eval {
            message: format!("{} (at byte {})", e.msg, e.pos),
        }
    }
}
