use super::spec::EnsembleSpec;
use crate::error::ConfigError;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// A parsed, validated ensemble spec (`run::resolve` turns it into the values a run uses).
#[derive(Clone, Debug)]
pub struct Parsed {
    pub path: PathBuf,
    /// The configuration as TOML text (card merged, overrides applied).
    pub toml: String,
    pub spec: EnsembleSpec,
    /// What the command line changed beyond its own keys (a `--set` of one of two
    /// alternative keys replaces the file's other one), for `check` and `run` to say.
    pub notes: Vec<String>,
    /// Where the keys came from, for the errors to name it.
    origin: Origin,
}

/// Where a configuration's keys came from besides its file: the command line's `--set`
/// arguments and the model card's keys (the card's path and the dotted keys it filled).
#[derive(Clone, Debug, Default)]
struct Origin {
    sets: SetKeys,
    card: Option<(PathBuf, Vec<String>)>,
}

impl Origin {
    /// An error about a key names the `--set` argument that gave it, else the model card
    /// that filled it, else the file.
    fn blame(&self, e: ConfigError) -> ConfigError {
        let e = blame_set(e, &self.sets);
        let Some((card, keys)) = &self.card else {
            return e;
        };
        match e {
            ConfigError::Key { key, message, .. } if keys.contains(&key) => ConfigError::Key {
                file: card.clone(),
                key,
                message,
            },
            ConfigError::Range {
                key,
                value,
                allowed,
                ..
            } if keys.contains(&key) => ConfigError::Range {
                file: card.clone(),
                key,
                value,
                allowed,
            },
            other => other,
        }
    }
}

impl Parsed {
    /// This configuration with a typed edit (a sweep's point, c0-check's second run),
    /// validated as a file would be: the errors name this file and the key.
    pub fn with(&self, edit: impl FnOnce(&mut EnsembleSpec)) -> Result<Parsed, ConfigError> {
        let mut spec = self.spec.clone();
        edit(&mut spec);
        super::validate::validate(&spec, &self.path)?;
        let toml = toml::to_string(&spec).expect("a validated spec serialises");
        Ok(Parsed {
            path: self.path.clone(),
            toml,
            spec,
            notes: self.notes.clone(),
            origin: self.origin.clone(),
        })
    }

    /// A stored configuration table (a merge of shards), deserialised and validated;
    /// errors name `path`.
    pub fn from_table(config: &Table, path: &Path) -> Result<Parsed, ConfigError> {
        let parsed = finish(config.clone(), path, Vec::new())?;
        Ok(parsed)
    }

    /// An error about a key: the `--set` argument that gave it, else the model card that
    /// filled it, else the file.
    pub fn blame(&self, e: ConfigError) -> ConfigError {
        self.origin.blame(e)
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |p| before.len() - p - 1)
        + 1;
    (line, col)
}

/// A serde message in the user's words: no Rust type names, no repeated key.
fn plain_message(m: &str) -> String {
    let mut m = m.trim().replace('\n', " ");
    if let Some(i) = m.rfind(" in `") {
        if m.ends_with('`') {
            m.truncate(i);
        }
    }
    for (from, to) in [
        ("expected usize", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u8", "expected a whole number >= 0"),
        ("expected i64", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("invalid type: sequence", "invalid type: an array"),
        ("invalid type: map", "invalid type: a table"),
    ] {
        m = m.replace(from, to);
    }
    m
}

fn read_table(path: &Path) -> Result<Table, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
        file: path.to_path_buf(),
        reason: crate::error::plain_io(&e),
    })?;
    if text
        .lines()
        .all(|l| l.trim().is_empty() || l.trim_start().starts_with('#'))
    {
        return Err(ConfigError::Key {
            file: path.to_path_buf(),
            key: "(file)".into(),
            message: "the file is empty (an ensemble needs [scene], [model] and [time]; see ensembles/ for examples)".into(),
        });
    }
    text.parse::<Table>().map_err(|e| {
        let (line, column) = e.span().map_or((0, 0), |s| line_col(&text, s.start));
        ConfigError::Syntax {
            file: path.to_path_buf(),
            line,
            column,
            message: e.message().trim().replace('\n', " "),
        }
    })
}

/// Parse a `--set` value as a TOML value; bare words become strings.
fn parse_value(raw: &str) -> Value {
    let doc = format!("v = {raw}");
    match doc.parse::<Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(raw.to_string())),
        Err(_) => Value::String(raw.to_string()),
    }
}

/// Keys of which a file may give one or the other, not both: a `--set` of one replaces
/// the file's other.
const ALTERNATIVES: [(&str, &str); 2] = [
    ("scene.reynolds", "scene.body_force"),
    // The background pressure in the momentum, or the transport velocity's (issue 20).
    ("scene.background_pressure", "scene.transport_pressure"),
];

