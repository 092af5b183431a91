//! Lepton expressions as OpenSim's `ExpressionBasedCoordinateForce` parses
//! and evaluates them: `Q = f(q, qdot)`, a string such as
//! `-10*(q-0.5) - 0.1*qdot`.
//!
//! What OpenSim 4.6 does, and so what is done here (read from its sources,
//! `ExpressionBasedCoordinateForce.cpp` and the Lepton it vendors,
//! `Parser.cpp`, `Operation.h`, `ParsedExpression.cpp`; written from what
//! they state, not copied):
//!
//! - **Whitespace** is removed from the whole string before parsing (the
//!   force's `extendConnectToModel`), so `2 3*q` is `23*q` and `1 e3` is
//!   `1e3`. Positions in errors are bytes of the string as given.
//! - **Subexpressions**: `a*q + b; a = 2; b = qdot` — the text after each
//!   `;` is `name = expression`, parsed from the last one back, a name
//!   usable in the main expression and in the definitions to its left.
//! - **Numbers** are Lepton's tokens (digits with one `.`, then `e` or `E`,
//!   an optional sign and digits) read as C++'s `stream >> double` reads
//!   them in the C locale: a token that is not a whole number (`1e`, `.`,
//!   `1e+`) is 0; one whose prefix is a number (`1e3.4`) is that prefix;
//!   one beyond the largest double (`1e400`) is the largest double.
//!   There is no unary plus.
//! - **Operators**: `+ -` bind least, then `* /`, then unary minus, then
//!   `^`, the binary ones left-associative except `^`: `-2^2` is −4,
//!   `2^3^2` is 512, `2*-3` is −6.
//! - **Functions** (Lepton's whole list, arity checked): `sqrt exp log sin
//!   cos sec csc tan cot asin acos atan sinh cosh tanh erf erfc step delta
//!   square cube recip min max abs`; `step(x)` is 1 for `x >= 0`,
//!   `delta(x)` 1 at `x == 0`, `min`/`max` are C++'s `std::min`/`std::max`
//!   (a NaN first argument wins, a NaN second one loses). There is no
//!   `atan2`, `floor`, `ceil` or `select` in this Lepton.
//! - **Variables**: the force binds `q` (the coordinate's value, rad or m)
//!   and `qdot` (its speed, rad/s or m/s), in SI units: OpenSim does no
//!   degree conversion here. Any other name is an error (OpenSim's would
//!   come at the first evaluation).
//! - **Evaluation** is of the tree after Lepton's `optimize()`: constant
//!   subexpressions folded, then its rewrites applied until none applies.
//!   They change values, not only rounding: `q/q` and `q^0` are 1 and
//!   `q-q`, `q*0`, `0/q`, `0^q` are 0 at every `q`; `x/c` is `x*(1/c)`;
//!   integral constant powers are repeated multiplications. All of that
//!   is reproduced, so values agree with OpenSim's to the last bit or
//!   nearly (the elementary functions are the platform's, as OpenSim's).
//! - **Size**: at most [`MAX_NODES`] nodes (a subexpression counted at each
//!   use), so that no text can exhaust the stack or the memory; Lepton
//!   sets no limit.

use std::fmt;

/// A variable of an `ExpressionBasedCoordinateForce`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variable {
    /// `q`: the coordinate's value, rad or m.
    Q,
    /// `qdot`: its speed, rad/s or m/s.
    Qdot,
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operator {
    /// `+`.
    Add,
    /// `-`.
    Subtract,
    /// `*`.
    Multiply,
    /// `/`.
    Divide,
    /// `^`: C's `pow`.
    Power,
}

/// One of Lepton's functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    /// `sqrt`.
    Sqrt,
    /// `exp`.
    Exp,
    /// `log`: natural.
    Log,
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
    /// `sec`: `1/cos`.
    Sec,
    /// `csc`: `1/sin`.
    Csc,
    /// `tan`.
    Tan,
    /// `cot`: `1/tan`.
    Cot,
    /// `asin`.
    Asin,
    /// `acos`.
    Acos,
    /// `atan`.
    Atan,
    /// `sinh`.
    Sinh,
    /// `cosh`.
    Cosh,
    /// `tanh`.
    Tanh,
    /// `erf`.
    Erf,
    /// `erfc`.
    Erfc,
    /// `step`: 1 for `x >= 0`, else 0 (NaN too).
    Step,
    /// `delta`: 1 at `x == 0`, else 0.
    Delta,
    /// `square`: `x*x`.
    Square,
    /// `cube`: `x*x*x`.
    Cube,
    /// `recip`: `1/x`.
    Recip,
    /// `min(a, b)`: `b < a ? b : a`.
    Min,
    /// `max(a, b)`: `a < b ? b : a`.
    Max,
    /// `abs`.
    Abs,
}

/// Lepton's function names, as written.
const FUNCTIONS: [(&str, Function); 25] = [
    ("sqrt", Function::Sqrt),
    ("exp", Function::Exp),
    ("log", Function::Log),
    ("sin", Function::Sin),
    ("cos", Function::Cos),
    ("sec", Function::Sec),
    ("csc", Function::Csc),
    ("tan", Function::Tan),
    ("cot", Function::Cot),
    ("asin", Function::Asin),
    ("acos", Function::Acos),
    ("atan", Function::Atan),
    ("sinh", Function::Sinh),
    ("cosh", Function::Cosh),
    ("tanh", Function::Tanh),
    ("erf", Function::Erf),
    ("erfc", Function::Erfc),
    ("step", Function::Step),
    ("delta", Function::Delta),
    ("square", Function::Square),
    ("cube", Function::Cube),
    ("recip", Function::Recip),
    ("min", Function::Min),
    ("max", Function::Max),
    ("abs", Function::Abs),
];

