//! Build script: records the git commit the binary is built from (for the
//! provenance of result files, `<out>.meta.json`) in
//! `SHELLFLUTTER_BUILD_COMMIT`: the commit hash, with `-dirty` when tracked
//! sources differ from it, or `unknown` outside a git checkout or without git.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?;
    Some(s.trim().to_string())
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let commit = git(&["rev-parse", "HEAD"]).filter(|c| c.len() >= 7);
    let Some(commit) = commit else {
        // Not a checkout (a crate tarball, a copy): nothing to watch.
        println!("cargo:rustc-env=SHELLFLUTTER_BUILD_COMMIT=unknown");
        return;
    };
    let dirty = git(&[
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
        "src",
        "build.rs",
        "Cargo.toml",
        "Cargo.lock",
    ])
    .is_some_and(|s| !s.is_empty());
    // Rerun when HEAD moves (checkout, commit) or the index changes (a
    // commit of the sources); a changed source reruns through `src`. Only
    // existing paths: a missing one would rerun the script on every build.
    let mut watched = vec!["src".to_string()];
    if let Some(git_dir) = git(&["rev-parse", "--git-dir"]) {
        watched.push(format!("{git_dir}/HEAD"));
        watched.push(format!("{git_dir}/index"));
        if let (Some(common), Some(branch)) = (
            git(&["rev-parse", "--git-common-dir"]),
            git(&["symbolic-ref", "-q", "HEAD"]),
        ) {
            watched.push(format!("{common}/{branch}"));
            watched.push(format!("{common}/packed-refs"));
        }
    }
    for path in watched.iter().filter(|p| Path::new(p).exists()) {
        println!("cargo:rerun-if-changed={path}");
    }
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=SHELLFLUTTER_BUILD_COMMIT={commit}{suffix}");
}
