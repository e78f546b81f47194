//! Checkpoints of a running campaign, so that `ilc campaign CONFIG --resume` continues an
//! interrupted one (killed at any point) to the outputs an uninterrupted run gives.
//!
//! `<out>/checkpoint/run.json` names the run (a fingerprint of the campaign file, the
//! procedure, the aircraft, the reference, the ilc build and the options that change the
//! outputs). For campaign `i` of a Monte Carlo run, `records_<i>.jsonl` gets one line per
//! flight record, appended and synced after each flight, and then `campaign_<i>.json` is
//! replaced atomically by the state after that flight ([`CampaignState`] without the
//! records, and their count). A kill leaves the previous state or the new one, never a
//! part; record lines beyond the state's count are cut off when the campaign resumes.
//! Appending keeps a checkpoint's cost independent of the flights flown. Every number is
//! stored as the bits of its `f64` (`u64`), so that a resumed campaign continues bit for
//! bit, NaN included, and every state and record carries a checksum of its content.

use super::run::{
    CampaignState, EffectivenessState, EventRecord, FlightSummary, SpeedErrors, ThrustLimits,
    TransferState,
};
use crate::output;
use anyhow::{Context, Result, bail};
use ilc_dynamics::vertical::NX;
use ilc_estimation::FilterState;
use ilc_planner::Reference;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// The checkpoint directory's name inside the output directory.
pub const DIR: &str = "checkpoint";
/// The format tag of both files.
const FORMAT: &str = "ilc-campaign-checkpoint-9";

/// The checkpoint directory of the output directory `out`.
pub fn dir(out: &Path) -> PathBuf {
    out.join(DIR)
}

fn run_path(out: &Path) -> PathBuf {
    dir(out).join("run.json")
}

/// The checkpoint file of campaign `i`.
pub fn state_path(out: &Path, i: usize) -> PathBuf {
    dir(out).join(format!("campaign_{i}.json"))
}

/// The flight records of campaign `i`, one line each.
fn records_path(out: &Path, i: usize) -> PathBuf {
    dir(out).join(format!("records_{i}.jsonl"))
}

/// The result of campaign `i` once it has finished, where a run keeps one until all its
/// campaigns have (a sweep's shard: [`save_result`]).
pub fn result_path(out: &Path, i: usize) -> PathBuf {
    dir(out).join(format!("result_{i}.json"))
}

/// Whether `out` holds the checkpoints of a run that has not finished.
pub fn started(out: &Path) -> bool {
    run_path(out).exists()
}

/// The number of flights in campaign `i`'s checkpoint, if it has a readable one.
pub fn flights(out: &Path, i: usize) -> Option<usize> {
    let text = std::fs::read_to_string(state_path(out, i)).ok()?;
    let json: Value = serde_json::from_str(&text).ok()?;
    usize::try_from(json["body"]["flights"].as_u64()?).ok()
}

/// A fingerprint of the running ilc executable, read in pieces: a rebuilt ilc may compute
/// other numbers, so its checkpoints are not resumed by another build.
pub fn this_build() -> Result<[u8; 8]> {
    use std::io::Read;
    let exe = std::env::current_exe().context("locating the ilc executable")?;
    let mut file = std::fs::File::open(&exe)
        .with_context(|| format!("{}: cannot read the ilc executable", exe.display()))?;
    let (mut hash, mut buffer) = (FNV_OFFSET, vec![0u8; 1 << 16]);
    loop {
        let read = file.read(&mut buffer).with_context(|| format!("reading {}", exe.display()))?;
        if read == 0 {
            return Ok(hash.to_le_bytes());
        }
        hash = fnv1a(hash, &buffer[..read]);
    }
}

/// The FNV-1a offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a over bytes: a fingerprint that a changed campaign file or reference changes.
pub fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// The fingerprint of a run: `parts` (the campaign file's bytes, the procedure's waypoints
/// and the aircraft as printed, the build), the reference's numbers, the number of campaigns
/// and whether timings are reported.
pub fn fingerprint(parts: &[&[u8]], reference: &Reference, seeds: usize, timings: bool) -> String {
    let mut h = FNV_OFFSET;
    for part in parts {
        h = fnv1a(h, &(part.len() as u64).to_le_bytes());
        h = fnv1a(h, part);
    }
    h = fnv1a(h, &reference.dt_s.to_bits().to_le_bytes());
    for v in reference.states.iter().flatten().chain(reference.inputs.iter().flatten()) {
        h = fnv1a(h, &v.to_bits().to_le_bytes());
    }
    h = fnv1a(h, &(seeds as u64).to_le_bytes());
    h = fnv1a(h, &[u8::from(timings)]);
    format!("{h:016x}")
}

