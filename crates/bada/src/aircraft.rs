//! An aircraft model (OPF + APF + global parameters) and the model directory that resolves it.
//!
//! Reading a directory is the one place this crate touches the file system: it only reads,
//! and every error names the file.

use crate::apf::Apf;
use crate::error::{BadaError, Result};
use crate::fixed::decode_latin1;
use crate::gpf::{GlobalParameters, Gpf};
use crate::opf::Opf;
use crate::synonym::{SynonymEntry, Synonyms};
use std::path::{Path, PathBuf};

/// Everything the performance model needs for one aircraft type.
#[derive(Clone, Debug, PartialEq)]
pub struct Aircraft {
    /// Operations performance file.
    pub opf: Opf,
    /// Airline procedures file.
    pub apf: Apf,
    /// Global parameters for the aircraft's engine type.
    pub globals: GlobalParameters,
    /// The SYNONYM.NEW entry it was resolved through, if any.
    pub synonym: Option<SynonymEntry>,
}

impl Aircraft {
    /// Assemble a model from parsed files.
    pub fn new(opf: Opf, apf: Apf, gpf: &Gpf) -> Result<Self> {
        let globals = GlobalParameters::from_gpf(gpf, opf.engine_type)?;
        Ok(Self { opf, apf, globals, synonym: None })
    }

    /// Whether `other` is the same performance model (its OPF, APF and global parameters),
    /// whichever code resolved it: `A320` through a SYNONYM.NEW entry and the model file code
    /// `J2M___` are one model.
    pub fn same_model(&self, other: &Self) -> bool {
        self.opf == other.opf && self.apf == other.apf && self.globals == other.globals
    }
}

/// A BADA 3 model directory: `BADA.GPF`, optionally `SYNONYM.NEW`, and `*.OPF`/`*.APF` pairs.
///
/// File names are matched without regard to case (`a320__.opf` is `A320__.OPF`), as copies
/// made on other systems often change it; a name present in two cases is an error naming
/// both. Files may have CRLF line endings and blanks after the closing `/`.
#[derive(Clone, Debug)]
pub struct BadaDir {
    path: PathBuf,
    /// The names of the directory's entries, as listed when it was opened.
    names: Vec<String>,
    gpf: Gpf,
    synonyms: Synonyms,
}

/// Read a file as ISO 8859-1 text.
fn read(path: &Path) -> Result<String> {
    std::fs::read(path)
        .map(|bytes| decode_latin1(&bytes))
        .map_err(|source| BadaError::Io { path: path.to_path_buf(), source })
}

impl BadaDir {
    /// Open a model directory: reads `BADA.GPF` (required) and `SYNONYM.NEW` (if present).
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        if !path.is_dir() {
            return Err(BadaError::Io {
                path: path.clone(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "not a directory (expected a BADA 3 model directory)",
                ),
            });
        }
        let names = std::fs::read_dir(&path)
            .and_then(|entries| {
                entries
                    .map(|entry| entry.map(|e| e.file_name().to_string_lossy().into_owned()))
                    .collect::<std::io::Result<Vec<_>>>()
            })
            .map_err(|source| BadaError::Io { path: path.clone(), source })?;
        let mut dir = Self { path, names, gpf: Gpf::default(), synonyms: Synonyms::default() };
        let gpf_path = dir.file("BADA.GPF")?.unwrap_or_else(|| dir.path.join("BADA.GPF"));
        dir.gpf = Gpf::parse(&gpf_path.display().to_string(), &read(&gpf_path)?)?;
        if let Some(synonym_path) = dir.file("SYNONYM.NEW")? {
            dir.synonyms =
                Synonyms::parse(&synonym_path.display().to_string(), &read(&synonym_path)?)?;
        }
        Ok(dir)
    }

    /// The path of the directory's file called `name` in any case, `None` if there is none.
    /// Two files whose names differ only in case are an error naming both.
    fn file(&self, name: &str) -> Result<Option<PathBuf>> {
        let mut matches = self.names.iter().filter(|n| n.eq_ignore_ascii_case(name));
        let Some(first) = matches.next() else {
            return Ok(None);
        };
        if let Some(second) = matches.next() {
            return Err(BadaError::File {
                file: self.path.join(first).display().to_string(),
                message: format!(
                    "{first} and {second} are both in the directory; they are the same BADA file \
                     in two cases, so keep one"
                ),
            });
        }
        Ok(Some(self.path.join(first)))
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The parsed SYNONYM.NEW (empty if the directory has none).
    pub fn synonyms(&self) -> &Synonyms {
        &self.synonyms
    }

    /// Resolve and load an aircraft by ICAO code through SYNONYM.NEW (`A320`) or by model
    /// file code (`A320__`; a code shorter than six characters is also tried padded with `_`).
    pub fn aircraft(&self, code: &str) -> Result<Aircraft> {
        let code = code.trim();
        if let Some(entry) = self.synonyms.find(code) {
            // Both model files must be there; a missing one is the synonym line's fault.
            for extension in ["OPF", "APF"] {
                let name = format!("{}.{extension}", entry.file);
                let path = self.file(&name)?.unwrap_or_else(|| self.path.join(&name));
                if !path.is_file() {
                    let problem = if path.exists() { "is not a file" } else { "does not exist" };
                    return Err(BadaError::Line {
                        file: self.path.join("SYNONYM.NEW").display().to_string(),
                        line: entry.line,
                        message: format!(
                            "{} maps to model file {}, but {} {problem}",
                            entry.code,
                            entry.file,
                            path.display()
                        ),
                    });
                }
            }
            let mut aircraft = self.load_files(&entry.file)?;
            aircraft.synonym = Some(entry.clone());
            return Ok(aircraft);
        }
        let padded = format!("{code:_<6}");
        for candidate in [code.to_string(), padded] {
            let valid = !candidate.is_empty()
                && candidate.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
            if valid && self.file(&format!("{candidate}.OPF"))?.is_some() {
                return self.load_files(&candidate);
            }
        }
        let mut known: Vec<&str> = self.synonyms.entries.iter().map(|e| e.code.as_str()).collect();
        known.truncate(20);
        Err(BadaError::UnknownAircraft {
            dir: self.path.clone(),
            code: code.into(),
            known: if known.is_empty() { "(no SYNONYM.NEW)".into() } else { known.join(", ") },
        })
    }

    fn load_files(&self, file_code: &str) -> Result<Aircraft> {
        let path = |extension: &str| -> Result<PathBuf> {
            let name = format!("{file_code}.{extension}");
            Ok(self.file(&name)?.unwrap_or_else(|| self.path.join(&name)))
        };
        let (opf_path, apf_path) = (path("OPF")?, path("APF")?);
        let opf = Opf::parse(&opf_path.display().to_string(), &read(&opf_path)?)?;
        let apf = Apf::parse(&apf_path.display().to_string(), &read(&apf_path)?)?;
        Aircraft::new(opf, apf, &self.gpf)
    }
}
