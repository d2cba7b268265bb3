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

/// The crates that wire the implementations together: the test bed may depend on every
/// sibling (and is the only one that may); the command line depends on it.
const WIRING: [&str; 2] = ["testbed", "xtask"];

/// Library crates (under `crates/`) and the workspace members they may depend on
/// (normal dependencies; dev-dependencies may use any sibling for integration tests,
/// except the planner crate and the wiring).
fn allowed_internal(krate: &str) -> Option<BTreeSet<&'static str>> {
    Some(match krate {
        "tamp-core" => BTreeSet::new(),
        "svm-train" => ["tamp-core", "feasibility-svm"].into(),
        // the wiring: the test bed and the OMPL comparison built on it
        "testbed" | "ompl-mbm" => return None,
        _ => ["tamp-core"].into(),
    })
}

/// A package's dependencies as (name, kind: `None` normal, `dev`, `build`).
type Deps = Vec<(String, Option<String>)>;

/// Every package of the tree: the workspace's, and those outside it (the OMPL
/// comparison's staticlib), each as (name, manifest path, dependencies).
fn all_packages() -> Vec<(String, PathBuf, Deps)> {
    let meta = metadata();
    let mut out: Vec<_> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .map(|d| {
                    (
                        d["name"].as_str().expect("dep name").to_owned(),
                        d["kind"].as_str().map(str::to_owned),
                    )
                })
                .collect();
            (
                p["name"].as_str().expect("name").to_owned(),
                PathBuf::from(p["manifest_path"].as_str().expect("manifest_path")),
                deps,
            )
        })
        .collect();
    // manifests outside the workspace, read as TOML tables by hand (no cargo metadata:
    // their lock files may need the network)
    let mut manifests = Vec::new();
    manifest_files(&repo_root().join("crates"), &mut manifests);
    for m in manifests {
        if out.iter().any(|(_, p, _)| *p == m) {
            continue;
        }
        let text = std::fs::read_to_string(&m).expect("manifest");
        let name = text
            .lines()
            .find_map(|l| l.strip_prefix("name = "))
            .map(|n| n.trim_matches('"').to_owned())
            .expect("package name");
        let mut deps = Vec::new();
        let mut kind: Option<Option<String>> = None;
        for l in text.lines() {
            let l = l.trim();
            if l.starts_with('[') {
                kind = match l {
                    "[dependencies]" => Some(None),
                    "[dev-dependencies]" => Some(Some("dev".into())),
                    "[build-dependencies]" => Some(Some("build".into())),
                    _ => None,
                };
            } else if let (Some(k), Some((dep, _))) = (&kind, l.split_once(" = ")) {
                deps.push((dep.trim().to_owned(), k.clone()));
            }
        }
        out.push((name, m, deps));
    }
    out
}

fn manifest_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() && p.file_name().is_some_and(|n| n != "target") {
            manifest_files(&p, out);
        } else if p.file_name().is_some_and(|n| n == "Cargo.toml") {
            out.push(p);
        }
    }
}

#[test]
fn library_crates_depend_on_the_vocabulary_and_only_the_test_bed_wires_them() {
    let packages = all_packages();
    let members: BTreeSet<&str> = packages.iter().map(|(n, _, _)| n.as_str()).collect();
    let mut checked = 0;
    for (name, manifest, deps) in &packages {
        if !manifest.to_string_lossy().contains("/crates/") {
            continue;
        }
        checked += 1;
        let allowed = allowed_internal(name);
        for (dep, kind) in deps {
            if !members.contains(dep.as_str()) {
                continue;
            }
            assert_ne!(
                dep, "xtask",
                "{name} links xtask: no crate may (it is the command line)"
            );
            if dep == "tamp-planner" {
                assert!(
                    ["tamp-planner", "testbed"].contains(&name.as_str()),
                    "{name} depends on the task planner: only the test bed may"
                );
            }
            if kind.as_deref() == Some("dev") {
                continue;
            }
            if let Some(allowed) = &allowed {
                assert!(
                    allowed.contains(dep.as_str())
                        || (name == "tamp-planner" && dep == "tamp-core"),
                    "{name} depends on sibling {dep}: library crates may depend on tamp-core only \
                     (svm-train may also depend on feasibility-svm); wire implementations in the \
                     testbed crate"
                );
            }
        }
    }
    assert!(
        checked >= 12,
        "expected the eleven library crates and the OMPL comparison, found {checked}"
    );
    for w in WIRING {
        assert!(members.contains(w), "the {w} crate is gone");
    }
}

#[test]
fn no_source_file_is_over_1000_lines() {
    let mut files = Vec::new();
    for sub in ["crates", "xtask", "tests"] {
        rust_files(&repo_root().join(sub), &mut files);
    }
    let long: Vec<String> = files
        .iter()
        .filter(|f| f.components().all(|c| c.as_os_str() != "target"))
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).ok()?.lines().count();
            (n > 1000).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "split these along their seams: {long:?}");
}

#[test]
fn xtask_is_the_command_line_only() {
    let mut files = Vec::new();
    rust_files(&repo_root().join("xtask"), &mut files);
    let lines: usize = files
        .iter()
        .map(|f| std::fs::read_to_string(f).map_or(0, |t| t.lines().count()))
        .sum();
    assert!(
        lines < 3000,
        "xtask has {lines} lines: logic belongs in the library crates"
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
        if p.is_dir() && p.file_name().is_some_and(|n| n != "target") {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_source_file_starts_with_a_module_doc() {
    let mut files = Vec::new();
    for sub in ["crates", "xtask/src", "tests"] {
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
