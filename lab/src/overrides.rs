//! Overrides of a [`RunConfig`] by dotted paths into its JSON
//! (`utree.alpha`, `utree.split.min_side`, `sarsa.bins`): what the suite's
//! `--set` and the Python package's `config=` apply.

use crate::api::RunConfig;

/// `cfg` with every `(path, value)` of `sets` applied in order: `path` is a
/// dotted path into the JSON of [`RunConfig`], and its last part is set to
/// `value` (an existing field, or a new key of an object that takes one,
/// such as an optional field left out). The result is checked by
/// deserialising it, so a value of the wrong type is an error that names
/// the field. Shaping ([`RunConfig::potential`], not serialised) is kept.
pub fn apply(cfg: &RunConfig, sets: &[(String, serde_json::Value)]) -> Result<RunConfig, String> {
    let mut v = serde_json::to_value(cfg).map_err(|e| e.to_string())?;
    for (path, value) in sets {
        let parts: Vec<&str> = path.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(format!("`{path}`: use a dotted path such as `utree.alpha`"));
        }
        let mut node = &mut v;
        for (i, p) in parts.iter().enumerate() {
            let obj = node
                .as_object_mut()
                .ok_or_else(|| format!("`{path}`: `{}` is not a section", parts[..i].join(".")))?;
            if i + 1 == parts.len() {
                let existed = obj.contains_key(*p);
                let fields: Vec<String> = obj.keys().cloned().collect();
                obj.insert(p.to_string(), value.clone());
                let parsed = serde_json::from_value::<RunConfig>(v.clone())
                    .map_err(|e| format!("invalid parameter `{path}` = {value}: {}", plain(&e.to_string())))?;
                // A key serde does not know would be dropped without a word.
                let back = serde_json::to_value(&parsed).map_err(|e| e.to_string())?;
                if !existed && back.pointer(&format!("/{}", parts.join("/"))).is_none() {
                    return Err(format!("`{path}`: no field `{p}` here; the fields are {fields:?}"));
                }
                break;
            }
            if !obj.get(*p).is_some_and(|n| n.is_object()) {
                let sections: Vec<&String> = obj.iter().filter(|(_, n)| n.is_object()).map(|(k, _)| k).collect();
                return Err(format!(
                    "`{path}`: no section `{p}`; the sections here are {sections:?}"
                ));
            }
            node = &mut obj[*p];
        }
    }
    let mut out: RunConfig = serde_json::from_value(v).map_err(|e| format!("{e}"))?;
    out.potential = cfg.potential.clone();
    Ok(out)
}

/// A serde message with Rust's integer type names said as ranges
/// (`expected u8` becomes `expected an integer from 0 to 255`).
fn plain(msg: &str) -> String {
    const RANGES: [(&str, &str); 6] = [
        ("expected u8", "expected an integer from 0 to 255"),
        ("expected u16", "expected an integer from 0 to 65535"),
        ("expected u32", "expected an integer from 0 to 4294967295"),
        ("expected u64", "expected an integer >= 0"),
        ("expected usize", "expected an integer >= 0"),
        ("expected f64", "expected a number"),
    ];
    let mut out = msg.to_string();
    for (rust, said) in RANGES {
        // Whole words only: `u8` must not match inside `u8x4`.
        if let Some(i) = out.find(rust) {
            let end = i + rust.len();
            if !out[end..].starts_with(|c: char| c.is_ascii_alphanumeric()) {
                out.replace_range(i..end, said);
            }
        }
    }
    out
}

/// `path=value` as [`apply`] takes it: the value parsed as JSON, or kept
/// as a string when it is not JSON (`method=sands`).
pub fn parse(s: &str) -> Result<(String, serde_json::Value), String> {
    let (path, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: use path=value, e.g. utree.alpha=0.2"))?;
    let value = serde_json::from_str(value).unwrap_or_else(|_| serde_json::Value::String(value.to_string()));
    Ok((path.trim().to_string(), value))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::Method;

    #[test]
    fn a_nested_field_is_set_and_others_kept() {
        let cfg = RunConfig::new(Method::Sands, 100, 3);
        let out = apply(
            &cfg,
            &[parse("utree.alpha=0.25").unwrap(), parse("sarsa.bins=4").unwrap()],
        )
        .unwrap();
        assert_eq!(out.utree.alpha, 0.25);
        assert_eq!(out.sarsa.bins, 4);
        assert_eq!(out.seed, 3);
        assert_eq!(out.utree.gamma, cfg.utree.gamma);
    }

    #[test]
    fn bad_paths_and_types_are_named() {
        let cfg = RunConfig::new(Method::Sands, 100, 3);
        let e = apply(&cfg, &[parse("utree.alhpa=0.2").unwrap()]).unwrap_err();
        assert!(e.contains("no field `alhpa`"), "{e}");
        let e = apply(&cfg, &[parse("utree.nope.x=1").unwrap()]).unwrap_err();
        assert!(e.contains("no section `nope`"), "{e}");
        let e = apply(&cfg, &[parse("utree.alpha=\"fast\"").unwrap()]).unwrap_err();
        assert!(e.starts_with("invalid parameter `utree.alpha`"), "{e}");
        assert!(parse("utree.alpha").is_err());
        let e = apply(&cfg, &[("utree..alpha".into(), serde_json::json!(1))]).unwrap_err();
        assert!(e.contains("dotted path"), "{e}");
    }

    #[test]
    fn an_integer_out_of_its_type_is_said_as_a_range() {
        let cfg = RunConfig::new(Method::Sands, 100, 3);
        let e = apply(&cfg, &[parse("utree.sample_steps=500").unwrap()]).unwrap_err();
        assert!(e.contains("expected an integer from 0 to 255"), "{e}");
        let e = apply(&cfg, &[parse("sarsa.bins=-1").unwrap()]).unwrap_err();
        assert!(e.contains("expected an integer >= 0") && !e.contains("usize"), "{e}");
        assert_eq!(plain("expected u8x4"), "expected u8x4");
    }
}
