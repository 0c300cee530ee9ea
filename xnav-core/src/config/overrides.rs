//! Overrides layered on a typed config with figment: a profile's `set` map, then `XNAV_…`
//! environment variables, then `--set key.path=value` arguments, in that order.
//!
//! figment cannot read RON's `( … )` structs, so the base value is the already-parsed typed
//! config, serialized into figment's data model; each override is merged on top and the result
//! extracted again with `deny_unknown_fields`, so a mistyped key is an error. Overrides are
//! applied one at a time, so every error names the override that caused it.

use figment::Figment;
use figment::providers::Serialized;
use figment::value::Value;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::error::{ConfigError, ConfigResult, Diagnostic, Origin};
use super::load::SourceFile;
use super::locate::{FieldPath, find_string_literal};

/// Prefix of environment variables that override settings: `XNAV_EVAL__TRIALS_PER_ROBOT=30`
/// sets `eval.trials_per_robot` (double underscores separate path segments).
pub const ENV_PREFIX: &str = "XNAV_";

/// One override: a dotted key path, a value and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted path (`experts.ppo.iterations`).
    pub key: String,
    /// The value.
    pub value: Value,
    /// Where it was written.
    pub origin: Origin,
    /// How the override is shown in a run's provenance (`--set eval.trials_per_robot=30`).
    pub written: String,
}

impl Override {
    /// The key as a field path.
    pub fn path(&self) -> FieldPath {
        FieldPath::from_dotted(&self.key)
    }
}

/// A value written on the command line or in an environment variable: a RON literal
/// (`3`, `1e-3`, `[64, 64]`, `"text"`, `true`); anything that is not one is taken as a string,
/// so enum variants can be written bare (`--set simulation.joints=Impulse`).
pub fn parse_literal(text: &str) -> Value {
    let trimmed = text.trim();
    match ron::from_str::<ron::Value>(trimmed) {
        Ok(ron::Value::Unit) | Err(_) => Value::from(trimmed.to_string()),
        Ok(value) => ron_to_figment(&value).unwrap_or_else(|| Value::from(trimmed.to_string())),
    }
}

/// Converts a RON value (from a `set` map) into figment's data model.
pub fn ron_to_figment(value: &ron::Value) -> Option<Value> {
    value.clone().into_rust::<Value>().ok()
}