/// Starts the checkpoints of a new run (the directory must not hold one).
pub fn start(out: &Path, fingerprint: &str) -> Result<()> {
    let dir = dir(out);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let text = serde_json::to_string_pretty(&json!({"format": FORMAT, "run": fingerprint}))?;
    output::write_new_file(&run_path(out), text.as_bytes(), false)
}

/// Checks that the checkpoints in `out` belong to this run.
pub fn check(out: &Path, fingerprint: &str) -> Result<()> {
    let path = run_path(out);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!("{}: no checkpoint to resume (the campaign has not started there)", path.display())
    })?;
    let json: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    if json["format"] != FORMAT {
        bail!("{}: not a checkpoint of this version of ilc ({FORMAT})", path.display());
    }
    if json["run"] != fingerprint {
        bail!(
            "{}: the checkpoint belongs to another run: the campaign file, its procedure, \
             aircraft or reference, the ilc build, --seeds or --no-timings changed since; \
             start over with --force",
            path.display()
        );
    }
    Ok(())
}

/// Removes the checkpoints of an earlier run that is being replaced (`--force`): the files
/// of this module's names and their temporaries, nothing else.
pub fn clear(out: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir(out)) else { return Ok(()) };
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", dir(out).display()))?;
        let file = entry.file_name();
        let file = file.to_string_lossy();
        // A file of ours, or the temporary of one a killed run was writing.
        let name = file
            .strip_prefix('.')
            .and_then(|rest| rest.rsplit_once(".tmp-"))
            .filter(|(_, pid)| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
            .map_or(&*file, |(name, _)| name);
        let numbered = |prefix: &str, suffix: &str| {
            name.strip_prefix(prefix)
                .and_then(|rest| rest.strip_suffix(suffix))
                .is_some_and(|i| !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()))
        };
        let ours = name == "run.json"
            || numbered("campaign_", ".json")
            || numbered("records_", ".jsonl")
            || numbered("result_", ".json");
        if ours {
            output::remove_if_present(&entry.path())?;
        }
    }
    Ok(())
}

/// Removes what a killed run left of a checkpoint it was writing, for the campaigns of
/// indices `campaigns`.
pub fn remove_temporaries(out: &Path, campaigns: impl IntoIterator<Item = usize>) -> Result<()> {
    let mut names: Vec<String> = campaigns
        .into_iter()
        .flat_map(|i| {
            [format!("campaign_{i}.json"), format!("records_{i}.jsonl"), format!("result_{i}.json")]
        })
        .collect();
    names.push("run.json".into());
    output::remove_stale_temporaries(&dir(out), &names)
}

/// Removes the checkpoints of a finished run, of the campaigns of indices `campaigns` (files
/// this module wrote, and the directory if that leaves it empty).
pub fn finish(out: &Path, campaigns: impl IntoIterator<Item = usize>) -> Result<()> {
    // run.json first: without it nothing is left to resume, whatever a kill spares.
    output::remove_if_present(&run_path(out))?;
    for i in campaigns {
        output::remove_if_present(&state_path(out, i))?;
        output::remove_if_present(&records_path(out, i))?;
        output::remove_if_present(&result_path(out, i))?;
    }
    // Only an empty directory is removed: anything else in it is not ours.
    let _ = std::fs::remove_dir(dir(out));
    Ok(())
}

/// Numbers as the bits of their `f64`, so that they read back bit for bit.
pub fn bits(values: &[f64]) -> Value {
    Value::Array(values.iter().map(|v| json!(v.to_bits())).collect())
}

/// A flight's record, every number as its bits.
pub fn record_json(r: &FlightSummary) -> Value {
    json!({
        "j": r.j,
        "weighted_error": r.weighted_error.to_bits(),
        "rms": bits(&r.rms),
        "max_abs": bits(&r.max_abs),
        "final_alt_error_m": r.final_alt_error_m.to_bits(),
        "fuel_kg": r.fuel_kg.to_bits(),
        "input_variation": bits(&r.input_variation),
        "waypoint_time_errors_s": r.waypoint_time_errors_s.iter()
            .map(|(name, e)| json!([name, e.to_bits()])).collect::<Vec<_>>(),
        "update_status": r.update_status,
        "update_iterations": r.update_iterations,
        "update_ms": r.update_ms.to_bits(),
        "envelope_events": r.envelope_events.iter().map(|e| json!({
            "limit": e.limit,
            "kind": e.kind,
            "first_sample": e.first_sample,
            "last_sample": e.last_sample,
            "worst_sample": e.worst_sample,
            "worst_excess": e.worst_excess.to_bits(),
        })).collect::<Vec<_>>(),
        "stopped": r.stopped,
        "failed": r.failed,
        "has_handed_reference": r.has_handed_reference,
        "thrust_effectiveness": r.thrust_effectiveness.map(f64::to_bits),
    })
}

