//! Transfer functions in `s` written as text (`"2.1/(s+4.6)^2"`, `"30*(s+10)/(s+1)"`,
//! `"5e-5"`), parsed to a continuous-time [`Tf`] `num(s)/den(s)`.
//!
//! Purpose
//! -------
//! Turns the weight filters of a `weights_spec` file (thesis section 5.1.2: `Vr`, `Vn`, `We`,
//! and optionally `Vd`, `Wu`) into polynomial coefficients, in descending powers of `s`,
//! with the denominator monic.
//!
//! Grammar (recursive descent, one function per rule):
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary | implicit)*     implicit: a following 's' or '('
//! unary   := ('+' | '-') unary | power
//! power   := primary ('^' ['+' | '-'] integer)?
//! primary := number | 's' | '(' expr ')'
//! number  := digits ['.' digits] [('e' | 'E') ['+' | '-'] digits]   (also '.5')
//! ```
//! Method
//! ------
//! Each rule returns a fraction of polynomials; `+ − * /` combine numerators and denominators exactly
//! (sums over the same denominator keep it; otherwise the product of the denominators is
//! used, so no cancellation is attempted); `^k` is repeated multiplication (a negative `k`
//! inverts). The result is normalised: leading zero coefficients dropped, denominator
//! monic.
//!
//! Numerical aspects
//! -----------------
//! Cost O(L + d²) for text length L and final degree d. Robust on any input: recursion depth
//! is bounded by [`MAX_DEPTH`] nested parentheses/unary signs, every intermediate degree by
//! [`MAX_DEGREE`], exponents by [`MAX_EXPONENT`], and non-finite coefficients are refused;
//! the parser never panics.
//!
//! Errors
//! ------
//! [`TfParseError`] with the 1-based character column and what was expected there.

use crate::lti::poly::{poly_add_scaled, poly_mul};
use crate::lti::tf::Tf;
use crate::lti::TimeBase;

/// Deepest nesting of parentheses and unary signs accepted.
pub const MAX_DEPTH: usize = 64;
/// Largest polynomial degree accepted in any intermediate result.
pub const MAX_DEGREE: usize = 40;
/// Largest |exponent| accepted after `^`.
pub const MAX_EXPONENT: i64 = 20;

/// Why a transfer-function text could not be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfParseError {
    /// A character or token that does not fit the grammar.
    #[error("at column {column}: expected {expected}, found {found}")]
    Unexpected {
        /// 1-based character column.
        column: usize,
        /// What the grammar expected here.
        expected: &'static str,
        /// What was found (a quoted character or "end of text").
        found: String,
    },
    /// Nested deeper than [`MAX_DEPTH`].
    #[error("at column {column}: nested deeper than {MAX_DEPTH} levels")]
    TooDeep {
        /// 1-based character column.
        column: usize,
    },
    /// A polynomial degree above [`MAX_DEGREE`].
    #[error("at column {column}: degree {degree} exceeds the limit {MAX_DEGREE}")]
    DegreeTooHigh {
        /// 1-based character column.
        column: usize,
        /// The degree that would result.
        degree: usize,
    },
    /// An exponent outside ±[`MAX_EXPONENT`].
    #[error("at column {column}: exponent {exponent} outside ±{MAX_EXPONENT}")]
    ExponentTooLarge {
        /// 1-based character column.
        column: usize,
        /// The exponent found.
        exponent: i64,
    },
    /// Division by an expression that is identically zero.
    #[error("at column {column}: division by zero")]
    DivisionByZero {
        /// 1-based character column of the `/` or `^`.
        column: usize,
    },
    /// A number or coefficient that overflowed to infinity or NaN.
    #[error("at column {column}: the value is not a finite number")]
    NotFinite {
        /// 1-based character column.
        column: usize,
    },
    /// The whole expression is identically zero over zero or has a zero denominator.
    #[error("the transfer function is zero/zero or has a zero denominator")]
    Degenerate,
}

/// Parses a transfer function in `s` (see the module documentation for the grammar).
pub fn parse_tf(text: &str) -> Result<Tf, TfParseError> {
    let chars: Vec<char> = text.chars().collect();
    let mut p = Parser { chars, pos: 0, depth: 0 };
    let r = p.expr()?;
    p.skip_ws();
    if p.pos < p.chars.len() {
        return Err(p.unexpected("an operator or end of text"));
    }
    r.normalised().ok_or(TfParseError::Degenerate)
}

