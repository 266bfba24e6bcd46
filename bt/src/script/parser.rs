//! Parser: source text to a list of expression trees.
//!
//! This reproduces the operator-precedence ("Pratt") parser that lexy builds
//! from BehaviorTree.CPP's grammar, with its binding powers, including two
//! quirks scripts depend on:
//!
//! * **Groups.**  The operand of a comparison is one of three groups (math
//!   `+ - * /` and prefix `-`; bits `& | ^` and prefix `~ !`; strings `..`).
//!   The first grouped operator of an expression fixes its group, and any
//!   operator of another group anywhere in the same expression (outside
//!   parentheses) is an error.
//! * **Right grouping.**  The right operand of `+ -` may itself contain `+ -`
//!   (and that of `* /` may contain `* /`), because lexy also reaches the math
//!   operators through the `..` operation at a deeper level: `8-4-2` is
//!   `8-(4-2)`.  `| ^ & .. && ||` group to the left.
//!
//! Every expression (the whole statement, the inside of parentheses, the
//! middle of `?:`) may hold at most 256 operators, as in lexy.

use super::lexer::{Atom, Class, Cursor, Infix, Prefix, SyntaxError, Ws};
use super::value::Value;

/// Most operators in one expression (lexy's `max_operator_nesting`).
const MAX_OPERATORS: u32 = 256;
/// Deepest recursion of the parser, to keep the stack bounded.
const MAX_RECURSION: u32 = 320;
/// Deepest expression tree, to keep evaluation's stack bounded.
const MAX_TREE_DEPTH: usize = 320;

/// A unary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum UnaryOp {
    Negate,
    Complement,
    Not,
}

/// A binary (non-comparison, non-assignment) operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Concat,
    BitAnd,
    BitOr,
    BitXor,
    And,
    Or,
}

impl BinaryOp {
    pub(super) fn symbol(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Concat => "..",
            BinaryOp::BitAnd => "&",
            BinaryOp::BitOr => "|",
            BinaryOp::BitXor => "^",
            BinaryOp::And => "&&",
            BinaryOp::Or => "||",
        }
    }
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum CmpOp {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    pub(super) fn symbol(self) -> &'static str {
        match self {
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }
}

/// An assignment operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum AssignOp {
    Create,
    Existing,
    Add,
    Sub,
    Mul,
    Div,
}

impl AssignOp {
    pub(super) fn symbol(self) -> &'static str {
        match self {
            AssignOp::Create => ":=",
            AssignOp::Existing => "=",
            AssignOp::Add => "+=",
            AssignOp::Sub => "-=",
            AssignOp::Mul => "*=",
            AssignOp::Div => "/=",
        }
    }
}

/// An expression tree.  `pos` is the byte offset of the operator (or name),
/// used in error messages.
#[derive(Clone, Debug)]
pub(super) enum Node {
    Literal(Value),
    Name {
        name: Box<str>,
        pos: u32,
    },
    Unary {
        op: UnaryOp,
        pos: u32,
        operand: Box<Node>,
    },
    Binary {
        op: BinaryOp,
        pos: u32,
        lhs: Box<Node>,
        rhs: Box<Node>,
    },
    /// `first op1 operand1 op2 operand2 ...`, all pairs must hold.
    Compare {
        first: Box<Node>,
        rest: Box<[(CmpOp, u32, Node)]>,
    },
    Conditional {
        pos: u32,
        cond: Box<Node>,
        then: Box<Node>,
        otherwise: Box<Node>,
    },
    /// `target` is `None` when the left side is not a name (an error when run).
    Assign {
        op: AssignOp,
        pos: u32,
        target: Option<Box<str>>,
        value: Box<Node>,
    },
}

/// One statement: its expression and where it starts.
#[derive(Clone, Debug)]
pub(super) struct Statement {
    pub(super) expr: Node,
    pub(super) pos: usize,
}

