//! Records the commit the extension is built from, as `HOPPER_BUILD_COMMIT` (empty when
//! the source is not a git checkout of this project, e.g. an unpacked sdist inside
//! another repository), so that results name the code that made them even when the
//! package is installed as a wheel (docs/harness.md, Output files).

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = manifest
        .parent()
        .expect("python/ lies in the project root")
        .to_path_buf();
    let commit = (|| {
        let top = PathBuf::from(git(&root, &["rev-parse", "--show-toplevel"])?);
        // Only this project's own repository: its top is the project root.
        if top.canonicalize().ok()? != root.canonicalize().ok()? {
            return None;
        }
        let git_dir = PathBuf::from(git(&root, &["rev-parse", "--absolute-git-dir"])?);
        // Rebuild when HEAD moves: the HEAD file, the branch it names, packed refs.
        println!("cargo:rerun-if-changed={}", git_dir.join("HEAD").display());
        println!(
            "cargo:rerun-if-changed={}",
            git_dir.join("packed-refs").display()
        );
        if let Some(branch) = git(&root, &["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={}", git_dir.join(branch).display());
        }
        git(&root, &["rev-parse", "HEAD"]).filter(|c| c.len() == 40)
    })();
    println!("cargo:rerun-if-changed=build.rs");
    println!(
        "cargo:rustc-env=HOPPER_BUILD_COMMIT={}",
        commit.unwrap_or_default()
    );
}
