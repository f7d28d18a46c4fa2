//! `aeuav-cli config defaults`: the tracker's whole default configuration as TOML, every field
//! with its doc comment (its meaning, unit and default) above it, as `--config` reads it.
//!
//! The comments are the doc comments of `fsft_core`'s configuration types, read from their
//! source, which `fsft_core::SECTION_SOURCES` includes at build time (`include_str!` inside
//! fsft-core, so each crate packages alone), so they cannot drift from the types; a test checks
//! that every field of the defaults finds its comment.

use std::fmt::Write as _;
use std::io::Write as _;

use anyhow::{Context, bail};
use fsft_core::TrackerConfig;

use crate::cli::{ConfigArgs, ConfigCommand};

/// Each TOML section of `TrackerConfig`, the type behind it and that type's source (from
/// `fsft_core`, which includes its own files: a crate may only include what it packages).
const SECTIONS: [(&str, &str, &str); 9] = fsft_core::SECTION_SOURCES;

/// Runs `config`.
pub fn run(args: &ConfigArgs) -> anyhow::Result<()> {
    match &args.command {
        ConfigCommand::Defaults { variant } => {
            let config = TrackerConfig::variant(*variant);
            let text = if crate::ui::json() {
                serde_json::to_string_pretty(&config)? + "\n"
            } else {
                documented_toml(&config, variant.name())?
            };
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())?;
            out.flush()?;
            Ok(())
        }
    }
}

/// `config` as TOML, each section and field under its doc comment.
///
/// # Errors
/// A field whose doc comment is not found (the source and the serialized names disagree).
pub fn documented_toml(config: &TrackerConfig, variant: &str) -> anyhow::Result<String> {
    let value = toml::Value::try_from(config).context("the configuration as TOML")?;
    let toml::Value::Table(root) = value else {
        bail!("the configuration is not a TOML table")
    };
    let mut out = format!(
        "# The FSFT tracker's configuration: every parameter with its unit and default\n\
         # (`aeuav-cli config defaults{}`). Missing fields take their defaults, so a file\n\
         # passed to `--config` need only hold what it changes.\n",
        if variant == "full" {
            String::new()
        } else {
            format!(" --variant {variant}")
        }
    );
    for (section, table) in &root {
        let toml::Value::Table(fields) = table else {
            bail!("section {section} is not a table")
        };
        let Some(&(_, struct_name, source)) = SECTIONS.iter().find(|(s, ..)| s == section) else {
            bail!("no source for the section [{section}]")
        };
        out.push('\n');
        if let Some(doc) = field_doc(SECTIONS[0].2, "TrackerConfig", section) {
            comment(&mut out, &doc);
        }
        let _ = writeln!(out, "[{section}]");
        for (field, value) in fields {
            let doc = field_doc(source, struct_name, field).with_context(|| {
                format!("no doc comment for {section}.{field} in {struct_name}")
            })?;
            comment(&mut out, &doc);
            let mut line = toml::map::Map::new();
            line.insert(field.clone(), value.clone());
            out.push_str(&toml::to_string(&toml::Value::Table(line))?);
        }
    }
    Ok(out)
}

fn comment(out: &mut String, doc: &str) {
    for line in doc.lines() {
        if line.is_empty() {
            out.push_str("#\n");
        } else {
            let _ = writeln!(out, "# {line}");
        }
    }
}

/// The doc comment of `field` in `pub struct name { … }` of `source`, its lines joined with
/// newlines; `None` when the struct or field is not there.
fn field_doc(source: &str, name: &str, field: &str) -> Option<String> {
    let start = source.find(&format!("pub struct {name} {{"))?;
    let body = &source[start..];
    let body = &body[..body.find("\n}")?];
    let mut doc: Vec<&str> = Vec::new();
    for line in body.lines().skip(1) {
        let line = line.trim();
        if let Some(text) = line.strip_prefix("///") {
            doc.push(text.strip_prefix(' ').unwrap_or(text));
        } else if line.starts_with("#[") || line.starts_with("//") {
            // attributes and plain comments between a doc and its field
        } else if let Some(rest) = line.strip_prefix("pub ") {
            if rest.split(':').next().map(str::trim) == Some(field) {
                return Some(doc.join("\n"));
            }
            doc.clear();
        } else {
            doc.clear();
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_field_has_its_doc_and_the_text_reads_back() {
        let config = TrackerConfig::default();
        let text = documented_toml(&config, "full").unwrap();
        let back: TrackerConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, config);
        assert!(text.contains("[kalman]\n"), "{text}");
        assert!(
            text.contains(
                "# Measurement standard deviation, px. Default 2.\nmeasurement_std_px = 2.0\n"
            ),
            "{text}"
        );
    }

    #[test]
    fn the_template_reseed_reads_its_names_and_the_booleans_it_once_was() {
        use fsft_core::TemplateReseed;
        let read = |v: &str| {
            toml::from_str::<TrackerConfig>(&format!("[slow_path]\nreseed_template = {v}\n"))
                .map(|c| c.slow_path.reseed_template)
        };
        assert_eq!(read("\"always\"").unwrap(), TemplateReseed::Always);
        assert_eq!(
            read("\"fast-targets\"").unwrap(),
            TemplateReseed::FastTargets
        );
        assert_eq!(read("\"never\"").unwrap(), TemplateReseed::Never);
        assert_eq!(read("true").unwrap(), TemplateReseed::Always);
        assert_eq!(read("false").unwrap(), TemplateReseed::Never);
        let err = read("\"sometimes\"").unwrap_err().to_string();
        assert!(
            err.contains("sometimes") && err.contains("fast-targets"),
            "{err}"
        );
        let err = read("1").unwrap_err().to_string();
        assert!(
            err.contains("invalid type") && err.contains("a boolean"),
            "{err}"
        );
    }

    #[test]
    fn the_paper_variant_reads_back_as_itself() {
        let config = TrackerConfig::paper();
        let back: TrackerConfig =
            toml::from_str(&documented_toml(&config, "paper").unwrap()).unwrap();
        assert_eq!(back, config);
    }
}
