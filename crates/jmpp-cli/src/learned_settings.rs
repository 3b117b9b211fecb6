//! The settings a discovered class library was learned with
//! ([`jmpp_io::library::LearnedWith`]): recorded when `jmpp profile --discover` saves the
//! library, applied when a run classifies with it (or starts a discovery from it), and an
//! error when the command line asks for a different value.

use jmpp_args::model::{ModelArgs, UnknownInput};
use jmpp_core::profile::reference_step::{PROFILE_SPACING, REFERENCE_STEP};
use jmpp_io::library::LearnedWith;
use std::collections::BTreeSet;

/// The options given on the command line (clap's argument ids, e.g. `measurement_noise`), as
/// opposed to those left at their defaults.
#[derive(Clone, Debug, Default)]
pub struct GivenOptions(BTreeSet<String>);

impl GivenOptions {
    /// The options of `matches` whose value came from the command line.
    pub fn of(matches: Option<&clap::ArgMatches>) -> Self {
        let Some(m) = matches else {
            return Self::default();
        };
        GivenOptions(
            m.ids()
                .filter(|id| {
                    m.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine)
                })
                .map(|id| id.as_str().to_string())
                .collect(),
        )
    }

    /// Whether the option with argument id `id` was given.
    pub fn has(&self, id: &str) -> bool {
        self.0.contains(id)
    }
}

/// The profile settings of this run, as a library records them.
pub struct RunSettings<'a> {
    pub model: &'a ModelArgs,
    /// `--gate`'s tail probability.
    pub gate: Option<f64>,
    pub min_samples: usize,
    pub max_gap: f64,
    pub keep_repeated: bool,
    pub seed: u64,
}

/// What a library saved by this run records.
pub fn record(run: &RunSettings) -> LearnedWith {
    LearnedWith {
        jmpp_version: env!("CARGO_PKG_VERSION").to_string(),
        profile_spacing_s: PROFILE_SPACING,
        reference_step_s: REFERENCE_STEP,
        measurement_noise: run.model.measurement_noise,
        process_noise_position: run.model.process_noise_position,
        process_noise_velocity: run.model.process_noise_velocity,
        unknown_input: unknown_input_name(run.model.unknown_input),
        input_variance: run.model.input_variance,
        initial_velocity_variance: run.model.initial_velocity_variance,
        gate: run.gate,
        min_samples: run.min_samples,
        max_gap: run.max_gap,
        keep_repeated: run.keep_repeated,
        seed: run.seed,
    }
}

fn unknown_input_name(u: UnknownInput) -> String {
    clap::ValueEnum::to_possible_value(&u)
        .expect("every treatment has a name")
        .get_name()
        .to_string()
}

/// The settings of this run that a library's record replaces, each mutable.
pub struct RunSettingsMut<'a> {
    pub model: &'a mut ModelArgs,
    /// `--gate`, or `None` for a command without a gate (a library learned with one is then
    /// an error).
    pub gate: Option<&'a mut Option<f64>>,
    pub min_samples: &'a mut usize,
    pub max_gap: &'a mut f64,
    pub keep_repeated: &'a mut bool,
    pub seed: &'a mut u64,
}

