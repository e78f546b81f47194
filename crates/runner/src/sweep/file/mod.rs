//! The sweep file (TOML): a base campaign file, the seeds of every point, and a `[sweep]`
//! table of campaign keys and the values each takes (`docs/sweeps.md`).
//!
//! A point's campaign is the base file with the point's values set at their keys, checked
//! by the campaign file's own checks. An error about a swept key is reported at the line of
//! the value in the sweep file, as `sweep.toml:7: sweep."truth.thrust_factor"[2]: ...`;
//! anything else names the point and the base file's key.

use crate::campaign::config::CampaignConfig;
use anyhow::{Context, Result};
use ilc_tomlfile::{FileError, Source};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The most points a sweep may have: a bound that catches a list pasted twice before it
/// starts a sweep of years.
pub const MAX_POINTS: usize = 100_000;
/// The most seeds per point.
pub const MAX_SEEDS: usize = 100_000;

/// Keys a sweep may not vary (with every key inside them), with the reason it says.
const NOT_SWEPT: [(&str, &str); 7] = [
    ("name", "the points share the base campaign's name"),
    (
        "seed",
        "every point flies the same seeds (common random numbers); set `seed` in the base campaign",
    ),
    ("flights", "every point flies the base campaign's flights, so that their curves compare"),
    ("procedure", "a path"),
    ("reference", "a path (the points share the base campaign's reference)"),
    ("stream", "a [stream] table"),
    (
        "learning.weather",
        "the points share the base campaign's reference, planned in the base's forecast",
    ),
];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweepFile {
    name: Option<Spanned<String>>,
    campaign: Spanned<String>,
    seeds: Spanned<usize>,
    sweep: Spanned<BTreeMap<String, Spanned<Vec<Spanned<toml::Value>>>>>,
}

/// One swept key and its values, in the file's order.
#[derive(Clone, Debug, PartialEq)]
pub struct SweptKey {
    /// The campaign key, dotted (`truth.thrust_factor`).
    pub key: String,
    /// Its values.
    pub values: Vec<toml::Value>,
    /// The line of each value.
    lines: Vec<usize>,
}

/// A validated sweep file.
#[derive(Clone, Debug)]
pub struct SweepFile {
    /// The file as named, for errors.
    pub file: String,
    /// The sweep's name (`name`, else the file's stem): the default output directory's.
    pub name: String,
    /// The base campaign file (`campaign`), its path from the working directory.
    pub campaign: PathBuf,
    /// The base campaign file as the sweep file names it (for the outputs, which do not
    /// depend on where the sweep was started from).
    pub campaign_as_written: String,
    /// The seeds of every point.
    pub seeds: usize,
    /// The swept keys, in the file's order.
    pub keys: Vec<SweptKey>,
    /// The line of the `[sweep]` table.
    sweep_line: usize,
}

/// The line of `span`'s start in `source`.
fn line(source: &Source<'_>, span: std::ops::Range<usize>) -> usize {
    source.line_of(span.start)
}

/// A value as it reads in the file (`0.97`, `"l1"`, `[1.0, 2.0]`).
pub fn shown(value: &toml::Value) -> String {
    value.to_string()
}

/// Whether `value` is what a numeric or enumerated key holds: a number, a name, a boolean,
/// an array of numbers (`learning.state_scale`) or of names (`hard_limits.off`).
fn is_scalar_or_numbers(value: &toml::Value) -> bool {
    use toml::Value;
    let number = |v: &Value| matches!(v, Value::Integer(_) | Value::Float(_));
    match value {
        Value::Integer(_) | Value::Float(_) | Value::String(_) | Value::Boolean(_) => true,
        Value::Array(items) => items.iter().all(number) || items.iter().all(Value::is_str),
        Value::Datetime(_) | Value::Table(_) => false,
    }
}

/// Whether two values are the same value: numbers by their value (`1` and `1.0` are one).
fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value;
    let number = |v: &Value| match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    };
    match (a, b) {
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same_value(x, y))
        }
        _ => match (number(a), number(b)) {
            (Some(x), Some(y)) => x == y,
            _ => a == b,
        },
    }
}

impl SweepFile {
    /// Reads and checks a sweep file: its keys and value lists (the campaign's own checks of
    /// the values come with [`SweepFile::point`]).
    pub fn load(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{file}: cannot read the sweep"))?;
        Self::from_text(&file, path.parent().unwrap_or(Path::new("")), &text)
    }

