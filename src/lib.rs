//! sieveflow: a 2D free-surface (gas–liquid) flow carrying solid particles through a
//! flexible porous body of spring-anchored "trapping particles" (Hirooka & Ushijima).
//! Map of the code: README.md.

pub mod bodies;
pub mod case;
pub mod coupling;
pub mod fluid;
pub mod record;
pub mod run;
pub mod sim;
pub mod summary;
pub mod validation;

/// `dir/.name.tmp-<pid>` beside `path`: outputs are written there and renamed into place.
pub fn temp_sibling(path: &std::path::Path) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}