fn check_key(key: &str, origin: &Origin) -> ConfigResult<()> {
    let valid = !key.is_empty()
        && key.split('.').all(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if valid {
        Ok(())
    } else {
        Err(ConfigError::single(
            origin.clone(),
            None,
            format!("`{key}` is not a field path; write dotted field names, e.g. `eval.trials_per_robot`"),
        ))
    }
}

/// Parses `--set key.path=value`.
pub fn from_set_argument(argument: &str) -> ConfigResult<Override> {
    let origin = Origin::Cli { argument: argument.to_string() };
    let Some((key, value)) = argument.split_once('=') else {
        return Err(ConfigError::single(origin, None, "expected key.path=value"));
    };
    let key = key.trim();
    check_key(key, &origin)?;
    Ok(Override { key: key.to_string(), value: parse_literal(value), origin, written: format!("--set {argument}") })
}

/// Overrides from `XNAV_…` variables, sorted by name so the order never depends on the process.
pub fn from_environment(vars: impl IntoIterator<Item = (String, String)>) -> ConfigResult<Vec<Override>> {
    let mut vars: Vec<(String, String)> = vars.into_iter().filter(|(k, _)| k.starts_with(ENV_PREFIX)).collect();
    vars.sort();
    vars.into_iter()
        .map(|(name, value)| {
            let key = name[ENV_PREFIX.len()..].to_lowercase().replace("__", ".");
            let origin = Origin::Env { variable: name.clone() };
            check_key(&key, &origin)?;
            Ok(Override { key, value: parse_literal(&value), origin, written: format!("{name}={value}") })
        })
        .collect()
}

/// Overrides from a `set` map in a RON file (a profile or a method variant).
pub fn from_set_map(
    set: &std::collections::BTreeMap<String, ron::Value>,
    file: &SourceFile,
    label: &str,
) -> ConfigResult<Vec<Override>> {
    set.iter()
        .map(|(key, value)| {
            let origin = file.origin_at(find_string_literal(&file.text, key));
            check_key(key, &origin)?;
            let figment_value = ron_to_figment(value).ok_or_else(|| {
                ConfigError::single(origin.clone(), None, format!("the value of {key:?} cannot be used as an override"))
            })?;
            let shown = ron::to_string(value).unwrap_or_default();
            Ok(Override {
                key: key.clone(),
                value: figment_value,
                origin,
                written: format!("{label}: {key} = {shown}"),
            })
        })
        .collect()
}

/// Applies overrides in order, each checked by extracting the typed value again. `prefix` is
/// prepended to every key (the variant tag when `T` is an enum).
pub fn apply<T: Serialize + DeserializeOwned>(base: &T, overrides: &[Override], prefix: &str) -> ConfigResult<T> {
    let mut current = Figment::from(Serialized::defaults(base));
    let mut value: Option<T> = None;
    for o in overrides {
        let key = format!("{prefix}{}", o.key);
        let next = current.clone().merge(Serialized::default(&key, &o.value));
        match next.extract::<T>() {
            Ok(v) => {
                value = Some(v);
                current = next;
            }
            Err(e) => return Err(describe(e, o, prefix)),
        }
    }
    match value {
        Some(v) => Ok(v),
        None => current.extract().map_err(|e| {
            ConfigError::single(
                Origin::Cli { argument: String::new() },
                None,
                format!("internal: a config did not survive its own round trip: {e}"),
            )
        }),
    }
}

fn describe(error: figment::Error, o: &Override, prefix: &str) -> ConfigError {
    let diagnostics = error
        .into_iter()
        .map(|e| {
            let mut at: Vec<&str> = e.path.iter().map(String::as_str).filter(|s| format!("{s}.") != prefix).collect();
            // figment's path ends with the unknown key itself; name its parent.
            if let figment::error::Kind::UnknownField(found, _) = &e.kind
                && at.last() == Some(&found.as_str())
            {
                at.pop();
            }
            let at = at.join(".");
            let message = match &e.kind {
                figment::error::Kind::UnknownField(found, expected) => format!(
                    "unknown field `{found}`{}; expected one of {}",
                    if at.is_empty() { String::new() } else { format!(" in `{at}`") },
                    expected.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
                ),
                figment::error::Kind::UnknownVariant(found, expected) => format!(
                    "unknown variant `{found}`{}; expected one of {}",
                    if at.is_empty() { String::new() } else { format!(" for `{at}`") },
                    expected.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
                ),
                figment::error::Kind::MissingField(field) => {
                    format!(
                        "`{}` is not a field here, or sets part of a value that is not written (missing `{field}`{})",
                        o.key,
                        if at.is_empty() { String::new() } else { format!(" in `{at}`") }
                    )
                }
                kind => {
                    if at.is_empty() {
                        kind.to_string()
                    } else {
                        format!("{kind} for `{at}`")
                    }
                }
            };
            Diagnostic { origin: o.origin.clone(), path: Some(o.path()), message }
        })
        .collect();
    ConfigError { diagnostics }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        rate: f64,
        layers: Vec<usize>,
        mode: Mode,
        limit: Option<f64>,
    }

    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    enum Mode {
        Fast,
        Exact,
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        name: String,
        inner: Inner,
    }

    fn base() -> Outer {
        Outer { name: "a".into(), inner: Inner { rate: 0.5, layers: vec![8], mode: Mode::Fast, limit: None } }
    }

    #[test]
    fn set_arguments_override_numbers_lists_enums_and_options() {
        let overrides = [
            from_set_argument("inner.rate=3").unwrap(),
            from_set_argument("inner.layers=[32, 16]").unwrap(),
            from_set_argument("inner.mode=Exact").unwrap(),
            from_set_argument("inner.limit=2.5").unwrap(),
            from_set_argument("name=\"b c\"").unwrap(),
        ];
        let out = apply(&base(), &overrides, "").unwrap();
        assert_eq!(
            out,
            Outer {
                name: "b c".into(),
                inner: Inner { rate: 3.0, layers: vec![32, 16], mode: Mode::Exact, limit: Some(2.5) }
            }
        );
    }

    #[test]
    fn no_overrides_round_trips_exactly() {
        assert_eq!(apply(&base(), &[], "").unwrap(), base());
    }

    #[test]
    fn a_mistyped_key_is_an_error_naming_the_argument_and_the_valid_fields() {
        let o = from_set_argument("inner.rat=3").unwrap();
        let e = apply(&base(), &[o], "").unwrap_err().to_string();
        assert!(e.starts_with("--set inner.rat=3: inner.rat: unknown field `rat`"), "{e}");
        assert!(e.contains("`rate`, `layers`, `mode`, `limit`"), "{e}");
    }

    #[test]
    fn a_wrong_type_is_an_error() {
        let o = from_set_argument("inner.rate=fast").unwrap();
        let e = apply(&base(), &[o], "").unwrap_err().to_string();
        assert!(e.contains("inner.rate"), "{e}");
        let o = from_set_argument("inner.mode=Slow").unwrap();
        let e = apply(&base(), &[o], "").unwrap_err().to_string();
        assert!(e.contains("unknown variant `Slow`") && e.contains("`Fast`, `Exact`"), "{e}");
    }

    #[test]
    fn environment_variables_map_double_underscores_to_dots_in_name_order() {
        let vars = vec![
            ("XNAV_INNER__RATE".to_string(), "0.25".to_string()),
            ("PATH".to_string(), "/bin".to_string()),
            ("XNAV_INNER__LAYERS".to_string(), "[4]".to_string()),
        ];
        let overrides = from_environment(vars).unwrap();
        assert_eq!(overrides.iter().map(|o| o.key.as_str()).collect::<Vec<_>>(), ["inner.layers", "inner.rate"]);
        let out = apply(&base(), &overrides, "").unwrap();
        assert_eq!(out.inner.rate, 0.25);
        assert_eq!(out.inner.layers, vec![4]);
        let bad = from_environment(vec![("XNAV_INNER__RATEE".to_string(), "1".to_string())]).unwrap();
        let e = apply(&base(), &bad, "").unwrap_err().to_string();
        assert!(e.starts_with("environment variable XNAV_INNER__RATEE: "), "{e}");
    }

    #[test]
    fn malformed_arguments_are_rejected() {
        assert!(from_set_argument("no_equals_sign").is_err());
        assert!(from_set_argument("a..b=1").is_err());
        assert!(from_set_argument("=1").is_err());
    }
}
