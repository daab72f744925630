//! `xytable export`: one axis' digital controller ([`AxisLaw`]) as source code for a
//! real-time computer, C99 (`NAME.h`, `NAME.c`) or a `no_std` Rust module (`NAME.rs`).
//!
//! Purpose: the generated `NAME_reset(s, in)` / `NAME_step(s, in, out)` run the law the
//! simulator runs, from the inputs (the CSV columns `NAME_INPUTS` of `xytable simulate`, e.g.
//! `r_x,x_m`) to the force command `F_x`, with the same operations in the same order
//! (saturation, the second loop's anti-windup conditioning and bumpless start included), so
//! that replaying a simulated run through it gives the CSV's force to rounding.
//!
//! Method: the law's numbers ([`crate::control::kernel::LawParams`]) are printed as
//! constants, shortest round-trip decimal (`{:e}`), so the compiled constants are the
//! simulator's bit for bit. The Rust module is [`crate::control::kernel`]'s source text
//! itself, with the constants and a struct around it, and a `core`-only sine ([`sin`]); the
//! C file prints the kernel's operations in C, each branch the constants decide resolved at
//! generation. Single precision (`--precision f32`, C only) runs the second loop in a
//! well-conditioned realisation ([`Realisation`]): the balanced one of a stable controller
//! (Gramians `P = Q = Σ`, Moore 1981), else the real Schur form (an orthogonal change of
//! coordinates, triangular A with the poles on its diagonal); its state update is in delta
//! form, `x⁺ = x + ((A − I) x + B in)` with `A − I` rounded, which keeps a slow pole's
//! distance to z = 1 (Middleton & Goodwin 1990).
//!
//! References: B. C. Moore, "Principal component analysis in linear systems", IEEE TAC
//! 26(1), 1981 (balanced realisation); C. T. Mullis, R. A. Roberts, "Synthesis of minimum
//! roundoff noise fixed point digital filters", IEEE TCS 23(9), 1976 (why balanced
//! coordinates round least); R. H. Middleton, G. C. Goodwin, "Digital control and estimation:
//! a unified approach", Prentice Hall, 1990 (the delta operator); ISO/IEC 9899:1999 (C99).
//!
//! Errors: [`ExportError`] for a name that is not an identifier, f32 for Rust, or a
//! realisation that cannot be computed.

pub mod sin;

mod c;
mod rust;

use crate::control::kernel::LawParams;
use crate::control::{AxisLaw, ControlLaw};
use crate::linalg::Mat;
use crate::lti::StateSpace;

/// The target language.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lang {
    /// C99: `NAME.h`, `NAME.c`.
    C,
    /// A `no_std` Rust module: `NAME.rs`.
    Rust,
}

/// The floating-point type of the generated arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// `double` / `f64`: the simulator's arithmetic, bit for bit.
    F64,
    /// `float` (C only): the second loop in a well-conditioned realisation.
    F32,
}

/// The second loop's state coordinates in the generated code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Realisation {
    /// The controller artifact's own (double precision; or no second loop).
    AsDesigned,
    /// Balanced: both Gramians equal to the diagonal of Hankel singular values.
    Balanced,
    /// Real Schur form (the controller is not stable, or its Gramians are singular).
    Schur,
}

impl Realisation {
    /// A name for reports.
    pub fn label(self) -> &'static str {
        match self {
            Realisation::AsDesigned => "as designed",
            Realisation::Balanced => "balanced",
            Realisation::Schur => "real Schur",
        }
    }
}

/// Why the code cannot be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// The name is not an identifier both languages accept.
    #[error(
        "expected a C and Rust identifier ([a-z_][a-z0-9_]*, not a keyword), found \"{name}\""
    )]
    Name {
        /// The name given.
        name: String,
    },
    /// Single precision was asked for Rust.
    #[error("single precision is generated for C only (the Rust module is the simulator's f64 kernel itself)")]
    PrecisionForRust,
    /// A realisation for single precision could not be computed.
    #[error("no well-conditioned realisation of the controller for single precision: {reason}")]
    Realisation {
        /// Why.
        reason: String,
    },
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// The name: file names, the C prefix (`NAME_step`, `NAME_N_IN`), the Rust struct's
    /// (in CamelCase).
    pub name: String,
    /// The language.
    pub lang: Lang,
    /// The precision.
    pub precision: Precision,
    /// Lines for the files' header comment (where the numbers came from).
    pub header: Vec<String>,
}