/// The dotted keys the command line set, each with its `KEY=VALUE` argument.
type SetKeys = Vec<(String, String)>;

/// Apply every `--set` to `root`: the dotted keys set, with their arguments, and the notes
/// on alternative keys the command line replaced.
fn apply_sets(root: &mut Table, sets: &[String]) -> Result<(SetKeys, Vec<String>), ConfigError> {
    let mut keys = Vec::new();
    for s in sets {
        apply_set(root, s)?;
        let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k).trim();
        keys.push((key.to_string(), s.clone()));
    }
    let given = |k: &str| keys.iter().any(|(key, _)| key == k);
    let mut notes = Vec::new();
    for (a, b) in ALTERNATIVES {
        for (set, other) in [(a, b), (b, a)] {
            let (table, leaf) = other.split_once('.').expect("a dotted key");
            if given(set) && !given(other) {
                let removed = root
                    .get_mut(table)
                    .and_then(Value::as_table_mut)
                    .and_then(|t| t.remove(leaf));
                if removed.is_some() {
                    notes.push(format!("--set {set} replaces the file's {other}"));
                }
            }
        }
    }
    Ok((keys, notes))
}

/// An error about a key the command line set names `--set KEY=VALUE`, not the file.
fn blame_set(e: ConfigError, keys: &[(String, String)]) -> ConfigError {
    let arg = |key: &str| {
        keys.iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, a)| a.clone())
    };
    match e {
        ConfigError::Key {
            ref key,
            ref message,
            ..
        } => match arg(key) {
            Some(arg) => ConfigError::Set {
                arg,
                message: message.clone(),
            },
            None => e,
        },
        ConfigError::Range {
            ref key,
            ref value,
            ref allowed,
            ..
        } => match arg(key) {
            Some(arg) => {
                // The value is said again only when it is not the argument's own.
                let raw = arg.split_once('=').map_or("", |(_, v)| v.trim());
                let message = if value.trim() == raw {
                    format!("allowed {allowed}")
                } else {
                    format!("{value}: allowed {allowed}")
                };
                ConfigError::Set { arg, message }
            }
            None => e,
        },
        other => other,
    }
}

fn apply_set(root: &mut Table, arg: &str) -> Result<(), ConfigError> {
    let (key, raw) = arg.split_once('=').ok_or_else(|| ConfigError::Set {
        arg: arg.to_string(),
        message: "expected KEY=VALUE, e.g. --set time.end=500".into(),
    })?;
    let parts: Vec<&str> = key.trim().split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ConfigError::Set {
            arg: arg.to_string(),
            message: "empty key segment".into(),
        });
    }
    let mut table = root;
    for p in &parts[..parts.len() - 1] {
        let entry = table
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        table = entry.as_table_mut().ok_or_else(|| ConfigError::Set {
            arg: arg.to_string(),
            message: format!("`{p}` is not a table"),
        })?;
    }
    table.insert(parts[parts.len() - 1].to_string(), parse_value(raw.trim()));
    Ok(())
}

/// Load, merge, override, deserialise and validate an ensemble spec.
pub fn load(path: &Path, sets: &[String]) -> Result<Parsed, ConfigError> {
    let mut root = read_table(path)?;
    // Overrides first, so that `--set model.card=...` chooses the card and every
    // `--set model.*` key wins over the card's.
    let (keys, notes) = apply_sets(&mut root, sets)?;
    let mut origin = Origin {
        sets: keys,
        card: None,
    };
    // Model card: its keys fill in what the ensemble's [model] and the overrides leave
    // unset. A card describes one variant: when [model] or `--set model.variant` asks for
    // another, the card does not apply (that variant's defaults do) and is dropped from the
    // resolved configuration.
    let card = root
        .get("model")
        .and_then(|m| m.get("card"))
        .and_then(|c| c.as_str())
        .map(str::to_string);
    if let Some(card) = card {
        let base = path.parent().unwrap_or(Path::new("."));
        let card_path = base.join(&card);
        let card_table = match read_table(&card_path) {
            Err(ConfigError::Read { reason, .. }) => {
                return Err(ConfigError::Range {
                    file: path.to_path_buf(),
                    key: "model.card".into(),
                    value: format!("\"{card}\""),
                    allowed: format!(
                        "a readable model card; card paths are relative to the ensemble file's directory ({}), and {} gives: {reason}",
                        if base.as_os_str().is_empty() { ".".into() } else { base.display().to_string() },
                        card_path.display()
                    ),
                })
            }
            other => other?,
        };
        let model = root
            .get_mut("model")
            .and_then(Value::as_table_mut)
            .expect("model table holds the card key");
        let other_variant = matches!(
            (model.get("variant"), card_table.get("variant")),
            (Some(a), Some(b)) if a != b
        );
        if other_variant {
            model.remove("card");
        } else {
            let mut filled = Vec::new();
            fill_from_card(model, card_table, "model", &mut filled);
            origin.card = Some((card_path, filled));
        }
    }
    finish(root, path, notes)
        .map(|p| p.keeping(origin.clone()))
        .map_err(|e| origin.blame(e))
}

