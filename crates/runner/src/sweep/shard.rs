//! A sweep's results as a shard keeps them: each (point, seed) campaign's flights and
//! floors, every number as the bits of its `f64`, and the header that tells whether two
//! shards belong to the same sweep (`shard.json`, read by `ilc merge`).

use crate::campaign::checkpoint::{self, Reader, bits, record_json};
use crate::campaign::run::{
    AchievableFloor, CampaignResult, FlightRecord, FloorMargin, FloorSolve,
};
use anyhow::{Context, Result, bail};
use faer::Col;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The format tag of `shard.json`.
pub const FORMAT: &str = "ilc-sweep-shard-2";
/// A shard's file in its directory; its presence marks a finished shard.
pub const FILE: &str = "shard.json";

/// The part `index` of `count` of a sweep's (point, seed) campaigns (`--shard I/N`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// From 0 (a Slurm array's task index).
    pub index: usize,
    /// The number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep, as one shard.
    pub const ALL: Self = Self { index: 0, count: 1 };

    /// Parses `I/N`, `I` in `0..N`.
    pub fn parse(text: &str) -> Result<Self> {
        let parsed = text.split_once('/').and_then(|(i, n)| {
            Some(Self { index: i.trim().parse().ok()?, count: n.trim().parse().ok()? })
        });
        match parsed {
            Some(shard) if shard.count == 0 => {
                bail!("--shard {text}: expected at least one shard (N >= 1 in I/N)")
            }
            Some(shard) if shard.index >= shard.count => bail!(
                "--shard {text}: the shard index {} is out of range: expected I from 0 to {} \
                 (like a Slurm array's task index)",
                shard.index,
                shard.count - 1
            ),
            Some(shard) => Ok(shard),
            None => bail!("--shard {text}: expected I/N, like 0/4, with I from 0 to N - 1"),
        }
    }

    /// Whether the campaign `pair` is this shard's: the pairs are dealt round-robin.
    pub fn has(&self, pair: usize) -> bool {
        pair % self.count == self.index
    }

    /// The shard's directory under a sweep's output directory.
    pub fn dir(&self, out: &Path) -> PathBuf {
        out.join(format!("shard-{}-of-{}", self.index, self.count))
    }
}

/// The value index of each key at point `p` of a sweep whose keys have `lengths` values: the
/// points run through the values like nested loops in the keys' order, the last key fastest.
pub fn point_indices(lengths: &[usize], mut p: usize) -> Vec<usize> {
    let mut indices = vec![0; lengths.len()];
    for (i, &n) in lengths.iter().enumerate().rev() {
        indices[i] = p % n;
        p /= n;
    }
    indices
}

/// One swept key and its values, as the outputs show them.
#[derive(Clone, Debug, PartialEq)]
pub struct HeaderKey {
    /// The dotted campaign key.
    pub key: String,
    /// The values, as JSON.
    pub values: Vec<Value>,
}

/// What every shard of a sweep shares and the outputs print: its name, its base campaign,
/// seeds and keys.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    /// The sweep's name.
    pub name: String,
    /// The base campaign file as the sweep file names it.
    pub campaign: String,
    /// The base campaign's seed: point p's campaign i has seed `seed + i`.
    pub seed: u64,
    /// Seeds per point.
    pub seeds: usize,
    /// Flights per campaign.
    pub flights: usize,
    /// The swept keys, in the file's order (the last varies fastest over the points).
    pub keys: Vec<HeaderKey>,
}

impl Header {
    /// The number of points.
    pub fn points(&self) -> usize {
        self.keys.iter().map(|k| k.values.len()).product()
    }

    /// The value indices of point `p` ([`point_indices`]).
    pub fn indices(&self, p: usize) -> Vec<usize> {
        point_indices(&self.keys.iter().map(|k| k.values.len()).collect::<Vec<_>>(), p)
    }