/// Apply the settings `learned` (the record of the library file `library`) to this run: each
/// setting takes the library's value; one given on the command line with another value is an
/// error that names the option and both values. A library of other profile constants (another
/// version's spacing or reference step) is an error too: its centres are in other features.
pub fn apply(
    learned: &LearnedWith,
    library: &str,
    given: &GivenOptions,
    run: RunSettingsMut,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        learned.profile_spacing_s == PROFILE_SPACING && learned.reference_step_s == REFERENCE_STEP,
        "{library}: learned by jmpp {} with acceleration samples {} s apart scaled to {} s; this \
         version uses {PROFILE_SPACING} s and {REFERENCE_STEP} s, so its features are not the \
         library's: learn the classes again with this version",
        learned.jmpp_version,
        learned.profile_spacing_s,
        learned.reference_step_s
    );
    let conflict = Conflicts { library, given };
    let m = run.model;
    conflict.take(
        "measurement_noise",
        &mut m.measurement_noise,
        &learned.measurement_noise,
    )?;
    conflict.take(
        "process_noise_position",
        &mut m.process_noise_position,
        &learned.process_noise_position,
    )?;
    conflict.take(
        "process_noise_velocity",
        &mut m.process_noise_velocity,
        &learned.process_noise_velocity,
    )?;
    let treatment = <UnknownInput as clap::ValueEnum>::from_str(&learned.unknown_input, false)
        .map_err(|_| {
            anyhow::anyhow!(
                "{library}: learned_with.unknown_input '{}' is not one of folded, estimated",
                learned.unknown_input
            )
        })?;
    conflict.take("unknown_input", &mut m.unknown_input, &treatment)?;
    conflict.take(
        "input_variance",
        &mut m.input_variance,
        &learned.input_variance,
    )?;
    conflict.take(
        "initial_velocity_variance",
        &mut m.initial_velocity_variance,
        &learned.initial_velocity_variance,
    )?;
    anyhow::ensure!(
        m.prior_mean.is_none(),
        "--prior-mean: {library} was learned with each track starting from its own first \
         measurement; a prior state for every track would change their profiles"
    );
    match run.gate {
        Some(gate) => conflict.take("gate", gate, &learned.gate)?,
        None => anyhow::ensure!(
            learned.gate.is_none(),
            "{library}: learned with --gate {}, which this command does not apply; classify \
             with `jmpp profile --classes {library}`",
            learned.gate.expect("checked")
        ),
    }
    conflict.take("min_samples", run.min_samples, &learned.min_samples)?;
    conflict.take("max_gap", run.max_gap, &learned.max_gap)?;
    conflict.take("keep_repeated", run.keep_repeated, &learned.keep_repeated)?;
    conflict.take("seed", run.seed, &learned.seed)?;
    Ok(())
}

/// [`apply`] the record of a discovered library file `library`, or say on stderr that a file
/// from before version 3 records none and this run's settings apply.
pub fn apply_record(
    learned: Option<&LearnedWith>,
    library: &str,
    given: &GivenOptions,
    run: RunSettingsMut,
) -> anyhow::Result<()> {
    match learned {
        Some(learned) => apply(learned, library, given, run),
        None => {
            eprintln!(
                "{library}: the file does not record the settings its classes were learned \
                 with (library format version 2 or older); this run's settings apply"
            );
            Ok(())
        }
    }
}

/// A value as the command line writes it.
trait AsOption {
    fn as_option(&self) -> String;
}

/// Numbers as `Display` writes them.
macro_rules! displayed_as_option {
    ($($t:ty),*) => {$(
        impl AsOption for $t {
            fn as_option(&self) -> String {
                self.to_string()
            }
        }
    )*};
}

displayed_as_option!(f64, usize, u64);

impl AsOption for bool {
    fn as_option(&self) -> String {
        if *self { "given" } else { "not given" }.to_string()
    }
}

impl AsOption for Option<f64> {
    fn as_option(&self) -> String {
        self.map_or_else(|| "none".to_string(), |v| v.to_string())
    }
}

impl AsOption for UnknownInput {
    fn as_option(&self) -> String {
        unknown_input_name(*self)
    }
}

struct Conflicts<'a> {
    library: &'a str,
    given: &'a GivenOptions,
}

