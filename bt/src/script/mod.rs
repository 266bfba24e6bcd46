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

mod convert;
mod eval;
mod lexer;
mod parser;
mod value;

#[cfg(test)]
mod tests;

pub use convert::{convert_from_string, string_to_double, string_to_number};
pub use value::{Env, MapEnv, ScriptError, Value, ValueKind};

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