    fn to_json(&self) -> Value {
        json!({
            "name": self.name,
            "campaign": self.campaign,
            "seed": self.seed,
            "seeds": self.seeds,
            "flights": self.flights,
            "keys": self.keys.iter().map(|k| json!({"key": k.key, "values": k.values})).collect::<Vec<_>>(),
        })
    }

    fn from_json(r: &Reader<'_>, v: &Value) -> Result<Self> {
        let keys = v["keys"]
            .as_array()
            .ok_or_else(|| r.bad("header.keys"))?
            .iter()
            .map(|k| {
                Ok(HeaderKey {
                    key: r.string(&k["key"], "header.keys")?,
                    values: k["values"].as_array().ok_or_else(|| r.bad("header.keys"))?.clone(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        if keys.iter().any(|k| k.values.is_empty()) {
            return Err(r.bad("header.keys"));
        }
        Ok(Self {
            name: r.string(&v["name"], "header.name")?,
            campaign: r.string(&v["campaign"], "header.campaign")?,
            seed: r.u64(&v["seed"], "header.seed")?,
            seeds: r.index(&v["seeds"], "header.seeds")?,
            flights: r.index(&v["flights"], "header.flights")?,
            keys,
        })
    }
}

/// One (point, seed) campaign of a sweep, finished: its flights (without trajectories) and
/// floors. The floor's decisions are kept as fingerprints of their bits only.
#[derive(Clone)]
pub struct PairResult {
    /// `point * seeds + campaign`.
    pub pair: usize,
    /// The point.
    pub point: usize,
    /// The campaign of the point (0-based; its seed is the base seed plus this).
    pub campaign: usize,
    /// Its seed.
    pub seed: u64,
    /// Its flights.
    pub flights: Vec<FlightRecord>,
    /// Its noise floor.
    pub noise_floor: f64,
    /// The e_w of each noise-floor flight.
    pub noise_floor_flights: Vec<f64>,
    /// Its achievable floor (the solves without their decisions).
    pub achievable_floor: AchievableFloor,
    /// A fingerprint of each floor solve's decision, in the order of its solves.
    pub decisions: Vec<String>,
}

/// The FNV-1a fingerprint of a decision's bits (64 bits: two decisions that differ in any
/// bit differ in it but for a chance of 2^-64).
fn decision_fingerprint(decision: &Col<f64>) -> String {
    let h = decision
        .iter()
        .fold(checkpoint::FNV_OFFSET, |h, v| checkpoint::fnv1a(h, &v.to_bits().to_le_bytes()));
    format!("{h:016x}")
}

impl PairResult {
    /// The result of campaign `campaign` (seed `seed`) of point `point`, pair `pair`; without
    /// `timings` the update times are left out (NaN), so that the result is the same bytes on
    /// every run.
    pub fn of(
        pair: usize,
        point: usize,
        campaign: usize,
        seed: u64,
        mut r: CampaignResult,
        timings: bool,
    ) -> Self {
        if !timings {
            for f in &mut r.flights {
                f.summary.update_ms = f64::NAN;
            }
        }
        let decisions =
            r.achievable_floor.solves.iter().map(|s| decision_fingerprint(&s.decision)).collect();
        let solves = r
            .achievable_floor
            .solves
            .iter()
            .map(|s| {
                // The decisions are kept as fingerprints (`decisions`), and the one without
                // the margin not at all.
                let margin = s
                    .margin
                    .as_ref()
                    .map(|m| FloorMargin { unmargined_decision: Col::zeros(0), ..m.clone() });
                Arc::new(FloorSolve {
                    decision: Col::zeros(0),
                    status: s.status.clone(),
                    margin,
                    ..**s
                })
            })
            .collect();
        Self {
            pair,
            point,
            campaign,
            seed,
            flights: r.flights,
            noise_floor: r.noise_floor,
            noise_floor_flights: r.noise_floor_flights,
            achievable_floor: AchievableFloor { solves, ..r.achievable_floor },
            decisions,
        }
    }

    /// What two shards that both solved this campaign's point's floor must agree on, bit for
    /// bit: each solve's iterations, status, last change, noise-free e_w and decision.
    pub fn floor_solves(&self) -> Value {
        Value::Array(
            self.achievable_floor
                .solves
                .iter()
                .zip(&self.decisions)
                .map(|(s, decision)| {
                    json!({
                        "iterations": s.iterations,
                        "last_change": s.last_change.to_bits(),
                        "converged": s.converged,
                        "status": s.status,
                        "noise_free_weighted_error": s.noise_free_weighted_error.to_bits(),
                        "decision": decision,
                        "margin": s.margin.as_ref().map(|m| json!({
                            "binding": m.binding,
                            "largest": bits(&m.largest),
                            "unmargined_weighted_error": m.unmargined_weighted_error.to_bits(),
                            "fuel_kg": bits(&m.fuel_kg),
                        })),
                    })
                })
                .collect(),
        )
    }

    /// The JSON of the result, every number as its bits.
    pub fn to_json(&self) -> Value {
        let floor = &self.achievable_floor;
        json!({
            "pair": self.pair,
            "point": self.point,
            "campaign": self.campaign,
            "seed": self.seed,
            "records": self.flights.iter().map(|f| record_json(&f.summary)).collect::<Vec<_>>(),
            "noise_floor": self.noise_floor.to_bits(),
            "noise_floor_flights": bits(&self.noise_floor_flights),
            "achievable_floor": {
                "mean": floor.mean.to_bits(),
                "per_flight": bits(&floor.per_flight),
                "flights": floor.flights.iter().map(|f| bits(f)).collect::<Vec<_>>(),
                "without_margin": floor.without_margin.iter().map(|w| w.map(f64::to_bits)).collect::<Vec<_>>(),
                "solves": self.floor_solves(),
            },
        })
    }

    /// Reads [`PairResult::to_json`] back, bit for bit.
    pub fn from_json(r: &Reader<'_>, v: &Value) -> Result<Self> {
        let records = v["records"]
            .as_array()
            .ok_or_else(|| r.bad("records"))?
            .iter()
            .map(|f| Ok(FlightRecord { summary: r.record(f)?, trajectory: None }))
            .collect::<Result<Vec<_>>>()?;
        let a = &v["achievable_floor"];
        let solves_json = a["solves"].as_array().ok_or_else(|| r.bad("achievable_floor.solves"))?;
        let mut solves = Vec::with_capacity(solves_json.len());
        let mut decisions = Vec::with_capacity(solves_json.len());
        for s in solves_json {
            let key = "achievable_floor.solves";
            solves.push(Arc::new(FloorSolve {
                iterations: r.index(&s["iterations"], key)?,
                last_change: r.f64(&s["last_change"], key)?,
                converged: s["converged"].as_bool().ok_or_else(|| r.bad(key))?,
                status: r.string(&s["status"], key)?,
                noise_free_weighted_error: r.f64(&s["noise_free_weighted_error"], key)?,
                decision: Col::zeros(0),
                margin: match &s["margin"] {
                    Value::Null => None,
                    m => {
                        let pair = |v: &Value| -> Result<[f64; 2]> {
                            r.floats(v, key)?.try_into().map_err(|_| r.bad(key))
                        };
                        Some(FloorMargin {
                            binding: m["binding"].as_bool().ok_or_else(|| r.bad(key))?,
                            largest: pair(&m["largest"])?,
                            unmargined_weighted_error: r
                                .f64(&m["unmargined_weighted_error"], key)?,
                            fuel_kg: pair(&m["fuel_kg"])?,
                            unmargined_decision: Col::zeros(0),
                        })
                    }
                },
            }));
            decisions.push(r.string(&s["decision"], key)?);
        }
        let without_margin: Vec<Option<f64>> = a["without_margin"]
            .as_array()
            .ok_or_else(|| r.bad("achievable_floor.without_margin"))?
            .iter()
            .map(|w| match w {
                Value::Null => Ok(None),
                w => r.f64(w, "achievable_floor.without_margin").map(Some),
            })
            .collect::<Result<_>>()?;
        if without_margin.len() != solves.len() {
            return Err(r.bad("achievable_floor.without_margin"));
        }
        let flights = a["flights"]
            .as_array()
            .ok_or_else(|| r.bad("achievable_floor.flights"))?
            .iter()
            .map(|f| r.floats(f, "achievable_floor.flights"))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            pair: r.index(&v["pair"], "pair")?,
            point: r.index(&v["point"], "point")?,
            campaign: r.index(&v["campaign"], "campaign")?,
            seed: r.u64(&v["seed"], "seed")?,
            flights: records,
            noise_floor: r.f64(&v["noise_floor"], "noise_floor")?,
            noise_floor_flights: r.floats(&v["noise_floor_flights"], "noise_floor_flights")?,
            achievable_floor: AchievableFloor {
                mean: r.f64(&a["mean"], "achievable_floor.mean")?,
                per_flight: r.floats(&a["per_flight"], "achievable_floor.per_flight")?,
                solves,
                flights,
                without_margin,
            },
            decisions,
        })
    }
}

/// What tells the shards of one sweep from another's: a fingerprint of the sweep (its file,
/// the base campaign, the reference and the aircraft of every point), of the ilc build, and
/// the options that change the numbers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Identity {
    /// The sweep's fingerprint, without the build.
    pub sweep: String,
    /// The ilc build's fingerprint.
    pub build: String,
    /// Whether update times are reported.
    pub timings: bool,
}

/// A finished shard.
pub struct ShardFile {
    /// Its directory, for messages.
    pub dir: PathBuf,
    /// Which part it is.
    pub shard: Shard,
    /// Which sweep it is of.
    pub identity: Identity,
    /// The sweep's header.
    pub header: Header,
    /// Its campaigns, in pair order.
    pub pairs: Vec<PairResult>,
}

impl ShardFile {
    /// Writes the shard's file into `dir`.
    pub fn write(&self, force: bool) -> Result<()> {
        let body = json!({
            "shard": self.shard.index,
            "shards": self.shard.count,
            "sweep": self.identity.sweep,
            "build": self.identity.build,
            "timings": self.identity.timings,
            "header": self.header.to_json(),
            "pairs": self.pairs.iter().map(PairResult::to_json).collect::<Vec<_>>(),
        });
        let text = checkpoint::seal(FORMAT, body)? + "\n";
        crate::output::write_new_file(&self.dir.join(FILE), text.as_bytes(), force)
    }

    /// Reads the shard in `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!(
                "{}: cannot read it; expected the directory of a finished shard, written by \
                 `ilc sweep SWEEP --shard I/N`",
                path.display()
            )
        })?;
        let file = path.display().to_string();
        let r = Reader { file: &file };
        let body = checkpoint::unseal_as(&r, FORMAT, text.trim_end(), "(document)")
            .with_context(|| format!("{file}: not a shard of this version of ilc ({FORMAT})"))?;
        let shard = Shard {
            index: r.index(&body["shard"], "shard")?,
            count: r.index(&body["shards"], "shards")?,
        };
        if shard.count == 0 || shard.index >= shard.count {
            return Err(r.bad("shard"));
        }
        let pairs = body["pairs"]
            .as_array()
            .ok_or_else(|| r.bad("pairs"))?
            .iter()
            .map(|p| PairResult::from_json(&r, p))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            dir: dir.to_path_buf(),
            shard,
            identity: Identity {
                sweep: r.string(&body["sweep"], "sweep")?,
                build: r.string(&body["build"], "build")?,
                timings: body["timings"].as_bool().ok_or_else(|| r.bad("timings"))?,
            },
            header: Header::from_json(&r, &body["header"])?,
            pairs,
        })
    }
}