impl Function {
    /// Its name in an expression.
    pub fn name(self) -> &'static str {
        FUNCTIONS
            .iter()
            .find(|(_, f)| *f == self)
            .map_or("", |(n, _)| n)
    }

    /// How many arguments it takes.
    pub fn arity(self) -> usize {
        match self {
            Function::Min | Function::Max => 2,
            _ => 1,
        }
    }

    fn apply(self, a: &[f64]) -> f64 {
        let x = a[0];
        match self {
            Function::Sqrt => x.sqrt(),
            Function::Exp => x.exp(),
            Function::Log => x.ln(),
            Function::Sin => x.sin(),
            Function::Cos => x.cos(),
            Function::Sec => 1.0 / x.cos(),
            Function::Csc => 1.0 / x.sin(),
            Function::Tan => x.tan(),
            Function::Cot => 1.0 / x.tan(),
            Function::Asin => x.asin(),
            Function::Acos => x.acos(),
            Function::Atan => x.atan(),
            Function::Sinh => x.sinh(),
            Function::Cosh => x.cosh(),
            Function::Tanh => x.tanh(),
            Function::Erf => libm::erf(x),
            Function::Erfc => libm::erfc(x),
            Function::Step => f64::from(u8::from(x >= 0.0)),
            Function::Delta => f64::from(u8::from(x == 0.0)),
            Function::Square => x * x,
            Function::Cube => x * x * x,
            Function::Recip => 1.0 / x,
            Function::Min => {
                if a[1] < x {
                    a[1]
                } else {
                    x
                }
            }
            Function::Max => {
                if x < a[1] {
                    a[1]
                } else {
                    x
                }
            }
            Function::Abs => x.abs(),
        }
    }
}

/// A node of an expression tree: what the parser builds and, with the
/// last three variants (which only Lepton's `optimize()` produces), what
/// is evaluated.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// A number.
    Constant(f64),
    /// `q` or `qdot`.
    Variable(Variable),
    /// `-x`.
    Negate(Box<Node>),
    /// `a op b`.
    Binary(Operator, Box<Node>, Box<Node>),
    /// `f(args)`, as many arguments as `f` takes.
    Call(Function, Vec<Node>),
    /// `x + c`.
    AddConstant(f64, Box<Node>),
    /// `x * c`.
    MultiplyConstant(f64, Box<Node>),
    /// `x ^ c`: by repeated multiplication when `c` is an integer.
    PowerConstant(f64, Box<Node>),
}

/// A parsed expression `f(q, qdot)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Expression {
    /// As parsed, subexpressions substituted.
    tree: Node,
    /// [`Expression::tree`] after Lepton's `optimize()`: what is evaluated.
    program: Node,
}

/// What an expression's text is missing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Expected {
    /// A number, a variable, a function call, `-` or `(`; found `found`
    /// (`None`: the end of the text).
    Operand(Option<String>),
    /// A binary operator or the end (of the expression or of its
    /// subexpression); found `found`.
    OperatorOrEnd(String),
    /// `)` (or `,` between a function's arguments); found `found`.
    CloseParen(Option<String>),
    /// One of Lepton's functions; found this name.
    Function(String),
    /// `count` arguments to `function`; found `found`.
    Arguments {
        /// The function.
        function: &'static str,
        /// How many it takes.
        count: usize,
        /// How many it was given.
        found: usize,
    },
    /// `q` or `qdot`; found this name.
    Variable(String),
    /// `name = expression` after a `;`.
    Subexpression,
    /// At most [`MAX_NODES`] operations and operands, subexpressions
    /// counted where they are used (and as deeply nested).
    Smaller,
}

/// A parse error: where (a byte offset into the text as given) and what
/// was expected there.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExpressionError {
    /// Byte offset into the expression's text.
    pub position: usize,
    /// What should have been there.
    pub expected: Expected,
}

impl fmt::Display for ExpressionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let found = |x: &Option<String>| match x {
            Some(t) => format!("`{t}`"),
            None => "the end".to_string(),
        };
        write!(f, "at byte {}: ", self.position)?;
        match &self.expected {
            Expected::Operand(x) => write!(
                f,
                "expected a number, a variable, a function, `-` or `(`, found {}",
                found(x)
            ),
            Expected::OperatorOrEnd(x) => {
                write!(f, "expected an operator (+ - * / ^) or the end, found `{x}`")
            }
            Expected::CloseParen(x) => write!(f, "expected `)`, found {}", found(x)),
            Expected::Function(x) => write!(
                f,
                "expected one of Lepton's functions ({}), found `{x}`",
                FUNCTIONS.map(|(n, _)| n).join(" ")
            ),
            Expected::Arguments {
                function,
                count,
                found,
            } => write!(f, "expected {count} argument(s) to `{function}`, found {found}"),
            Expected::Variable(x) => write!(
                f,
                "expected the variable `q` or `qdot` (all an ExpressionBasedCoordinateForce binds), found `{x}`"
            ),
            Expected::Subexpression => write!(f, "expected `name = expression` after `;`"),
            Expected::Smaller => write!(
                f,
                "expected at most {MAX_NODES} operations and operands (subexpressions counted where used)"
            ),
        }
    }
}

impl std::error::Error for ExpressionError {}

/// A token of Lepton's tokenizer: its kind and its span in the text
/// without whitespace.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Number,
    Operator(u8),
    Name,
    /// `name(`: the span includes the `(`.
    Function,
    LeftParen,
    RightParen,
    Comma,
}

#[derive(Clone, Copy, Debug)]
struct Token {
    kind: Kind,
    start: usize,
    end: usize,
}

/// C's `isspace` in the C locale.
fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\x0b' | b'\x0c' | b'\r')
}

