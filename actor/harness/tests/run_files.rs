//! Every run file committed under `results/` (every JSON file there: the runs behind the
//! tables, the ablation, the smoke demonstration and the archives) loads through the typed
//! [`proto::RunRecord`] (the probes under `results/probes/` outside a `runs` folder,
//! `actor local` summaries, through [`proto::LocalSummary`]), and nothing in it is lost on
//! the way: every key and value of the file is in the record written back.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};

use serde_json::Value;

fn run_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            run_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "json") {
            out.push(p);
        }
    }
}

/// Whether every key of `sub` (recursively) is in `sup` with an equal value (numbers equal
/// at least as the `f32` they were written from).
fn contained(sub: &Value, sup: &Value, at: &str) -> Result<(), String> {
    match (sub, sup) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                let w = b.get(k).ok_or_else(|| format!("{at}.{k} dropped"))?;
                contained(v, w, &format!("{at}.{k}"))?;
            }
            Ok(())
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .try_for_each(|(i, (v, w))| contained(v, w, &format!("{at}[{i}]"))),
        _ if sub == sup => Ok(()),
        // An `f32` field the old writer widened to f64 digits and the typed one prints short.
        (Value::Number(a), Value::Number(b))
            if a.as_f64().map(|x| x as f32) == b.as_f64().map(|x| x as f32) =>
        {
            Ok(())
        }
        _ => Err(format!("{at}: {sub} became {sup}")),
    }
}

#[test]
fn every_committed_run_file_loads_typed_and_loses_nothing() {
    let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results");
    let mut files = Vec::new();
    run_files(&results, &mut files);
    files.sort();
    // smoke 12, archive 45 + 30 + 75 + 6 (as of this test's writing; more will come).
    assert!(files.len() >= 168, "found only {} run files", files.len());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let original: Value = serde_json::from_str(&text).unwrap();
        // `reproduce` writes its run records into a `runs` folder wherever its `--out` is
        // (a probe's `--config-dir` runs included); any other file under `probes/` is an
        // `actor local --json` summary.
        let in_runs = f
            .parent()
            .and_then(Path::file_name)
            .is_some_and(|d| d == "runs");
        if !in_runs && f.components().any(|c| c.as_os_str() == "probes") {
            // A probe is one `actor local --json` summary (named after what it probes).
            let s: proto::LocalSummary = match serde_json::from_str(&text) {
                Ok(s) => s,
                Err(e) => panic!("{}: {e}", f.display()),
            };
            let again: Value = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
            if let Err(e) = contained(&original, &again, "") {
                panic!("{}: {e}", f.display());
            }
            continue;
        }
        let r: proto::RunRecord = match serde_json::from_str(&text) {
            Ok(r) => r,
            Err(e) => panic!("{}: {e}", f.display()),
        };
        let name = f.file_stem().unwrap().to_str().unwrap();
        assert_eq!(
            name,
            format!("{}-{}-{}", r.task, r.method, r.seed),
            "{}",
            f.display()
        );
        assert_eq!((r.detail.task, r.detail.method), (r.task, r.method));
        let again: Value = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        if let Err(e) = contained(&original, &again, "") {
            panic!("{}: {e}", f.display());
        }
    }
}