impl Conflicts<'_> {
    /// Set `current` to `learned`, unless the command line gave option `id` another value.
    fn take<T: PartialEq + Clone + AsOption>(
        &self,
        id: &str,
        current: &mut T,
        learned: &T,
    ) -> anyhow::Result<()> {
        if current != learned {
            anyhow::ensure!(
                !self.given.has(id),
                "--{}: {} conflicts with {}, whose classes were learned with {}; leave the \
                 option out (the library's settings apply) or learn the classes again",
                id.replace('_', "-"),
                current.as_option(),
                self.library,
                learned.as_option()
            );
            *current = learned.clone();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        model: ModelArgs,
        #[arg(long)]
        gate: Option<f64>,
        #[arg(long, default_value_t = 10)]
        min_samples: usize,
        #[arg(long, default_value_t = 600.0)]
        max_gap: f64,
        #[arg(long)]
        keep_repeated: bool,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    }

    fn parse(args: &[&str]) -> (Cli, GivenOptions) {
        use clap::{CommandFactory, FromArgMatches};
        let m =
            Cli::command().get_matches_from(std::iter::once("jmpp").chain(args.iter().copied()));
        (
            Cli::from_arg_matches(&m).unwrap(),
            GivenOptions::of(Some(&m)),
        )
    }

    /// What a library learned with `c`'s settings records.
    fn recorded(c: &Cli) -> LearnedWith {
        record(&RunSettings {
            model: &c.model,
            gate: c.gate,
            min_samples: c.min_samples,
            max_gap: c.max_gap,
            keep_repeated: c.keep_repeated,
            seed: c.seed,
        })
    }

    fn learned_by(args: &[&str]) -> LearnedWith {
        recorded(&parse(args).0)
    }

    /// [`apply`] to `c`, as a command with a gate (`with_gate`) or without.
    fn apply_to(
        c: &mut Cli,
        learned: &LearnedWith,
        given: &GivenOptions,
        with_gate: bool,
    ) -> anyhow::Result<()> {
        apply(
            learned,
            "lib.json",
            given,
            RunSettingsMut {
                model: &mut c.model,
                gate: with_gate.then_some(&mut c.gate),
                min_samples: &mut c.min_samples,
                max_gap: &mut c.max_gap,
                keep_repeated: &mut c.keep_repeated,
                seed: &mut c.seed,
            },
        )
    }

    /// Defaults take the library's values; the same value given again is fine; another value
    /// given is an error naming the option, both values and the file.
    #[test]
    fn the_library_settings_apply_and_a_conflict_is_an_error() {
        let learned = learned_by(&[
            "--measurement-noise",
            "100",
            "--gate",
            "0.001",
            "--keep-repeated",
            "--seed",
            "7",
        ]);
        let (mut c, given) = parse(&[]);
        apply_to(&mut c, &learned, &given, true).unwrap();
        assert_eq!(c.model.measurement_noise, 100.0);
        assert_eq!(c.gate, Some(0.001));
        assert!(c.keep_repeated);
        assert_eq!(c.seed, 7);
        assert_eq!(recorded(&c), learned);
        let (mut same, given) = parse(&["--measurement-noise", "100"]);
        apply_to(&mut same, &learned, &given, true).unwrap();
        let (mut other, given) = parse(&["--measurement-noise", "1"]);
        let e = apply_to(&mut other, &learned, &given, true)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--measurement-noise: 1 conflicts with lib.json")
                && e.contains("learned with 100"),
            "{e}"
        );
        let (mut other, given) = parse(&["--gate", "0.01"]);
        let e = apply_to(&mut other, &learned, &given, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--gate: 0.01 conflicts"), "{e}");
    }

    /// A command without a gate refuses a library learned with one; other profile constants
    /// are refused whatever the options.
    #[test]
    fn what_cannot_be_applied_is_refused() {
        let learned = learned_by(&["--gate", "0.001"]);
        let (mut c, given) = parse(&[]);
        let e = apply_to(&mut c, &learned, &given, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("learned with --gate 0.001"), "{e}");
        let mut old = learned_by(&[]);
        old.profile_spacing_s = 5.0;
        let e = apply_to(&mut c, &old, &given, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("learn the classes again"), "{e}");
    }
}