/// The generated files (name, text) and the realisation their second loop runs in.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// `(file name, contents)`, e.g. `("kx.h", …)`, `("kx.c", …)`.
    pub files: Vec<(String, String)>,
    /// The second loop's coordinates.
    pub realisation: Realisation,
}

const KEYWORDS: &[&str] = &[
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
    "union", "unsigned", "void", "volatile", "while", "as", "async", "await", "crate", "dyn",
    "false", "fn", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
    "self", "super", "trait", "true", "type", "unsafe", "use", "where", "abstract", "become",
    "box", "final", "gen", "macro", "override", "priv", "try", "typeof", "unsized", "virtual",
    "yield", "core", "std", "kernel", "main",
];

/// Checks that `name` is an identifier of C and Rust that is no keyword.
pub fn check_name(name: &str) -> Result<(), ExportError> {
    let mut chars = name.chars();
    let ok = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !KEYWORDS.contains(&name)
        && name.len() <= 40;
    if ok {
        Ok(())
    } else {
        Err(ExportError::Name { name: name.to_string() })
    }
}

/// The balanced realisation `x = T z` of a stable, minimal controller: `T = Sᵀ V Σ^{-1/2}`,
/// `T⁻¹ = Σ^{-1/2} Uᵀ R` from the Gramian factors `P = SᵀS`, `Q = RᵀR` and the SVD
/// `R Sᵀ = U Σ Vᵀ` (cf. SLICOT AB09AD's balancing step); else the real Schur vectors.
pub fn well_conditioned(sys: &StateSpace) -> Result<(Mat, Mat, Realisation), ExportError> {
    let n = sys.nstates();
    if let Ok(h) = crate::lti::gram::hankel_svd(sys) {
        let smallest = h.sigma.last().copied().unwrap_or(1.0);
        let largest = h.sigma.first().copied().unwrap_or(1.0);
        if smallest > 1e-12 * largest {
            let scale = Mat::from_fn(n, n, |i, j| if i == j { h.sigma[i].powf(-0.5) } else { 0.0 });
            let t = h.s.transpose() * &h.v * &scale;
            let t_inv = &scale * h.u.transpose() * &h.r;
            return Ok((t, t_inv, Realisation::Balanced));
        }
    }
    let schur = crate::linalg::schur::real_schur(&sys.a)
        .map_err(|e| ExportError::Realisation { reason: e.to_string() })?;
    let t_inv = schur.q.transpose();
    Ok((schur.q, t_inv, Realisation::Schur))
}

/// Generates the code of `law`; `controller` is its second loop's system (for the f32
/// realisation), `None` for the first loop alone.
pub fn export(
    law: &AxisLaw,
    controller: Option<&StateSpace>,
    options: &ExportOptions,
) -> Result<Generated, ExportError> {
    check_name(&options.name)?;
    let (law, realisation) = match (options.precision, law.second_loop(), controller) {
        (Precision::F32, Some(k), Some(sys)) if k.nstates() > 0 => {
            if options.lang == Lang::Rust {
                return Err(ExportError::PrecisionForRust);
            }
            let (t, t_inv, kind) = well_conditioned(sys)?;
            let k2 = k.transformed(&t, &t_inv);
            (AxisLaw::new(law.axis(), law.first_loop().clone(), Some(k2)), kind)
        }
        (Precision::F32, ..) if options.lang == Lang::Rust => {
            return Err(ExportError::PrecisionForRust)
        }
        _ => (law.clone(), Realisation::AsDesigned),
    };
    let spec = Spec {
        name: &options.name,
        inputs: law.inputs().join(","),
        n_in: law.inputs().len(),
        outputs: law.outputs().join(","),
        law: law.params(),
        header: &options.header,
        realisation,
    };
    let files = match options.lang {
        Lang::C => c::generate(&spec, options.precision == Precision::F32),
        Lang::Rust => rust::generate(&spec),
    };
    Ok(Generated { files, realisation })
}

