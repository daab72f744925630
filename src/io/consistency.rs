//! Cross-checks of artifacts that belong together: the models, bound, weights and
//! controllers one command is given must be of one axis.
//!
//! An artifact records its axis (`"axis": "x" | "y"`, or none when it was made from columns
//! that name no axis). A command that combines artifacts refuses two that name different
//! axes, naming both files and the field: a y controller combined into an x design, or a
//! y model checked against an x controller, is nonsense that would otherwise be accepted.

use crate::error::{InputError, Result};
use std::path::Path;

/// One artifact's claim: its file, the field that holds the axis, and the axis (if any).
pub type AxisClaim<'a> = (&'a Path, &'a str, Option<&'a str>);

/// Refuses the first artifact whose axis differs from the first artifact that names one
/// (exit 2), naming both files.
pub fn same_axis(claims: &[AxisClaim<'_>]) -> Result<()> {
    let mut first: Option<&AxisClaim<'_>> = None;
    for claim in claims {
        let (path, field, Some(axis)) = claim else { continue };
        match first {
            None => first = Some(claim),
            Some((p0, f0, Some(a0))) if a0 != axis => {
                return Err(InputError::new(format!(
                    "axis {axis}, but {} ({f0}) is of axis {a0}: the artifacts a command \
                     combines must be of one axis",
                    p0.display()
                ))
                .field(field.to_string())
                .in_file(path)
                .hint("give the files of one axis")
                .into());
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Refuses a model (of `axis`) that none of the `controllers` (file, axis) is for: a check
/// of the model against the controller of its axis would otherwise be skipped silently.
pub fn model_has_controller(model: &Path, axis: &str, controllers: &[(&Path, &str)]) -> Result<()> {
    if controllers.iter().any(|(_, a)| *a == axis) {
        return Ok(());
    }
    let given = if controllers.is_empty() {
        "none given".to_string()
    } else {
        let list: Vec<String> =
            controllers.iter().map(|(p, a)| format!("{} of axis {a}", p.display())).collect();
        list.join(", ")
    };
    Err(InputError::new(format!(
        "a model of the {axis} axis, but no controller given is of that axis ({given}): its check \
         would be skipped"
    ))
    .field(".axis")
    .in_file(model)
    .hint("give the controller of that axis, or leave the model out")
    .into())
}

/// The axis a CSV column's name carries: `u_x`, `r_x`, `F_pd_x` (suffix) and `x_m`, `x_e`
/// (prefix) are of x; likewise for y. None for other names.
pub fn column_axis(name: &str) -> Option<&'static str> {
    if name.ends_with("_x") || name.starts_with("x_") {
        Some("x")
    } else if name.ends_with("_y") || name.starts_with("y_") {
        Some("y")
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differing_axes_are_refused_naming_both_files() {
        let (b, k) = (Path::new("bound_x.json"), Path::new("controller_y.json"));
        let e = same_axis(&[(b, ".axis", Some("x")), (k, ".axis", Some("y"))]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("controller_y.json: .axis: axis y"), "{msg}");
        assert!(msg.contains("bound_x.json"), "{msg}");
        // An artifact without an axis is not a contradiction.
        assert!(same_axis(&[(b, ".axis", None), (k, ".axis", Some("y"))]).is_ok());
        assert!(same_axis(&[(b, ".axis", Some("y")), (k, ".axis", Some("y"))]).is_ok());
    }

    #[test]
    fn column_names_carry_their_axis() {
        assert_eq!(column_axis("u_x"), Some("x"));
        assert_eq!(column_axis("x_m"), Some("x"));
        assert_eq!(column_axis("F_pd_y"), Some("y"));
        assert_eq!(column_axis("force"), None);
    }
}