/// The checksum of a checkpoint's body: FNV-1a of its compact JSON (serde_json's maps are
/// ordered by key, so the same value always prints the same).
fn checksum(body: &Value) -> Result<String> {
    Ok(format!("{:016x}", fnv1a(FNV_OFFSET, serde_json::to_string(body)?.as_bytes())))
}

/// A JSON value with the checksum of its compact form, as one line.
fn sealed(body: Value) -> Result<String> {
    seal(FORMAT, body)
}

/// `body` with its format tag and the checksum of its compact form, as one line: a file that
/// [`unseal_as`] reads back only unchanged.
pub fn seal(format: &str, body: Value) -> Result<String> {
    Ok(serde_json::to_string(
        &json!({"format": format, "checksum": checksum(&body)?, "body": body}),
    )?)
}

/// Keeps the result of campaign `i`, which has finished, until the run is done
/// ([`load_result`], [`finish`]).
pub fn save_result(out: &Path, i: usize, body: Value) -> Result<()> {
    output::write_new_file(&result_path(out, i), sealed(body)?.as_bytes(), true)
}

/// The result of campaign `i` if it finished before the run was interrupted.
pub fn load_result(out: &Path, i: usize) -> Result<Option<Value>> {
    let path = result_path(out, i);
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            let file = path.display().to_string();
            Ok(Some(unseal(&Reader { file: &file }, &text, "(document)")?))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("reading {}", path.display())),
    }
}

/// Checkpoints campaign `i` after its latest flight: appends that flight's record to the
/// records file (which holds the earlier ones) and then replaces the state.
pub fn save(out: &Path, i: usize, seed: u64, state: &CampaignState) -> Result<()> {
    use std::io::Write;
    let Some(latest) = state.records.last() else { bail!("no flight to checkpoint") };
    let path = records_path(out, i);
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .with_context(|| format!("opening {}", path.display()))?;
    let line = sealed(record_json(latest))? + "\n";
    file.write_all(line.as_bytes())
        .and_then(|()| file.sync_data())
        .with_context(|| format!("writing {}", path.display()))?;
    let body = json!({
        "seed": seed,
        "flights": state.records.len(),
        "decision": bits(&state.decision),
        "last_good_decision": bits(&state.last_good_decision),
        "kalman": filter_json(&state.kalman),
        "temperature": state.temperature.as_ref().map(filter_json),
        "speed_errors": {
            "flights": state.speed_errors.flights,
            "sums": bits(&state.speed_errors.sums.concat()),
        },
        "thrust_limits": bits(&state.thrust_limits.ratios),
        "effectiveness": state.effectiveness.as_ref().map(|e| json!({
            "kappa": e.kappa.to_bits(),
            "numerator": e.numerator.to_bits(),
            "denominator": e.denominator.to_bits(),
            "previous_deviation": bits(&e.previous_deviation),
            "previous_gate": bits(&e.previous_gate),
            "previous_input": bits(&e.previous_input),
        })),
        "linearized": state.linearized.as_ref().map(|states| bits(&states.concat())),
        "transfer": state.transfer.as_ref().map(|t| json!({
            "flights": t.flights,
            "atmosphere": bits(&t.atmosphere.concat()),
            "atmosphere_variance": bits(&t.atmosphere_variance.concat()),
            "factors": bits(&t.factors),
            "factors_covariance": bits(&t.factors_covariance),
            "type_flights": t.type_flights,
        })),
    });
    output::write_new_file(&state_path(out, i), sealed(body)?.as_bytes(), true)
}

/// A filter's learned state, its numbers as bit patterns.
fn filter_json(filter: &FilterState) -> Value {
    json!({
        "flights": filter.flights,
        "estimate": bits(&filter.estimate),
        "covariance": bits(&filter.covariance),
    })
}