/// What both generators print.
struct Spec<'a> {
    name: &'a str,
    inputs: String,
    /// How many inputs the law reads (the second loop's, then the motor encoder a blended
    /// first loop reads besides).
    n_in: usize,
    outputs: String,
    law: LawParams<'a>,
    header: &'a [String],
    realisation: Realisation,
}

impl Spec<'_> {
    /// The header comment's lines.
    fn about(&self) -> Vec<String> {
        let mut lines = vec![
            format!(
                "{}: one axis' digital controller, generated by xytable {} (xytable export).",
                self.name,
                env!("CARGO_PKG_VERSION")
            ),
            format!("Inputs {}; output {}.", self.inputs, self.outputs),
        ];
        lines.push(match &self.law.second {
            None => "The first loop alone: PD with friction compensation, clipped (eq. 4.5).".into(),
            Some(k) => format!(
                "First loop (PD, friction compensation, clipping) inside a second loop of {} states, every {} sample(s), {} conditioning; realisation: {}.",
                k.n,
                k.ratio,
                if k.conditioned { "with" } else { "without" },
                self.realisation.label()
            ),
        });
        lines.extend(self.header.iter().cloned());
        lines
    }
}

/// `v` as the shortest decimal that reads back as the same f64.
fn lit64(v: f64) -> String {
    format!("{v:e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_identifiers_of_both_languages() {
        for good in ["kx", "law_y2", "_k", "Kx"] {
            assert!(check_name(good).is_ok(), "{good}");
        }
        for bad in ["2k", "k-x", "", "static", "fn", "k x", "kx.c"] {
            assert_eq!(check_name(bad), Err(ExportError::Name { name: bad.into() }), "{bad}");
        }
    }

    #[test]
    fn literals_read_back_exactly() {
        for v in [0.1, -246.0, 1e-300, 6.02214076e23, -0.0, 0.30000000000000004] {
            let s = lit64(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }

    #[test]
    fn the_balanced_realisation_has_equal_diagonal_gramians() {
        // A stable discrete 2-state controller: in the balanced coordinates both Gramians
        // are diag(σ) (‖T⁻¹ P T⁻ᵀ − Σ‖ and ‖Tᵀ Q T − Σ‖ at rounding level).
        let sys = StateSpace::new(
            Mat::from_row_slice(2, 2, &[0.9, 0.2, -0.1, 0.5]),
            Mat::from_row_slice(2, 2, &[1.0, -1.0, 0.3, 0.2]),
            Mat::from_row_slice(1, 2, &[0.4, 2.0]),
            Mat::from_row_slice(1, 2, &[1.0, -0.5]),
            crate::lti::TimeBase::Discrete { dt: 0.01 },
        )
        .unwrap();
        let (t, t_inv, kind) = well_conditioned(&sys).unwrap();
        assert_eq!(kind, Realisation::Balanced);
        assert!((&t_inv * &t - Mat::identity(2, 2)).norm() < 1e-13);
        let a = &t_inv * &sys.a * &t;
        let b = &t_inv * &sys.b;
        let c = &sys.c * &t;
        // Discrete Gramians by the series P = Σ Aᵏ B Bᵀ Aᵀᵏ (ρ(A) < 0.9: 400 terms).
        let (mut p, mut q) = (Mat::zeros(2, 2), Mat::zeros(2, 2));
        let (mut ak, mut akt) = (Mat::identity(2, 2), Mat::identity(2, 2));
        for _ in 0..400 {
            p += &ak * &b * b.transpose() * ak.transpose();
            q += akt.transpose() * c.transpose() * &c * &akt;
            ak = &a * ak;
            akt = &akt * &a;
        }
        let sigma = crate::lti::gram::hankel_singular_values(&sys).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                let s = if i == j { sigma[i] } else { 0.0 };
                assert!((p[(i, j)] - s).abs() < 1e-10 && (q[(i, j)] - s).abs() < 1e-10, "{p} {q}");
            }
        }
    }
}
