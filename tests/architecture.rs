//! The binary's and the runner library's modules form layers: no module imports, directly or
//! through others, a module that imports it. A cycle is named in the failure, e.g.
//! `runner → slurm → runner`. And the library knows nothing of the command line.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The modules `source` names through `crate::…`, comments left out.
fn imports_of(source: &str) -> BTreeSet<String> {
    let code: String = source.lines().map(|line| line.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
    let mut names = BTreeSet::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("crate::") {
        rest = &rest[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a::X, b, c::{Y, Z}}`: the first segment of every top-level item.
            let (mut depth, mut item_start, mut end) = (0usize, 0usize, group.len());
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        end = i;
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        names.insert(first_segment(&group[item_start..i]));
                        item_start = i + 1;
                    }
                    _ => {}
                }
            }
            names.insert(first_segment(&group[item_start..end]));
        } else {
            names.insert(first_segment(rest));
        }
    }
    names.remove("");
    names
}

fn first_segment(path: &str) -> String {
    path.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect()
}

/// Every module of a crate's `src/` (one file each, `main.rs` and `lib.rs` left out: the root
/// declares the modules) with the modules it imports.
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph = BTreeMap::new();
    for entry in std::fs::read_dir(src).expect("src/ is readable") {
        let path = entry.expect("a directory entry").path();
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
        if path.extension().is_some_and(|e| e == "rs") && stem != "main" && stem != "lib" {
            let source = std::fs::read_to_string(&path).expect("a source file");
            let mut imports = imports_of(&source);
            imports.remove(&stem);
            graph.insert(stem, imports);
        }
    }
    graph
}

/// A cycle of `graph`, as the modules along it with the first repeated at the end.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(node: &str, graph: &BTreeMap<String, BTreeSet<String>>, path: &mut Vec<String>, done: &mut BTreeSet<String>) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|n| n == node) {
            let mut cycle = path[at..].to_vec();
            cycle.push(node.to_string());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten().filter(|n| graph.contains_key(*n)) {
            if let Some(cycle) = visit(next, graph, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|start| visit(start, graph, &mut Vec::new(), &mut done))
}

#[test]
fn the_imports_of_a_source_file_are_the_first_segments_after_crate() {
    let source = "use crate::cli::{A, B};\nuse crate::{error::CliError, setup::{x, y}};\n// crate::commented\nlet z = crate::runner::run(crate::jobs::trains(j));\n";
    let names: Vec<String> = imports_of(source).into_iter().collect();
    assert_eq!(names, ["cli", "error", "jobs", "runner", "setup"]);
}

#[test]
fn a_cycle_is_found_and_named() {
    let graph: BTreeMap<String, BTreeSet<String>> = [("runner", vec!["slurm", "cli"]), ("slurm", vec!["jobs", "runner"]), ("jobs", vec![]), ("cli", vec![])]
        .into_iter()
        .map(|(m, deps)| (m.to_string(), deps.into_iter().map(String::from).collect()))
        .collect();
    assert_eq!(find_cycle(&graph), Some(vec!["runner".to_string(), "slurm".into(), "runner".into()]));
    let mut acyclic = graph.clone();
    acyclic.get_mut("slurm").unwrap().remove("runner");
    assert_eq!(find_cycle(&acyclic), None);
}

fn assert_layered(src: &Path, at_least: usize) {
    let graph = module_graph(src);
    assert!(graph.len() >= at_least, "read {} modules from {}", graph.len(), src.display());
    if let Some(cycle) = find_cycle(&graph) {
        panic!("the modules of {} import each other in a cycle: {}", src.display(), cycle.join(" → "));
    }
}

#[test]
fn the_binary_s_modules_import_each_other_without_a_cycle() {
    assert_layered(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), 8);
}

#[test]
fn the_runner_library_s_modules_import_each_other_without_a_cycle() {
    assert_layered(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../xnav-run/src"), 14);
}

#[test]
fn the_runner_library_does_not_know_the_command_line() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../xnav-run");
    let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).expect("xnav-run/Cargo.toml");
    assert!(!manifest.lines().any(|l| l.trim_start().starts_with("clap")), "xnav-run depends on clap: argv belongs to xnav-bench");
}
