//! Case files: TOML text → (with `--set` overrides) → [`CaseFile`] → validated
//! [`Scene`] (`crate::scene`, what the solvers read).
//!
//! Every failure is a [`CaseError`] naming the file, the dotted key or the line, and what
//! would be valid. Nothing here panics on any input (property-tested in tests/bad_input.rs).

mod feeds;
mod resolve;
pub mod schema;

pub use resolve::{
    DEFAULT_CFL, DEFAULT_MAX_DT, DEFAULT_OPEN_PRESSURE_TOLERANCE, DEFAULT_PRESSURE_TOLERANCE,
    MAX_DEM_SUBSTEPS,
};
pub use schema::CaseFile;

use crate::scene::Scene;

use std::fmt;
use std::path::Path;

/// A case that parsed and validated, with the exact text it came from after overrides.
#[derive(Debug, Clone)]
pub struct LoadedCase {
    pub path: String,
    /// The effective case (file + `--set` overrides) as TOML, stored in every recording.
    pub effective_toml: String,
    pub file: CaseFile,
    pub scene: Scene,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    /// File the error is about (filled in by [`load`]).
    pub file: String,
    /// 1-based line and column, when the error has a position in the text.
    pub line_col: Option<(usize, usize)>,
    /// Dotted key, e.g. `particles[0].diameter`.
    pub key: Option<String>,
    /// Set when the offending value came from `--set`.
    pub from_set: bool,
    pub message: String,
}

impl CaseError {
    pub fn invalid(key: &str, message: String) -> Self {
        CaseError {
            file: String::new(),
            line_col: None,
            key: Some(key.to_string()),
            from_set: false,
            message,
        }
    }
    fn at_file(mut self, file: &str) -> Self {
        self.file = file.to_string();
        self
    }
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((l, c)) = self.line_col {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": ")?;
        if self.from_set {
            write!(f, "--set ")?;
        }
        if let Some(k) = &self.key {
            write!(f, "{k}: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for CaseError {}

/// `v` when it is a finite number > 0; else the error naming `key`.
fn positive(key: &str, v: f64) -> Result<f64, CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CaseError::invalid(
            key,
            format!("must be a finite number > 0 (got {v})"),
        ))
    }
}

/// Reads, overrides, parses and validates a case file.
pub fn load(path: &Path, sets: &[String]) -> Result<LoadedCase, CaseError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CaseError {
        file: name.clone(),
        line_col: None,
        key: None,
        from_set: false,
        message: format!("cannot read the case file ({e}); give the path of a TOML case file, e.g. cases/oscillator_c1.toml"),
    })?;
    load_str(&name, &text, sets)
}

/// As [`load`], from text already in memory (`name` is used in messages).
pub fn load_str(name: &str, text: &str, sets: &[String]) -> Result<LoadedCase, CaseError> {
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| syntax_error(text, &e).at_file(name))?;
    let mut set_paths = Vec::new();
    for s in sets {
        let path = apply_set(&mut table, s).map_err(|e| e.at_file(name))?;
        set_paths.push(path);
    }
    let file: CaseFile = if sets.is_empty() {
        // Straight from the text, so type errors carry a line and column.
        let de =
            toml::Deserializer::parse(text).map_err(|e| syntax_error(text, &e).at_file(name))?;
        serde_path_to_error::deserialize(de)
            .map_err(|e| schema_error(text, e, &[]).at_file(name))?
    } else {
        let value = toml::Value::Table(table.clone());
        serde_path_to_error::deserialize(value)
            .map_err(|e| schema_error(text, e, &set_paths).at_file(name))?
    };
    let scene = resolve::resolve(&file).map_err(|mut e| {
        e.from_set = e
            .key
            .as_ref()
            .is_some_and(|k| set_paths.iter().any(|p| key_matches(k, p)));
        if !e.from_set {
            e.line_col = e.key.as_deref().and_then(|k| key_line_col(text, k));
        }
        e.at_file(name)
    })?;
    let effective_toml = toml::to_string(&table).unwrap_or_else(|_| text.to_string());
    Ok(LoadedCase {
        path: name.to_string(),
        effective_toml,
        file,
        scene,
    })
}

