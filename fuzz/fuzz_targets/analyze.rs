//! `xytable analyze` end to end on a fuzzed `statespace` file: the reader, the CLI's range
//! check, poles, H∞ norm, H2 norm and Hankel singular values. Any file gives an analysis or
//! an error (exit 2 or 3), never a panic. (Slower than the reader targets: a file per run.)
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use xytable::cli::{analyze::AnalyzeArgs, run, Command, Context};

fn dir() -> &'static std::path::Path {
    static DIR: OnceLock<std::path::PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("xytable-fuzz-analyze-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("a temporary folder");
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let sys = dir().join("sys.json");
    std::fs::write(&sys, data).expect("the temporary file is writable");
    let args = AnalyzeArgs { sys, output: Some(dir().join("out.json")) };
    let ctx = Context { argv: vec!["xytable".into(), "analyze".into()], progress: false };
    let _ = run(Command::Analyze(args), &ctx);
});
