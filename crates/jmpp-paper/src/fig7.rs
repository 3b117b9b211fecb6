//! Fig. 7: "Estimating motion trajectories of two objects of different types in 3D space with
//! unknown input". Two objects of the Table 1 scenario (the first of class 1 and the first of
//! class 2), Step 1 run on each with both treatments of the unknown input, and the paper's
//! MSE ratio `Σ(x − x̂)² / Σx²` on the full state (the paper's definition) and on positions.

use clap::Args;
use jmpp_args::model::{ModelArgs, UnknownInput};
use jmpp_args::output::{create_dir, print_json, Format};
use jmpp_core::eval::metrics::MseRatio;
use jmpp_core::filter::tracking::estimate_track;
use jmpp_core::model::linear::{InputTreatment, LinearModel};
use jmpp_core::sim::simulation::{simulate_track, Scenario, SimulatedTrack};
use jmpp_plot::{line_chart, Chart, Series, Style};
use std::path::Path;

/// Arguments of `jmpp reproduce fig7`.
#[derive(Args, Debug)]
pub struct Fig7Args {
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub output: crate::OutputArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// MSE ratios of one method on the two objects.
#[derive(Clone, Debug)]
pub struct Fig7Method {
    pub name: &'static str,
    pub total: MseRatio,
    pub per_object: Vec<MseRatio>,
    pub estimates: Vec<Vec<(usize, jmpp_core::filter::kalman::Gaussian)>>,
}

/// The two objects of Fig. 7 and the ratios of both methods.
pub struct Fig7 {
    pub objects: Vec<SimulatedTrack>,
    pub methods: Vec<Fig7Method>,
}

/// Run the experiment: `base` gives the noises and the folded input variance.
pub fn compute(seed: u64, base: &LinearModel, fallback: f64) -> anyhow::Result<Fig7> {
    let scenario = Scenario::paper();
    scenario.validate()?;
    let first_of_class2 = scenario.classes[0].objects;
    let objects = vec![
        simulate_track(&scenario, 0, 0, seed),
        simulate_track(&scenario, 1, first_of_class2, seed),
    ];
    let folded = LinearModel {
        input: match base.input {
            InputTreatment::Folded { variance } => InputTreatment::Folded { variance },
            InputTreatment::Estimated { fallback_variance } => InputTreatment::Folded {
                variance: fallback_variance,
            },
        },
        ..*base
    };
    let estimated = LinearModel {
        input: InputTreatment::Estimated {
            fallback_variance: fallback,
        },
        ..*base
    };
    let mut methods = Vec::new();
    for (name, model) in [("folded", folded), ("estimated", estimated)] {
        let mut total = MseRatio::default();
        let mut per_object = Vec::new();
        let mut estimates = Vec::new();
        for o in &objects {
            let e = estimate_track(&model, &o.rows, false)?;
            let mut m = MseRatio::default();
            for (k, g) in &e.states {
                m.add(&o.truth[*k], &g.mean);
                total.add(&o.truth[*k], &g.mean);
            }
            per_object.push(m);
            estimates.push(e.states);
        }
        methods.push(Fig7Method {
            name,
            total,
            per_object,
            estimates,
        });
    }
    Ok(Fig7 { objects, methods })
}

/// Draw the top view and the altitude of truth against estimate.
pub fn plot(fig: &Fig7, method: usize, dir: &Path) -> anyhow::Result<()> {
    let m = &fig.methods[method];
    let mut xy = Vec::new();
    let mut alt = Vec::new();
    // Estimates first (markers), truth on top (lines), so both stay visible.
    for (i, (o, est)) in fig.objects.iter().zip(&m.estimates).enumerate() {
        let class = o.class + 1;
        let (truth_colour, estimate_colour) = [(0, 4), (1, 5)][i % 2];
        xy.push(Series {
            name: format!("class {class}: estimate ({})", m.name),
            points: est.iter().map(|(_, g)| (g.mean[0], g.mean[1])).collect(),
            style: Style::Points,
            colour: estimate_colour,
        });
        xy.push(Series {
            name: format!("class {class}: truth"),
            points: o.truth.iter().map(|x| (x[0], x[1])).collect(),
            style: Style::Line,
            colour: truth_colour,
        });
        alt.push(Series {
            name: format!("class {class}: estimate ({})", m.name),
            points: est.iter().map(|(k, g)| (o.rows[*k].t, g.mean[2])).collect(),
            style: Style::Points,
            colour: estimate_colour,
        });
        alt.push(Series {
            name: format!("class {class}: truth"),
            points: o
                .truth
                .iter()
                .enumerate()
                .map(|(k, x)| (o.rows[k].t, x[2]))
                .collect(),
            style: Style::Line,
            colour: truth_colour,
        });
    }
    line_chart(
        &dir.join("fig7.svg"),
        &Chart {
            title: "Fig. 7: two objects of different classes, top view",
            x_label: "x (m)",
            y_label: "y (m)",
            log_y: false,
            equal_aspect: true,
            legend_outside: false,
        },
        &xy,
    )?;
    line_chart(
        &dir.join("fig7-altitude.svg"),
        &Chart {
            title: "Fig. 7: altitude against time",
            x_label: "t (s)",
            y_label: "z (m)",
            log_y: false,
            equal_aspect: false,
            legend_outside: false,
        },
        &alt,
    )?;
    Ok(())
}

pub fn run(args: Fig7Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let fig = compute(args.seed, &model, args.model.input_variance)?;
    create_dir(&args.output.out)?;
    let chosen = match args.model.unknown_input {
        UnknownInput::Folded => 0,
        UnknownInput::Estimated => 1,
    };
    plot(&fig, chosen, &args.output.out)?;
    let m = &fig.methods[chosen];
    match args.output.format {
        Format::Json => {
            let method_json = |m: &Fig7Method| {
                serde_json::json!({
                    "mse_ratio_state": m.total.state(),
                    "mse_ratio_position": m.total.position(),
                    "objects": fig.objects.iter().zip(&m.per_object).map(|(o, r)| serde_json::json!({
                        "track_id": o.id, "class": o.class + 1,
                        "mse_ratio_state": r.state(), "mse_ratio_position": r.position(),
                    })).collect::<Vec<_>>(),
                })
            };
            print_json(&serde_json::json!({
                "mse_ratio_state": m.total.state(),
                "mse_ratio_position": m.total.position(),
                "method": m.name,
                "seed": args.seed,
                "methods": fig.methods.iter().map(|m| (m.name.to_string(), method_json(m))).collect::<serde_json::Map<_, _>>(),
                "svg": [args.output.out.join("fig7.svg"), args.output.out.join("fig7-altitude.svg")],
            }))
        }
        Format::Table => {
            println!(
                "Fig. 7 (seed {}): MSE ratio Σ(x − x̂)²/Σx² (paper: < 1% for both classes)",
                args.seed
            );
            println!(
                "{:<10} {:<8} {:>14} {:>14}",
                "method", "object", "full state", "positions"
            );
            for m in &fig.methods {
                for (o, r) in fig.objects.iter().zip(&m.per_object) {
                    println!(
                        "{:<10} class {:<2} {:>14.3e} {:>14.3e}",
                        m.name,
                        o.class + 1,
                        r.state(),
                        r.position()
                    );
                }
                println!(
                    "{:<10} {:<8} {:>14.3e} {:>14.3e}",
                    m.name,
                    "both",
                    m.total.state(),
                    m.total.position()
                );
            }
            println!(
                "figures: {}/fig7.svg, {}/fig7-altitude.svg ({})",
                args.output.out.display(),
                args.output.out.display(),
                m.name
            );
        }
    }
    Ok(())
}
