//! The layering of `src/` (issue 15): `src/lib.rs` lists the top-level modules in dependency
//! order, and a module may refer (`crate::other`) only to modules listed before it. A total
//! order with no upward reference has no cycle.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

const SRC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src");

/// The numbered list `N. [`name`]` of `src/lib.rs`' crate docs, in order.
fn declared_order() -> Vec<String> {
    let lib = fs::read_to_string(Path::new(SRC).join("lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .filter_map(|l| {
            let l = l.trim_start();
            let (num, rest) = l.split_once(". [`")?;
            num.parse::<usize>().ok()?;
            Some(rest.split_once('`')?.0.to_string())
        })
        .collect()
}

fn declared_modules() -> BTreeSet<String> {
    let lib = fs::read_to_string(Path::new(SRC).join("lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';').to_string())
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The files of top-level module `name`: `src/name.rs` or everything under `src/name/`.
fn module_files(name: &str) -> Vec<PathBuf> {
    let dir = Path::new(SRC).join(name);
    let mut files = Vec::new();
    if dir.is_dir() {
        rust_files(&dir, &mut files);
    } else {
        files.push(Path::new(SRC).join(format!("{name}.rs")));
    }
    files
}

/// The top-level modules `text` names through `crate::name` paths, including the first
/// segment of every item of a `crate::{a::…, b}` group.
fn referenced_modules(text: &str) -> BTreeSet<String> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices("crate::") {
        let rest = &text[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 0usize;
            let mut item_start = true;
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && !c.is_whitespace() => {
                        out.insert(ident(&group[k..]));
                        item_start = false;
                    }
                    _ => {}
                }
            }
        } else {
            out.insert(ident(rest));
        }
    }
    out.retain(|m| !m.is_empty());
    out
}

#[test]
fn every_module_imports_only_from_the_layers_below_it() {
    let order = declared_order();
    let declared = declared_modules();
    let listed: BTreeSet<String> = order.iter().cloned().collect();
    assert_eq!(
        listed, declared,
        "src/lib.rs' layer list and its `pub mod`s must name the same modules"
    );
    assert_eq!(
        listed.len(),
        order.len(),
        "a module is listed twice: {order:?}"
    );
    let mut violations = Vec::new();
    for (level, module) in order.iter().enumerate() {
        for file in module_files(module) {
            let text = fs::read_to_string(&file).unwrap();
            for used in referenced_modules(&text) {
                if used == *module {
                    continue;
                }
                match order.iter().position(|m| *m == used) {
                    Some(l) if l < level => {}
                    Some(_) => violations.push(format!(
                        "{} (layer {module}) imports crate::{used}, a layer above it",
                        file.display()
                    )),
                    None => violations.push(format!(
                        "{} refers to crate::{used}, which is not a top-level module",
                        file.display()
                    )),
                }
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn the_reference_reader_sees_groups_and_paths() {
    // the test's own parser, on the forms an upward import could take
    let text = "use crate::mesh::Mesh;\nuse crate::{solver::X, stokes::{a, b},\n  scene};\n\
                let _ = crate::output::write();";
    let found: Vec<String> = referenced_modules(text).into_iter().collect();
    assert_eq!(found, ["mesh", "output", "scene", "solver", "stokes"]);
}
