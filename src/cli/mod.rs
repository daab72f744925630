//! The command line: one file per subcommand (parse → read → call one library function →
//! write). Only this module knows argv, stderr and exit codes; library code never prints.
//!
//! Exit codes (pipeline.md): 0 success; 1 a negative verdict that is not an error; 2 bad
//! input (usage, unreadable or invalid file, data too short); 3 numerical breakdown.

pub mod analyze;
pub mod bound;
pub mod c2d;
pub mod evaluate;
pub mod export;
pub mod friction;
pub mod identify;
pub mod messages;
pub mod plant;
pub mod reduce;
pub mod report;
pub mod robustness;
pub mod simulate;
pub mod summary;
pub mod synthesize;
pub mod weights;

use crate::error::Error;
use clap::{Parser, Subcommand};

const EXIT_CODES: &str = "The subcommands are listed in pipeline order (iteration 0: friction; then simulate → identify → \
bound → weights → synthesize → reduce → evaluate; report and summary; robustness), then the utilities.

Exit codes: 0 success; 1 negative verdict (e.g. an unstable case, no γ below the bound); \
2 bad input (usage, unreadable or invalid file, data too short); 3 numerical breakdown (with its reason).

Warnings go to stderr and into the artifact written. XYTABLE_WARNINGS=brief (what the Makefile sets) prints the \
warnings that are expected where they arise once per stage, as a summary; every artifact still records all of its own.";

/// xytable: identification for robust control of a flexible XY-table.
#[derive(Debug, Parser)]
#[command(name = "xytable", version, about, after_help = EXIT_CODES)]
pub struct Cli {
    /// The stage to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands, one per stage of the loop plus utilities.
// Parsed once per process: the size difference between variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Iteration 0: estimate an axis' Coulomb friction (level, position ripple, period,
    /// viscous part) from first-loop runs → friction.json, with the first-loop compensation
    /// chosen from it.
    Friction(friction::FrictionArgs),
    /// Simulate experiments on the nonlinear XY-table (one run or a campaign).
    Simulate(simulate::Args),
    /// Identify one experiment: high-order ARX, low-order model, spectra, Zhu's error bound,
    /// actuator model, validation figures → model.json.
    Identify(identify::IdentifyArgs),
    /// Combine many models: the nominal model and the cover ΔG,max → bound.json.
    Bound(bound::BoundArgs),
    /// Weight filters Vr, Vd, Vn, We, Wu for one axis, Vd and Wu fitted to bound.json.
    Weights(weights::WeightsArgs),
    /// H∞ design by γ-iteration: the XY flow (`--bound`, `--weights`) or any generalized
    /// plant (`--generalized-plant P.json`) → design.json.
    Synthesize(synthesize::Args),
    /// Reduce a system by balanced truncation or singular perturbation (unstable part kept exactly).
    Reduce(reduce::ReduceArgs),
    /// Run the test campaign on the simulator with the first loop alone and with the given
    /// controllers: tracking errors, stability verdicts, robust-stability checks, figures.
    Evaluate(evaluate::EvaluateArgs),
    /// One self-contained HTML page comparing the iterations' eval artifacts, with figures.
    Report(report::ReportArgs),
    /// A Markdown table of evaluations: checks, improvements, damping, delay margins.
    Summary(summary::SummaryArgs),
    /// Monte-Carlo robustness of fixed controllers over perturbed plants (shardable).
    Robustness(robustness::RobustnessArgs),
    /// One axis' digital controller (first loop, optional second loop) as C99 or `no_std`
    /// Rust source for a real-time computer: the law simulate runs, operation for operation.
    Export(export::ExportArgs),
    /// Poles, stability, H∞ norm and peak frequency, H2 norm and Hankel singular values of
    /// the system of any artifact that holds one (statespace, generalized_plant, controller,
    /// design, model).
    Analyze(analyze::AnalyzeArgs),
    /// Check a plant file and write it again, optionally with a first loop's motor encoder
    /// blended into its measurement (`--encoder-weight-x 0.4`: the thesis' recommendation).
    Plant(plant::PlantArgs),
    /// Discretise a continuous system: Tustin (optionally prewarped) or zero-order hold.
    C2d(c2d::C2dArgs),
    /// Map a discrete system to continuous time by the inverse Tustin transformation.
    D2c(c2d::D2cArgs),
}

/// What a subcommand needs besides its own arguments: the command line for provenance and
/// whether stderr is a terminal (for progress bars).
#[derive(Debug, Clone)]
pub struct Context {
    /// The whole command line, program name first (recorded in provenance).
    pub argv: Vec<String>,
    /// True when stderr is a terminal: long stages then show progress.
    pub progress: bool,
    /// `XYTABLE_WARNINGS=brief`: expected warnings are summarised once per stage on stderr
    /// (artifacts record every warning either way; see [`messages`]).
    pub brief: bool,
}

impl Context {
    /// Provenance for an artifact this command writes.
    pub fn provenance(&self) -> crate::io::Provenance {
        crate::io::Provenance::from_args(&self.argv)
    }

    /// Prints a warning to stderr (warnings are also recorded in the artifact).
    pub fn warn(&self, message: &str) {
        eprint_line(&format!("xytable: warning: {}", crate::error::compact_numbers(message)));
    }

    /// Prints a note to stderr: what is expected and needs no action (a summary of expected
    /// warnings, an old spelling that still works).
    pub fn note(&self, message: &str) {
        eprint_line(&format!("xytable: note: {}", crate::error::compact_numbers(message)));
    }