    fn from_text(file: &str, base: &Path, text: &str) -> Result<Self> {
        let source = Source { file, text };
        let raw: RawSweepFile = toml::from_str(text).map_err(|e| source.toml_error(&e))?;
        let fail = |span: std::ops::Range<usize>, key: &str, message: String| -> anyhow::Error {
            source.error(Some(span), key, message).into()
        };
        let name = match &raw.name {
            Some(name) => name.get_ref().trim().to_owned(),
            None => path_stem(file),
        };
        if name.is_empty() || name == "." || name == ".." || name.contains(['/', '\\']) {
            let span = raw.name.as_ref().map_or(0..0, Spanned::span);
            return Err(fail(
                span,
                "name",
                format!(
                    "{name:?}: expected a sweep name without '/' or '\\' that is not empty, '.' \
                     or '..' (it names the default output directory)"
                ),
            ));
        }
        let campaign = base.join(raw.campaign.get_ref());
        if !campaign.is_file() {
            return Err(fail(
                raw.campaign.span(),
                "campaign",
                format!(
                    "{} does not exist or is not a file; expected the base campaign file \
                     (relative paths start at the sweep file's directory)",
                    campaign.display()
                ),
            ));
        }
        let seeds = *raw.seeds.get_ref();
        if !(1..=MAX_SEEDS).contains(&seeds) {
            return Err(fail(
                raw.seeds.span(),
                "seeds",
                format!("{seeds}: expected at least 1 and at most {MAX_SEEDS} seeds per point"),
            ));
        }
        let sweep_line = line(&source, raw.sweep.span());
        let mut entries: Vec<(String, Spanned<Vec<Spanned<toml::Value>>>)> =
            raw.sweep.into_inner().into_iter().collect();
        // The file's order, from the spans (the map is sorted by name).
        entries.sort_by_key(|(_, values)| values.span().start);
        if entries.is_empty() {
            return Err(FileError::new(
                file,
                Some(sweep_line),
                "sweep",
                "an empty table: expected at least one key with its values, like \
                 \"truth.thrust_factor\" = [0.95, 1.0]"
                    .into(),
            )
            .into());
        }
        let mut keys = Vec::with_capacity(entries.len());
        let mut points = 1usize;
        for (key, values) in entries {
            let at = format!("sweep.{key:?}");
            let span = values.span();
            if let Some(reason) = not_sweepable(&key) {
                return Err(fail(
                    span,
                    &at,
                    format!(
                        "not a key a sweep can vary: {reason}; expected a numeric or enumerated key of the campaign file"
                    ),
                ));
            }
            let values = values.into_inner();
            if values.is_empty() {
                return Err(fail(span, &at, "an empty list: expected at least one value".into()));
            }
            let mut swept = SweptKey { key: key.clone(), values: Vec::new(), lines: Vec::new() };
            for (i, value) in values.into_iter().enumerate() {
                let value_span = value.span();
                let value = value.into_inner();
                if !is_scalar_or_numbers(&value) {
                    return Err(fail(
                        value_span,
                        &format!("{at}[{i}]"),
                        format!(
                            "{}: expected a number, a name, a boolean, or an array of numbers or \
                             of names (a key of tables is swept by its keys)",
                            shown(&value)
                        ),
                    ));
                }
                if let Some(first) = swept.values.iter().position(|v| same_value(v, &value)) {
                    return Err(fail(
                        value_span,
                        &format!("{at}[{i}]"),
                        format!(
                            "{}: the same value as {at}[{first}]; expected distinct values",
                            shown(&value)
                        ),
                    ));
                }
                swept.lines.push(line(&source, value_span));
                swept.values.push(value);
            }
            points = points.saturating_mul(swept.values.len());
            keys.push(swept);
        }
        if points > MAX_POINTS {
            return Err(FileError::new(
                file,
                Some(sweep_line),
                "sweep",
                format!("{points} points: expected at most {MAX_POINTS}"),
            )
            .into());
        }
        let campaign_as_written = raw.campaign.into_inner();
        Ok(Self {
            file: file.to_owned(),
            name,
            campaign,
            campaign_as_written,
            seeds,
            keys,
            sweep_line,
        })
    }

    /// The number of points: the product of the lists' lengths.
    pub fn points(&self) -> usize {
        self.keys.iter().map(|k| k.values.len()).product()
    }

    /// The value indices of point `p`: the points run through the keys' values like nested
    /// loops in the file's order, the last key fastest.
    pub fn indices(&self, p: usize) -> Vec<usize> {
        super::shard::point_indices(
            &self.keys.iter().map(|k| k.values.len()).collect::<Vec<_>>(),
            p,
        )
    }

