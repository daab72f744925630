//! The Rust generator: `NAME.rs`, a `no_std` module (`core` only) with the law's constants,
//! [`crate::control::kernel`]'s source text verbatim, a `core`-only sine
//! ([`super::sin`]'s source text) and a struct with `reset` and `step`.

use super::{lit64, Spec};
use crate::control::kernel::SecondParams;
use std::fmt::Write;

/// The kernel's and the sine's source, as compiled into this crate.
const KERNEL: &str = include_str!("../kernel.rs");
const SINE: &str = include_str!("sin.rs");

/// `Some(v)`/`None` of an optional field.
fn opt<T>(v: &Option<T>, f: impl Fn(&T) -> String) -> String {
    match v {
        Some(x) => format!("Some({})", f(x)),
        None => "None".into(),
    }
}

fn array(out: &mut String, name: &str, values: &[f64]) {
    let _ = write!(out, "const {name}: [f64; {}] = [", values.len());
    for (i, v) in values.iter().enumerate() {
        if i % 4 == 0 {
            out.push_str("\n    ");
        } else {
            out.push(' ');
        }
        let _ = write!(out, "{},", lit64(*v));
    }
    out.push_str("\n];\n");
}

/// The CamelCase struct name of `name` (`kx` → `Kx`, `law_y` → `LawY`).
pub(super) fn struct_name(name: &str) -> String {
    let mut out = String::new();
    for part in name.split('_').filter(|p| !p.is_empty()) {
        let mut cs = part.chars();
        if let Some(first) = cs.next() {
            out.push(first.to_ascii_uppercase());
            out.extend(cs);
        }
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'L');
    }
    out
}

/// Strips the file's own `//!` documentation (the sine's tests stay out too).
fn body_of(source: &str) -> String {
    let code: Vec<&str> =
        source.lines().skip_while(|l| l.starts_with("//!") || l.is_empty()).collect();
    let code = code.join("\n");
    match code.find("#[cfg(test)]") {
        Some(i) => code[..i].trim_end().to_string() + "\n",
        None => code + "\n",
    }
}

