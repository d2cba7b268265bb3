//! Policy checks ("tidy"): the dependency rule of ARCHITECTURE.md, read from
//! `cargo metadata`, and the conventions every crate follows.

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

fn metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(repo_root())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// Library crates (under `crates/`) and the workspace members they may depend on
/// (normal dependencies; dev-dependencies may use any sibling for integration tests).
fn allowed_internal(krate: &str) -> BTreeSet<&'static str> {
    match krate {
        "tamp-core" => BTreeSet::new(),
        "svm-train" => ["tamp-core", "feasibility-svm"].into(),
        _ => ["tamp-core"].into(),
    }
}

#[test]
fn library_crates_depend_only_on_tamp_core() {
    let meta = metadata();
    let packages = meta["packages"].as_array().expect("packages");
    let members: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().expect("name").to_owned())
        .collect();
    let mut checked = 0;
    for p in packages {
        let name = p["name"].as_str().expect("name");
        let manifest = p["manifest_path"].as_str().expect("manifest_path");
        if !manifest.contains("/crates/") {
            continue;
        }
        checked += 1;
        let allowed = allowed_internal(name);
        for d in p["dependencies"].as_array().expect("dependencies") {
            let dep = d["name"].as_str().expect("dep name");
            let kind = d["kind"].as_str(); // null for normal, "dev", "build"
            if kind == Some("dev") || !members.contains(dep) {
                continue;
            }
            assert!(
                allowed.contains(dep),
                "{name} depends on sibling {dep}: library crates may depend on tamp-core only \
                 (svm-train may also depend on feasibility-svm); wire implementations in xtask"
            );
        }
    }
    assert!(
        checked >= 8,
        "expected the eight library crates, found {checked}"
    );
}

#[test]
fn every_crate_uses_workspace_lints_and_has_a_readme() {
    let root = repo_root().join("crates");
    for entry in std::fs::read_dir(&root).expect("crates/") {
        let dir = entry.expect("entry").path();
        let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).expect("Cargo.toml");
        assert!(
            manifest.contains("[lints]") && manifest.contains("workspace = true"),
            "{} must inherit the workspace lints",
            dir.display()
        );
        assert!(
            dir.join("README.md").exists(),
            "{} needs a README.md",
            dir.display()
        );
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_source_file_starts_with_a_module_doc() {
    let mut files = Vec::new();
    for sub in ["crates", "xtask/src"] {
        rust_files(&repo_root().join(sub), &mut files);
    }
    assert!(!files.is_empty());
    let missing: Vec<_> = files
        .iter()
        .filter(|f| f.components().all(|c| c.as_os_str() != "target"))
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            !(first.starts_with("//!") || first.starts_with("#![doc"))
        })
        .collect();
    assert!(
        missing.is_empty(),
        "files without a `//!` header: {missing:?}"
    );
}