    /// Point `p` as `key = value, ...`.
    pub fn describe(&self, p: usize) -> String {
        self.keys
            .iter()
            .zip(self.indices(p))
            .map(|(k, i)| format!("{} = {}", k.key, shown(&k.values[i])))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The campaign of point `p`: `base_text` (the base campaign file's text, which loads on
    /// its own) with the point's values at their keys, checked as a campaign file.
    pub fn point(&self, base_text: &str, p: usize) -> Result<CampaignConfig> {
        let base_file = self.campaign.display().to_string();
        let base_dir = self.campaign.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut table: toml::Table = toml::from_str(base_text)
            .with_context(|| format!("{base_file}: the base campaign is not TOML"))?;
        let indices = self.indices(p);
        for (k, &i) in self.keys.iter().zip(&indices) {
            set(&mut table, &k.key, k.values[i].clone()).map_err(|message| {
                FileError::new(
                    &self.file,
                    Some(k.lines[i]),
                    &format!("sweep.{:?}[{i}]", k.key),
                    message,
                )
            })?;
        }
        let text = toml::to_string(&table).context("writing a point's campaign")?;
        CampaignConfig::from_text(&base_file, &base_dir, &text).map_err(|e| self.point_error(p, e))
    }

    /// An error of point `p`'s campaign: at the swept value's line when it is about a swept
    /// key, else naming the point and the base file's key.
    pub fn point_error(&self, p: usize, error: anyhow::Error) -> anyhow::Error {
        let indices = self.indices(p);
        let Some(e) = error.downcast_ref::<FileError>() else {
            return error.context(format!("{}: sweep point {p} ({})", self.file, self.describe(p)));
        };
        // The error is about a swept key when its key is the swept one, inside it
        // (`learning.state_scale[2]`), or a table the swept key made (`trut` of
        // `trut.thrust_factor`).
        let swept = self.keys.iter().zip(&indices).find_map(|(k, &i)| {
            if let Some(rest) = e.key.strip_prefix(k.key.as_str())
                && (rest.is_empty() || rest.starts_with(['.', '[']))
            {
                return Some((k, i, rest));
            }
            k.key
                .strip_prefix(e.key.as_str())
                .is_some_and(|r| r.starts_with('.'))
                .then_some((k, i, ""))
        });
        match swept {
            Some((k, i, rest)) => FileError::new(
                &self.file,
                Some(k.lines[i]),
                &format!("sweep.{:?}[{i}]{rest}", k.key),
                e.message.clone(),
            )
            .into(),
            None => FileError::new(
                &self.file,
                Some(self.sweep_line),
                "sweep",
                format!(
                    "point {p} ({}) makes the base campaign {} invalid: {}: {}",
                    self.describe(p),
                    e.file,
                    e.key,
                    e.message
                ),
            )
            .into(),
        }
    }
}

/// The stem of a file name (`thrust-wind` of `fixtures/sweeps/thrust-wind.toml`).
fn path_stem(file: &str) -> String {
    Path::new(file).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

/// Why `key` may not be swept, if it may not.
fn not_sweepable(key: &str) -> Option<String> {
    let inside =
        |name: &str| key.strip_prefix(name).is_some_and(|r| r.is_empty() || r.starts_with('.'));
    if let Some((name, reason)) = NOT_SWEPT.iter().find(|(name, _)| inside(name)) {
        return Some(format!("`{name}`: {reason}"));
    }
    if key.split('.').any(str::is_empty) {
        return Some("an empty part in the dotted key".into());
    }
    key.ends_with(".bada_dir").then(|| "a path".to_owned())
}

/// Sets the dotted `key` of `table` to `value`, making the tables on the way; an error says
/// why the key cannot hold a value.
fn set(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().ok_or("an empty key")?;
    let mut at = table;
    for (i, part) in path.iter().enumerate() {
        let entry =
            at.entry((*part).to_owned()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        at = match entry {
            toml::Value::Table(t) => t,
            other => {
                return Err(format!(
                    "`{}` is {} in the base campaign, not a table",
                    parts[..=i].join("."),
                    shown(other)
                ));
            }
        };
    }
    match at.get(*last) {
        Some(toml::Value::Table(_)) => {
            Err(format!("`{key}` is a table of the base campaign; sweep its keys instead"))
        }
        Some(toml::Value::Array(items)) if items.iter().any(toml::Value::is_table) => {
            Err(format!("`{key}` is an array of tables of the base campaign, not a numeric key"))
        }
        _ => {
            at.insert((*last).to_owned(), value);
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests;