const OPERATORS: &[u8] = b"+-*/^";

/// The most nodes an expression's tree may have (a subexpression counted
/// at each use), which bounds its depth too: evaluating and simplifying
/// recurse over the tree (Lepton sets no limit; its expressions are a few
/// dozen nodes).
pub const MAX_NODES: usize = 2000;

/// The text being parsed: the bytes without whitespace and, for each, its
/// offset in the text as given.
struct Text {
    bytes: Vec<u8>,
    offset: Vec<usize>,
    /// The length of the text as given.
    len: usize,
}

impl Text {
    fn position(&self, i: usize) -> usize {
        self.offset.get(i).copied().unwrap_or(self.len)
    }

    fn str(&self, t: Token) -> String {
        String::from_utf8_lossy(&self.bytes[t.start..t.end]).into_owned()
    }

    fn err(&self, at: usize, expected: Expected) -> ExpressionError {
        ExpressionError {
            position: self.position(at),
            expected,
        }
    }

    /// Lepton's tokens of `bytes[from..to]`.
    fn tokenize(&self, from: usize, to: usize) -> Vec<Token> {
        let b = &self.bytes;
        let mut out = Vec::new();
        let mut i = from;
        while i < to {
            let c = b[i];
            let (kind, end) = match c {
                b'(' => (Kind::LeftParen, i + 1),
                b')' => (Kind::RightParen, i + 1),
                b',' => (Kind::Comma, i + 1),
                _ if OPERATORS.contains(&c) => (Kind::Operator(c), i + 1),
                _ if c == b'.' || c.is_ascii_digit() => {
                    let (mut decimal, mut exp) = (c == b'.', false);
                    let mut j = i + 1;
                    while j < to {
                        let d = b[j];
                        if d.is_ascii_digit() {
                        } else if d == b'.' && !decimal {
                            decimal = true;
                        } else if (d == b'e' || d == b'E') && !exp {
                            exp = true;
                            if j + 1 < to && (b[j + 1] == b'-' || b[j + 1] == b'+') {
                                j += 1;
                            }
                        } else {
                            break;
                        }
                        j += 1;
                    }
                    (Kind::Number, j)
                }
                _ => {
                    let mut j = i;
                    let mut kind = Kind::Name;
                    while j < to {
                        let d = b[j];
                        if d == b'(' {
                            kind = Kind::Function;
                            j += 1;
                            break;
                        }
                        if OPERATORS.contains(&d) || d == b',' || d == b')' {
                            break;
                        }
                        j += 1;
                    }
                    (kind, j)
                }
            };
            out.push(Token {
                kind,
                start: i,
                end,
            });
            i = end;
        }
        out
    }
}

/// A number token's value as libstdc++'s `istream >> double` gives it:
/// the longest prefix of the form `digits[.digits][(e|E)[sign]digits]`
/// (an exponent only after a digit) is what is converted; if that prefix
/// is not a whole number (no digit, or an `e` without exponent digits)
/// the value is 0, and an overflow is the largest double.
fn number(token: &[u8]) -> f64 {
    let mut i = 0;
    let mut mantissa = false;
    let mut decimal = false;
    while i < token.len() {
        match token[i] {
            b'0'..=b'9' => mantissa = true,
            b'.' if !decimal => decimal = true,
            _ => break,
        }
        i += 1;
    }
    let mut whole = mantissa;
    if mantissa && i < token.len() && (token[i] == b'e' || token[i] == b'E') {
        i += 1;
        if i < token.len() && (token[i] == b'+' || token[i] == b'-') {
            i += 1;
        }
        let digits = token[i..].iter().take_while(|d| d.is_ascii_digit()).count();
        whole = digits > 0;
        i += digits;
    }
    if !whole {
        return 0.0;
    }
    let text = std::str::from_utf8(&token[..i]).unwrap_or("0");
    let value: f64 = text.parse().unwrap_or(0.0);
    if value.is_infinite() {
        f64::MAX
    } else {
        value
    }
}

/// Lepton's precedence of a binary operator and whether it is
/// left-associative.
fn precedence(op: u8) -> (u8, bool) {
    match op {
        b'+' | b'-' => (0, true),
        b'*' | b'/' => (1, true),
        _ => (3, false),
    }
}

fn operator(op: u8) -> Operator {
    match op {
        b'+' => Operator::Add,
        b'-' => Operator::Subtract,
        b'*' => Operator::Multiply,
        b'/' => Operator::Divide,
        _ => Operator::Power,
    }
}

