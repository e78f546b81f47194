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
}

/// A BADA 3 model directory: `BADA.GPF`, optionally `SYNONYM.NEW`, and `*.OPF`/`*.APF` pairs.
#[derive(Clone, Debug)]
pub struct BadaDir {
    path: PathBuf,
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
        let gpf_path = path.join("BADA.GPF");
        let gpf = Gpf::parse(&gpf_path.display().to_string(), &read(&gpf_path)?)?;
        let synonym_path = path.join("SYNONYM.NEW");
        let synonyms = if synonym_path.exists() {
            Synonyms::parse(&synonym_path.display().to_string(), &read(&synonym_path)?)?
        } else {
            Synonyms::default()
        };
        Ok(Self { path, gpf, synonyms })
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
                let path = self.path.join(format!("{}.{extension}", entry.file));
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
            if valid && self.path.join(format!("{candidate}.OPF")).exists() {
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
        let opf_path = self.path.join(format!("{file_code}.OPF"));
        let apf_path = self.path.join(format!("{file_code}.APF"));
        let opf = Opf::parse(&opf_path.display().to_string(), &read(&opf_path)?)?;
        let apf = Apf::parse(&apf_path.display().to_string(), &read(&apf_path)?)?;
        Aircraft::new(opf, apf, &self.gpf)
    }
}
