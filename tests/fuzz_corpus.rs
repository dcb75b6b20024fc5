//! The fuzzers' kept corpus (`fuzz/corpus/`, minimised with `cargo fuzz cmin`) replayed as
//! regression tests on stable Rust: every input that once found new coverage must still run
//! without a panic and keep the targets' invariants.

use std::path::Path;

fn replay(target: &str, f: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let ok = std::panic::catch_unwind(|| f(&data));
        assert!(ok.is_ok(), "{} panics", path.display());
        n += 1;
    }
    assert!(n >= 3, "{target}: only {n} corpus files");
}

#[test]
fn scenario_toml_corpus() {
    replay(
        "scenario_toml",
        drone_buildings::fuzz_targets::scenario_toml,
    );
}

#[test]
fn env_step_corpus() {
    replay("env_step", drone_buildings::fuzz_targets::env_step);
}

#[test]
fn env_snapshot_corpus() {
    replay("env_snapshot", drone_buildings::fuzz_targets::env_snapshot);
}

#[test]
fn geojson_corpus() {
    replay("geojson", drone_buildings::fuzz_targets::geojson);
}