/// Parses a whole script into its statements.
pub(super) fn parse(src: &str) -> Result<Vec<Statement>, SyntaxError> {
    let mut p = Parser {
        cur: Cursor::new(src),
        depth: 0,
    };
    let mut statements = Vec::new();
    p.cur.skip_ws(Ws::Top);
    if p.cur.at_end() {
        return Err(SyntaxError::new(0, "Empty Script"));
    }
    loop {
        let pos = p.cur.pos();
        let expr = p.expression(Ws::Top)?;
        check_depth(&expr)?;
        statements.push(Statement { expr, pos });
        p.cur.skip_ws(Ws::Top);
        if p.cur.at_end() {
            return Ok(statements);
        }
        if !p.cur.peek_is(b';') {
            return Err(SyntaxError::new(p.cur.pos(), "expected ';'"));
        }
        let separator = p.cur.pos();
        p.cur.advance(1);
        p.cur.skip_ws(Ws::Top);
        if p.cur.at_end() {
            return Err(SyntaxError::new(separator, "unexpected trailing separator"));
        }
    }
}

/// Per-expression state: the operator group in use and the operator count.
struct ExprState {
    group: u8,
    operators: u32,
    ws: Ws,
}

struct Parser<'a> {
    cur: Cursor<'a>,
    depth: u32,
}

/// Binding powers, as lexy derives them from the grammar.
mod bp {
    /// Where a whole expression starts (the assignment's left power).
    pub(super) const ROOT: u8 = 2;
    pub(super) const PREFIX_OPERAND: u8 = 15;
}

impl Class {
    /// The highest left binding power with which lexy can see this operator
    /// (math operators are also reachable through `..` one level deeper).
    fn max_left(self) -> u8 {
        match self {
            Class::Assign => 2,
            Class::Conditional => 4,
            Class::Logical => 6,
            Class::Comparison => 8,
            Class::BitOr | Class::Concat => 10,
            Class::MathSum | Class::BitAnd => 12,
            Class::MathProduct => 14,
        }
    }

    /// The binding power its right operand is parsed with.
    fn right(self) -> u8 {
        match self {
            Class::Assign => 3,
            Class::Conditional => 5,
            Class::Logical => 7,
            Class::Comparison => 9,
            Class::MathSum | Class::BitOr | Class::Concat => 11,
            Class::MathProduct | Class::BitAnd => 13,
        }
    }

    /// Operator group: 1 math, 2 bits, 3 strings, 0 none.
    fn group(self) -> u8 {
        match self {
            Class::MathSum | Class::MathProduct => 1,
            Class::BitOr | Class::BitAnd => 2,
            Class::Concat => 3,
            Class::Assign | Class::Conditional | Class::Logical | Class::Comparison => 0,
        }
    }
}

fn prefix_group(op: Prefix) -> u8 {
    match op {
        Prefix::Negate => 1,
        Prefix::Complement | Prefix::Not => 2,
    }
}

fn to_u32(pos: usize) -> u32 {
    u32::try_from(pos).unwrap_or(u32::MAX)
}

impl<'a> Parser<'a> {
    /// A complete expression with its own operator state.
    fn expression(&mut self, ws: Ws) -> Result<Node, SyntaxError> {
        let mut state = ExprState {
            group: 0,
            operators: 0,
            ws,
        };
        self.parse_bp(bp::ROOT, &mut state)
    }

    /// Counts an operator and checks its group.
    fn operator(&self, st: &mut ExprState, pos: usize, group: u8) -> Result<(), SyntaxError> {
        if st.operators >= MAX_OPERATORS {
            return Err(SyntaxError::new(
                pos,
                "maximum operator nesting level exceeded",
            ));
        }
        st.operators += 1;
        if group != 0 {
            if st.group == 0 {
                st.group = group;
            } else if st.group != group {
                return Err(SyntaxError::new(
                    pos,
                    "operator cannot be mixed with previous operators",
                ));
            }
        }
        Ok(())
    }

    fn parse_bp(&mut self, min: u8, st: &mut ExprState) -> Result<Node, SyntaxError> {
        if self.depth >= MAX_RECURSION {
            return Err(SyntaxError::new(
                self.cur.pos(),
                "expression nested too deeply",
            ));
        }
        self.depth += 1;
        let result = self.parse_bp_inner(min, st);
        self.depth -= 1;
        result
    }