/// Lepton's recursive-descent parser over one (sub)expression's tokens.
struct Parser<'t> {
    text: &'t Text,
    tokens: Vec<Token>,
    pos: usize,
    /// Where the tokens end, for errors at the end.
    end: usize,
    /// The definitions so far: name, tree and its number of nodes.
    subexpressions: &'t [(Vec<u8>, Node, usize)],
    /// Nodes made so far, and the nesting of [`Parser::parse`].
    nodes: usize,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<Token> {
        self.tokens.get(self.pos).copied()
    }

    fn at(&self) -> usize {
        self.peek().map_or(self.end, |t| t.start)
    }

    /// `k` more nodes, made at `at`, within [`MAX_NODES`].
    fn count(&mut self, k: usize, at: usize) -> Result<(), ExpressionError> {
        self.nodes += k;
        if self.nodes > MAX_NODES {
            return Err(self.text.err(at, Expected::Smaller));
        }
        Ok(())
    }

    /// An operand and the binary operators after it that bind at least as
    /// tightly as `min`.
    fn parse(&mut self, min: u8) -> Result<Node, ExpressionError> {
        let Some(token) = self.peek() else {
            return Err(self.text.err(self.end, Expected::Operand(None)));
        };
        self.depth += 1;
        if self.depth > MAX_NODES {
            return Err(self.text.err(token.start, Expected::Smaller));
        }
        self.pos += 1;
        // the operand's own node (a subexpression counts its size)
        self.count(1, token.start)?;
        let mut result = match token.kind {
            Kind::Number => Node::Constant(number(&self.text.bytes[token.start..token.end])),
            Kind::Name => {
                let name = &self.text.bytes[token.start..token.end];
                if let Some((_, n, size)) =
                    self.subexpressions.iter().rev().find(|(k, _, _)| k == name)
                {
                    self.count(size - 1, token.start)?;
                    n.clone()
                } else {
                    match name {
                        b"q" => Node::Variable(Variable::Q),
                        b"qdot" => Node::Variable(Variable::Qdot),
                        _ => {
                            return Err(self
                                .text
                                .err(token.start, Expected::Variable(self.text.str(token))))
                        }
                    }
                }
            }
            Kind::LeftParen => {
                let inner = self.parse(0)?;
                self.close()?;
                inner
            }
            Kind::Function => {
                let mut args = vec![self.parse(0)?];
                while self.peek().is_some_and(|t| t.kind == Kind::Comma) {
                    self.pos += 1;
                    args.push(self.parse(0)?);
                }
                self.close()?;
                let name = &self.text.bytes[token.start..token.end - 1];
                let Some((n, f)) = FUNCTIONS.iter().find(|(n, _)| n.as_bytes() == name) else {
                    let name = String::from_utf8_lossy(name).into_owned();
                    return Err(self.text.err(token.start, Expected::Function(name)));
                };
                if args.len() != f.arity() {
                    return Err(self.text.err(
                        token.start,
                        Expected::Arguments {
                            function: n,
                            count: f.arity(),
                            found: args.len(),
                        },
                    ));
                }
                Node::Call(*f, args)
            }
            Kind::Operator(b'-') => Node::Negate(Box::new(self.parse(2)?)),
            _ => {
                return Err(self
                    .text
                    .err(token.start, Expected::Operand(Some(self.text.str(token)))))
            }
        };
        while let Some(Kind::Operator(op)) = self.peek().map(|t| t.kind) {
            let (p, left) = precedence(op);
            if p < min {
                break;
            }
            let at = self.at();
            self.pos += 1;
            self.count(1, at)?;
            let rhs = self.parse(if left { p + 1 } else { p })?;
            result = Node::Binary(operator(op), Box::new(result), Box::new(rhs));
        }
        self.depth -= 1;
        Ok(result)
    }

    fn close(&mut self) -> Result<(), ExpressionError> {
        match self.peek() {
            Some(t) if t.kind == Kind::RightParen => {
                self.pos += 1;
                Ok(())
            }
            t => Err(self
                .text
                .err(self.at(), Expected::CloseParen(t.map(|t| self.text.str(t))))),
        }
    }

    /// The whole token list as one expression, and its number of nodes.
    fn all(mut self) -> Result<(Node, usize), ExpressionError> {
        let node = self.parse(0)?;
        match self.peek() {
            None => Ok((node, self.nodes)),
            Some(t) => Err(self
                .text
                .err(t.start, Expected::OperatorOrEnd(self.text.str(t)))),
        }
    }
}

impl Expression {
    /// Parses `text` as OpenSim's `ExpressionBasedCoordinateForce` does
    /// (see the module's doc): whitespace removed, subexpressions after
    /// `;`, only `q` and `qdot` bound.
    ///
    /// # Errors
    /// The first thing Lepton would refuse (and a variable other than `q`
    /// and `qdot`), with its byte position in `text`.
    pub fn parse(text: &str) -> Result<Expression, ExpressionError> {
        let mut t = Text {
            bytes: Vec::with_capacity(text.len()),
            offset: Vec::with_capacity(text.len()),
            len: text.len(),
        };
        for (i, b) in text.bytes().enumerate() {
            if !is_space(b) {
                t.bytes.push(b);
                t.offset.push(i);
            }
        }
        // the subexpressions, split off from the last `;` back
        let mut primary = t.bytes.len();
        let mut defs: Vec<(Vec<u8>, Node, usize)> = Vec::new();
        while let Some(k) = t.bytes[..primary].iter().rposition(|&b| b == b';') {
            let (from, to) = (k + 1, primary);
            primary = k;
            if from == to {
                continue;
            }
            let Some(eq) = t.bytes[from..to].iter().position(|&b| b == b'=') else {
                return Err(t.err(from, Expected::Subexpression));
            };
            if eq == 0 {
                return Err(t.err(from, Expected::Subexpression));
            }
            let name = t.bytes[from..from + eq].to_vec();
            let node = Parser {
                text: &t,
                tokens: t.tokenize(from + eq + 1, to),
                pos: 0,
                end: to,
                subexpressions: &defs,
                nodes: 0,
                depth: 0,
            }
            .all()?;
            defs.push((name, node.0, node.1));
        }
        let tree = Parser {
            text: &t,
            tokens: t.tokenize(0, primary),
            pos: 0,
            end: primary,
            subexpressions: &defs,
            nodes: 0,
            depth: 0,
        }
        .all()?
        .0;
        let program = optimize(&tree);
        Ok(Expression { tree, program })
    }

    /// The tree as parsed (subexpressions substituted).
    pub fn tree(&self) -> &Node {
        &self.tree
    }

    /// The tree evaluated: [`Expression::tree`] after Lepton's
    /// `optimize()`.
    pub fn program(&self) -> &Node {
        &self.program
    }

    /// `f(q, qdot)`: N·m or N for a force's expression, at `q` (rad or m)
    /// and `qdot` (rad/s or m/s).
    pub fn eval(&self, q: f64, qdot: f64) -> f64 {
        eval(&self.program, q, qdot)
    }
}