/// Reads a checkpoint's JSON values back, naming the file and the key that is wrong.
pub struct Reader<'a> {
    /// The file, for errors.
    pub file: &'a str,
}

impl Reader<'_> {
    /// The error of a value that is not what the file should hold at `key`.
    pub fn bad(&self, key: &str) -> anyhow::Error {
        anyhow::anyhow!("{}: {key}: not what a checkpoint holds (a damaged file?)", self.file)
    }

    /// A non-negative integer.
    pub fn u64(&self, v: &Value, key: &str) -> Result<u64> {
        v.as_u64().ok_or_else(|| self.bad(key))
    }

    /// A number stored as its bits.
    pub fn f64(&self, v: &Value, key: &str) -> Result<f64> {
        Ok(f64::from_bits(self.u64(v, key)?))
    }

    /// Numbers stored as their bits.
    pub fn floats(&self, v: &Value, key: &str) -> Result<Vec<f64>> {
        v.as_array().ok_or_else(|| self.bad(key))?.iter().map(|x| self.f64(x, key)).collect()
    }

    /// A filter's learned state (`key.flights`, `key.estimate`, `key.covariance`).
    fn filter(&self, v: &Value, key: &str) -> Result<FilterState> {
        let flights = format!("{key}.flights");
        Ok(FilterState {
            flights: usize::try_from(self.u64(&v["flights"], &flights)?)
                .map_err(|_| self.bad(&flights))?,
            estimate: self.floats(&v["estimate"], &format!("{key}.estimate"))?,
            covariance: self.floats(&v["covariance"], &format!("{key}.covariance"))?,
        })
    }

    /// The transfer learner's estimate (`transfer`), of this build's shape.
    fn transfer(&self, v: &Value) -> Result<TransferState> {
        let triples = |key: &str| -> Result<Vec<[f64; 3]>> {
            let values = self.floats(&v[key], &format!("transfer.{key}"))?;
            if values.len() % 3 != 0 {
                return Err(self.bad(&format!("transfer.{key}")));
            }
            Ok(values.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
        };
        let state = TransferState {
            flights: usize::try_from(self.u64(&v["flights"], "transfer.flights")?)
                .map_err(|_| self.bad("transfer.flights"))?,
            atmosphere: triples("atmosphere")?,
            atmosphere_variance: triples("atmosphere_variance")?,
            factors: self.floats(&v["factors"], "transfer.factors")?,
            factors_covariance: self
                .floats(&v["factors_covariance"], "transfer.factors_covariance")?,
            type_flights: v["type_flights"]
                .as_array()
                .ok_or_else(|| self.bad("transfer.type_flights"))?
                .iter()
                .map(|n| {
                    usize::try_from(self.u64(n, "transfer.type_flights")?)
                        .map_err(|_| self.bad("transfer.type_flights"))
                })
                .collect::<Result<Vec<usize>>>()?,
        };
        if !state.fits(state.type_flights.len()) {
            return Err(self.bad("transfer"));
        }
        Ok(state)
    }

    /// The flights' prediction errors of the speeds (`speed_errors`).
    fn speed_errors(&self, v: &Value) -> Result<SpeedErrors> {
        let flights = usize::try_from(self.u64(&v["flights"], "speed_errors.flights")?)
            .map_err(|_| self.bad("speed_errors.flights"))?;
        let sums = self.floats(&v["sums"], "speed_errors.sums")?;
        if sums.len() % 2 != 0 {
            return Err(self.bad("speed_errors.sums"));
        }
        let sums = sums.chunks_exact(2).map(|pair| [pair[0], pair[1]]).collect();
        Ok(SpeedErrors { flights, sums })
    }

    /// The linearisation states (`linearized`), flattened.
    fn states(&self, v: &Value, key: &str) -> Result<Vec<[f64; NX]>> {
        let flat = self.floats(v, key)?;
        if flat.len() % NX != 0 {
            return Err(self.bad(key));
        }
        Ok(flat.chunks_exact(NX).map(|x| std::array::from_fn(|i| x[i])).collect())
    }

    /// `K` numbers (one per state, or per input), as their bits.
    fn array<const K: usize>(&self, v: &Value, key: &str) -> Result<[f64; K]> {
        let values = self.floats(v, key)?;
        values.try_into().map_err(|_| self.bad(key))
    }

    /// A string.
    pub fn string(&self, v: &Value, key: &str) -> Result<String> {
        v.as_str().map(str::to_owned).ok_or_else(|| self.bad(key))
    }

    /// An index or count.
    pub fn index(&self, v: &Value, key: &str) -> Result<usize> {
        usize::try_from(self.u64(v, key)?).map_err(|_| self.bad(key))
    }

    fn events(&self, v: &Value) -> Result<Vec<EventRecord>> {
        let key = "envelope_events";
        v.as_array()
            .ok_or_else(|| self.bad(key))?
            .iter()
            .map(|e| {
                Ok(EventRecord {
                    limit: self.string(&e["limit"], key)?,
                    kind: self.string(&e["kind"], key)?,
                    first_sample: self.index(&e["first_sample"], key)?,
                    last_sample: self.index(&e["last_sample"], key)?,
                    worst_sample: self.index(&e["worst_sample"], key)?,
                    worst_excess: self.f64(&e["worst_excess"], key)?,
                })
            })
            .collect()
    }

    /// A flight's record ([`record_json`]).
    pub fn record(&self, v: &Value) -> Result<FlightSummary> {
        let waypoint_time_errors_s = v["waypoint_time_errors_s"]
            .as_array()
            .ok_or_else(|| self.bad("waypoint_time_errors_s"))?
            .iter()
            .map(|pair| {
                Ok((
                    self.string(&pair[0], "waypoint_time_errors_s")?,
                    self.f64(&pair[1], "waypoint_time_errors_s")?,
                ))
            })
            .collect::<Result<_>>()?;
        Ok(FlightSummary {
            j: usize::try_from(self.u64(&v["j"], "j")?).map_err(|_| self.bad("j"))?,
            weighted_error: self.f64(&v["weighted_error"], "weighted_error")?,
            rms: self.array(&v["rms"], "rms")?,
            max_abs: self.array(&v["max_abs"], "max_abs")?,
            final_alt_error_m: self.f64(&v["final_alt_error_m"], "final_alt_error_m")?,
            fuel_kg: self.f64(&v["fuel_kg"], "fuel_kg")?,
            input_variation: self.array(&v["input_variation"], "input_variation")?,
            waypoint_time_errors_s,
            update_status: self.string(&v["update_status"], "update_status")?,
            update_iterations: u32::try_from(
                self.u64(&v["update_iterations"], "update_iterations")?,
            )
            .map_err(|_| self.bad("update_iterations"))?,
            update_ms: self.f64(&v["update_ms"], "update_ms")?,
            envelope_events: self.events(&v["envelope_events"])?,
            stopped: match &v["stopped"] {
                Value::Null => None,
                other => Some(self.string(other, "stopped")?),
            },
            failed: v["failed"].as_bool().ok_or_else(|| self.bad("failed"))?,
            has_handed_reference: v["has_handed_reference"]
                .as_bool()
                .ok_or_else(|| self.bad("has_handed_reference"))?,
            thrust_effectiveness: match &v["thrust_effectiveness"] {
                Value::Null => None,
                other => Some(self.f64(other, "thrust_effectiveness")?),
            },
        })
    }
}