fn key_matches(key: &str, set_path: &str) -> bool {
    key == set_path
        || key.starts_with(&format!("{set_path}."))
        || key.starts_with(&format!("{set_path}["))
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn syntax_error(text: &str, e: &toml::de::Error) -> CaseError {
    let mut message = format!("TOML syntax error: {}", e.message().trim());
    // A key given twice (a side named twice): say which, from the text at the error.
    if let Some(span) = e.span().filter(|_| message.ends_with("duplicate key")) {
        let key: String = text[span.start.min(text.len())..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '"' | '.'))
            .collect();
        if !key.is_empty() {
            message += &format!(" `{}`: each key may be given once", key.trim_matches('"'));
        }
    }
    CaseError {
        file: String::new(),
        line_col: e.span().map(|s| line_col(text, s.start)),
        key: None,
        from_set: false,
        message,
    }
}

fn schema_error<E: fmt::Display + SpannedError>(
    text: &str,
    e: serde_path_to_error::Error<E>,
    set_paths: &[String],
) -> CaseError {
    let path = e.path().to_string();
    let inner = e.inner();
    let raw = inner.message_text();
    let mut line_col = inner.span_start().map(|s| line_col(text, s));
    let mut message = plain_type_names(raw.trim());
    let mut key = if path == "." || path.is_empty() {
        None
    } else {
        Some(path.clone())
    };
    if let Some(unknown) = unknown_field_name(&message) {
        // The path may or may not end in the unknown key itself (it does with
        // serde_path_to_error 0.1); name the key once and its table for the suggestion.
        let table = match &key {
            Some(p) if p == &unknown => None,
            Some(p) => match p.strip_suffix(&format!(".{unknown}")) {
                Some(t) => Some(t.to_string()),
                None => Some(p.clone()),
            },
            None => None,
        };
        let full = match &table {
            Some(t) => format!("{t}.{unknown}"),
            None => unknown.clone(),
        };
        let expected = expected_fields(&message);
        let prefix = table.map(|t| format!("{t}.")).unwrap_or_default();
        let nearest = expected
            .iter()
            .map(|f| (strsim::damerau_levenshtein(&unknown, f), f))
            .min_by_key(|(d, _)| *d)
            .map(|(_, f)| format!("{prefix}{f}"));
        message = match nearest {
            Some(n) => format!(
                "unknown key; the nearest valid key is `{n}` (valid here: {})",
                expected.join(", ")
            ),
            None => "unknown key".to_string(),
        };
        key = Some(full);
    } else if let Some(field) = missing_field_name(&message) {
        let full = match &key {
            Some(p) => format!("{p}.{field}"),
            None => field.clone(),
        };
        message = "missing: this key is required (docs/case-format.md)".to_string();
        key = Some(full);
    }
    let from_set = key.as_ref().is_some_and(|k| {
        set_paths
            .iter()
            .any(|p| key_matches(k, p) || key_matches(p, k))
    });
    if from_set {
        line_col = None;
    } else if line_col.is_none() {
        line_col = key.as_deref().and_then(|k| key_line_col(text, k));
    }
    CaseError {
        file: String::new(),
        line_col,
        key,
        from_set,
        message,
    }
}

/// serde names Rust types ("expected f64", "expected struct DomainSpec"); say it in
/// TOML's words.
fn plain_type_names(msg: &str) -> String {
    let mut out = msg
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected a whole number >= 0")
        .replace("expected a sequence", "expected an array");
    if let Some(i) = out.find("expected struct ") {
        let rest = &out[i + "expected struct ".len()..];
        let end = rest
            .find(|c: char| !c.is_ascii_alphanumeric() && c != '_')
            .unwrap_or(rest.len());
        out = format!("{}expected a table{}", &out[..i], &rest[end..]);
    }
    out
}

fn missing_field_name(msg: &str) -> Option<String> {
    let rest = msg.strip_prefix("missing field `")?;
    Some(rest.split('`').next()?.to_string())
}

/// Line and column of the value of a dotted key (`particles[1].center`,
/// `domain.size[0]`) in the case text, if it is written there; for its table otherwise.
fn key_line_col(text: &str, key: &str) -> Option<(usize, usize)> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let segments = parse_path(key)?;
    let mut value = toml::de::DeValue::Table(root.into_inner());
    let mut span = None;
    for (name, index) in segments {
        let Some(v) = value.get(name.as_str()) else {
            break;
        };
        span = Some(v.span());
        let mut next = v.get_ref().clone();
        if let Some(i) = index {
            let Some(item) = next.get(i) else {
                break;
            };
            span = Some(item.span());
            next = item.get_ref().clone();
        }
        value = next;
    }
    span.map(|s| line_col(text, s.start))
}

