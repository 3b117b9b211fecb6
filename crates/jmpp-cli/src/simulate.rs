//! `jmpp simulate`: the generative model of section III into observation and truth files.

use crate::wording::counted;
use clap::Args;
use jmpp_args::output::{print_json, Format};
use jmpp_core::sim::simulation::simulate;
use jmpp_io::scenario::{load_scenario, scenario_to_commented_toml};
use jmpp_io::states::write_simulation;
use std::path::PathBuf;

/// Arguments of `jmpp simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// `paper` (Table 1 with the notes' readings) or a scenario TOML file.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Random seed; the same seed gives the same files, bit for bit.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Override the scenario's observation rate r.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Override the number of steps.
    #[arg(long)]
    pub steps: Option<usize>,
    /// Observations CSV to write.
    #[arg(long, short, default_value = "observations.csv")]
    pub out: PathBuf,
    /// True states CSV to write (`track_id,class,t,x,y,z,vx,vy,vz`).
    #[arg(long, default_value = "truth.csv")]
    pub truth: PathBuf,
    /// True class and motion profile per track, JSON.
    #[arg(long, default_value = "truth.json")]
    pub profiles: PathBuf,
    /// Write the observations as WGS-84 positions about this origin `LAT,LON[,ALT]`
    /// (`track_id,t,lat,lon,alt_m,label,source`, the layout of recorded data, labelled with the
    /// true class) instead of local `x,y,z`; the truth stays in the local ENU frame.
    #[arg(long, value_parser = crate::input::parse_origin)]
    pub origin: Option<jmpp_core::model::geodesy::Geodetic>,
    /// Print the scenario as TOML and exit (a template for your own).
    #[arg(long)]
    pub print_scenario: bool,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let mut scenario = load_scenario(&args.scenario)?;
    if let Some(r) = args.rate {
        scenario.observation_rate = r;
    }
    if let Some(s) = args.steps {
        scenario.steps = s;
    }
    scenario.validate()?;
    if args.print_scenario {
        print!("{}", scenario_to_commented_toml(&scenario));
        return Ok(());
    }
    let objects: usize = scenario.classes.iter().map(|c| c.objects).sum();
    let busy = jmpp_args::output::working(&format!(
        "simulating {} of {} steps and writing them:",
        counted(objects, "object", "objects"),
        scenario.steps
    ));
    let tracks = simulate(&scenario, args.seed)?;
    let written = write_simulation(
        &scenario,
        args.seed,
        &tracks,
        &args.out,
        &args.truth,
        &args.profiles,
        args.origin,
    );
    busy.finish_and_clear();
    written?;
    let present: usize = tracks
        .iter()
        .flat_map(|t| &t.rows)
        .filter(|r| r.measurement.is_some())
        .count();
    let rows = tracks.len() * scenario.steps;
    match args.format {
        Format::Json => print_json(&serde_json::json!({
            "scenario": scenario.name,
            "seed": args.seed,
            "tracks": tracks.len(),
            "rows": rows,
            "observations_present": present,
            "observations": args.out,
            "truth": args.truth,
            "profiles": args.profiles,
        })),
        Format::Table => {
            println!("scenario      {} (seed {})", scenario.name, args.seed);
            for c in &scenario.classes {
                println!(
                    "  class       {:<12} {}",
                    c.name,
                    counted(c.objects, "object", "objects")
                );
            }
            println!(
                "rows          {rows} ({present} observed, r = {})",
                scenario.observation_rate
            );
            println!("observations  {}", args.out.display());
            println!(
                "truth         {}, {}",
                args.truth.display(),
                args.profiles.display()
            );
        }
    }
    Ok(())
}