    fn parse_bp_inner(&mut self, min: u8, st: &mut ExprState) -> Result<Node, SyntaxError> {
        let mut lhs = self.parse_lhs(st)?;
        loop {
            self.cur.skip_ws(st.ws);
            let Some((op, len)) = self.cur.infix(|op| op.class().max_left() >= min) else {
                return Ok(lhs);
            };
            let pos = self.cur.pos();
            let class = op.class();
            self.operator(st, pos, class.group())?;
            self.cur.advance(len);
            lhs = match class {
                Class::Comparison => self.comparison(lhs, op, pos, st)?,
                Class::Conditional => self.conditional(lhs, pos, st)?,
                Class::Assign => self.assignment(lhs, op, pos, st)?,
                _ => {
                    let rhs = self.parse_bp(class.right(), st)?;
                    Node::Binary {
                        op: binary_op(op),
                        pos: to_u32(pos),
                        lhs: Box::new(lhs),
                        rhs: Box::new(rhs),
                    }
                }
            };
        }
    }

    /// `lhs op operand (op operand)*`; only the first operator counts.
    fn comparison(
        &mut self,
        first: Node,
        op: Infix,
        pos: usize,
        st: &mut ExprState,
    ) -> Result<Node, SyntaxError> {
        let mut rest = Vec::new();
        let mut op = op;
        let mut pos = pos;
        loop {
            let operand = self.parse_bp(Class::Comparison.right(), st)?;
            rest.push((cmp_op(op), to_u32(pos), operand));
            self.cur.skip_ws(st.ws);
            match self.cur.infix(|o| o.class() == Class::Comparison) {
                Some((next, len)) => {
                    op = next;
                    pos = self.cur.pos();
                    self.cur.advance(len);
                }
                None => break,
            }
        }
        Ok(Node::Compare {
            first: Box::new(first),
            rest: rest.into_boxed_slice(),
        })
    }

    /// `cond ? then : otherwise`, not chainable.
    fn conditional(
        &mut self,
        cond: Node,
        pos: usize,
        st: &mut ExprState,
    ) -> Result<Node, SyntaxError> {
        let then = self.expression(Ws::Nested)?;
        self.cur.skip_ws(Ws::Nested);
        if !self.cur.peek_is(b':') {
            return Err(SyntaxError::new(self.cur.pos(), "expected ':'"));
        }
        self.cur.advance(1);
        let otherwise = self.parse_bp(Class::Conditional.right(), st)?;
        self.cur.skip_ws(st.ws);
        if self.cur.peek_is(b'?') {
            return Err(SyntaxError::new(
                self.cur.pos(),
                "operator cannot be chained",
            ));
        }
        Ok(Node::Conditional {
            pos: to_u32(pos),
            cond: Box::new(cond),
            then: Box::new(then),
            otherwise: Box::new(otherwise),
        })
    }

    /// `target op value`, not chainable.
    fn assignment(
        &mut self,
        target: Node,
        op: Infix,
        pos: usize,
        st: &mut ExprState,
    ) -> Result<Node, SyntaxError> {
        let value = self.parse_bp(Class::Assign.right(), st)?;
        self.cur.skip_ws(st.ws);
        if self.cur.infix(|o| o.class() == Class::Assign).is_some() {
            return Err(SyntaxError::new(
                self.cur.pos(),
                "operator cannot be chained",
            ));
        }
        let target = match target {
            Node::Name { name, .. } => Some(name),
            _ => None,
        };
        Ok(Node::Assign {
            op: assign_op(op),
            pos: to_u32(pos),
            target,
            value: Box::new(value),
        })
    }

