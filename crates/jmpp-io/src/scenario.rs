//! Scenario files (TOML). Every key of [`jmpp_core::sim::simulation::Scenario`] must be given; an
//! unknown key is an error naming its line. See `scenarios/paper.toml` for the full form.

use crate::error::{InputError, Problem};
use jmpp_core::sim::simulation::Scenario;
use std::path::Path;

/// Parse and validate a scenario from TOML text; `path` names the source in errors.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario, InputError> {
    let scenario: Scenario = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() as u64 + 1);
        // The messages of the toml crate quote the input (an unknown key, a bad value): at
        // most ~100 bytes of it reach the error.
        let message = e.message().to_string();
        let field = message
            .split('`')
            .nth(1)
            .filter(|_| message.contains("field"))
            .map(crate::byte_lines::quote);
        let message = match message.split('`').nth(1) {
            Some(quoted) if quoted.len() > 100 => {
                message.replacen(quoted, &crate::byte_lines::quote(quoted), 1)
            }
            _ => message,
        };
        InputError::new(
            path,
            line,
            field.as_deref(),
            Problem::InvalidScenario,
            message,
        )
    })?;
    scenario.validate().map_err(|e| {
        let text_e = e.to_string();
        let field = text_e.split(':').next().unwrap_or("").to_string();
        let key = field.rsplit(['.', ']']).next().unwrap_or("").to_string();
        let line = text
            .lines()
            .position(|l| l.trim_start().starts_with(&key) && !key.is_empty())
            .map(|i| i as u64 + 1);
        InputError::new(path, line, Some(&field), Problem::InvalidScenario, text_e)
    })?;
    Ok(scenario)
}

/// Read a scenario file.
pub fn read_scenario(path: &Path) -> Result<Scenario, InputError> {
    let text = crate::settings_text::read_settings_text(path)?;
    parse_scenario(&text, path)
}

/// The scenario as TOML text (what `jmpp simulate --print-scenario` shows).
pub fn scenario_to_toml(scenario: &Scenario) -> String {
    toml::to_string(scenario).expect("scenario serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An unknown key of 5,000 characters is quoted short (the message echoed it whole).
    #[test]
    fn long_unknown_keys_are_quoted_short() {
        let text = format!("{} = 1\n", "k".repeat(5000));
        let e = parse_scenario(&text, Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 1000, "{} bytes: {e}", e.len());
        assert!(e.contains("unknown field"), "{e}");
    }

    #[test]
    fn paper_scenario_round_trips_through_toml() {
        let s = Scenario::paper();
        let text = scenario_to_toml(&s);
        assert_eq!(parse_scenario(&text, Path::new("p.toml")).unwrap(), s);
    }

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let text = scenario_to_toml(&Scenario::paper()).replacen("steps", "stepz", 1);
        let e = parse_scenario(&text, Path::new("s.toml")).unwrap_err();
        let line = text.lines().position(|l| l.starts_with("stepz")).unwrap() as u64 + 1;
        assert_eq!(e.line, Some(line));
        assert_eq!(e.field.as_deref(), Some("stepz"));
        assert!(e.to_string().contains("unknown field `stepz`"), "{e}");
    }

    #[test]
    fn invalid_value_is_named() {
        let text = scenario_to_toml(&Scenario::paper()).replacen(
            "observation_rate = 1.0",
            "observation_rate = 2.0",
            1,
        );
        let e = parse_scenario(&text, Path::new("s.toml")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("observation_rate"));
        assert!(e.line.is_some());
    }
}

#[cfg(test)]
mod shipped_file {
    use super::*;

    /// `scenarios/paper.toml` stays the built-in `paper` scenario.
    #[test]
    fn shipped_paper_scenario_is_the_builtin_one() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
        assert_eq!(read_scenario(&path).unwrap(), Scenario::paper());
    }

    /// `scenarios/fig10-low-noise.toml` is the built-in `paper` scenario with every noise
    /// divided by 10⁴ (docs/REPRODUCING.md, Fig. 10).
    #[test]
    fn shipped_low_noise_scenario_is_paper_with_smaller_noises() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/fig10-low-noise.toml");
        let mut expected = Scenario::paper();
        expected.name = "fig10-low-noise".into();
        expected.process_noise_position = 1e-4;
        expected.process_noise_velocity = 1e-4;
        expected.measurement_noise = 1e-4;
        assert_eq!(read_scenario(&path).unwrap(), expected);
    }
}

/// The built-in scenario `paper` (Table 1), or the scenario file at `name`.
pub fn load_scenario(name: &str) -> Result<Scenario, InputError> {
    if name == "paper" {
        return Ok(Scenario::paper());
    }
    read_scenario(Path::new(name))
}