/// Fill the keys of `model` (at dotted path `at`) that it leaves unset from the card's
/// `card`, table by table: a nested table (`[frequency]`) the ensemble or `--set` gives in
/// part keeps the card's other keys. `filled` collects the dotted keys the card gave.
fn fill_from_card(model: &mut toml::Table, card: toml::Table, at: &str, filled: &mut Vec<String>) {
    for (k, v) in card {
        let key = format!("{at}.{k}");
        match (model.get_mut(&k), v) {
            (None, v) => {
                filled.push(key);
                model.insert(k, v);
            }
            (Some(Value::Table(mine)), Value::Table(theirs)) => {
                fill_from_card(mine, theirs, &key, filled)
            }
            _ => {}
        }
    }
}

/// Load a resolved configuration (a run's or checkpoint's `config`, its card already
/// merged, so not read again) with overrides; errors name `origin`.
pub fn load_text(text: &str, origin: &Path, sets: &[String]) -> Result<Parsed, ConfigError> {
    let mut root: Table = text
        .parse()
        .map_err(|e: toml::de::Error| ConfigError::Key {
            file: origin.to_path_buf(),
            key: "(file)".into(),
            message: format!("its configuration does not parse: {}", e.message()),
        })?;
    // `model.card` stays (as in the run it came from) but is not read: its keys are merged.
    let (keys, notes) = apply_sets(&mut root, sets)?;
    let from = Origin {
        sets: keys,
        card: None,
    };
    finish(root, origin, notes)
        .map(|p| p.keeping(from.clone()))
        .map_err(|e| from.blame(e))
}

/// Deserialise and validate the merged table.
fn finish(root: Table, path: &Path, notes: Vec<String>) -> Result<Parsed, ConfigError> {
    // SPH numerics left the model card: say where they went.
    for key in ["viscous_form", "wall_beta_max"] {
        if root.get("model").and_then(|m| m.get(key)).is_some() {
            return Err(ConfigError::Key {
                file: path.to_path_buf(),
                key: format!("model.{key}"),
                message: format!(
                    "SPH numerics are scene keys: write it as scene.{key} (the model card holds the turbulence model only)"
                ),
            });
        }
    }
    let value = Value::Table(root.clone());
    let spec: EnsembleSpec = serde_path_to_error::deserialize(value).map_err(|e| {
        let mut key = e.path().to_string();
        let mut message = plain_message(&e.into_inner().to_string());
        // `missing field `end`` at `time` reads better as `time.end`: missing.
        if let Some(field) = message
            .strip_prefix("missing field `")
            .and_then(|m| m.strip_suffix('`'))
        {
            let table = key == ".";
            key = if table {
                field.to_string()
            } else {
                format!("{key}.{field}")
            };
            message = if table {
                format!("missing: the ensemble needs a [{field}] table")
            } else {
                "missing (required)".into()
            };
        }
        // A value of the wrong type: say what the key allows (the configuration
        // reference's range), not only the type the parser wanted.
        if message.starts_with("invalid type") || message.starts_with("invalid value") {
            if let Some(k) = super::reference::KEYS.iter().find(|k| k.key == key) {
                message = format!("{message}; allowed {}", k.allowed());
            }
        }
        ConfigError::Key {
            file: path.to_path_buf(),
            key,
            message,
        }
    })?;
    super::validate::validate(&spec, path)?;
    let toml = toml::to_string(&root).expect("a parsed table serialises");
    Ok(Parsed {
        path: path.to_path_buf(),
        toml,
        spec,
        notes,
        origin: Origin::default(),
    })
}

impl Parsed {
    fn keeping(mut self, origin: Origin) -> Self {
        self.origin = origin;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_values_parse_as_toml() {
        assert_eq!(parse_value("500"), Value::Integer(500));
        assert_eq!(parse_value("2.5e-3"), Value::Float(2.5e-3));
        assert_eq!(
            parse_value("[1, 2]"),
            Value::Array(vec![Value::Integer(1), Value::Integer(2)])
        );
        assert_eq!(
            parse_value("consistent"),
            Value::String("consistent".into())
        );
        let mut t = Table::new();
        apply_set(&mut t, "time.end=500").unwrap();
        assert_eq!(t["time"]["end"], Value::Integer(500));
        assert!(apply_set(&mut t, "novalue").is_err());
    }

    #[test]
    fn line_and_column_are_one_based() {
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
        assert_eq!(line_col("ab", 0), (1, 1));
    }
}
