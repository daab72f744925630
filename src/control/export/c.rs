//! The C99 generator: `NAME.h` and `NAME.c`, no dynamic memory, only `<math.h>`, clean
//! under `cc -std=c99 -Wall -Wextra -Werror -pedantic`. Every statement below prints one of
//! [`crate::control::kernel`]'s operations, in its order; a branch that depends only on the
//! law's constants (compensation, ripple, ramp, conditioning, start at rest) is resolved
//! here.

use super::{lit64, Spec};
use crate::control::kernel::SecondParams;
use std::fmt::Write;

/// The number types of one precision.
struct Num {
    f32: bool,
}

impl Num {
    fn ty(&self) -> &'static str {
        if self.f32 {
            "float"
        } else {
            "double"
        }
    }
    /// A literal of the type (f32: the value rounded to float, shortest round trip).
    fn lit(&self, v: f64) -> String {
        if self.f32 {
            let s = format!("{:e}", v as f32);
            format!("{s}f")
        } else {
            lit64(v)
        }
    }
    fn sin(&self) -> &'static str {
        if self.f32 {
            "sinf"
        } else {
            "sin"
        }
    }
}

fn array(out: &mut String, num: &Num, name: &str, values: &[f64]) {
    let _ = write!(out, "static const {} {name}[{}] = {{", num.ty(), values.len().max(1));
    if values.is_empty() {
        out.push('0');
    }
    for (i, v) in values.iter().enumerate() {
        if i % 4 == 0 {
            out.push_str("\n    ");
        } else {
            out.push(' ');
        }
        let _ = write!(out, "{},", num.lit(*v));
    }
    out.push_str("\n};\n");
}