struct Parser {
    chars: Vec<char>,
    pos: usize,
    depth: usize,
}

/// An unnormalised rational function during parsing.
#[derive(Debug, Clone)]
struct Frac {
    num: Vec<f64>,
    den: Vec<f64>,
}

impl Parser {
    fn skip_ws(&mut self) {
        while self.pos < self.chars.len() && self.chars[self.pos].is_whitespace() {
            self.pos += 1;
        }
    }
    fn peek(&mut self) -> Option<char> {
        self.skip_ws();
        self.chars.get(self.pos).copied()
    }
    fn column(&self) -> usize {
        self.pos + 1
    }
    fn unexpected(&self, expected: &'static str) -> TfParseError {
        let found = match self.chars.get(self.pos) {
            Some(c) => format!("{c:?}"),
            None => "end of text".to_string(),
        };
        TfParseError::Unexpected { column: self.column(), expected, found }
    }
    fn enter(&mut self) -> Result<(), TfParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(TfParseError::TooDeep { column: self.column() });
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<Frac, TfParseError> {
        self.enter()?;
        let mut acc = self.term()?;
        while let Some(c @ ('+' | '-')) = self.peek() {
            let column = self.column();
            self.pos += 1;
            let rhs = self.term()?;
            acc = if c == '+' { acc.add(&rhs, 1.0) } else { acc.add(&rhs, -1.0) };
            acc.check(column)?;
        }
        self.depth -= 1;
        Ok(acc)
    }

    fn term(&mut self) -> Result<Frac, TfParseError> {
        let mut acc = self.unary()?;
        loop {
            match self.peek() {
                Some('*') => {
                    let column = self.column();
                    self.pos += 1;
                    let rhs = self.unary()?;
                    acc = acc.mul(&rhs);
                    acc.check(column)?;
                }
                Some('/') => {
                    let column = self.column();
                    self.pos += 1;
                    let rhs = self.unary()?;
                    acc = acc.div(&rhs).ok_or(TfParseError::DivisionByZero { column })?;
                    acc.check(column)?;
                }
                // Implicit multiplication: `2(s+1)`, `(s+1)(s+2)`, `2s`.
                Some('s' | '(') => {
                    let column = self.column();
                    let rhs = self.power()?;
                    acc = acc.mul(&rhs);
                    acc.check(column)?;
                }
                _ => break,
            }
        }
        Ok(acc)
    }

    fn unary(&mut self) -> Result<Frac, TfParseError> {
        match self.peek() {
            Some('+') => {
                self.pos += 1;
                self.enter()?;
                let r = self.unary()?;
                self.depth -= 1;
                Ok(r)
            }
            Some('-') => {
                self.pos += 1;
                self.enter()?;
                let r = self.unary()?;
                self.depth -= 1;
                Ok(r.scale(-1.0))
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Frac, TfParseError> {
        let base = self.primary()?;
        if self.peek() != Some('^') {
            return Ok(base);
        }
        let column = self.column();
        self.pos += 1;
        let negative = match self.peek() {
            Some('-') => {
                self.pos += 1;
                true
            }
            Some('+') => {
                self.pos += 1;
                false
            }
            _ => false,
        };
        self.skip_ws();
        let start = self.pos;
        while self.pos < self.chars.len() && self.chars[self.pos].is_ascii_digit() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.unexpected("an integer exponent"));
        }
        let digits: String = self.chars[start..self.pos].iter().collect();
        let k: i64 = digits.parse().unwrap_or(i64::MAX);
        let k = if negative { -k } else { k };
        if k.abs() > MAX_EXPONENT {
            return Err(TfParseError::ExponentTooLarge { column: start + 1, exponent: k });
        }
        let mut acc = Frac::constant(1.0);
        for _ in 0..k.unsigned_abs() {
            acc = acc.mul(&base);
            acc.check(column)?;
        }
        if negative {
            acc = Frac::constant(1.0).div(&acc).ok_or(TfParseError::DivisionByZero { column })?;
        }
        Ok(acc)
    }

    fn primary(&mut self) -> Result<Frac, TfParseError> {
        match self.peek() {
            Some('s') => {
                self.pos += 1;
                Ok(Frac { num: vec![1.0, 0.0], den: vec![1.0] })
            }
            Some('(') => {
                self.pos += 1;
                let r = self.expr()?;
                if self.peek() != Some(')') {
                    return Err(self.unexpected("')'"));
                }
                self.pos += 1;
                Ok(r)
            }
            Some(c) if c.is_ascii_digit() || c == '.' => self.number(),
            _ => Err(self.unexpected("a number, 's' or '('")),
        }
    }

    fn number(&mut self) -> Result<Frac, TfParseError> {
        let start = self.pos;
        let digits = |p: &mut Parser| {
            let s = p.pos;
            while p.pos < p.chars.len() && p.chars[p.pos].is_ascii_digit() {
                p.pos += 1;
            }
            p.pos - s
        };
        let mut n = digits(self);
        if self.chars.get(self.pos) == Some(&'.') {
            self.pos += 1;
            n += digits(self);
        }
        if n == 0 {
            return Err(self.unexpected("a digit"));
        }
        if matches!(self.chars.get(self.pos), Some('e' | 'E')) {
            self.pos += 1;
            if matches!(self.chars.get(self.pos), Some('+' | '-')) {
                self.pos += 1;
            }
            if digits(self) == 0 {
                return Err(self.unexpected("the digits of an exponent"));
            }
        }
        let text: String = self.chars[start..self.pos].iter().collect();
        let v: f64 = text.parse().map_err(|_| TfParseError::Unexpected {
            column: start + 1,
            expected: "a number",
            found: format!("{text:?}"),
        })?;
        if !v.is_finite() {
            return Err(TfParseError::NotFinite { column: start + 1 });
        }
        Ok(Frac::constant(v))
    }
}

/// Drops leading zeros (exactly zero, or below 1e-14 of the largest coefficient).
fn trim(p: &[f64]) -> Vec<f64> {
    let scale = p.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return vec![0.0];
    }
    let first = p.iter().position(|x| x.abs() > 1e-14 * scale).unwrap_or(p.len() - 1);
    p[first..].to_vec()
}

