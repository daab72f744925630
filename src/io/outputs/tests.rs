//! Tests of the output policy.

use super::*;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn an_output_on_an_input_is_refused_naming_both() {
    let d = tempfile::tempdir().unwrap();
    let input = d.path().join("run.csv");
    std::fs::write(&input, "t\n0\n").unwrap();
    let e = Outputs::new().input("RUN", &input).output("-o", &input).check().unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("-o") && msg.contains("RUN") && msg.contains("run.csv"), "{msg}");
    assert_eq!(e.exit_code(), 2);
    // Through another spelling of the path and through a hard link.
    let other = d.path().join(".").join("run.csv");
    assert!(Outputs::new().input("RUN", &input).output("-o", &other).check().is_err());
    let link = d.path().join("link.csv");
    std::fs::hard_link(&input, &link).unwrap();
    assert!(Outputs::new().input("RUN", &input).output("-o", &link).check().is_err());
    assert_eq!(std::fs::read_to_string(&input).unwrap(), "t\n0\n");
}

#[test]
fn two_outputs_on_one_path_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let m = d.path().join("m.json");
    let e = Outputs::new().output("-o", &m).output("--svg", &m).check().unwrap_err();
    assert!(e.to_string().contains("--svg") && e.to_string().contains("-o"), "{e}");
    let pl = d.path().join("pl");
    let fig = pl.join("orbit.svg");
    let e = Outputs::new().folder("--plots", &pl, &["orbit.svg"]).output("-o", &fig).check();
    assert!(e.unwrap_err().to_string().contains("--plots"));
    // Devices are written in place: /dev/null twice is fine.
    let null = PathBuf::from("/dev/null");
    assert!(Outputs::new().output("-o", &null).output("--svg", &null).check().is_ok());
}

#[test]
fn the_commit_writes_all_or_nothing_and_leaves_no_temporary() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a.json");
    let b = d.path().join("b.json");
    std::fs::write(&a, "old a\n").unwrap();
    let mut o = Outputs::new().output("-o", &a).output("--svg", &b).check().unwrap();
    o.text(&a, "new a\n");
    o.text(&b, "new b\n");
    o.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a\n");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b\n");
    assert_eq!(names(d.path()), ["a.json", "b.json"]);
    // The second target became a folder after the check: nothing is written.
    let c = d.path().join("c.json");
    let mut o = Outputs::new().output("-o", &a).output("--svg", &c).check().unwrap();
    std::fs::create_dir(&c).unwrap();
    o.text(&a, "newer a\n");
    o.text(&c, "c\n");
    assert!(o.commit().is_err());
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a\n");
    assert_eq!(names(d.path()), ["a.json", "b.json", "c.json"]);
}

#[test]
fn a_stale_temporary_of_this_process_id_is_replaced() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a.json");
    let stale = d.path().join(temp_name(a.file_name().unwrap(), "", 0));
    std::fs::write(&stale, "left by a killed process").unwrap();
    let mut o = Outputs::new().output("-o", &a).check().unwrap();
    o.text(&a, "a\n");
    o.commit().unwrap();
    assert_eq!(names(d.path()), ["a.json"]);
}

#[test]
fn a_long_name_gets_a_short_temporary() {
    let d = tempfile::tempdir().unwrap();
    let long = d.path().join(format!("{}.json", "é".repeat(120)));
    assert!(long.file_name().unwrap().len() <= NAME_MAX);
    let mut o = Outputs::new().output("-o", &long).check().unwrap();
    o.text(&long, "x\n");
    o.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&long).unwrap(), "x\n");
    let t = temp_name(long.file_name().unwrap(), ".old", 12);
    assert!(t.len() <= NAME_MAX && t.contains(".tmp-"), "{t}");
}

#[test]
fn a_replaced_folder_appears_only_when_complete_and_replaces_an_earlier_one() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("data");
    let mut o = Outputs::new().whole_folder("--out-dir", &dir).check().unwrap();
    let staging = o.replaced_folder(&dir).unwrap();
    std::fs::write(staging.join("a.csv"), "t\n0\n").unwrap();
    std::fs::write(staging.join("a.csv.json"), r#"{"kind":"run"}"#).unwrap();
    assert!(!dir.exists());
    o.commit().unwrap();
    assert_eq!(names(&dir), ["a.csv", "a.csv.json"]);
    std::fs::write(dir.join(".done"), "").unwrap();
    // A rerun replaces it whole.
    let mut o = Outputs::new().whole_folder("--out-dir", &dir).check().unwrap();
    let staging = o.replaced_folder(&dir).unwrap();
    std::fs::write(staging.join("b.csv"), "t\n0\n").unwrap();
    o.commit().unwrap();
    assert_eq!(names(&dir), ["b.csv"]);
    assert_eq!(names(d.path()), ["data"]);
    // A failed one leaves nothing.
    let o = Outputs::new().whole_folder("--out-dir", &d.path().join("new/data")).check();
    let mut o = o.unwrap();
    o.replaced_folder(&d.path().join("new/data")).unwrap();
    drop(o);
    assert_eq!(names(d.path()), ["data"]);
    // A folder with the user's own files is not replaced.
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = Outputs::new().whole_folder("--out-dir", &dir).check().unwrap_err();
    assert!(e.to_string().contains("notes.txt"), "{e}");
}