/// `(NAME.h, text), (NAME.c, text)`.
pub(super) fn generate(spec: &Spec<'_>, f32: bool) -> Vec<(String, String)> {
    let num = Num { f32 };
    let n = spec.name;
    let up = n.to_ascii_uppercase();
    let ty = num.ty();
    let law = &spec.law;
    let fl = &law.first;
    let n_in = spec.n_in;
    let nx = law.second.as_ref().map_or(0, |k| k.n);

    let mut about = String::new();
    for line in spec.about() {
        let _ = writeln!(about, " * {}", line.replace("*/", "* /"));
    }
    if f32 {
        about.push_str(" * Single precision: inputs, outputs and every operation in float.\n");
    }

    // The header.
    let mut h = String::new();
    let _ = write!(h, "/*\n{about} */\n#ifndef {up}_H\n#define {up}_H\n\n");
    let _ = writeln!(h, "/** Inputs per sample. */\n#define {up}_N_IN {n_in}");
    let _ = writeln!(h, "/** Outputs per sample. */\n#define {up}_N_OUT 1");
    let _ = writeln!(
        h,
        "/** The inputs, in order: columns of `xytable simulate`'s CSV. */\n#define {up}_INPUTS \"{}\"",
        spec.inputs
    );
    let _ = writeln!(h, "/** The outputs, in order. */\n#define {up}_OUTPUTS \"{}\"", spec.outputs);
    let _ = writeln!(
        h,
        "/** Sample time (s): call {n}_step every {up}_DT. */\n#define {up}_DT {}",
        lit64(fl.dt)
    );
    let _ = writeln!(h, "/** States of the second loop. */\n#define {up}_N_STATES {nx}\n");
    let _ =
        writeln!(h, "/** The number type of the inputs and outputs. */\ntypedef {ty} {n}_real;\n");
    h.push_str("/** The law's memory; set it with the reset function before the first step. */\ntypedef struct {\n");
    if nx > 0 {
        let _ = writeln!(h, "    {n}_real x[{up}_N_STATES]; /* the second loop's state */");
        let _ = writeln!(h, "    {n}_real u_held;  /* its output since its last sample (m) */");
        h.push_str("    unsigned int phase; /* samples since its last sample */\n");
    } else if law.second.is_some() {
        let _ = writeln!(
            h,
            "    {n}_real u_held;  /* the second loop's output since its last sample (m) */"
        );
        h.push_str("    unsigned int phase; /* samples since its last sample */\n");
    }
    let _ = writeln!(h, "    {n}_real prev_u;  /* the first loop's previous reference (m) */");
    let _ = writeln!(h, "    {n}_real prev_pm; /* its previous measured position (m) */");
    let _ = writeln!(h, "    {n}_real prev_cam; /* the camera's previous reading (m) */");
    let _ = writeln!(h, "}} {n}_state;\n");
    let _ = writeln!(
        h,
        "/** Starts at rest at the inputs in (those of the rest position, e.g. the first sample's),\n    as the simulator starts. */\nvoid {n}_reset({n}_state *s, const {n}_real in[{up}_N_IN]);"
    );
    let _ = writeln!(
        h,
        "/** One sample: reads in, writes the force command out (N), advances the memory. */\nvoid {n}_step({n}_state *s, const {n}_real in[{up}_N_IN], {n}_real out[{up}_N_OUT]);\n"
    );
    let _ = writeln!(h, "#endif");

    // The source.
    let mut c = String::new();
    let _ = write!(c, "/*\n{about} */\n#include <math.h>\n\n#include \"{n}.h\"\n\n");
    let (ri, mi) = (law.r_index, law.m_index);
    // The first loop's measured position: the camera, or the motor encoder blended in as
    // the kernel's `measured_position` computes it.
    let measured = |camera: &str| {
        let w = fl.encoder_weight;
        if w == 0.0 {
            camera.to_string()
        } else {
            format!("{} * {camera} + {} * in[{}]", num.lit(1.0 - w), num.lit(w), law.e_index)
        }
    };
    let _ = writeln!(c, "#define P_GAIN ({})", num.lit(fl.p));
    let _ = writeln!(c, "#define D_GAIN ({})", num.lit(fl.d));
    let _ = writeln!(c, "#define F_MAX ({})", num.lit(fl.f_max));
    let _ = writeln!(c, "#define T_S ({})\n", num.lit(fl.dt));
    if let Some(k) = &law.second {
        second_constants(&mut c, &num, n, k, law.anti_windup);
    }
    // The compensation.
    if let Some(w) = &fl.compensation {
        let _ = writeln!(c, "static {ty} compensation({ty} p_m, {ty} v_m)\n{{\n    {ty} dir;");
        if w.ramp_m_per_s > 0.0 {
            let _ = writeln!(c, "    dir = v_m / {};", num.lit(w.ramp_m_per_s));
            let _ = writeln!(
                c,
                "    if (dir < {m1}) dir = {m1};\n    if (dir > {p1}) dir = {p1};",
                m1 = num.lit(-1.0),
                p1 = num.lit(1.0)
            );
        } else {
            let _ = writeln!(
                c,
                "    dir = v_m > {z} ? {p1} : (v_m < {z} ? {m1} : {z});",
                z = num.lit(0.0),
                p1 = num.lit(1.0),
                m1 = num.lit(-1.0)
            );
        }
        let _ = writeln!(c, "    if (dir == {}) return {};", num.lit(0.0), num.lit(0.0));
        if w.ripple == 0.0 {
            let _ = writeln!(c, "    return dir * {};", num.lit(w.level_n));
        } else {
            let _ = writeln!(
                c,
                "    return dir * ({} * ({} + {} * {}({} * {} * p_m / {} + {})));",
                num.lit(w.level_n),
                num.lit(1.0),
                num.lit(w.ripple),
                num.sin(),
                num.lit(2.0),
                num.lit(std::f64::consts::PI),
                num.lit(w.period_m),
                num.lit(w.phase_rad)
            );
        }
        c.push_str("}\n\n");
    }
    // reset
    let _ = writeln!(c, "void {n}_reset({n}_state *s, const {ty} in[{up}_N_IN])\n{{");
    let _ = writeln!(c, "    const {ty} r0 = in[{ri}];\n    const {ty} a0 = in[{mi}];");
    let _ = writeln!(c, "    s->prev_u = r0;\n    s->prev_pm = {};", measured("a0"));
    let _ = writeln!(c, "    s->prev_cam = a0;");
    if let Some(k) = &law.second {
        let _ = writeln!(c, "    s->phase = 0;");
        if k.n > 0 {
            let _ = writeln!(
                c,
                "    {{\n        int i;\n        for (i = 0; i < NX; i++) s->x[i] = {};\n    }}",
                num.lit(0.0)
            );
        }
        if let (Some(rest), true) = (&k.rest, k.n > 0) {
            let _ = writeln!(c, "    {{\n        {ty} a_star = a0;\n        {ty} v[NIN];\n        int i, j, finite = 1;");
            if rest.solve_position {
                let _ = writeln!(c, "        {{\n            {ty} num = r0 - G[{ri}] * r0;");
                for j in (0..k.m).filter(|&j| j != ri && j != mi) {
                    let _ = writeln!(c, "            num -= G[{j}] * in[{j}];");
                }
                let _ = writeln!(c, "            a_star = num / G[{mi}];\n        }}");
            }
            let _ = writeln!(c, "        for (j = 0; j < NIN; j++) v[j] = in[j];");
            let _ = writeln!(c, "        v[{ri}] = r0;\n        v[{mi}] = a_star;");
            let _ = writeln!(
                c,
                "        for (i = 0; i < NX; i++) {{\n            {ty} acc = XS[i * NIN] * v[0];"
            );
            let _ =
                writeln!(c, "            for (j = 1; j < NIN; j++) acc += XS[i * NIN + j] * v[j];");
            let _ = writeln!(c, "            s->x[i] = acc;\n            if (!isfinite(acc)) finite = 0;\n        }}");
            let _ = writeln!(
                c,
                "        if (!finite)\n            for (i = 0; i < NX; i++) s->x[i] = {};\n    }}",
                num.lit(0.0)
            );
        }
        let _ = writeln!(c, "    s->u_held = second_output(s, in);");
    }
    c.push_str("}\n\n");
    // step
    let _ = writeln!(
        c,
        "void {n}_step({n}_state *s, const {ty} in[{up}_N_IN], {ty} out[{up}_N_OUT])\n{{"
    );
    if law.second.is_none() {
        let _ = writeln!(c, "    const {ty} r = in[{ri}];");
    }
    let _ = writeln!(c, "    const {ty} p_m = {};", measured(&format!("in[{mi}]")));
    let _ = writeln!(c, "    {ty} u, v_m, r_dot, f_pd, comp, raw, force;");
    match &law.second {
        Some(_) => {
            let _ = writeln!(c, "    const int second_sample = s->phase == 0;");
            let _ = writeln!(c, "    u = second_sample ? second_output(s, in) : s->u_held;");
        }
        None => {
            let _ = writeln!(c, "    u = r;");
        }
    }
    let _ = writeln!(c, "    v_m = (p_m - s->prev_pm) / T_S;");
    let _ = writeln!(c, "    r_dot = (u - s->prev_u) / T_S;");
    let _ = writeln!(c, "    f_pd = P_GAIN * (u - p_m) + D_GAIN * (r_dot - v_m);");
    if fl.compensation.is_some() {
        let _ = writeln!(c, "    comp = compensation(in[{mi}], (in[{mi}] - s->prev_cam) / T_S);");
    } else {
        let _ = writeln!(c, "    comp = {};", num.lit(0.0));
    }
    let _ = writeln!(c, "    raw = comp + f_pd;\n    force = raw;");
    let _ = writeln!(
        c,
        "    if (force < -F_MAX) force = -F_MAX;\n    if (force > F_MAX) force = F_MAX;"
    );
    let _ = writeln!(c, "    s->prev_u = u;\n    s->prev_pm = p_m;");
    let _ = writeln!(c, "    s->prev_cam = in[{mi}];");
    if let Some(k) = &law.second {
        let _ = writeln!(c, "    if (second_sample) {{");
        if k.n > 0 {
            let _ = writeln!(c, "        {ty} next[NX];\n        int i, j;");
            let _ = writeln!(
                c,
                "        for (i = 0; i < NX; i++) {{\n            {ty} acc = A[i * NX] * s->x[0];"
            );
            let _ =
                writeln!(c, "            for (j = 1; j < NX; j++) acc += A[i * NX + j] * s->x[j];");
            let _ =
                writeln!(c, "            for (j = 0; j < NIN; j++) acc += B[i * NIN + j] * in[j];");
            if f32 {
                // The delta form: A − I is stored, the state adds its increment.
                let _ = writeln!(c, "            next[i] = s->x[i] + acc;\n        }}");
            } else {
                let _ = writeln!(c, "            next[i] = acc;\n        }}");
            }
        }
        if k.conditioned && law.anti_windup {
            let _ = writeln!(c, "        if (force != raw) {{");
            let _ = writeln!(c, "            const {ty} gain = P_GAIN + D_GAIN / T_S;");
            let _ = writeln!(
                c,
                "            const {ty} u_r = s->prev_u + (force - comp - f_pd) / gain;"
            );
            let _ = writeln!(c, "            s->prev_u = u_r;");
            if k.n > 0 {
                let _ = writeln!(
                    c,
                    "            for (i = 0; i < NX; i++) next[i] -= L[i] * (u - u_r);"
                );
            }
            let _ = writeln!(c, "        }}");
        }
        if k.n > 0 {
            let _ = writeln!(c, "        for (i = 0; i < NX; i++) s->x[i] = next[i];");
        }
        let _ = writeln!(c, "        s->u_held = u;\n    }}");
        let _ = writeln!(c, "    if (++s->phase == {}u) s->phase = 0;", k.ratio);
    }
    let _ = writeln!(c, "    out[0] = force;\n}}");
    vec![(format!("{n}.h"), h), (format!("{n}.c"), c)]
}

