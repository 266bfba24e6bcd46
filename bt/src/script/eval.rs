//! Evaluation of expression trees, following BehaviorTree.CPP's
//! `operators.hpp` rule for rule.

use std::borrow::Cow;

use super::convert::{
    self, EQ_EPSILON, ERR_EMPTY_CAST, ERR_FLOAT_TO_INT, ERR_STRING_TO_NUMBER, Msg,
};
use super::parser::{AssignOp, BinaryOp, CmpOp, Node, UnaryOp};
use super::value::{Env, Value, ValueKind};

/// A run-time error: message and byte offset of the operator or name.
#[derive(Debug)]
pub(super) struct EvalError {
    pub(super) msg: Msg,
    pub(super) pos: u32,
}

type Result<T> = std::result::Result<T, EvalError>;

fn fail<T>(pos: u32, msg: impl Into<Msg>) -> Result<T> {
    Err(EvalError {
        msg: msg.into(),
        pos,
    })
}

/// Attaches a position to a conversion error.
trait At<T> {
    fn at(self, pos: u32) -> Result<T>;
}

impl<T> At<T> for std::result::Result<T, Msg> {
    fn at(self, pos: u32) -> Result<T> {
        self.map_err(|msg| EvalError { msg, pos })
    }
}

/// Evaluates a node.  Literals are borrowed from the tree, so evaluating
/// `s == 'text'` allocates nothing for `'text'`.
pub(super) fn eval<'n>(node: &'n Node, env: &mut dyn Env) -> Result<Cow<'n, Value>> {
    match node {
        Node::Literal(v) => Ok(Cow::Borrowed(v)),
        Node::Name { name, pos } => read_name(name, *pos, env).map(Cow::Owned),
        Node::Unary { op, pos, operand } => {
            let v = eval(operand, env)?;
            unary(*op, &v, *pos).map(Cow::Owned)
        }
        Node::Binary { op, pos, lhs, rhs } => {
            let l = eval(lhs, env)?;
            let r = eval(rhs, env)?;
            binary(*op, l, &r, *pos).map(Cow::Owned)
        }
        Node::Compare { first, rest } => compare(first, rest, env).map(Cow::Owned),
        Node::Conditional {
            pos,
            cond,
            then,
            otherwise,
        } => {
            let c = eval(cond, env)?;
            if condition_holds(&c, *pos)? {
                eval(then, env)
            } else {
                eval(otherwise, env)
            }
        }
        Node::Assign {
            op,
            pos,
            target,
            value,
        } => match target {
            Some(key) => assign(*op, key, value, *pos, env).map(Cow::Owned),
            None => fail(*pos, "Assignment left operand not a blackboard entry"),
        },
    }
}

/// A name is an enum (read as a real) or else a blackboard entry.
fn read_name(name: &str, pos: u32, env: &dyn Env) -> Result<Value> {
    if let Some(v) = env.enum_value(name) {
        return Ok(Value::Double(convert::i64_to_f64_lossy(v)));
    }
    match env.get(name) {
        Some(v) => Ok(v),
        None => fail(pos, format!("Variable not found: {name}")),
    }
}

fn not_initialized(side: &str, op: &str, pos: u32) -> EvalError {
    EvalError {
        msg: Cow::Owned(format!(
            "The {side} operand of the operator [{op}] is not initialized"
        )),
        pos,
    }
}

fn unary(op: UnaryOp, v: &Value, pos: u32) -> Result<Value> {
    if v.is_number() {
        let rv = convert::number_to_double(v).at(pos)?;
        Ok(Value::Double(match op {
            UnaryOp::Negate => -rv,
            UnaryOp::Complement => {
                // NaN passes, as in BehaviorTree.CPP (its range test is false for NaN).
                let in_range = rv.is_nan()
                    || (-9_223_372_036_854_775_808.0..=9_223_372_036_854_775_807.0).contains(&rv);
                if !in_range {
                    return fail(pos, "Number out of range for bitwise operation");
                }
                convert::i64_to_f64_lossy(!convert::truncate_like_x86(rv))
            }
            UnaryOp::Not => {
                if rv != 0.0 {
                    0.0
                } else {
                    1.0
                }
            }
        }))
    } else if v.is_string() {
        fail(pos, "Invalid operator for std::string")
    } else {
        fail(pos, "ExprUnaryArithmetic: undefined")
    }
}