/// `(NAME.rs, text)`.
pub(super) fn generate(spec: &Spec<'_>) -> Vec<(String, String)> {
    let law = &spec.law;
    let fl = &law.first;
    let name = struct_name(spec.name);
    let n_in = spec.n_in;
    let nx = law.second.as_ref().map_or(0, |k| k.n);
    let mut s = String::new();
    for line in spec.about() {
        let _ = writeln!(s, "//! {line}");
    }
    s.push_str("//!\n//! `no_std`: `core` only, no allocation. Use: `let mut k = ");
    let _ = writeln!(
        s,
        "{name}::new(); k.reset(&first_inputs);` then\n//! `k.step(&inputs, &mut force)` every `DT` seconds."
    );
    s.push_str("#![allow(dead_code)]\n\n");
    let _ = writeln!(s, "/// Inputs per sample.\npub const N_IN: usize = {n_in};");
    let _ = writeln!(s, "/// Outputs per sample.\npub const N_OUT: usize = 1;");
    let _ = writeln!(s, "/// The inputs, in order: columns of `xytable simulate`'s CSV.\npub const INPUTS: &str = \"{}\";", spec.inputs);
    let _ =
        writeln!(s, "/// The outputs, in order.\npub const OUTPUTS: &str = \"{}\";", spec.outputs);
    let _ = writeln!(s, "/// Sample time (s).\npub const DT: f64 = {};", lit64(fl.dt));
    let _ = writeln!(s, "/// States of the second loop.\npub const N_STATES: usize = {nx};\n");
    if let Some(k) = &law.second {
        second_constants(&mut s, k);
    }
    let comp = opt(&fl.compensation, |w| {
        format!(
            "kernel::FrictionCompensation {{ level_n: {}, ripple: {}, period_m: {}, phase_rad: {}, ramp_m_per_s: {} }}",
            lit64(w.level_n),
            lit64(w.ripple),
            lit64(w.period_m),
            lit64(w.phase_rad),
            lit64(w.ramp_m_per_s)
        )
    });
    let second = opt(&law.second, |k| {
        let rest = opt(&k.rest, |r| {
            format!("kernel::RestParams {{ xs: &XS, g: &G, solve_position: {} }}", r.solve_position)
        });
        format!(
            "kernel::SecondParams {{ n: N_STATES, m: {}, ratio: {}, a: &A, b: &B, c: &C, d: &D, l: &L, conditioned: {}, rest: {rest} }}",
            k.m, k.ratio, k.conditioned
        )
    });
    let _ = writeln!(
        s,
        "static LAW: kernel::LawParams<'static> = kernel::LawParams {{\n    r_index: {},\n    m_index: {},\n    e_index: {},\n    first: kernel::FirstLoopParams {{ p: {}, d: {}, compensation: {comp}, f_max: {}, dt: DT, encoder_weight: {} }},\n    second: {second},\n    anti_windup: {},\n}};\n",
        law.r_index,
        law.m_index,
        law.e_index,
        lit64(fl.p),
        lit64(fl.d),
        lit64(fl.f_max),
        lit64(fl.encoder_weight),
        law.anti_windup
    );
    let _ = writeln!(
        s,
        r#"/// The law's memory: reset it, then step it every `DT` seconds.
pub struct {name} {{
    mem: kernel::Memory,
    x: [f64; N_STATES],
    scratch: [f64; N_STATES],
}}

impl {name} {{
    /// A law at rest at 0 (call `reset` with the first sample's inputs before stepping).
    pub const fn new() -> Self {{
        {name} {{
            mem: kernel::Memory {{ prev_u: 0.0, prev_pm: 0.0, prev_camera: 0.0, u_held: 0.0, phase: 0 }},
            x: [0.0; N_STATES],
            scratch: [0.0; N_STATES],
        }}
    }}

    /// Starts at rest at `inputs` (those of the rest position), as the simulator starts.
    pub fn reset(&mut self, inputs: &[f64; N_IN]) {{
        kernel::reset(&LAW, &mut self.mem, &mut self.x, inputs);
    }}

    /// One sample: reads `inputs`, writes the force command (N) to `outputs`.
    pub fn step(&mut self, inputs: &[f64; N_IN], outputs: &mut [f64; N_OUT]) {{
        let s = kernel::step(&LAW, &mut self.mem, &mut self.x, &mut self.scratch, inputs, sine::sin);
        outputs[0] = s.force;
    }}
}}

impl Default for {name} {{
    fn default() -> Self {{
        Self::new()
    }}
}}
"#
    );
    s.push_str("/// The law's arithmetic: xytable's `control::kernel`, verbatim.\nmod kernel {\n");
    s.push_str(&body_of(KERNEL));
    s.push_str(
        "}\n\n/// A `core`-only sine: xytable's `control::export::sin`, verbatim.\nmod sine {\n",
    );
    s.push_str(&body_of(SINE));
    s.push_str("}\n");
    vec![(format!("{}.rs", spec.name), s)]
}

/// The second loop's constant arrays.
fn second_constants(s: &mut String, k: &SecondParams<'_>) {
    array(s, "A", k.a);
    array(s, "B", k.b);
    array(s, "C", k.c);
    array(s, "D", k.d);
    array(s, "L", k.l);
    match &k.rest {
        Some(r) => {
            array(s, "XS", r.xs);
            array(s, "G", r.g);
        }
        None => s.push_str("const XS: [f64; 0] = [];\nconst G: [f64; 0] = [];\n"),
    }
    s.push('\n');
}

#[cfg(test)]
mod tests {
    #[test]
    fn struct_names_are_camel_case() {
        assert_eq!(super::struct_name("kx"), "Kx");
        assert_eq!(super::struct_name("law_y2"), "LawY2");
        assert_eq!(super::struct_name("_k"), "K");
    }
}
