//! Helpers shared by the tests of the `ilc` binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `ilc ARGS`, run to the end.
pub fn ilc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ilc")).args(args).output().expect("the ilc binary runs")
}

/// `ilc campaign CONFIG --out OUT FLAGS`, run to the end.
pub fn run_campaign(config: &Path, out: &Path, flags: &[&str]) -> Output {
    let mut args = vec!["campaign", config.to_str().expect("utf-8"), "--out"];
    args.push(out.to_str().expect("utf-8"));
    args.extend_from_slice(flags);
    ilc(&args)
}

pub fn write(path: &Path, text: &str) {
    std::fs::write(path, text).expect("write test input");
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

/// A fixture with its `"../` paths made absolute.
pub fn fixture_text(name: &str) -> String {
    let text = std::fs::read_to_string(fixtures().join(name)).expect("fixture");
    text.replace("\"../", &format!("\"{}/", fixtures().display()))
}

/// The default campaign with `flights` flights and `floor` noise-floor flights, its paths
/// absolute.
pub fn default_campaign(flights: usize, floor: usize) -> String {
    fixture_campaign("default", flights, floor)
}

/// `fixtures/campaigns/<scenario>.toml` with `flights` flights and `floor` noise-floor
/// flights (for the scenarios of 10 flights and a floor of 20), its paths absolute.
pub fn fixture_campaign(scenario: &str, flights: usize, floor: usize) -> String {
    fixture_text(&format!("campaigns/{scenario}.toml"))
        .replace("flights = 10", &format!("flights = {flights}"))
        .replace("flights = 20", &format!("flights = {floor}"))
}