fn binary(op: BinaryOp, l: Cow<'_, Value>, r: &Value, pos: u32) -> Result<Value> {
    if l.is_empty() {
        return Err(not_initialized("left", op.symbol(), pos));
    }
    if r.is_empty() {
        return Err(not_initialized("right", op.symbol(), pos));
    }
    if l.is_number() && r.is_number() {
        let lv = convert::number_to_double(&l).at(pos)?;
        let rv = convert::number_to_double(r).at(pos)?;
        return Ok(match op {
            BinaryOp::Add => Value::Double(lv + rv),
            BinaryOp::Sub => Value::Double(lv - rv),
            BinaryOp::Mul => Value::Double(lv * rv),
            BinaryOp::Div => Value::Double(lv / rv),
            // BehaviorTree.CPP falls through to an empty value here.
            BinaryOp::Concat => Value::Empty,
            BinaryOp::BitAnd | BinaryOp::BitOr | BinaryOp::BitXor => {
                let (Some(li), Some(ri)) = (convert::number_to_int(&l), convert::number_to_int(r))
                else {
                    return fail(
                        pos,
                        "Binary operators are not allowed if one of the operands is not an integer",
                    );
                };
                let bits = match op {
                    BinaryOp::BitAnd => li & ri,
                    BinaryOp::BitOr => li | ri,
                    _ => li ^ ri,
                };
                Value::Double(convert::i64_to_f64_lossy(bits))
            }
            BinaryOp::And | BinaryOp::Or => {
                let (Ok(lb), Ok(rb)) = (convert::cast_bool(&l), convert::cast_bool(r)) else {
                    return fail(
                        pos,
                        "Logic operators are not allowed if one of the operands is not castable to bool",
                    );
                };
                let result = if op == BinaryOp::And {
                    lb && rb
                } else {
                    lb || rb
                };
                Value::Double(if result { 1.0 } else { 0.0 })
            }
        });
    }
    let concat_ok = match op {
        BinaryOp::Add => l.is_string() && r.is_string(),
        BinaryOp::Concat => l.is_string() || r.is_string(),
        _ => false,
    };
    if !concat_ok {
        return fail(pos, "Operation not permitted");
    }
    let mut out = match l {
        Cow::Owned(Value::Str(s)) => s,
        other => {
            let mut s = String::new();
            convert::append_string(&mut s, &other);
            s
        }
    };
    convert::append_string(&mut out, r);
    Ok(Value::Str(out))
}

fn compare(first: &Node, rest: &[(CmpOp, u32, Node)], env: &mut dyn Env) -> Result<Value> {
    let mut lhs = eval(first, env)?;
    for (op, pos, node) in rest {
        let rhs = eval(node, env)?;
        let pos = *pos;
        if lhs.is_empty() {
            return Err(not_initialized("left", op.symbol(), pos));
        }
        if rhs.is_empty() {
            return Err(not_initialized("right", op.symbol(), pos));
        }
        let holds = match (&*lhs, &*rhs) {
            (Value::Str(a), Value::Str(b)) => compare_ord(*op, a.as_str(), b.as_str()),
            (Value::Str(a), b) => {
                let lv = convert::string_to_number_impl(a, env).at(pos)?;
                let rv = convert::number_to_double(b).at(pos)?;
                compare_f64(*op, lv, rv)
            }
            (a, Value::Str(b)) => {
                let lv = convert::number_to_double(a).at(pos)?;
                let rv = convert::string_to_number_impl(b, env).at(pos)?;
                compare_f64(*op, lv, rv)
            }
            (a, b) => {
                let lv = convert::number_to_double(a).at(pos)?;
                let rv = convert::number_to_double(b).at(pos)?;
                compare_f64(*op, lv, rv)
            }
        };
        if !holds {
            return Ok(Value::Double(0.0));
        }
        lhs = rhs;
    }
    Ok(Value::Double(1.0))
}

/// Numbers are equal within `f32::EPSILON`; the orderings are written as
/// BehaviorTree.CPP writes them (`<` is "not `>=`"), which makes every
/// ordering with a NaN hold.
fn compare_f64(op: CmpOp, l: f64, r: f64) -> bool {
    let same = (l - r).abs() <= EQ_EPSILON;
    let unordered = l.is_nan() || r.is_nan();
    match op {
        CmpOp::Eq => same,
        CmpOp::Ne => !same,
        CmpOp::Lt => unordered || l < r,
        CmpOp::Gt => unordered || l > r,
        CmpOp::Le => unordered || l <= r,
        CmpOp::Ge => unordered || l >= r,
    }
}

fn compare_ord<T: PartialOrd + ?Sized>(op: CmpOp, l: &T, r: &T) -> bool {
    match op {
        CmpOp::Eq => l == r,
        CmpOp::Ne => l != r,
        CmpOp::Lt => l < r,
        CmpOp::Gt => l > r,
        CmpOp::Le => l <= r,
        CmpOp::Ge => l >= r,
    }
}

/// The test of `?:`: a number is true when not 0; a string is read as a
/// double (`'0'` is false, `'abc'` an error).
fn condition_holds(v: &Value, pos: u32) -> Result<bool> {
    match v {
        Value::Empty => fail(pos, ERR_EMPTY_CAST),
        Value::Str(s) => match convert::string_to_double(s) {
            Some(d) => Ok(d != 0.0),
            None => fail(pos, ERR_STRING_TO_NUMBER),
        },
        number => Ok(convert::number_to_double(number).at(pos)? != 0.0),
    }
}