/// Uniform access to the two deserializer error types we see.
trait SpannedError {
    fn message_text(&self) -> String;
    fn span_start(&self) -> Option<usize>;
}

impl SpannedError for toml::de::Error {
    fn message_text(&self) -> String {
        self.message().to_string()
    }
    fn span_start(&self) -> Option<usize> {
        self.span().map(|s| s.start)
    }
}

fn unknown_field_name(msg: &str) -> Option<String> {
    let rest = msg.strip_prefix("unknown field `")?;
    Some(rest.split('`').next()?.to_string())
}

fn expected_fields(msg: &str) -> Vec<String> {
    let Some(idx) = msg.find("expected") else {
        return Vec::new();
    };
    msg[idx..]
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// Applies `KEY=VALUE` to the table. KEY is a dotted path (`trapping.stiffness`,
/// `particles[1].center`); VALUE is a TOML value (a bare word is taken as a string).
/// Returns the dotted path that was set.
fn apply_set(table: &mut toml::Table, set: &str) -> Result<String, CaseError> {
    let err = |key: Option<String>, message: String| CaseError {
        file: String::new(),
        line_col: None,
        key,
        from_set: true,
        message,
    };
    let Some((path, raw)) = set.split_once('=') else {
        return Err(err(
            None,
            format!("`{set}` is not KEY=VALUE (e.g. --set trapping.stiffness=5e4)"),
        ));
    };
    let path = path.trim();
    let raw = raw.trim();
    let value = parse_value(raw).ok_or_else(|| {
        err(Some(path.to_string()), format!("value `{raw}` does not parse as a TOML value (number, boolean, \"string\", [array] or {{ table }})"))
    })?;
    let segments = parse_path(path).ok_or_else(|| {
        err(
            Some(path.to_string()),
            "is not a dotted key path (e.g. trapping.stiffness or particles[0].center)".into(),
        )
    })?;
    let mut current = table;
    for (n, (name, index)) in segments.iter().enumerate() {
        let last = n + 1 == segments.len();
        match index {
            None if last => {
                current.insert(name.clone(), value);
                return Ok(path.to_string());
            }
            None => {
                let entry = current
                    .entry(name.clone())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                current = entry.as_table_mut().ok_or_else(|| {
                    err(
                        Some(path.to_string()),
                        format!("`{name}` is not a table, so it has no sub-keys"),
                    )
                })?;
            }
            Some(i) => {
                let array = current
                    .get_mut(name)
                    .and_then(|v| v.as_array_mut())
                    .ok_or_else(|| {
                        err(
                            Some(path.to_string()),
                            format!("`{name}` is not an array in this case"),
                        )
                    })?;
                let len = array.len();
                let item = array.get_mut(*i).ok_or_else(|| {
                    err(
                        Some(path.to_string()),
                        format!("index {i} is out of range: `{name}` has {len} entries, valid indices 0..{len}"),
                    )
                })?;
                if last {
                    *item = value;
                    return Ok(path.to_string());
                }
                current = item.as_table_mut().ok_or_else(|| {
                    err(
                        Some(path.to_string()),
                        format!("`{name}[{i}]` is not a table"),
                    )
                })?;
            }
        }
    }
    Err(err(Some(path.to_string()), "empty key path".into()))
}

fn parse_value(raw: &str) -> Option<toml::Value> {
    let doc = format!("v = {raw}");
    if let Ok(mut t) = doc.parse::<toml::Table>() {
        return t.remove("v");
    }
    let bare = !raw.is_empty()
        && raw
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    bare.then(|| toml::Value::String(raw.to_string()))
}

fn parse_path(path: &str) -> Option<Vec<(String, Option<usize>)>> {
    let mut out = Vec::new();
    for seg in path.split('.') {
        let (name, index) = match seg.split_once('[') {
            Some((name, rest)) => (name, Some(rest.strip_suffix(']')?.parse::<usize>().ok()?)),
            None => (seg, None),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return None;
        }
        out.push((name.to_string(), index));
    }
    (!out.is_empty()).then_some(out)
}