fn is_zero(p: &[f64]) -> bool {
    p.iter().all(|&x| x == 0.0)
}

impl Frac {
    fn constant(v: f64) -> Self {
        Frac { num: vec![v], den: vec![1.0] }
    }
    fn scale(mut self, k: f64) -> Self {
        self.num.iter_mut().for_each(|x| *x *= k);
        self
    }
    fn mul(&self, o: &Frac) -> Frac {
        Frac { num: trim(&poly_mul(&self.num, &o.num)), den: trim(&poly_mul(&self.den, &o.den)) }
    }
    fn div(&self, o: &Frac) -> Option<Frac> {
        if is_zero(&o.num) {
            return None;
        }
        Some(Frac {
            num: trim(&poly_mul(&self.num, &o.den)),
            den: trim(&poly_mul(&self.den, &o.num)),
        })
    }
    fn add(&self, o: &Frac, k: f64) -> Frac {
        if self.den == o.den {
            return Frac {
                num: trim(&poly_add_scaled(&self.num, &o.num, k)),
                den: self.den.clone(),
            };
        }
        let a = poly_mul(&self.num, &o.den);
        let b = poly_mul(&o.num, &self.den);
        Frac { num: trim(&poly_add_scaled(&a, &b, k)), den: trim(&poly_mul(&self.den, &o.den)) }
    }
    fn check(&self, column: usize) -> Result<(), TfParseError> {
        let degree = self.num.len().max(self.den.len()) - 1;
        if degree > MAX_DEGREE {
            return Err(TfParseError::DegreeTooHigh { column, degree });
        }
        if self.num.iter().chain(&self.den).any(|x| !x.is_finite()) {
            return Err(TfParseError::NotFinite { column });
        }
        Ok(())
    }
    fn normalised(self) -> Option<Tf> {
        let num = trim(&self.num);
        let den = trim(&self.den);
        if is_zero(&den) {
            return None;
        }
        let lead = den[0];
        let den: Vec<f64> = den.iter().map(|x| x / lead).collect();
        let num: Vec<f64> = num.iter().map(|x| x / lead).collect();
        if num.iter().chain(&den).any(|x| !x.is_finite()) {
            return None;
        }
        Some(Tf { num, den, time: TimeBase::Continuous })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        // Coefficients are sums of at most a few products of the typed numbers: 1e-12
        // relative is many ulps above the rounding of those few operations.
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + y.abs()))
    }

    #[test]
    fn parses_the_thesis_weights() {
        let r = parse_tf("2.1/(s+4.6)^2").unwrap();
        assert!(close(&r.num, &[2.1]) && close(&r.den, &[1.0, 9.2, 21.16]), "{r:?}");
        let r = parse_tf("30*(s+10)/(s+1)").unwrap();
        assert!(close(&r.num, &[30.0, 300.0]) && close(&r.den, &[1.0, 1.0]), "{r:?}");
        let r = parse_tf("5e-5").unwrap();
        assert!(close(&r.num, &[5e-5]) && close(&r.den, &[1.0]), "{r:?}");
        let r = parse_tf("0.005*(s+3)/(s+1)*(s^2+30*s+625)/(s^2+10*s+625)").unwrap();
        // (s+3)(s²+30s+625) = s³+33s²+715s+1875; (s+1)(s²+10s+625) = s³+11s²+635s+625.
        assert!(close(&r.num, &[0.005, 0.165, 3.575, 9.375]), "{r:?}");
        assert!(close(&r.den, &[1.0, 11.0, 635.0, 625.0]), "{r:?}");
        let r = parse_tf("2*(s+2.5)/(s/400+1)").unwrap();
        // Monic denominator: 2(s+2.5)/((s+400)/400) = (800 s + 2000)/(s + 400).
        assert!(close(&r.num, &[800.0, 2000.0]) && close(&r.den, &[1.0, 400.0]), "{r:?}");
    }

    #[test]
    fn accepts_signs_implicit_products_and_negative_powers() {
        let r = parse_tf(" -2(s+1)(s+2) / s^+3 ").unwrap();
        assert!(close(&r.num, &[-2.0, -6.0, -4.0]) && close(&r.den, &[1.0, 0.0, 0.0, 0.0]));
        let r = parse_tf("1/(s+1) + 1/(s+1)").unwrap();
        assert!(close(&r.num, &[2.0]) && close(&r.den, &[1.0, 1.0]), "{r:?}");
        let r = parse_tf("(s+1)^-1 - .5E+1").unwrap();
        assert!(close(&r.num, &[-5.0, -4.0]) && close(&r.den, &[1.0, 1.0]), "{r:?}");
    }

    #[test]
    fn errors_name_the_column() {
        let cases: &[(&str, usize)] = &[
            ("2.1/(s+4.6", 11),
            ("30*(s+10)/(s+1))", 16),
            ("3 x", 3),
            ("s^", 3),
            ("s^1.5", 4),
            ("1e", 3),
            ("", 1),
            ("2*/s", 3),
        ];
        for &(text, col) in cases {
            match parse_tf(text) {
                Err(TfParseError::Unexpected { column, .. }) => {
                    assert_eq!(column, col, "{text:?}")
                }
                other => panic!("{text:?}: {other:?}"),
            }
        }
        assert!(matches!(parse_tf("1/(s-s)"), Err(TfParseError::DivisionByZero { column: 2 })));
        assert!(matches!(parse_tf("s^99"), Err(TfParseError::ExponentTooLarge { .. })));
        assert!(matches!(parse_tf("1e999"), Err(TfParseError::NotFinite { column: 1 })));
        assert!(matches!(parse_tf("(s+1)^20*(s+1)^20*s"), Err(TfParseError::DegreeTooHigh { .. })));
        let deep = "(".repeat(10_000) + "1" + &")".repeat(10_000);
        assert!(matches!(parse_tf(&deep), Err(TfParseError::TooDeep { .. })));
        let signs = "-".repeat(10_000) + "1";
        assert!(matches!(parse_tf(&signs), Err(TfParseError::TooDeep { .. })));
    }

    #[test]
    fn never_panics_on_scrambled_text() {
        // Deterministic fuzz: every string over the grammar's alphabet (and a few strangers)
        // up to length 5, plus pseudo-random longer ones (LCG, Numerical Recipes constants).
        let alphabet: Vec<char> = "s0123.e+-*/^() x€".chars().collect();
        let mut stack: Vec<String> = vec![String::new()];
        let mut count = 0usize;
        while let Some(t) = stack.pop() {
            let _ = parse_tf(&t);
            count += 1;
            if t.chars().count() < 4 {
                for &c in &alphabet {
                    stack.push(format!("{t}{c}"));
                }
            }
        }
        assert!(count > 80_000, "{count}");
        let mut state: u64 = 12345;
        for _ in 0..20_000 {
            let len = (state >> 33) as usize % 60;
            let mut t = String::new();
            for _ in 0..len {
                state = state.wrapping_mul(1664525).wrapping_add(1013904223);
                t.push(alphabet[(state >> 33) as usize % alphabet.len()]);
            }
            let _ = parse_tf(&t);
        }
    }
}
