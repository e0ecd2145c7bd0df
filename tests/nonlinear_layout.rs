//! The layout of `src/nonlinear/` as its openings draw it: four rooms
//! (`orbits`, `model`, `waves`, `time`), each `mod.rs` listing its files in a
//! `text` block from the bottom floor up. Every import points down: a file
//! imports only files listed above it in its own room, and only rooms below
//! its own (`orbits` < `model` < `waves`, `time`; `waves` and `time` apart).
//! Checked on the source text, so a new import that climbs or closes a circle
//! fails here with the file and the import named.

use std::collections::HashMap;
use std::path::Path;

const ROOMS: [(&str, usize); 4] = [("orbits", 0), ("model", 1), ("waves", 2), ("time", 2)];

/// The file names in the first column of the room's `text` block, in order.
fn floors(room: &str) -> Vec<String> {
    let text = std::fs::read_to_string(format!("src/nonlinear/{room}/mod.rs")).unwrap();
    let block: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("//! ```text"))
        .skip(1)
        .take_while(|l| !l.starts_with("//! ```"))
        .collect();
    let mut names = Vec::new();
    for line in block {
        let line = line.trim_start_matches("//!");
        if line.starts_with("   ") {
            continue; // a continuation line of the entry above
        }
        if let Some(name) = line.split_whitespace().next() {
            names.push(name.to_string());
        }
    }
    names
}

/// Code of a file without comments and test modules.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap();
    text.lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// Module names that follow `prefix` anywhere in the code (`prefix` then an identifier).
fn after(code: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let tail = &rest[i + prefix.len()..];
        let name: String = tail
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.push(name);
        }
        rest = tail;
    }
    out
}

#[test]
fn every_import_inside_nonlinear_points_down() {
    let level: HashMap<&str, usize> = ROOMS.iter().copied().collect();
    let mut faults = Vec::new();
    for (room, lvl) in ROOMS {
        let order = floors(room);
        let dir = format!("src/nonlinear/{room}");
        let mut files: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|f| f.ends_with(".rs") && f != "mod.rs")
            .map(|f| f.trim_end_matches(".rs").to_string())
            .collect();
        files.sort();
        for f in &files {
            assert!(
                order.contains(f),
                "src/nonlinear/{room}/{f}.rs is not listed in the text block of {room}/mod.rs ({order:?})"
            );
        }
        assert_eq!(
            order.len(),
            files.len(),
            "{room}/mod.rs lists {order:?}, the folder holds {files:?}"
        );
        for (pos, f) in order.iter().enumerate() {
            let c = code(Path::new(&format!("{dir}/{f}.rs")));
            for sibling in after(&c, "super::") {
                if let Some(p) = order.iter().position(|o| *o == sibling) {
                    if p >= pos {
                        faults.push(format!(
                            "{room}/{f}.rs imports super::{sibling}, listed above it"
                        ));
                    }
                }
            }
            for other in after(&c, "crate::nonlinear::") {
                match level.get(other.as_str()) {
                    Some(_) if other == room => faults.push(format!(
                        "{room}/{f}.rs names its own room as crate::nonlinear::{other}"
                    )),
                    Some(&l) if l >= lvl => faults.push(format!(
                        "{room}/{f}.rs imports crate::nonlinear::{other}, not below it"
                    )),
                    _ => {}
                }
            }
        }
    }
    assert!(
        faults.is_empty(),
        "imports that do not point down:\n{}",
        faults.join("\n")
    );
}

#[test]
fn the_rooms_are_what_the_opening_lists() {
    // The floors parsed from the openings are the files the layout test checks:
    // a sanity check of the parser on a known room.
    assert_eq!(
        floors("orbits"),
        [
            "fourier",
            "periodic",
            "rk4",
            "harmonic_balance",
            "whole_series",
            "branch_end",
            "continuation"
        ]
    );
}