/// Checks that `shards` are all the shards of one sweep, each once, and that the floors of
/// every point agree bit for bit wherever two campaigns share them; returns the header, the
/// identity and every campaign in pair order.
pub fn combine(shards: Vec<ShardFile>) -> Result<(Header, Identity, Vec<PairResult>)> {
    let Some(first) = shards.first() else { bail!("no shard to merge") };
    let (header, identity, count) =
        (first.header.clone(), first.identity.clone(), first.shard.count);
    let first_dir = first.dir.display().to_string();
    for s in &shards[1..] {
        let this = s.dir.display().to_string();
        let differ = |what: &str| -> Result<()> {
            bail!(
                "{this} and {first_dir} are shards of different {what}; merge the shards of one run"
            )
        };
        if s.header.seeds != header.seeds {
            differ(&format!("seeds ({} and {} seeds per point)", s.header.seeds, header.seeds))?;
        }
        if s.identity.sweep != identity.sweep || s.header != header {
            differ(
                "sweeps (the sweep file, its base campaign, the reference or an aircraft differ)",
            )?;
        }
        if s.identity.build != identity.build {
            differ(
                "builds of ilc (a rebuilt ilc may compute other numbers: run every shard with one build)",
            )?;
        }
        if s.shard.count != count {
            differ(&format!(
                "splits ({} of {} shards, {} of {count})",
                s.shard.index, s.shard.count, first.shard.index
            ))?;
        }
        if s.identity.timings != identity.timings {
            differ("options (one with update timings, one with --no-timings)")?;
        }
    }
    let mut by_index: Vec<Option<&ShardFile>> = vec![None; count];
    for s in &shards {
        if let Some(other) = by_index[s.shard.index] {
            bail!(
                "shard {} of {count} is given twice: {} and {}",
                s.shard.index,
                other.dir.display(),
                s.dir.display()
            );
        }
        by_index[s.shard.index] = Some(s);
    }
    if let Some(missing) = by_index.iter().position(Option::is_none) {
        bail!(
            "shard {missing} of {count} is missing (a directory like {}); run it with \
             `ilc sweep SWEEP --shard {missing}/{count}` and merge again",
            Shard { index: missing, count }
                .dir(first.dir.parent().unwrap_or(Path::new("")))
                .display()
        );
    }
    let total = header.points() * header.seeds;
    let mut pairs: Vec<Option<(PairResult, &Path)>> = vec![None; total];
    for s in &shards {
        for p in &s.pairs {
            if p.pair >= total || !s.shard.has(p.pair) || pairs[p.pair].is_some() {
                bail!(
                    "{}: campaign {} is not this shard's (a damaged file?)",
                    s.dir.display(),
                    p.pair
                );
            }
            pairs[p.pair] = Some((p.clone(), &s.dir));
        }
    }
    if let Some(missing) = pairs.iter().position(Option::is_none) {
        bail!(
            "{}: campaign {missing} of the sweep is not in its shard (a damaged file?)",
            by_index[missing % count].map_or(String::new(), |s| s.dir.display().to_string())
        );
    }
    let pairs: Vec<(PairResult, &Path)> = pairs.into_iter().flatten().collect();
    check_floors(&pairs)?;
    Ok((header, identity, pairs.into_iter().map(|(p, _)| p).collect()))
}