    /// Prefix operators, then an atom.
    fn parse_lhs(&mut self, st: &mut ExprState) -> Result<Node, SyntaxError> {
        self.cur.skip_ws(st.ws);
        if let Some(op) = self.cur.prefix() {
            let pos = self.cur.pos();
            self.operator(st, pos, prefix_group(op))?;
            self.cur.advance(1);
            let operand = self.parse_bp(bp::PREFIX_OPERAND, st)?;
            return Ok(Node::Unary {
                op: match op {
                    Prefix::Negate => UnaryOp::Negate,
                    Prefix::Complement => UnaryOp::Complement,
                    Prefix::Not => UnaryOp::Not,
                },
                pos: to_u32(pos),
                operand: Box::new(operand),
            });
        }
        let pos = self.cur.pos();
        Ok(match self.cur.atom()? {
            Atom::LParen => {
                let inner = self.expression(Ws::Nested)?;
                self.cur.skip_ws(Ws::Nested);
                if !self.cur.peek_is(b')') {
                    return Err(SyntaxError::new(self.cur.pos(), "expected ')'"));
                }
                self.cur.advance(1);
                inner
            }
            Atom::Bool(b) => Node::Literal(Value::Bool(b)),
            Atom::Name(name) => Node::Name {
                name: name.into(),
                pos: to_u32(pos),
            },
            Atom::Str(s) => Node::Literal(Value::Str(s.to_owned())),
            Atom::Int(i) => Node::Literal(Value::Int(i)),
            Atom::Real(r) => Node::Literal(Value::Double(r)),
        })
    }
}

fn binary_op(op: Infix) -> BinaryOp {
    match op {
        Infix::Add => BinaryOp::Add,
        Infix::Sub => BinaryOp::Sub,
        Infix::Mul => BinaryOp::Mul,
        Infix::Div => BinaryOp::Div,
        Infix::Concat => BinaryOp::Concat,
        Infix::BitAnd => BinaryOp::BitAnd,
        Infix::BitOr => BinaryOp::BitOr,
        Infix::BitXor => BinaryOp::BitXor,
        Infix::And => BinaryOp::And,
        // Only `||` is left; other classes never reach here.
        _ => BinaryOp::Or,
    }
}

fn cmp_op(op: Infix) -> CmpOp {
    match op {
        Infix::Ne => CmpOp::Ne,
        Infix::Lt => CmpOp::Lt,
        Infix::Le => CmpOp::Le,
        Infix::Gt => CmpOp::Gt,
        Infix::Ge => CmpOp::Ge,
        _ => CmpOp::Eq,
    }
}

fn assign_op(op: Infix) -> AssignOp {
    match op {
        Infix::AssignExisting => AssignOp::Existing,
        Infix::AssignAdd => AssignOp::Add,
        Infix::AssignSub => AssignOp::Sub,
        Infix::AssignMul => AssignOp::Mul,
        Infix::AssignDiv => AssignOp::Div,
        _ => AssignOp::Create,
    }
}

/// Rejects trees too deep to evaluate recursively (walks without recursion).
fn check_depth(root: &Node) -> Result<(), SyntaxError> {
    let mut stack: Vec<(&Node, usize)> = vec![(root, 1)];
    while let Some((node, depth)) = stack.pop() {
        if depth > MAX_TREE_DEPTH {
            return Err(SyntaxError::new(
                node_pos(node).unwrap_or_else(|| node_pos(root).unwrap_or(0)),
                "expression nested too deeply",
            ));
        }
        match node {
            Node::Literal(_) | Node::Name { .. } => {}
            Node::Unary { operand, .. } => stack.push((operand, depth + 1)),
            Node::Binary { lhs, rhs, .. } => {
                stack.push((lhs, depth + 1));
                stack.push((rhs, depth + 1));
            }
            Node::Compare { first, rest } => {
                stack.push((first, depth + 1));
                stack.extend(rest.iter().map(|(_, _, n)| (n, depth + 1)));
            }
            Node::Conditional {
                cond,
                then,
                otherwise,
                ..
            } => {
                stack.push((cond, depth + 1));
                stack.push((then, depth + 1));
                stack.push((otherwise, depth + 1));
            }
            Node::Assign { value, .. } => stack.push((value, depth + 1)),
        }
    }
    Ok(())
}

fn node_pos(node: &Node) -> Option<usize> {
    match node {
        Node::Literal(_) => None,
        Node::Name { pos, .. }
        | Node::Unary { pos, .. }
        | Node::Binary { pos, .. }
        | Node::Conditional { pos, .. }
        | Node::Assign { pos, .. } => Some(*pos as usize),
        Node::Compare { rest, .. } => rest.first().map(|(_, p, _)| *p as usize),
    }
}