/// `node` at `(q, qdot)`, each operation as Lepton's.
fn eval(node: &Node, q: f64, qdot: f64) -> f64 {
    let e = |n: &Node| eval(n, q, qdot);
    match node {
        Node::Constant(c) => *c,
        Node::Variable(Variable::Q) => q,
        Node::Variable(Variable::Qdot) => qdot,
        Node::Negate(x) => -e(x),
        Node::Binary(op, a, b) => {
            let (a, b) = (e(a), e(b));
            match op {
                Operator::Add => a + b,
                Operator::Subtract => a - b,
                Operator::Multiply => a * b,
                Operator::Divide => a / b,
                Operator::Power => a.powf(b),
            }
        }
        Node::Call(f, args) => {
            let mut v = [0.0; 2];
            for (v, a) in v.iter_mut().zip(args) {
                *v = e(a);
            }
            f.apply(&v)
        }
        Node::AddConstant(c, x) => e(x) + c,
        Node::MultiplyConstant(c, x) => e(x) * c,
        Node::PowerConstant(c, x) => {
            let x = e(x);
            // Lepton: `(int) c == c` selects repeated multiplication
            let n = *c as i32;
            if f64::from(n) != *c {
                return x.powf(*c);
            }
            let (mut base, mut n) = (x, i64::from(n));
            if n < 0 {
                n = -n;
                base = 1.0 / base;
            }
            let mut r = 1.0;
            while n != 0 {
                if n & 1 == 1 {
                    r *= base;
                }
                base *= base;
                n >>= 1;
            }
            r
        }
    }
}

/// The children of `node`.
fn children(node: &Node) -> Vec<&Node> {
    match node {
        Node::Constant(_) | Node::Variable(_) => Vec::new(),
        Node::Negate(x)
        | Node::AddConstant(_, x)
        | Node::MultiplyConstant(_, x)
        | Node::PowerConstant(_, x) => vec![&**x],
        Node::Binary(_, a, b) => vec![&**a, &**b],
        Node::Call(_, args) => args.iter().collect(),
    }
}

/// `node` with its children replaced by `new` (in order).
fn with_children(node: &Node, mut new: Vec<Node>) -> Node {
    let mut next = || Box::new(new.remove(0));
    match node {
        Node::Constant(_) | Node::Variable(_) => node.clone(),
        Node::Negate(_) => Node::Negate(next()),
        Node::AddConstant(c, _) => Node::AddConstant(*c, next()),
        Node::MultiplyConstant(c, _) => Node::MultiplyConstant(*c, next()),
        Node::PowerConstant(c, _) => Node::PowerConstant(*c, next()),
        Node::Binary(op, _, _) => {
            let a = next();
            Node::Binary(*op, a, next())
        }
        Node::Call(f, _) => Node::Call(*f, new),
    }
}

/// Lepton's tree equality: the same operation (constants by value, so a
/// NaN equals nothing) over equal children, `+` and `*` either way round.
fn same(a: &Node, b: &Node) -> bool {
    let op = match (a, b) {
        (Node::Constant(x), Node::Constant(y))
        | (Node::AddConstant(x, _), Node::AddConstant(y, _))
        | (Node::MultiplyConstant(x, _), Node::MultiplyConstant(y, _))
        | (Node::PowerConstant(x, _), Node::PowerConstant(y, _)) => x == y,
        (Node::Variable(x), Node::Variable(y)) => x == y,
        (Node::Negate(_), Node::Negate(_)) => true,
        (Node::Binary(x, _, _), Node::Binary(y, _, _)) => x == y,
        (Node::Call(x, _), Node::Call(y, _)) => x == y,
        _ => false,
    };
    if !op {
        return false;
    }
    let (ca, cb) = (children(a), children(b));
    let pairwise = |ca: &[&Node], cb: &[&Node]| ca.iter().zip(cb).all(|(x, y)| same(x, y));
    if let Node::Binary(Operator::Add | Operator::Multiply, _, _) = a {
        pairwise(&ca, &cb) || (same(ca[0], cb[1]) && same(ca[1], cb[0]))
    } else {
        pairwise(&ca, &cb)
    }
}

/// Lepton's `ParsedExpression::optimize()`: constant subexpressions
/// folded, then [`simplify`] until the tree no longer changes.
fn optimize(tree: &Node) -> Node {
    let mut r = fold(tree);
    loop {
        let s = simplify(&r);
        // Lepton loops while the tree changes, by its equality, which a NaN
        // constant never meets (OpenSim would hang there): a tree that is
        // the same but for NaN's ends the loop here
        if same(&s, &r) || format!("{s:?}") == format!("{r:?}") {
            return s;
        }
        r = s;
    }
}

/// Constant subexpressions replaced by their values.
fn fold(node: &Node) -> Node {
    let kids: Vec<Node> = children(node).into_iter().map(fold).collect();
    let all_constant = kids.iter().all(|k| matches!(k, Node::Constant(_)));
    let n = with_children(node, kids);
    match n {
        Node::Variable(_) | Node::Constant(_) => n,
        _ if all_constant => Node::Constant(eval(&n, 0.0, 0.0)),
        _ => n,
    }
}

/// A constant's value, NaN for anything else (Lepton's
/// `getConstantValue`).
fn value(n: &Node) -> f64 {
    match n {
        Node::Constant(c) => *c,
        _ => f64::NAN,
    }
}

fn bx(n: &Node) -> Box<Node> {
    Box::new(n.clone())
}

/// The operand of a negation.
fn negated(n: &Node) -> Option<&Node> {
    match n {
        Node::Negate(x) => Some(x),
        _ => None,
    }
}