/// The floor of a point without drift is one solve that every campaign of the point shares:
/// wherever two shards solved it, they must agree bit for bit.
fn check_floors(pairs: &[(PairResult, &Path)]) -> Result<()> {
    let mut first_of_point: std::collections::BTreeMap<usize, (Value, &Path)> = Default::default();
    for (p, dir) in pairs.iter().filter(|(p, _)| p.achievable_floor.solves.len() == 1) {
        let solves = p.floor_solves();
        match first_of_point.get(&p.point) {
            None => {
                first_of_point.insert(p.point, (solves, dir));
            }
            Some((first, first_dir)) if *first != solves => bail!(
                "the achievable floor of point {} differs between {} and {}: {first} against \
                 {solves}; the shards did not compute the same numbers (another build, or \
                 machines that round differently)",
                p.point,
                first_dir.display(),
                dir.display()
            ),
            Some(_) => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::run::FlightSummary;

    /// Campaign `pair` of a sweep of `seeds` seeds per point: one flight, and a floor of one
    /// solve whose noise-free e_w is `floor`.
    fn pair(pair: usize, seeds: usize, floor: f64) -> PairResult {
        let summary = FlightSummary {
            j: 1,
            weighted_error: 100.0 + pair as f64,
            rms: [0.0; 5],
            max_abs: [0.0; 5],
            final_alt_error_m: 0.0,
            fuel_kg: 1000.0,
            input_variation: [100e3, 0.5],
            waypoint_time_errors_s: Vec::new(),
            update_status: "none".into(),
            update_iterations: 0,
            update_ms: 0.0,
            envelope_events: Vec::new(),
            stopped: None,
            failed: false,
            has_handed_reference: false,
            thrust_effectiveness: None,
        };
        let mut achievable_floor = AchievableFloor::constant(2.0 * floor, 1);
        achievable_floor.solves = vec![Arc::new(FloorSolve {
            noise_free_weighted_error: floor,
            ..(*achievable_floor.solves[0]).clone()
        })];
        PairResult {
            pair,
            point: pair / seeds,
            campaign: pair % seeds,
            seed: 7 + (pair % seeds) as u64,
            flights: vec![FlightRecord { summary, trajectory: None }],
            noise_floor: 50.0,
            noise_floor_flights: vec![50.0],
            achievable_floor,
            decisions: vec!["0".into()],
        }
    }

    fn header(seeds: usize) -> Header {
        Header {
            name: "s".into(),
            campaign: "c.toml".into(),
            seed: 7,
            seeds,
            flights: 1,
            keys: vec![HeaderKey {
                key: "truth.thrust_factor".into(),
                values: vec![json!(0.97), json!(1.0)],
            }],
        }
    }

    /// Shard `index` of `count` of a sweep of two points and `seeds` seeds.
    fn shard(index: usize, count: usize, seeds: usize) -> ShardFile {
        let shard = Shard { index, count };
        ShardFile {
            dir: PathBuf::from(format!("out/shard-{index}-of-{count}")),
            shard,
            identity: Identity { sweep: "a".into(), build: "b".into(), timings: false },
            header: header(seeds),
            pairs: (0..2 * seeds).filter(|&p| shard.has(p)).map(|p| pair(p, seeds, 60.0)).collect(),
        }
    }

    fn refusal(shards: Vec<ShardFile>) -> String {
        format!("{:#}", combine(shards).map(|_| ()).expect_err("refused"))
    }

    #[test]
    fn shards_parse_as_i_of_n_and_deal_the_pairs_round_robin() {
        assert_eq!(Shard::parse("2/3").expect("valid"), Shard { index: 2, count: 3 });
        for (text, fragment) in [
            ("3/3", "out of range: expected I from 0 to 2"),
            ("0/0", "at least one shard"),
            ("1", "expected I/N"),
            ("-1/2", "expected I/N"),
        ] {
            let message = Shard::parse(text).expect_err(text).to_string();
            assert!(message.contains(fragment), "{text}: {message}");
        }
        let shard = Shard { index: 1, count: 3 };
        assert_eq!((0..8).filter(|&p| shard.has(p)).collect::<Vec<_>>(), [1, 4, 7]);
    }

    #[test]
    fn all_shards_of_one_sweep_combine_in_pair_order() {
        let (h, _, pairs) =
            combine(vec![shard(2, 3, 4), shard(0, 3, 4), shard(1, 3, 4)]).expect("combined");
        assert_eq!(h, header(4));
        assert_eq!(pairs.iter().map(|p| p.pair).collect::<Vec<_>>(), (0..8).collect::<Vec<_>>());
    }

    #[test]
    fn missing_duplicated_and_foreign_shards_are_refused_by_name() {
        let message = refusal(vec![shard(0, 3, 4), shard(2, 3, 4)]);
        assert!(
            message.contains("shard 1 of 3 is missing") && message.contains("shard-1-of-3"),
            "{message}"
        );
        let message = refusal(vec![shard(0, 3, 4), shard(1, 3, 4), shard(1, 3, 4), shard(2, 3, 4)]);
        assert!(message.contains("shard 1 of 3 is given twice"), "{message}");
        let mut other = shard(1, 3, 4);
        other.identity.build = "c".into();
        let message = refusal(vec![shard(0, 3, 4), other, shard(2, 3, 4)]);
        assert!(
            message.contains("out/shard-1-of-3 and out/shard-0-of-3")
                && message.contains("builds of ilc"),
            "{message}"
        );
        let mut other = shard(1, 3, 4);
        other.identity.sweep = "z".into();
        assert!(refusal(vec![shard(0, 3, 4), other]).contains("different sweeps"));
        let message = refusal(vec![shard(0, 3, 4), shard(1, 3, 2)]);
        assert!(message.contains("different seeds (2 and 4 seeds per point)"), "{message}");
        let message = refusal(vec![shard(0, 3, 4), shard(1, 2, 4)]);
        assert!(message.contains("different splits"), "{message}");
        let mut other = shard(1, 3, 4);
        other.identity.timings = true;
        assert!(refusal(vec![shard(0, 3, 4), other, shard(2, 3, 4)]).contains("--no-timings"));
    }

    #[test]
    fn floors_that_differ_between_shards_by_one_bit_are_refused() {
        let mut other = shard(1, 3, 4);
        // Pair 4 is point 1's, as is pair 6 of shard 0.
        let p = other.pairs.iter_mut().find(|p| p.pair == 4).expect("pair 4");
        *p = pair(4, 4, f64::from_bits(60.0_f64.to_bits() + 1));
        let message = refusal(vec![shard(0, 3, 4), other, shard(2, 3, 4)]);
        assert!(message.contains("the achievable floor of point 1 differs between"), "{message}");
    }

    #[test]
    fn a_pair_result_reads_back_bit_for_bit() {
        let mut original = pair(3, 2, 61.25);
        original.flights[0].summary.weighted_error = f64::NAN;
        original.noise_floor_flights = vec![0.1, 1.0 / 3.0];
        // A floor whose margin bound, and one without.
        let solve = FloorSolve {
            margin: Some(FloorMargin {
                binding: true,
                largest: [2.19, 0.1 / 3.0],
                unmargined_weighted_error: 62.19,
                fuel_kg: [1193.8, 1196.5],
                unmargined_decision: Col::zeros(0),
            }),
            ..(*original.achievable_floor.solves[0]).clone()
        };
        original.achievable_floor.solves.push(Arc::new(solve));
        original.achievable_floor.flights.push(vec![146.4]);
        original.achievable_floor.without_margin.push(Some(133.4));
        original.decisions.push("1".into());
        let json = original.to_json();
        let back = PairResult::from_json(&Reader { file: "f" }, &json).expect("readable");
        assert_eq!(back.to_json(), json);
        assert!(back.flights[0].summary.weighted_error.is_nan());
        assert_eq!(back.floor_solves(), original.floor_solves());
        assert_eq!(back.achievable_floor.without_margin, vec![None, Some(133.4)]);
        assert!(back.achievable_floor.solves[1].margin.as_ref().is_some_and(|m| m.binding));
    }
}
