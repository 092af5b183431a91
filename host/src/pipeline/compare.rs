//! `wmido compare`: the paper's Fig. 4 (SO, EID, WMIDO without and with
//! activation dynamics, for J1 and J2: cost and time relative to EID) and
//! Fig. 7 sweeps (window and step) on one prepared recording.

use std::time::Instant;

use wmido_core::{ActivationDynamics, Criterion, FrameResult, Method, SolveStatus};

use crate::pipeline::prepare::Prepared;

/// One method's run.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Label, e.g. `WMIDO_ac (10, 5)`.
    pub label: String,
    /// Criterion name.
    pub criterion: String,
    /// Window and step.
    pub window: usize,
    /// Step.
    pub step: usize,
    /// Activation dynamics on.
    pub activation_dynamics: bool,
    /// Total cost of the saved frames.
    pub cost: f64,
    /// Solve time (preprocessing excluded), s.
    pub seconds: f64,
    /// Frames not solved.
    pub failed: usize,
    /// Largest frame-to-frame change of any activation.
    pub max_activation_step: f64,
}

/// Runs one method over every frame.
///
/// # Errors
/// The marcher's error as text.
pub fn run_method(
    p: &Prepared,
    criterion: Criterion,
    method: Method,
    label: &str,
) -> Result<Row, String> {
    // EID with activation dynamics as `wmido solve` runs it: its window
    // store in a temporary file
    let eid_ac = method.activation_dynamics.is_some() && method.window == p.frames.len();
    let mut storage = p.march_storage(&method, eid_ac)?;
    let mut m = p.storage_marcher(criterion, method, &mut storage)?;
    let mut prev: Option<Vec<f64>> = None;
    let mut max_step = 0.0f64;
    let mut failed = 0;
    let mut sink = |r: &FrameResult<'_>| {
        if r.status != SolveStatus::Solved {
            failed += 1;
        }
        if let Some(pa) = &prev {
            for (a, b) in r.activations.iter().zip(pa) {
                max_step = max_step.max((a - b).abs());
            }
        }
        prev = Some(r.activations.to_vec());
    };
    let t0 = Instant::now();
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).map_err(|e| e.to_string())?;
    }
    m.finish(&mut sink);
    let seconds = t0.elapsed().as_secs_f64();
    let cost = m.stats().cost;
    storage.check()?;
    Ok(Row {
        label: label.to_string(),
        criterion: match criterion {
            Criterion::J1 { .. } => "j1",
            Criterion::J2 => "j2",
            Criterion::SumSquares => "sumsq",
        }
        .into(),
        window: method.window,
        step: method.step,
        activation_dynamics: method.activation_dynamics.is_some(),
        cost,
        seconds,
        failed,
        max_activation_step: max_step,
    })
}

/// Fig. 4: SO, EID, WMIDO_c and WMIDO_ac (`k = 10, l = 5`) for J1 (the
/// model's weights) and J2; then Fig. 7: `k` in {4, 10, 20} with `l = k/2`,
/// and `l` in {1, 5, 10} with `k = 10`, activation dynamics on, J1.
///
/// # Errors
/// The first run that fails to start.
pub fn compare(p: &Prepared) -> Result<(Vec<Row>, Vec<Row>), String> {
    let n = p.frames.len();
    let ad = Some(ActivationDynamics::default());
    let j1 = match p.criterion {
        c @ Criterion::J1 { .. } => c,
        _ => return Err("the model has no J1 weights ([criterion] kind = \"j1\")".into()),
    };
    let mut fig4 = Vec::new();
    for criterion in [j1, Criterion::J2] {
        for (method, label) in [
            (Method::eid(n, None), FIG4_REFERENCE),
            (Method::so(), "SO"),
            (Method::wmido(10, 5, None), "WMIDO_c"),
            (Method::wmido(10, 5, ad), "WMIDO_ac"),
            (Method::eid(n, ad), "EID_ac"),
        ] {
            fig4.push(run_method(p, criterion, method, label)?);
        }
    }
    let mut fig7 = Vec::new();
    for (k, l) in [(4, 2), (10, 5), (20, 10), (10, 1), (10, 10)] {
        fig7.push(run_method(
            p,
            j1,
            Method::wmido(k, l, ad),
            &format!("WMIDO_ac ({k}, {l})"),
        )?);
    }
    Ok((fig4, fig7))
}

/// The label of the row Fig. 4 is relative to (per criterion).
pub const FIG4_REFERENCE: &str = "EID";
/// The label of the row Fig. 7 is relative to.
pub const FIG7_REFERENCE: &str = "WMIDO_ac (10, 5)";

/// `r`'s cost and time relative to the `reference` row of the same
/// criterion in `rows` (NaN when there is none).
pub fn relative(rows: &[Row], r: &Row, reference: &str) -> (f64, f64) {
    rows.iter()
        .find(|b| b.label == reference && b.criterion == r.criterion)
        .map_or((f64::NAN, f64::NAN), |b| {
            (r.cost / b.cost, r.seconds / b.seconds)
        })
}