/// The second loop's constant arrays, the dot product and its output.
fn second_constants(
    c: &mut String,
    num: &Num,
    name: &str,
    k: &SecondParams<'_>,
    anti_windup: bool,
) {
    let ty = num.ty();
    let _ = writeln!(c, "#define NX {}\n#define NIN {}\n", k.n, k.m);
    if k.n > 0 {
        if num.f32 {
            // A − I in double, then rounded: a pole near z = 1 keeps its distance to 1 to
            // float's relative precision (the delta operator; Middleton & Goodwin 1990).
            let n = k.n;
            let delta: Vec<f64> =
                (0..n * n).map(|ij| k.a[ij] - if ij / n == ij % n { 1.0 } else { 0.0 }).collect();
            array(c, num, "A", &delta);
        } else {
            array(c, num, "A", k.a);
        }
        array(c, num, "B", k.b);
        array(c, num, "C", k.c);
        if k.conditioned && anti_windup {
            array(c, num, "L", k.l);
        }
    }
    array(c, num, "D", k.d);
    if let (Some(rest), true) = (&k.rest, k.n > 0) {
        array(c, num, "XS", rest.xs);
        if rest.solve_position {
            array(c, num, "G", rest.g);
        }
    }
    c.push('\n');
    if k.n > 0 {
        // nalgebra's dot: eight partial sums over blocks of eight, then the rest in order.
        let _ = writeln!(
            c,
            "static {ty} dot(const {ty} *a, const {ty} *b, int n)\n{{\n    {ty} res = {z};\n    {ty} acc[8] = {{{z}, {z}, {z}, {z}, {z}, {z}, {z}, {z}}};\n    int i = 0, j;",
            z = num.lit(0.0)
        );
        c.push_str("    while (n - i >= 8) {\n        for (j = 0; j < 8; j++) acc[j] += a[i + j] * b[i + j];\n        i += 8;\n    }\n");
        c.push_str("    res += acc[0] + acc[4];\n    res += acc[1] + acc[5];\n    res += acc[2] + acc[6];\n    res += acc[3] + acc[7];\n");
        c.push_str("    for (; i < n; i++) res += a[i] * b[i];\n    return res;\n}\n\n");
    }
    let _ = writeln!(c, "static {ty} second_output(const {name}_state *s, const {ty} in[NIN])\n{{");
    if k.n > 0 {
        let _ = writeln!(c, "    {ty} u = dot(C, s->x, NX);");
    } else {
        let _ = writeln!(c, "    {ty} u = {};\n    (void)s;", num.lit(0.0));
    }
    c.push_str(
        "    int j;\n    for (j = 0; j < NIN; j++) u += D[j] * in[j];\n    return u;\n}\n\n",
    );
}