/// The body of a sealed JSON text, if its format and checksum are right.
fn unseal(r: &Reader<'_>, text: &str, what: &str) -> Result<Value> {
    unseal_as(r, FORMAT, text, what)
}

/// The body of a text [`seal`]ed with `format`, if its format and checksum are right; an
/// error names `what` of the reader's file.
pub fn unseal_as(r: &Reader<'_>, format: &str, text: &str, what: &str) -> Result<Value> {
    let sealed: Value = serde_json::from_str(text).map_err(|_| r.bad(what))?;
    if sealed["format"] != format {
        return Err(r.bad(&format!("{what}: format")));
    }
    let body = sealed["body"].clone();
    if sealed["checksum"] != checksum(&body)? {
        bail!(
            "{}: {what}: the checksum does not match the content: the file was changed or \
             damaged",
            r.file
        );
    }
    Ok(body)
}

/// Campaign `i`'s state, if it has flown a flight; an error if its files are damaged or
/// belong to another seed. Record lines beyond the state's count (a kill between the two
/// writes of [`save`]) are cut from the records file, so that the campaign appends after
/// the last flight the state knows.
pub fn load(out: &Path, i: usize, seed: u64) -> Result<Option<CampaignState>> {
    let path = state_path(out, i);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // Killed before its first state: a record it appended is not part of it.
            output::remove_if_present(&records_path(out, i))?;
            return Ok(None);
        }
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let file = path.display().to_string();
    let r = Reader { file: &file };
    let json = unseal(&r, &text, "(document)")?;
    if r.u64(&json["seed"], "seed")? != seed {
        bail!("{file}: the checkpoint is of seed {}, campaign {i} has seed {seed}", json["seed"]);
    }
    let flights =
        usize::try_from(r.u64(&json["flights"], "flights")?).map_err(|_| r.bad("flights"))?;

    let records_file = records_path(out, i);
    let records_name = records_file.display().to_string();
    let rr = Reader { file: &records_name };
    let text = std::fs::read_to_string(&records_file)
        .with_context(|| format!("reading {records_name}"))?;
    let lines: Vec<&str> = text.split_inclusive('\n').take(flights).collect();
    if lines.len() < flights || lines.iter().any(|l| !l.ends_with('\n')) {
        bail!("{records_name}: holds fewer than the {flights} records of {file}");
    }
    let records = lines
        .iter()
        .enumerate()
        .map(|(k, line)| rr.record(&unseal(&rr, line, &format!("line {}", k + 1))?))
        .collect::<Result<Vec<_>>>()?;
    if records.iter().enumerate().any(|(k, rec)| rec.j != k + 1) {
        return Err(rr.bad("j"));
    }
    if text.len() != lines.iter().map(|l| l.len()).sum::<usize>() {
        output::write_new_file(&records_file, lines.concat().as_bytes(), true)?;
    }
    let speed_errors = r.speed_errors(&json["speed_errors"])?;
    Ok(Some(CampaignState {
        records,
        decision: r.floats(&json["decision"], "decision")?,
        last_good_decision: r.floats(&json["last_good_decision"], "last_good_decision")?,
        kalman: r.filter(&json["kalman"], "kalman")?,
        temperature: match &json["temperature"] {
            Value::Null => None,
            t => Some(r.filter(t, "temperature")?),
        },
        thrust_limits: match &json["thrust_limits"] {
            // A state without them (none written since they were added; `--resume` refuses
            // another build's checkpoint anyway): nothing known, at each of the samples its
            // speed errors have.
            Value::Null => ThrustLimits::new(speed_errors.sums.len()),
            v => ThrustLimits { ratios: r.floats(v, "thrust_limits")? },
        },
        speed_errors,
        effectiveness: match &json["effectiveness"] {
            Value::Null => None,
            e => Some(EffectivenessState {
                kappa: r.f64(&e["kappa"], "effectiveness.kappa")?,
                numerator: r.f64(&e["numerator"], "effectiveness.numerator")?,
                denominator: r.f64(&e["denominator"], "effectiveness.denominator")?,
                previous_deviation: r
                    .floats(&e["previous_deviation"], "effectiveness.previous_deviation")?,
                previous_gate: r.floats(&e["previous_gate"], "effectiveness.previous_gate")?,
                previous_input: r.floats(&e["previous_input"], "effectiveness.previous_input")?,
            }),
        },
        linearized: match &json["linearized"] {
            Value::Null => None,
            states => Some(r.states(states, "linearized")?),
        },
        transfer: match &json["transfer"] {
            Value::Null => None,
            t => Some(r.transfer(t)?),
        },
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{mutate, mutation};
    use proptest::prelude::*;

    /// A scratch output directory with an empty checkpoint directory.
    fn scratch(name: &str) -> PathBuf {
        let dir = crate::testing::scratch(&format!("checkpoint-{name}"));
        std::fs::create_dir_all(dir.join(DIR)).expect("checkpoint directory");
        dir
    }

    fn record(j: usize) -> FlightSummary {
        FlightSummary {
            j,
            weighted_error: if j == 2 { f64::NAN } else { 100.0 / j as f64 + 0.1 },
            rms: [0.1, 0.2, 0.3, 0.4, 0.5],
            max_abs: [1.5, -0.0, 2.5, f64::INFINITY, 1e-300],
            final_alt_error_m: -1317.78153542,
            fuel_kg: 1077.1,
            input_variation: [101e3 + j as f64, 0.57],
            waypoint_time_errors_s: vec![("MD051".into(), -3.25), ("RBO, \"x\"".into(), 0.5)],
            update_status: "solved".into(),
            update_iterations: 17,
            update_ms: 25.125,
            envelope_events: vec![EventRecord {
                limit: "thrust_max".into(),
                kind: "saturated".into(),
                first_sample: 3,
                last_sample: 9,
                worst_sample: 5,
                worst_excess: 1234.5678901234567,
            }],
            stopped: (j == 2).then(|| "flight stopped at sample 3".into()),
            failed: j == 2,
            has_handed_reference: j != 2,
            thrust_effectiveness: (j == 3).then_some(0.953_109_815_863_843),
        }
    }

    fn state() -> CampaignState {
        CampaignState {
            records: (1..=3).map(record).collect(),
            decision: vec![0.1, -2.5e4, f64::MIN_POSITIVE, 3.0],
            last_good_decision: vec![0.0, 1.0, -1.0, 0.3],
            kalman: FilterState {
                flights: 3,
                estimate: vec![1.0 / 3.0, 2.0 / 3.0],
                covariance: vec![0.1, 0.2, 0.2, 0.7],
            },
            temperature: Some(FilterState {
                flights: 2,
                estimate: vec![-14.25, -1.0 / 3.0, 0.0],
                covariance: vec![0.5, 0.25, 1.0 / 7.0],
            }),
            speed_errors: SpeedErrors { flights: 2, sums: vec![[0.0, 1e-5 / 3.0], [2.5, 0.0]] },
            thrust_limits: ThrustLimits { ratios: vec![f64::NAN, 0.9 / 1.1] },
            effectiveness: Some(EffectivenessState {
                kappa: 0.9535,
                numerator: -1.25e3,
                denominator: 2.5e4 / 3.0,
                previous_deviation: vec![1.0, -f64::MIN_POSITIVE],
                previous_gate: vec![0.5, -0.0],
                previous_input: vec![3.0e3, 1e-3],
            }),
            linearized: Some(vec![
                [170.0, 0.1, 1.0 / 3.0, 4e3, 6.6e4],
                [-0.0, 1e-310, 2.0, 3.0, 4.0],
            ]),
            transfer: Some({
                let mut t = TransferState::new(&Default::default(), 2);
                t.flights = 3;
                t.atmosphere[3] = [-12.5, 1.0 / 3.0, -8.25];
                t.atmosphere_variance[3] = [9.0, 1e-300, 0.25];
                t.type_flights = vec![2, 1];
                t.factors[1] = -0.02;
                t.factors_covariance[9] = 1.0 / 7.0;
                t
            }),
        }
    }

    /// Checkpoints `state` flight by flight, as a campaign does.
    fn save_all(out: &Path, i: usize, seed: u64, state: &CampaignState) {
        for j in 1..=state.records.len() {
            let partial = CampaignState { records: state.records[..j].to_vec(), ..state.clone() };
            save(out, i, seed, &partial).expect("written");
        }
    }

    #[test]
    fn a_state_without_thrust_limits_loads_knowing_none() {
        // A state with no `thrust_limits` loads with no ratio known, one per sample.
        let out = scratch("before-thrust-limits");
        save_all(&out, 1, 2027, &state());
        let path = state_path(&out, 1);
        let file = path.display().to_string();
        let text = std::fs::read_to_string(&path).expect("written");
        let mut body = unseal(&Reader { file: &file }, &text, "(document)").expect("sealed");
        assert!(body.as_object_mut().expect("object").remove("thrust_limits").is_some());
        std::fs::write(&path, sealed(body).expect("sealed") + "\n").expect("write");
        let loaded = load(&out, 1, 2027).expect("readable").expect("present");
        assert_eq!(loaded.thrust_limits.ratios.len(), 2);
        assert!(loaded.thrust_limits.ratios.iter().all(|r| r.is_nan()));
        assert_eq!(loaded.speed_errors, state().speed_errors);
    }

    #[test]
    fn a_saved_state_loads_back_bit_for_bit() {
        let out = scratch("round-trip");
        let saved = state();
        save_all(&out, 1, 2027, &saved);
        let loaded = load(&out, 1, 2027).expect("readable").expect("present");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&loaded.decision), bits(&saved.decision));
        assert_eq!(bits(&loaded.last_good_decision), bits(&saved.last_good_decision));
        assert_eq!(loaded.kalman, saved.kalman);
        assert_eq!(loaded.temperature, saved.temperature);
        assert_eq!(loaded.speed_errors, saved.speed_errors);
        // An unknown ratio is NaN: compared by the bits.
        assert_eq!(bits(&loaded.thrust_limits.ratios), bits(&saved.thrust_limits.ratios));
        assert_eq!(loaded.effectiveness, saved.effectiveness);
        let along_bits = |a: &Option<Vec<[f64; NX]>>| {
            a.as_ref().map(|states| states.concat().iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        };
        assert_eq!(along_bits(&loaded.linearized), along_bits(&saved.linearized));
        // The transfer state's unmeasured nodes are NaN: compared by their bits.
        let transfer_bits = |t: &Option<TransferState>| {
            t.as_ref().map(|t| {
                let all = [
                    t.atmosphere.concat(),
                    t.atmosphere_variance.concat(),
                    t.factors.clone(),
                    t.factors_covariance.clone(),
                ];
                (t.flights, t.type_flights.clone(), all.map(|v| bits(&v)))
            })
        };
        assert!(saved.transfer.as_ref().is_some_and(|t| t.atmosphere[0][0].is_nan()));
        assert_eq!(transfer_bits(&loaded.transfer), transfer_bits(&saved.transfer));
        assert_eq!(loaded.records.len(), 3);
        for (a, b) in loaded.records.iter().zip(&saved.records) {
            assert_eq!(record_json(a), record_json(b));
            assert_eq!(a.weighted_error.to_bits(), b.weighted_error.to_bits());
            assert_eq!(a.stopped, b.stopped);
            assert_eq!(a.waypoint_time_errors_s, b.waypoint_time_errors_s);
            assert_eq!(a.input_variation.map(f64::to_bits), b.input_variation.map(f64::to_bits));
            assert_eq!(
                a.thrust_effectiveness.map(f64::to_bits),
                b.thrust_effectiveness.map(f64::to_bits)
            );
        }
        assert_eq!(flights(&out, 1), Some(3));
        // A record appended after the last state (a kill between the two writes) is cut off.
        let records = records_path(&out, 1);
        let before = std::fs::read_to_string(&records).expect("written");
        std::fs::write(&records, before.clone() + "{\"format\": \"ilc-camp").expect("write");
        let again = load(&out, 1, 2027).expect("readable").expect("present");
        assert_eq!(again.records.len(), 3);
        assert_eq!(std::fs::read_to_string(&records).expect("cut"), before);
        // One changed digit, in the state or in a record, is refused, not resumed from.
        for path in [state_path(&out, 1), records.clone()] {
            let text = std::fs::read_to_string(&path).expect("written");
            let changed = if path == records {
                text.replacen("\"update_iterations\":17", "\"update_iterations\":18", 1)
            } else {
                text.replacen("\"flights\":3", "\"flights\":4", 1)
            };
            assert_ne!(changed, text, "{}", path.display());
            std::fs::write(&path, &changed).expect("write");
            let message = format!("{:#}", load(&out, 1, 2027).map(|_| ()).expect_err("damaged"));
            assert!(message.contains("checksum"), "{message}");
            std::fs::write(&path, text).expect("restore");
        }
        // Another campaign's index has no state (and loses a stray record); another seed is
        // refused.
        std::fs::write(records_path(&out, 0), "stray").expect("write");
        assert!(load(&out, 0, 2027).expect("readable").is_none());
        assert!(!records_path(&out, 0).exists());
        let message = load(&out, 1, 2026).map(|_| ()).expect_err("another seed").to_string();
        assert!(message.contains("seed"), "{message}");
    }

    #[test]
    fn clearing_removes_only_checkpoint_files_and_their_temporaries() {
        let out = scratch("clear");
        let dir = dir(&out);
        for name in [
            "run.json",
            "campaign_0.json",
            "campaign_12.json",
            "records_12.jsonl",
            ".campaign_3.json.tmp-991",
        ] {
            std::fs::write(dir.join(name), "{}").expect("write");
        }
        for name in ["notes.txt", "campaign_x.json", "campaign_.json", ".campaign_3.json.tmp-x"] {
            std::fs::write(dir.join(name), "mine").expect("write");
        }
        clear(&out).expect("cleared");
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .expect("dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [".campaign_3.json.tmp-x", "campaign_.json", "campaign_x.json", "notes.txt"]
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn loading_a_damaged_checkpoint_never_panics(
            edits in prop::collection::vec(mutation(), 1..6),
        ) {
            let out = scratch("damaged");
            for path in [state_path(&out, 0), records_path(&out, 0)] {
                let _ = std::fs::remove_file(records_path(&out, 0));
                save_all(&out, 0, 7, &state());
                let text = std::fs::read_to_string(&path).expect("written");
                std::fs::write(&path, mutate(&text, &edits)).expect("write");
                let _ = load(&out, 0, 7);
            }
        }
    }
}
