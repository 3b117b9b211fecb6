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

/// The scenario as TOML text.
pub fn scenario_to_toml(scenario: &Scenario) -> String {
    toml::to_string(scenario).expect("scenario serialises")
}

/// What each key of a scenario file means, for [`scenario_to_commented_toml`]: `(key, top
/// level?, comment)`. Keys of a class prior repeat per channel; they are explained once.
const KEY_COMMENTS: [(&str, bool, &str); 18] = [
    ("name", true, "name for reports"),
    ("steps", true, "steps per track"),
    ("dt", true, "time step (s)"),
    ("process_noise_position", true, "process noise Q: variance per position axis per step (m²; the paper's R)"),
    ("process_noise_velocity", true, "process noise Q: variance per velocity axis per step ((m/s)²)"),
    ("measurement_noise", true, "measurement noise R: variance per axis (m²; the paper's Q)"),
    ("initial_speed", true, "initial speed (m/s); the heading is uniform in [0, 2π)"),
    ("start_half_width", true, "start positions uniform in [-h, h] per axis (m)"),
    ("observation_rate", true, "probability r that a step's observation is present"),
    ("dimensions", true, "\"3d\", or \"2d\" for horizontal movers"),
    ("gamma", true, "how a prior's gamma = [α, β] reads: \"shape_scale\" (mean αβ) or \"shape_rate\" (mean α/β)"),
    ("bound", true, "optional: objects reflect off the walls of [-b, b] per axis (m)"),
    ("objects", false, "objects of this class"),
    ("formation", false, "optional: the class's objects share one profile, heading and pulse sequence"),
    ("beta", false, "Beta(a, b) prior of the pulse probability λ per step"),
    ("gamma", false, "Gamma prior of the pulse precision 1/σ² (read as the top-level gamma says)"),
    ("mean", false, "class mean μ_c of the pulse mean"),
    ("shrinkage", false, "n: the pulse mean is Normal(μ_c, σ²/n) given σ²"),
];

/// [`scenario_to_toml`] with a comment on what each key means (what `jmpp simulate
/// --print-scenario` shows, a template to edit).
pub fn scenario_to_commented_toml(scenario: &Scenario) -> String {
    let mut out = String::from(
        "# A jmpp scenario (jmpp simulate --scenario FILE). Every setting below is required\n\
         # unless marked optional; units are SI. Each [[classes]] block is one class: its name,\n\
         # its object count and its prior Ψ_c on the three channels of the input pulses\n\
         # (speed in m/s per step, heading in rad per step, vertical in m/s per step).\n",
    );
    let mut explained = [false; KEY_COMMENTS.len()];
    let mut top = true;
    for line in scenario_to_toml(scenario).lines() {
        if line.starts_with('[') {
            top = false;
        }
        let key = line.split(" = ").next().unwrap_or("");
        let found = KEY_COMMENTS
            .iter()
            .position(|(k, level, _)| *k == key && *level == top);
        match found {
            Some(i) if !explained[i] => {
                explained[i] = true;
                out.push_str(&format!("{line:<28} # {}\n", KEY_COMMENTS[i].2));
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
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

    /// The commented template parses back to the same scenario, and explains every top-level
    /// key and every key of a class once.
    #[test]
    fn commented_template_round_trips_and_explains_every_key() {
        let s = Scenario::paper();
        let text = scenario_to_commented_toml(&s);
        assert_eq!(parse_scenario(&text, Path::new("p.toml")).unwrap(), s);
        for line in scenario_to_toml(&s).lines() {
            if let Some((key, _)) = line.split_once(" = ") {
                assert!(
                    text.lines()
                        .any(|l| l.starts_with(key) && l.contains(" # ")),
                    "{key} has no comment"
                );
            }
        }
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
