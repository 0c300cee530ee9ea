//! Every crate's files form layers: no file imports, directly or through others, a file that
//! imports it (its `crate::`, `super::` and `self::` paths, resolved to the file they name; a
//! file's `#[cfg(test)] mod tests` left out). A cycle is named in the failure, e.g.
//! `world::field → world::paths → world::field`. And the runner library knows nothing of the
//! command line.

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
            expand_group("", group, &mut |path| {
                names.insert(first_segment(path));
            });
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
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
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

/// A file's module path in its crate (`world::field`; `task::env` for `task/env/mod.rs`; `` for
/// `lib.rs` and `main.rs`).
fn module_path(src: &Path, file: &Path) -> String {
    let relative = file.strip_prefix(src).expect("a file under src/").with_extension("");
    let mut segments: Vec<String> = relative.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if matches!(segments.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        segments.pop();
    }
    segments.join("::")
}

/// The code of `source` without comments and without its `#[cfg(test)] mod tests` (tests may
/// reach anything).
fn code_of(source: &str) -> String {
    let code: String = source.lines().map(|line| line.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
    match code.find("#[cfg(test)]\nmod tests") {
        Some(at) => code[..at].to_string(),
        None => code,
    }
}

/// The paths `code` (of the file at module path `me`) names from `crate::`, `super::` and
/// `self::`, absolute, with each item of a `{…}` group as its own path.
fn paths_named(code: &str, me: &str) -> Vec<String> {
    let parent = me.rsplit_once("::").map_or("", |(p, _)| p);
    let mut paths = Vec::new();
    let bytes = code.as_bytes();
    for (at, _) in code.match_indices("::") {
        // The head word just before the first `::` of a path.
        let start = code[..at].rfind(|c: char| !(c.is_alphanumeric() || c == '_')).map_or(0, |i| i + 1);
        let head = &code[start..at];
        if start > 0 && (bytes[start - 1] == b':' || bytes[start - 1].is_ascii_alphanumeric()) {
            continue;
        }
        let mut base: Vec<&str> = match head {
            "crate" => Vec::new(),
            "super" => parent.split("::").filter(|s| !s.is_empty()).collect(),
            "self" => me.split("::").filter(|s| !s.is_empty()).collect(),
            _ => continue,
        };
        let mut rest = &code[at + 2..];
        while let Some(after) = rest.strip_prefix("super::") {
            base.pop();
            rest = after;
        }
        let prefix = base.join("::");
        let join = |tail: &str| {
            if prefix.is_empty() {
                tail.to_string()
            } else if tail.is_empty() {
                prefix.clone()
            } else {
                format!("{prefix}::{tail}")
            }
        };
        let path_chars = |c: char| c.is_alphanumeric() || c == '_' || c == ':';
        let tail: String = rest.chars().take_while(|c| path_chars(*c)).collect();
        let tail = tail.trim_end_matches(':');
        let after_tail = &rest[tail.len()..];
        if let Some(group) =
            after_tail.strip_prefix("::{").or_else(|| if tail.is_empty() { rest.strip_prefix('{') } else { None })
        {
            expand_group(tail, group, &mut |full| paths.push(join(full)));
        } else {
            paths.push(join(tail));
        }
    }
    paths
}

/// Each path of a `use` group `{a::X, b::{c, d}}` (`group` starts after its `{`) under `prefix`.
fn expand_group(prefix: &str, group: &str, out: &mut dyn FnMut(&str)) {
    let (mut depth, mut item_start, mut end) = (0usize, 0usize, group.len());
    let mut items = Vec::new();
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                end = i;
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&group[item_start..i]);
                item_start = i + 1;
            }
            _ => {}
        }
    }
    items.push(&group[item_start..end]);
    for item in items {
        let item = item.trim();
        let head: String = item.chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':').collect();
        let head = head.trim_end_matches(':');
        let full = if prefix.is_empty() {
            head.to_string()
        } else if head.is_empty() {
            prefix.to_string()
        } else {
            format!("{prefix}::{head}")
        };
        match item[head.len()..].trim_start_matches(':').strip_prefix('{') {
            Some(inner) => expand_group(&full, inner, out),
            None => out(&full),
        }
    }
}

/// Every file of a crate's `src/` (folders included) with the files it imports.
fn file_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("a readable folder") {
            let path = entry.expect("a directory entry").path();
            if path.is_dir() {
                files(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let mut all = Vec::new();
    files(src, &mut all);
    let modules: BTreeMap<String, std::path::PathBuf> = all.into_iter().map(|f| (module_path(src, &f), f)).collect();
    let resolve = |path: &str| -> Option<String> {
        let segments: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
        (1..=segments.len()).rev().map(|k| segments[..k].join("::")).find(|candidate| modules.contains_key(candidate))
    };
    modules
        .iter()
        .map(|(me, file)| {
            let code = code_of(&std::fs::read_to_string(file).expect("a source file"));
            let mut imports: BTreeSet<String> = paths_named(&code, me).iter().filter_map(|p| resolve(p)).collect();
            imports.remove(me);
            (me.clone(), imports)
        })
        .collect()
}

#[test]
fn a_file_s_imports_are_the_files_its_crate_super_and_self_paths_name() {
    let code = "use super::batch::ChunkBatch;\nuse crate::{error::LearnError, ppo::{a, b}};\n\
        use self::inner::X;\nlet y = super::super::world::paths::shortest_path(p);\n";
    let named = paths_named(code, "student::nets");
    assert_eq!(
        named,
        [
            "student::batch::ChunkBatch",
            "error::LearnError",
            "ppo::a",
            "ppo::b",
            "student::nets::inner::X",
            "world::paths::shortest_path"
        ]
    );
}

fn assert_files_layered(krate: &str, at_least: usize) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(krate).join("src");
    let graph = file_graph(&src);
    assert!(graph.len() >= at_least, "read {} files from {}", graph.len(), src.display());
    if let Some(cycle) = find_cycle(&graph) {
        panic!("the files of {krate} import each other in a cycle: {}", cycle.join(" → "));
    }
}

#[test]
fn no_file_of_any_crate_imports_a_file_that_imports_it() {
    for (krate, at_least) in
        [("xnav-core", 50), ("xnav-learn", 30), ("xnav-data", 5), ("xnav-run", 14), ("xnav-bench", 8)]
    {
        assert_files_layered(krate, at_least);
    }
}

#[test]
fn the_imports_of_a_source_file_are_the_first_segments_after_crate() {
    let source = "use crate::cli::{A, B};\nuse crate::{error::CliError, setup::{x, y}};\n// crate::commented\n\
        let z = crate::runner::run(crate::jobs::trains(j));\n";
    let names: Vec<String> = imports_of(source).into_iter().collect();
    assert_eq!(names, ["cli", "error", "jobs", "runner", "setup"]);
}

#[test]
fn a_cycle_is_found_and_named() {
    let graph: BTreeMap<String, BTreeSet<String>> =
        [("runner", vec!["slurm", "cli"]), ("slurm", vec!["jobs", "runner"]), ("jobs", vec![]), ("cli", vec![])]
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
    assert!(
        !manifest.lines().any(|l| l.trim_start().starts_with("clap")),
        "xnav-run depends on clap: argv belongs to xnav-bench"
    );
}