/// `:=` `=` `+=` `-=` `*=` `/=`, in BehaviorTree.CPP's order: check or
/// create the entry, evaluate the right side, then convert into the entry's
/// type.
fn assign(op: AssignOp, key: &str, rhs: &Node, pos: u32, env: &mut dyn Env) -> Result<Value> {
    if !env.contains(key) {
        if op != AssignOp::Create {
            return fail(
                pos,
                format!(
                    "The blackboard entry [{key}] doesn't exist, yet. If you want to create a \
                     new one, use the operator [:=] instead of [=]"
                ),
            );
        }
        env.set(key, Value::Empty).map_err(|m| EvalError {
            msg: Cow::Owned(m),
            pos,
        })?;
    }
    let value = eval(rhs, env)?;
    if value.is_empty() {
        return Err(not_initialized("right", op.symbol(), pos));
    }
    let current = env.get(key).unwrap_or_default();
    let declared = env.entry_kind(key);
    let stored = match op {
        AssignOp::Create | AssignOp::Existing => {
            store(key, declared, current, value.into_owned(), pos, env)?
        }
        _ => compound(op, declared, current, &value, pos)?,
    };
    env.set(key, stored.clone()).map_err(|m| EvalError {
        msg: Cow::Owned(m),
        pos,
    })?;
    Ok(stored)
}

/// The value `:=` / `=` stores into an entry currently holding `current`.
fn store(
    key: &str,
    declared: Option<ValueKind>,
    current: Value,
    value: Value,
    pos: u32,
    env: &dyn Env,
) -> Result<Value> {
    let mismatch = |current: &Value, value: &Value| {
        let entry_type = declared.map_or(current.type_name(), ValueKind::name);
        format!(
            "Error assigning a value to entry [{key}] with type [{entry_type}]. The right \
             operand has type [{}] and can't be converted to [{entry_type}]",
            value.type_name(),
        )
    };
    match (&current, value) {
        (Value::Str(_), value @ Value::Str(_)) => Ok(value),
        // A string into a typed entry that does not hold a string: its
        // converter (`convertFromString<T>`).
        (_, Value::Str(s)) if declared.is_some() => {
            let kind = declared.unwrap_or(ValueKind::Str);
            convert::convert_from_string_impl(&s, kind).at(pos)
        }
        // An empty entry takes any value.
        (Value::Empty, value) => Ok(value),
        // A string into a free number: read as a number.
        (_, Value::Str(s)) => convert::string_to_number_impl(&s, env)
            .map(Value::Double)
            .at(pos),
        (Value::Str(_), value) => fail(pos, mismatch(&current, &value)),
        // Number into number: keep the entry's type.
        (Value::Double(_), value) => match convert::number_to_double(&value) {
            Ok(d) => Ok(Value::Double(d)),
            Err(_) => fail(pos, mismatch(&current, &value)),
        },
        (Value::Int(_) | Value::Bool(_), value) => match convert::number_to_int(&value) {
            Some(i) => Ok(into_integer_entry(&current, declared, i)),
            None => fail(pos, mismatch(&current, &value)),
        },
    }
}

/// An integer stored into an `Int` or `Bool` entry (BehaviorTree.CPP keeps
/// booleans as integers, so a boolean entry can end up holding 5).
fn into_integer_entry(current: &Value, declared: Option<ValueKind>, i: i64) -> Value {
    let boolean = match declared {
        Some(kind) => kind == ValueKind::Bool,
        None => matches!(current, Value::Bool(_)),
    };
    match i {
        0 | 1 if boolean => Value::Bool(i == 1),
        _ => Value::Int(i),
    }
}

/// `+=` `-=` `*=` `/=`.
fn compound(
    op: AssignOp,
    declared: Option<ValueKind>,
    current: Value,
    value: &Value,
    pos: u32,
) -> Result<Value> {
    if current.is_empty() {
        return Err(not_initialized("left", op.symbol(), pos));
    }
    if value.is_number() {
        if !current.is_number() {
            return fail(
                pos,
                "This Assignment operator can't be used with a non-numeric type",
            );
        }
        let lv = convert::number_to_double(&current).at(pos)?;
        let rv = convert::number_to_double(value).at(pos)?;
        let result = match op {
            AssignOp::Add => lv + rv,
            AssignOp::Sub => lv - rv,
            AssignOp::Mul => lv * rv,
            _ => lv / rv,
        };
        return match current {
            Value::Double(_) => Ok(Value::Double(result)),
            _ => match convert::double_to_int(result) {
                Some(i) => Ok(into_integer_entry(&current, declared, i)),
                None => fail(pos, ERR_FLOAT_TO_INT),
            },
        };
    }
    // The right side is a string.
    if op != AssignOp::Add {
        return fail(pos, "Operator not supported for strings");
    }
    match current {
        Value::Str(mut s) => {
            convert::append_string(&mut s, value);
            Ok(Value::Str(s))
        }
        _ => fail(pos, "Any::copyInto fails"),
    }
}