/// The factor and operand of a multiplication by a constant.
fn scaled(n: &Node) -> Option<(f64, &Node)> {
    match n {
        Node::MultiplyConstant(c, x) => Some((*c, x)),
        _ => None,
    }
}

/// The operand of a reciprocal.
fn reciprocal(n: &Node) -> Option<&Node> {
    match n {
        Node::Call(Function::Recip, a) => Some(&a[0]),
        _ => None,
    }
}

fn binary(op: Operator, a: &Node, b: &Node) -> Node {
    Node::Binary(op, bx(a), bx(b))
}

fn call(f: Function, x: &Node) -> Node {
    Node::Call(f, vec![x.clone()])
}

/// One pass of Lepton's `substituteSimplerExpression`: children first,
/// then the first of its rewrites of this node that applies.
fn simplify(node: &Node) -> Node {
    use Operator::{Add, Divide, Multiply, Power, Subtract};
    let kids: Vec<Node> = children(node).into_iter().map(simplify).collect();
    let is_const = |n: &Node| matches!(n, Node::Constant(_));
    match node {
        Node::Binary(op, _, _) => {
            let (a, b) = (&kids[0], &kids[1]);
            let (first, second) = (value(a), value(b));
            match op {
                Add => {
                    if first == 0.0 {
                        return b.clone();
                    }
                    if second == 0.0 {
                        return a.clone();
                    }
                    if !first.is_nan() {
                        return Node::AddConstant(first, bx(b));
                    }
                    if !second.is_nan() {
                        return Node::AddConstant(second, bx(a));
                    }
                    if let Some(x) = negated(b) {
                        return binary(Subtract, a, x);
                    }
                    if let Some(x) = negated(a) {
                        return binary(Subtract, b, x);
                    }
                }
                Subtract => {
                    if same(a, b) {
                        return Node::Constant(0.0);
                    }
                    if first == 0.0 {
                        return Node::Negate(bx(b));
                    }
                    if second == 0.0 {
                        return a.clone();
                    }
                    if !second.is_nan() {
                        return Node::AddConstant(-second, bx(a));
                    }
                    if let Some(x) = negated(b) {
                        return binary(Add, a, x);
                    }
                }
                Multiply => {
                    if first == 0.0 || second == 0.0 {
                        return Node::Constant(0.0);
                    }
                    if first == 1.0 {
                        return b.clone();
                    }
                    if second == 1.0 {
                        return a.clone();
                    }
                    if is_const(a) {
                        return match scaled(b) {
                            Some((c, x)) => Node::MultiplyConstant(first * c, bx(x)),
                            None => Node::MultiplyConstant(first, bx(b)),
                        };
                    }
                    if is_const(b) {
                        return match scaled(a) {
                            Some((c, x)) => Node::MultiplyConstant(second * c, bx(x)),
                            None => Node::MultiplyConstant(second, bx(a)),
                        };
                    }
                    match (negated(a), negated(b), scaled(a), scaled(b)) {
                        (Some(x), Some(y), _, _) => return binary(Multiply, x, y),
                        (Some(x), _, _, Some((c, y))) => {
                            return Node::Binary(
                                Multiply,
                                bx(x),
                                Box::new(Node::MultiplyConstant(-c, bx(y))),
                            )
                        }
                        (_, Some(y), Some((c, x)), _) => {
                            return Node::Binary(
                                Multiply,
                                Box::new(Node::MultiplyConstant(-c, bx(x))),
                                bx(y),
                            )
                        }
                        (Some(x), _, _, _) => {
                            return Node::Negate(Box::new(binary(Multiply, x, b)))
                        }
                        (_, Some(y), _, _) => {
                            return Node::Negate(Box::new(binary(Multiply, a, y)))
                        }
                        _ => {}
                    }
                    if let Some(y) = reciprocal(b) {
                        return binary(Divide, a, y);
                    }
                    if let Some(x) = reciprocal(a) {
                        return binary(Divide, b, x);
                    }
                    if same(a, b) {
                        return call(Function::Square, a);
                    }
                    if let Node::Call(Function::Square, x) = a {
                        if same(&x[0], b) {
                            return call(Function::Cube, b);
                        }
                    }
                    if let Node::Call(Function::Square, y) = b {
                        if same(&y[0], a) {
                            return call(Function::Cube, a);
                        }
                    }
                }
                Divide => {
                    if same(a, b) {
                        return Node::Constant(1.0);
                    }
                    if first == 0.0 {
                        return Node::Constant(0.0);
                    }
                    if first == 1.0 {
                        return call(Function::Recip, b);
                    }
                    if second == 1.0 {
                        return a.clone();
                    }
                    if is_const(b) {
                        return match scaled(a) {
                            Some((c, x)) => Node::MultiplyConstant(c / second, bx(x)),
                            None => Node::MultiplyConstant(1.0 / second, bx(a)),
                        };
                    }
                    match (negated(a), negated(b), scaled(a)) {
                        (Some(x), Some(y), _) => return binary(Divide, x, y),
                        (_, Some(y), Some((c, x))) => {
                            return Node::Binary(
                                Divide,
                                Box::new(Node::MultiplyConstant(-c, bx(x))),
                                bx(y),
                            )
                        }
                        (Some(x), _, _) => return Node::Negate(Box::new(binary(Divide, x, b))),
                        (_, Some(y), _) => return Node::Negate(Box::new(binary(Divide, a, y))),
                        _ => {}
                    }
                    if let Some(y) = reciprocal(b) {
                        return binary(Multiply, a, y);
                    }
                }
                Power => {
                    if first == 0.0 {
                        return Node::Constant(0.0);
                    }
                    if first == 1.0 {
                        return Node::Constant(1.0);
                    }
                    if second == 0.0 {
                        return Node::Constant(1.0);
                    }
                    if second == 1.0 {
                        return a.clone();
                    }
                    if second == -1.0 {
                        return call(Function::Recip, a);
                    }
                    if second == 2.0 {
                        return call(Function::Square, a);
                    }
                    if second == 3.0 {
                        return call(Function::Cube, a);
                    }
                    if second == 0.5 {
                        return call(Function::Sqrt, a);
                    }
                    if !second.is_nan() {
                        return Node::PowerConstant(second, bx(a));
                    }
                }
            }
        }
        Node::Negate(_) => {
            let a = &kids[0];
            if let Some((c, x)) = scaled(a) {
                return Node::MultiplyConstant(-c, bx(x));
            }
            if is_const(a) {
                return Node::Constant(-value(a));
            }
            if let Some(x) = negated(a) {
                return x.clone();
            }
        }
        Node::MultiplyConstant(c, _) => {
            let a = &kids[0];
            if let Some((d, x)) = scaled(a) {
                return Node::MultiplyConstant(c * d, bx(x));
            }
            if is_const(a) {
                return Node::Constant(c * value(a));
            }
            if let Some(x) = negated(a) {
                return Node::MultiplyConstant(-c, bx(x));
            }
        }
        _ => {}
    }
    with_children(node, kids)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(text: &str, q: f64, qdot: f64) -> f64 {
        Expression::parse(text)
            .unwrap_or_else(|e| panic!("{text}: {e}"))
            .eval(q, qdot)
    }

    fn err(text: &str) -> ExpressionError {
        Expression::parse(text).unwrap_err()
    }

    /// Lepton's precedence and associativity: unary minus binds tighter
    /// than `*` but looser than `^`, which is right-associative.
    #[test]
    fn precedence_and_associativity() {
        assert_eq!(v("-2^2", 0.0, 0.0), -4.0);
        assert_eq!(v("(-2)^2", 0.0, 0.0), 4.0);
        assert_eq!(v("2^3^2", 0.0, 0.0), 512.0);
        assert_eq!(v("2*-3", 0.0, 0.0), -6.0);
        assert_eq!(v("1--2", 0.0, 0.0), 3.0);
        assert_eq!(v("1+2*3^2", 0.0, 0.0), 19.0);
        assert_eq!(v("8/4/2", 0.0, 0.0), 1.0);
        assert_eq!(v("8-4-2", 0.0, 0.0), 2.0);
        assert_eq!(v("-q^2", 3.0, 0.0), -9.0);
        assert_eq!(v("2^-q", 3.0, 0.0), 0.125);
        assert_eq!(v("-q*qdot", 2.0, 5.0), -10.0);
        let got = v("-10*(q-0.5) - 0.1*qdot", 0.7, -2.0);
        assert!((got - (-10.0 * 0.2 + 0.2)).abs() < 1e-15, "{got}");
        // the parsed tree of -2^2: a negation of a power
        let t = Expression::parse("-2^2").unwrap();
        assert_eq!(
            t.tree(),
            &Node::Negate(Box::new(Node::Binary(
                Operator::Power,
                Box::new(Node::Constant(2.0)),
                Box::new(Node::Constant(2.0))
            )))
        );
        assert_eq!(t.program(), &Node::Constant(-4.0));
    }

    /// Whitespace goes before parsing (OpenSim removes it); numbers as
    /// C++ streams read Lepton's number tokens.
    #[test]
    fn whitespace_and_numbers() {
        assert_eq!(v("2 3", 0.0, 0.0), 23.0);
        assert_eq!(v(" 1 e3 * q ", 2.0, 0.0), 2000.0);
        assert_eq!(v("2.5E-1*q", 2.0, 0.0), 0.5);
        assert_eq!(v(".5+1.", 0.0, 0.0), 1.5);
        assert_eq!(v("1e", 0.0, 0.0), 0.0);
        assert_eq!(v("1e+ + 7", 0.0, 0.0), 7.0);
        assert_eq!(v(".", 0.0, 0.0), 0.0);
        assert_eq!(v(".e3", 0.0, 0.0), 0.0);
        assert_eq!(v("1e3.4", 0.0, 0.0), 1000.0);
        assert_eq!(v("1e400", 0.0, 0.0), f64::MAX);
        assert_eq!(v("1e-400", 0.0, 0.0), 0.0);
        assert_eq!(v("s qrt(q d o t)", 0.0, 16.0), 4.0);
        // a second `.` ends a number: `1.2.3` is `1.2` then `.3`
        assert_eq!(
            err("1.2.3"),
            ExpressionError {
                position: 3,
                expected: Expected::OperatorOrEnd(".3".into())
            }
        );
    }

    /// Every function, at real numbers.
    #[test]
    fn functions() {
        let x = 0.3f64;
        for (name, want) in [
            ("sqrt", x.sqrt()),
            ("exp", x.exp()),
            ("log", x.ln()),
            ("sin", x.sin()),
            ("cos", x.cos()),
            ("sec", 1.0 / x.cos()),
            ("csc", 1.0 / x.sin()),
            ("tan", x.tan()),
            ("cot", 1.0 / x.tan()),
            ("asin", x.asin()),
            ("acos", x.acos()),
            ("atan", x.atan()),
            ("sinh", x.sinh()),
            ("cosh", x.cosh()),
            ("tanh", x.tanh()),
            ("erf", 0.328_626_759_459_127_4),
            ("erfc", 0.671_373_240_540_872_6),
            ("step", 1.0),
            ("delta", 0.0),
            ("square", 0.09),
            ("cube", 0.027),
            ("recip", 1.0 / 0.3),
            ("abs", 0.3),
        ] {
            let got = v(&format!("{name}(q)"), x, 0.0);
            assert!((got - want).abs() <= 1e-15, "{name}: {got} vs {want}");
        }
        assert_eq!(v("step(q)", 0.0, 0.0), 1.0);
        assert_eq!(v("step(q)", -1e-300, 0.0), 0.0);
        assert_eq!(v("delta(q)", 0.0, 0.0), 1.0);
        assert_eq!(v("min(q, qdot)", 1.0, -2.0), -2.0);
        assert_eq!(v("max(q, qdot)", 1.0, -2.0), 1.0);
        assert_eq!(v("abs(q)", -1.5, 0.0), 1.5);
        // std::min / std::max with a NaN
        assert!(v("min(q, 1)", f64::NAN, 0.0).is_nan());
        assert_eq!(v("min(1, q)", f64::NAN, 0.0), 1.0);
        assert!(v("max(q, 1)", f64::NAN, 0.0).is_nan());
        assert_eq!(v("max(1, q)", f64::NAN, 0.0), 1.0);
    }

    /// Lepton's optimize() rewrites, which change values at some points.
    #[test]
    fn optimized_as_lepton() {
        assert_eq!(v("q/q", 0.0, 0.0), 1.0);
        assert_eq!(v("q-q", f64::INFINITY, 0.0), 0.0);
        assert_eq!(v("q*0", f64::INFINITY, 0.0), 0.0);
        assert_eq!(v("0/q", 0.0, 0.0), 0.0);
        assert_eq!(v("0^q", 0.0, 0.0), 0.0);
        assert_eq!(v("q^0", f64::NAN, 0.0), 1.0);
        assert_eq!(v("(q+1)*(1+q)", 2.0, 0.0), 9.0);
        // q^4 by repeated multiplication: (q²)², not pow
        let q = 0.7f64;
        assert_eq!(v("q^4", q, 0.0), (q * q) * (q * q));
        assert_eq!(v("q^-2", 0.0, 0.0), f64::INFINITY);
        // x/c is x·(1/c)
        assert_eq!(v("q/3", 0.7, 0.0), 0.7 * (1.0 / 3.0));
        assert_eq!(
            Expression::parse("2*q*3").unwrap().program(),
            &Node::MultiplyConstant(6.0, Box::new(Node::Variable(Variable::Q)))
        );
        assert_eq!(
            Expression::parse("-(q*2)").unwrap().program(),
            &Node::MultiplyConstant(-2.0, Box::new(Node::Variable(Variable::Q)))
        );
        // a NaN constant ends the loop (where OpenSim's would not)
        assert!(v("(0/0)*q", 1.0, 0.0).is_nan());
    }

    /// Subexpressions after `;`, from the last back.
    #[test]
    fn subexpressions() {
        assert_eq!(v("a*q + b; a = 2*c; b=3 ; c = qdot", 2.0, 5.0), 23.0);
        assert_eq!(v("q;", 2.0, 0.0), 2.0);
        // a definition sees only those to its right
        assert_eq!(
            err("a; b = 1; a = b").expected,
            Expected::Variable("b".into())
        );
        assert_eq!(err("q; 2").expected, Expected::Subexpression);
    }

    /// Errors: the byte position in the text as given and what was
    /// expected there.
    #[test]
    fn errors() {
        let e = |text: &str, position: usize, expected: Expected| {
            assert_eq!(err(text), ExpressionError { position, expected }, "{text}");
        };
        e("", 0, Expected::Operand(None));
        e("q +", 3, Expected::Operand(None));
        e("2 * )", 4, Expected::Operand(Some(")".into())));
        e("+q", 0, Expected::Operand(Some("+".into())));
        e("(q + 1", 6, Expected::CloseParen(None));
        e(
            "sin(q, 2)",
            0,
            Expected::Arguments {
                function: "sin",
                count: 1,
                found: 2,
            },
        );
        e(
            "min(q)",
            0,
            Expected::Arguments {
                function: "min",
                count: 2,
                found: 1,
            },
        );
        e("q + foo(q)", 4, Expected::Function("foo".into()));
        e("atan2(q, 1)", 0, Expected::Function("atan2".into()));
        e("-10 * theta", 6, Expected::Variable("theta".into()));
        e("2q", 1, Expected::OperatorOrEnd("q".into()));
        // without its blank, `q (1)` is a call of a function `q`
        e("q (1)", 0, Expected::Function("q".into()));
        e("q*2 (1)", 4, Expected::OperatorOrEnd("(".into()));
        // trees beyond MAX_NODES, nested, long or grown by subexpressions
        let deep = format!("{}q{}", "(".repeat(100_000), ")".repeat(100_000));
        assert_eq!(err(&deep).expected, Expected::Smaller);
        assert_eq!(err(&"-".repeat(100_000)).expected, Expected::Smaller);
        assert_eq!(
            err(&format!("{}q", "q+".repeat(1000))).expected,
            Expected::Smaller
        );
        assert_eq!(v(&format!("{}q", "q+".repeat(999)), 1.0, 0.0), 1000.0);
        // as deep as allowed, without exhausting a test thread's stack
        assert_eq!(v(&format!("{}q", "-".repeat(1998)), 1.5, 0.0), 1.5);
        assert_eq!(v(&format!("{}q", "1^".repeat(999)), 1.5, 0.0), 1.0);
        assert_eq!(v(&format!("{}q", "q^".repeat(999)), 1.0, 0.0), 1.0);
        let doubling: String = (0..12)
            .map(|i| format!("; a{i} = a{}*a{}", i + 1, i + 1))
            .collect();
        assert_eq!(
            err(&format!("a0{doubling}; a12 = q")).expected,
            Expected::Smaller
        );
        let msg = err("-10 * theta").to_string();
        assert!(
            msg.contains("byte 6") && msg.contains("theta") && msg.contains("qdot"),
            "{msg}"
        );
    }
}