    /// Prints a warning unless it is expected and the brief form is asked for (it is then
    /// summarised by the stage that sees them all); it is recorded either way.
    pub fn warn_unless_expected(&self, message: &str, expected: bool) {
        if !(self.brief && expected) {
            self.warn(message);
        }
    }
}

/// Writes one line to stderr; a closed or full stderr is ignored (there is nowhere left to
/// report it, and `eprintln!` would panic).
pub fn eprint_line(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// The command line as UTF-8 text (artifacts record it in their provenance), or a bad-input
/// error naming the first argument that is not valid UTF-8.
fn utf8_args(args: Vec<std::ffi::OsString>) -> Result<Vec<String>, crate::error::InputError> {
    args.into_iter()
        .enumerate()
        .map(|(i, a)| {
            a.into_string().map_err(|a| {
                crate::error::InputError::new(format!(
                    "argument {i} ({}) is not valid UTF-8: artifacts record the command line \
                     and file names as UTF-8 text",
                    a.to_string_lossy()
                ))
                .hint("rename the file to a UTF-8 name")
            })
        })
        .collect()
}

/// True for the error of a closed stdout pipe (`xytable analyze sys.json | head`): the
/// reader has what it wanted, and the command ends quietly with 0, as ripgrep does.
fn is_closed_pipe(e: &Error) -> bool {
    matches!(e, Error::Io { path, source }
        if path.as_os_str() == "stdout" && source.kind() == std::io::ErrorKind::BrokenPipe)
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    crate::io::outputs::install_signal_cleanup();
    let argv = match utf8_args(std::env::args_os().collect()) {
        Ok(argv) => argv,
        Err(e) => {
            eprint_line(&format!("xytable: error: {e}"));
            return 2;
        }
    };
    let (parse_args, notes) = messages::legacy_spellings(&argv);
    let cli = match Cli::try_parse_from(&parse_args) {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            use std::io::IsTerminal;
            let text = if std::io::stderr().is_terminal() {
                e.render().ansi().to_string()
            } else {
                e.render().to_string()
            };
            eprint_line(text.trim_end());
            return 2;
        }
        // --help and --version: to stdout, whose failure is an error like any other.
        Err(e) => {
            use std::io::IsTerminal;
            let text = if std::io::stdout().is_terminal() {
                e.render().ansi().to_string()
            } else {
                e.render().to_string()
            };
            return match crate::io::outputs::write_stdout(text.as_bytes()) {
                Ok(()) => 0,
                Err(e) if is_closed_pipe(&e) => 0,
                Err(e) => {
                    eprint_line(&format!("xytable: error: {e}"));
                    e.exit_code()
                }
            };
        }
    };
    use std::io::IsTerminal;
    let ctx = Context {
        argv,
        progress: std::io::stderr().is_terminal(),
        brief: messages::brief_from_env(),
    };
    for n in &notes {
        ctx.note(n);
    }
    match run(cli.command, &ctx) {
        Ok(()) => 0,
        Err(e) if is_closed_pipe(&e) => 0,
        Err(e) => {
            eprint_line(&format!("xytable: error: {e}"));
            e.exit_code()
        }
    }
}

/// Dispatches to the subcommand.
pub fn run(command: Command, ctx: &Context) -> Result<(), Error> {
    match command {
        Command::Evaluate(args) => evaluate::run(args, ctx),
        Command::Reduce(args) => reduce::run(&args, ctx),
        Command::Analyze(args) => analyze::run(&args, ctx),
        Command::Synthesize(args) => synthesize::run(args, ctx),
        Command::Weights(args) => weights::run(args, ctx),
        Command::Plant(args) => plant::run(args, ctx),
        Command::C2d(args) => c2d::run(args, ctx),
        Command::D2c(args) => c2d::run_d2c(args, ctx),
        Command::Simulate(args) => simulate::run(args, ctx),
        Command::Identify(args) => identify::run(args, ctx),
        Command::Bound(args) => bound::run(args, ctx),
        Command::Friction(args) => friction::run(args, ctx),
        Command::Report(args) => report::run(args, ctx),
        Command::Robustness(args) => robustness::run(args, ctx),
        Command::Summary(args) => summary::run(args, ctx),
        Command::Export(args) => export::run(args, ctx),
    }
}

/// From this many states on, the O(n³) kernels (Schur forms, Lyapunov and Riccati
/// equations, Hamiltonian level sets) take seconds to minutes: they are shown as they run.
pub const PROGRESS_STATES: usize = 500;

/// A spinner on stderr naming a long kernel on a system of `n` states, with the time spent,
/// when stderr is a terminal and `n ≥` [`PROGRESS_STATES`]; hidden otherwise.
pub fn kernel_spinner(ctx: &Context, n: usize, what: &str) -> indicatif::ProgressBar {
    if !ctx.progress || n < PROGRESS_STATES {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new_spinner();
    if let Ok(style) = indicatif::ProgressStyle::with_template("{spinner} {msg} {elapsed}") {
        bar.set_style(style);
    }
    bar.set_message(format!("{what} ({n} states)"));
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}

/// A progress bar on stderr for `len` steps when stderr is a terminal, hidden otherwise.
pub fn progress_bar(ctx: &Context, len: u64, label: &str) -> indicatif::ProgressBar {
    if !ctx.progress {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    let style =
        indicatif::ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(label.to_string());
    bar
}