/// The rows as CSV, cost and time also relative to the `reference` row of
/// the same criterion.
pub fn to_csv(rows: &[Row], reference: &str) -> String {
    let head = "label,criterion,window,step,activation_dynamics,cost,seconds,cost_rel,time_rel,failed_frames,max_activation_step\n";
    table(head.into(), rows, reference, |r, cr, tr| {
        format!(
            "{},{},{},{},{},{:.10e},{:.6},{:.8},{:.4},{},{:.6}\n",
            r.label,
            r.criterion,
            r.window,
            r.step,
            r.activation_dynamics,
            r.cost,
            r.seconds,
            cr,
            tr,
            r.failed,
            r.max_activation_step
        )
    })
}

/// `head`, then a line per row from `line(row, cost, time)` with its cost
/// and time relative to the `reference` row of its criterion.
fn table(
    mut head: String,
    rows: &[Row],
    reference: &str,
    line: impl Fn(&Row, f64, f64) -> String,
) -> String {
    for r in rows {
        let (cr, tr) = relative(rows, r, reference);
        head.push_str(&line(r, cr, tr));
    }
    head
}

/// The rows as a grouped bar chart: one group per label, for each
/// criterion a bar of cost and one of time relative to `reference`.
///
/// # Errors
/// A message when drawing fails.
pub fn chart(
    rows: &[Row],
    reference: &str,
    title: &str,
) -> Result<crate::formats::plot::Plot, String> {
    let mut labels: Vec<String> = Vec::new();
    let mut criteria: Vec<String> = Vec::new();
    for r in rows {
        if !labels.contains(&r.label) {
            labels.push(r.label.clone());
        }
        if !criteria.contains(&r.criterion) {
            criteria.push(r.criterion.clone());
        }
    }
    let mut series = Vec::new();
    for c in &criteria {
        for (i, what) in ["cost", "time"].into_iter().enumerate() {
            let values = labels
                .iter()
                .map(|l| {
                    rows.iter()
                        .find(|r| &r.label == l && &r.criterion == c)
                        .map_or(0.0, |r| {
                            let (cost, time) = relative(rows, r, reference);
                            [cost, time][i]
                        })
                })
                .collect();
            series.push((format!("{what}, {c}"), values));
        }
    }
    crate::formats::plot::bars(title, &format!("relative to {reference}"), &labels, &series)
}

/// Fig. 4 as the text table `wmido compare` prints.
pub fn fig4_table(rows: &[Row]) -> String {
    let mut s = String::from(
        "Fig. 4: cost and time relative to EID (without activation dynamics) of the same criterion\n",
    );
    s.push_str(&format!(
        "{:<10} {:<6} {:>14} {:>10} {:>10} {:>9} {:>7}\n",
        "method", "crit", "cost", "cost/EID", "time/EID", "time ms", "failed"
    ));
    table(s, rows, FIG4_REFERENCE, |r, cr, tr| {
        format!(
            "{:<10} {:<6} {:>14.6e} {:>10.6} {:>10.3} {:>9.1} {:>7}\n",
            r.label,
            r.criterion,
            r.cost,
            cr,
            tr,
            r.seconds * 1e3,
            r.failed
        )
    })
}

/// Fig. 7 as the text table `wmido compare` prints.
pub fn fig7_table(rows: &[Row]) -> String {
    let head = "Fig. 7: WMIDO with activation dynamics, J1, relative to (k, l) = (10, 5)\n";
    table(head.into(), rows, FIG7_REFERENCE, |r, cr, tr| {
        format!(
            "{:<20} {:>14.6e} {:>10.6} {:>10.3} {:>9.1} max Δa {:.4}\n",
            r.label,
            r.cost,
            cr,
            tr,
            r.seconds * 1e3,
            r.max_activation_step
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(label: &str, criterion: &str, cost: f64, seconds: f64) -> Row {
        Row {
            label: label.into(),
            criterion: criterion.into(),
            window: 1,
            step: 1,
            activation_dynamics: false,
            cost,
            seconds,
            failed: 0,
            max_activation_step: 0.0,
        }
    }

    #[test]
    fn relative_is_per_criterion_and_the_chart_names_every_bar() {
        let rows = [
            row("EID", "j1", 2.0, 4.0),
            row("SO", "j1", 2.0, 1.0),
            row("EID", "j2", 5.0, 2.0),
            row("SO", "j2", 6.0, 1.0),
        ];
        assert_eq!(relative(&rows, &rows[1], "EID"), (1.0, 0.25));
        assert_eq!(relative(&rows, &rows[3], "EID"), (1.2, 0.5));
        assert!(relative(&rows, &rows[1], "none").0.is_nan());
        let svg = chart(&rows, "EID", "Fig. 4").unwrap().svg;
        for text in [
            "Fig. 4",
            "EID",
            "SO",
            "cost, j1",
            "time, j2",
            "relative to EID",
        ] {
            assert!(svg.contains(text), "{text}");
        }
    }
}
