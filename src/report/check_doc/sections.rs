//! `check.md`'s sections, in order: [`SECTIONS`] is the list [`markdown`] writes, one function per
//! section, so a new section is one function and one entry.

use std::fmt::Write as _;

use super::plots::{figure, Plot, FOV, MARGINS, PAIRS, PLOTS, PSF, TORNADO};
use super::text::{at, bound, distance, first, g, last, list_or, pct, pct0, signed, table};
use super::{RENDER_CAPTION, RENDER_PNG};
use crate::report::check::{CaptureRow, CheckReport, CriterionRow, LensRow, PairRow, Verdict};

/// A section of `check.md`: it appends its Markdown.
pub type Section = fn(&mut String, &CheckReport);

/// The sections of `check.md`, in the order it shows them.
pub const SECTIONS: [Section; 14] = [
    verdicts,
    top_deviations,
    design,
    pairs,
    tolerance,
    captures,
    sensitivity,
    scene,
    shortcuts,
    methods,
    mesh_trace,
    machined,
    criterion,
    files,
];

/// `check.md`: the verdicts with their numbers, the three most damaging deviations, the sensitivity
/// table, the scene-distance scan, the shortcuts, the mesh trace and the criterion, with links to the
/// plots (relative file names).
pub fn markdown(r: &CheckReport) -> String {
    let mut md = String::new();
    for section in SECTIONS {
        section(&mut md, r);
    }
    md
}

/// The title, the overall verdict and the table of the two verdicts with their numbers.
fn verdicts(md: &mut String, r: &CheckReport) {
    let c = &r.criterion;
    let t = &r.tolerance;
    let _ = writeln!(md, "# {}: tolerance check\n", r.spec_name);
    let _ = writeln!(md, "**Verdict: {}.** {}\n", r.verdict.name().to_uppercase(), overall_sentence(r));

    let design_numbers = match limiting(r) {
        Some(l) => format!(
            "worst margin {} at κT = {} ({} lens, {})",
            pct(l.worst_margin),
            g(l.limiting_kappa_t),
            l.lens,
            side(l, &r.design.kappa_t, c).0
        ),
        None => "no lens evaluated".into(),
    };
    let comp = &t.compensated;
    md.push_str(&table(
        &["verdict", "result", "the numbers"],
        vec![
            vec![
                "design: does the nominal design adapt?".into(),
                Verdict::of(r.design.pass).name().into(),
                design_numbers,
            ],
            vec![
                "tolerance: do molds made inside the tolerances still adapt?".into(),
                t.status.name().into(),
                format!(
                    "yield {} of {} samples, 95 % interval {}–{}, against min_yield {}",
                    pct0(t.yield_),
                    t.samples,
                    pct0(t.yield_ci95[0]),
                    pct0(t.yield_ci95[1]),
                    pct0(t.min_yield)
                ),
            ],
            vec![
                "after compensation at assembly".into(),
                if comp.yield_ci95[0] >= t.min_yield { "lower end ≥ min_yield" } else { "lower end < min_yield" }
                    .into(),
                format!(
                    "yield {} of {} samples, 95 % interval {}–{} ({})",
                    pct0(comp.yield_),
                    comp.samples,
                    pct0(comp.yield_ci95[0]),
                    pct0(comp.yield_ci95[1]),
                    list_or(&comp.compensators, "no compensator")
                ),
            ],
            vec!["overall".into(), r.verdict.name().into(), "pass only when both verdicts pass".into()],
        ],
    ));
    md.push_str(
        "\nMargins are in units of FOV_des: a margin ≥ 0 keeps the adaptation, below 0 it is lost \
         (see *Criterion* at the end).\n\n",
    );
}

/// The three most damaging deviations, with their numbers.
fn top_deviations(md: &mut String, r: &CheckReport) {
    md.push_str("## The three most damaging deviations\n\n");
    if r.top_deviations.is_empty() {
        md.push_str("No deviation was evaluated.\n\n");
    }
    for (i, name) in r.top_deviations.iter().enumerate() {
        let _ = match r.sensitivity.iter().find(|s| &s.parameter == name) {
            Some(s) => writeln!(
                md,
                "{}. `{}` ({}, {}): the worst margin changes by {} at the low end of the bound, {} at the high end.",
                i + 1,
                name,
                bound(s),
                s.distribution,
                pct(s.delta_margin_low),
                pct(s.delta_margin_high)
            ),
            None => writeln!(md, "{}. `{}`", i + 1, name),
        };
    }
    md.push('\n');
}

fn design(md: &mut String, r: &CheckReport) {
    let d = &r.design;
    let c = &r.criterion;
    md.push_str("## Design verdict: does the nominal design adapt?\n\n");
    let _ = writeln!(
        md,
        "{} over κT {}–{} at a scene distance of {}. The limiting lens is the {} lens.\n",
        if d.pass { "The nominal design adapts" } else { "The nominal design does NOT adapt" },
        g(first(&d.kappa_t)),
        g(last(&d.kappa_t)),
        distance(c.scene_distance_mm),
        d.limiting_lens
    );
    md.push_str(&table(
        &["lens", "worst margin", "at κT", "nearer limit", "adapts"],
        d.lenses
            .iter()
            .map(|l| {
                vec![
                    l.lens.clone(),
                    pct(l.worst_margin),
                    g(l.limiting_kappa_t),
                    side(l, &d.kappa_t, c).1,
                    Verdict::of(l.pass).name().into(),
                ]
            })
            .collect(),
    ));
    let mut head = vec!["κT".to_string(), "FOV_des (°)".into()];
    for l in &d.lenses {
        head.push(format!("FOV_sim {} (°)", l.lens));
        head.push(format!("margin {}", l.lens));
    }
    let rows = (0..d.kappa_t.len())
        .map(|i| {
            let mut row = vec![g(d.kappa_t[i]), at(&d.fov_des_deg, i, g)];
            for l in &d.lenses {
                row.push(at(&l.fov_sim_deg, i, g));
                row.push(at(&l.margin, i, pct));
            }
            row
        })
        .collect();
    md.push('\n');
    md.push_str(&table(&head.iter().map(String::as_str).collect::<Vec<_>>(), rows));
    let _ = writeln!(
        md,
        "\nA rigid (flat) array keeps FOV_fix = {}° at every curvature: the adaptation is what the bent \
         array gains over it.\n",
        g(d.fov_fix_deg)
    );
    figure(md, &FOV);
}

/// Runs of columns as text: "columns 6–28", "columns 1–2 and 5–6", "no column".
fn columns(runs: &[[usize; 2]]) -> String {
    let each: Vec<String> =
        runs.iter().map(|r| if r[0] == r[1] { format!("{}", r[0]) } else { format!("{}–{}", r[0], r[1]) }).collect();
    match each.len() {
        0 => "no column".into(),
        1 if runs[0][0] == runs[0][1] => format!("column {}", each[0]),
        _ => format!("columns {}", each.join(", ")),
    }
}

/// Every boundary of the strip along the bend: the adapting region, a table and the plot.
fn pairs(md: &mut String, r: &CheckReport) {
    let d = &r.design;
    let a = &d.adapting;
    md.push_str("### Every lens along the bend\n\n");
    if d.pairs.is_empty() {
        md.push_str(
            "The FEM strip is not modelled (`check.lenses` has no edge pair): the boundaries along the bend \
             are not evaluated.\n\n",
        );
        return;
    }
    let all = columns(&a.columns);
    let _ = writeln!(
        md,
        "**{} at every κT** ({} of the {} lenses along the bend). A column adapts when the boundaries on \
         both its sides pass. Per κT: {}.\n",
        if a.columns.is_empty() { "No column adapts".to_string() } else { format!("{all} adapt") },
        pct0(a.fraction),
        a.lenses,
        a.per_kappa_t
            .iter()
            .map(|p| format!("κT {}: {} ({})", g(p.kappa_t), columns(&p.columns), pct0(p.fraction)))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let traced: Vec<&PairRow> = d.pairs.iter().filter(|p| p.traced).collect();
    let mut bounds: Vec<[usize; 2]> = d.pairs.iter().map(|p| p.columns).collect();
    bounds.dedup();
    let first_untraced = bounds.iter().position(|b| !d.pairs.iter().any(|p| p.columns == *b && p.traced));
    let _ = writeln!(
        md,
        "The model covers the bend direction: the FEM strip's {} lenses in plane strain (every row of the array \
         bends alike; across the bend each lens's ring holds copies of itself). Each lens is traced on the \
         exact front with its real neighbours, and past the free face there is none; the strip is symmetric, \
         so the boundaries from the free face to the middle are all of them. Each lens carries the machined \
         cavity's shift of its checked kind (the outermost two lenses their own, the others the interior \
         lens's). Each is traced coarse first and again at `check.accuracy` where a margin lay within its \
         error of the pass line ({} of {} traced boundaries and κT).{}\n",
        a.lenses,
        traced.iter().filter(|p| p.refined).count(),
        traced.len(),
        match first_untraced {
            Some(b) => format!(
                " Inward the strip becomes the unit cell: the last traced boundaries agree with the centre pair \
                 at every κT within both errors, so from boundary {} / {} to the middle the figures are the \
                 centre pair's, and no lens further in is traced.",
                bounds[b][0], bounds[b][1]
            ),
            None => String::new(),
        }
    );
    let mut head = vec!["boundary (columns)".to_string()];
    head.extend(d.kappa_t.iter().map(|k| format!("margin at κT {}", g(*k))));
    let shown = first_untraced.map_or(bounds.len(), |b| b + 1);
    let rows = bounds[..shown]
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let name = match (first_untraced, bounds.last()) {
                (Some(f), Some(l)) if f == i && l != b => {
                    format!("{} / {} … {} / {} (centre pair)", b[0], b[1], l[0], l[1])
                }
                (Some(f), _) if f == i => format!("{} / {} (centre pair)", b[0], b[1]),
                _ => format!("{} / {}", b[0], b[1]),
            };
            let mut row = vec![name];
            for &k in &d.kappa_t {
                row.push(d.pairs.iter().find(|p| p.columns == *b && p.kappa_t == k).map_or("—".into(), |p| {
                    format!("{} ± {}", pct(p.margin), pct(p.margin_error).trim_start_matches(['+', '−']))
                }));
            }
            row
        })
        .collect();
    md.push_str(&table(&head.iter().map(String::as_str).collect::<Vec<_>>(), rows));
    md.push('\n');
    figure(md, &PAIRS);
}

fn tolerance(md: &mut String, r: &CheckReport) {
    let t = &r.tolerance;
    let comp = &t.compensated;
    md.push_str("## Tolerance verdict: does a mold made inside its tolerance still adapt?\n\n");
    if t.machined_exceeds_tolerance {
        let _ = writeln!(
            md,
            "- **fail before sampling**: the simulated machined cavity alone leaves {} mm under the lenses, \
             more than mold.tolerance, so no mold these programs cut is inside the tolerance (the random form \
             error got no zone); `fabrication.md` names the cause (with `mold.trim_rings = 0`, the wall fillet).",
            g(t.machined_max_mm)
        );
    }
    let rule = match t.status {
        Verdict::Pass => {
            format!("its lower end {} is at least min_yield {}: **pass**", pct0(t.yield_ci95[0]), pct0(t.min_yield))
        }
        Verdict::Fail if t.machined_exceeds_tolerance => {
            format!("against min_yield {} it does not decide the verdict here (above): **fail**", pct0(t.min_yield))
        }
        Verdict::Fail => {
            format!("its upper end {} is below min_yield {}: **fail**", pct0(t.yield_ci95[1]), pct0(t.min_yield))
        }
        Verdict::Inconclusive => {
            format!("it straddles min_yield {} and the sample cap was reached: **{}**", pct0(t.min_yield), t.status)
        }
    };
    let _ = writeln!(
        md,
        "- Monte Carlo (seed {}): {} of {} samples keep the adaptation, a yield of {} with the 95 % \
         interval {}–{}; {}.",
        r.seed,
        t.passed,
        t.samples,
        pct0(t.yield_),
        pct0(t.yield_ci95[0]),
        pct0(t.yield_ci95[1]),
        rule
    );
    let wc = &t.worst_case;
    let corner: Vec<String> = wc.deviations.iter().map(|v| format!("`{}` = {}", v.parameter, g(v.value))).collect();
    let _ = writeln!(
        md,
        "- Worst-case corner (every deviation at the end of its bound that the sensitivities call worse): \
         margin {} predicted from the sensitivities, {} traced in full; {}.",
        pct(wc.margin_predicted),
        pct(wc.margin_traced),
        list_or(&corner, "no deviation")
    );
    let _ = writeln!(
        md,
        "- After compensation at assembly ({}): {} of {} samples keep the adaptation, a yield of {} with \
         the 95 % interval {}–{} ({} points over the uncompensated yield).\n",
        list_or(&comp.compensators, "no compensator"),
        comp.passed,
        comp.samples,
        pct0(comp.yield_),
        pct0(comp.yield_ci95[0]),
        pct0(comp.yield_ci95[1]),
        signed(100.0 * (comp.yield_ - t.yield_), 1)
    );
    figure(md, &MARGINS);
    let _ = writeln!(
        md,
        "The PSF of the lens that limits the worst case, the {} pair's {} lens, at κT = {}: nominal and for the \
         worst case:\n",
        r.psf.site,
        r.psf.lens,
        g(r.psf.kappa_t)
    );
    figure(md, &PSF);
}

/// Which traced lens's PSF the adaptive array's columns take, as a sentence (columns counted from 1).
pub(super) fn column_lenses(column_lens: &[String]) -> String {
    let mut kinds: Vec<(&str, Vec<usize>)> = Vec::new();
    for (i, lens) in column_lens.iter().enumerate() {
        match kinds.iter_mut().find(|k| k.0 == lens) {
            Some(k) => k.1.push(i + 1),
            None => kinds.push((lens, vec![i + 1])),
        }
    }
    let columns = |c: &[usize]| match c {
        [one] => format!("column {one}"),
        [a, b] => format!("columns {a} and {b}"),
        _ if c.windows(2).all(|w| w[1] == w[0] + 1) => format!("columns {}–{}", c[0], c[c.len() - 1]),
        _ => format!("columns {}", c.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let parts: Vec<String> = kinds.iter().map(|(lens, c)| format!("{} the {lens} lens's", columns(c))).collect();
    format!(
        "Each column of the adaptive array takes the PSF the check traced for its lens (an edge lens's \
         mirrored at the far end of the array): {}; every lens of the rigid array takes the flat lens's. \
         The contrast kept is the centre column's.",
        parts.join(", ")
    )
}

/// What the sheet captures, nominal and worst sample (`lensmold render`'s model at the check's scene).
fn captures(md: &mut String, r: &CheckReport) {
    let Some(x) = &r.render else { return };
    md.push_str(
        "## What the sheet captures: aliasing, nominal and worst sample

",
    );
    let _ = writeln!(
        md,
        "At κT = {} and the scene at {}, two sinusoids of {:.4} and {:.4} cycles/{} (the bent array's \
         Nyquist frequency is {:.4}): the share of the captured signal that is alias, and the contrast each array \
         keeps of each sinusoid. The worst sample is Monte Carlo draw {} (margin {}), re-traced.\n",
        g(x.kappa_t),
        distance(x.scene_distance_mm),
        x.frequencies[0],
        x.frequencies[1],
        x.unit,
        x.nyquist,
        x.worst_sample.index,
        pct(x.worst_sample.margin)
    );
    let _ = writeln!(md, "{}\n", column_lenses(&x.column_lens));
    let kept = |c: &CaptureRow| c.contrast.iter().map(|k| g(k.kept)).collect::<Vec<_>>().join(" / ");
    let rows = [
        ("nominal", &x.nominal.adaptive, &x.nominal.rigid),
        ("worst sample", &x.worst_sample.adaptive, &x.worst_sample.rigid),
    ];
    md.push_str(&table(
        &["design", "aliasing adaptive", "aliasing rigid", "contrast kept adaptive (low / high)", "rigid (low / high)"],
        rows.iter()
            .map(|(name, a, b)| vec![name.to_string(), g(a.aliasing), g(b.aliasing), kept(a), kept(b)])
            .collect(),
    ));
    let _ = writeln!(md, "\n![{RENDER_CAPTION}]({RENDER_PNG})\n");
}

/// The sensitivity table and its tornado chart.
fn sensitivity(md: &mut String, r: &CheckReport) {
    md.push_str("## Sensitivity: one deviation at a time, at the ends of its bound\n\n");
    md.push_str(&table(
        &["parameter", "bound", "distribution", "Δmargin low", "Δmargin high"],
        r.sensitivity
            .iter()
            .map(|s| {
                vec![
                    format!("`{}`", s.parameter),
                    bound(s),
                    s.distribution.clone(),
                    pct(s.delta_margin_low),
                    pct(s.delta_margin_high),
                ]
            })
            .collect(),
    ));
    md.push_str("\nSorted by damage (the most damaging first).\n\n");
    figure(md, &TORNADO);
}

fn scene(md: &mut String, r: &CheckReport) {
    let d = &r.design;
    md.push_str("## Scene distance: where the nominal design adapts\n\n");
    let spans: Vec<String> = d
        .adapts_mm
        .iter()
        .map(|&[a, b]| {
            // A scan passing at one distance only gives an interval of one point.
            if a == b {
                distance(Some(a))
            } else {
                format!("{} to {}", distance(Some(a)), distance(Some(b)))
            }
        })
        .collect();
    let where_ = if spans.is_empty() {
        "at no scene distance in the scanned range".to_string()
    } else {
        format!("at scene distances {}", spans.join(", "))
    };
    let _ = writeln!(
        md,
        "From the two-stop model calibrated on the trace, the nominal design adapts {where_}. The check's \
         criterion is evaluated at {}.\n",
        distance(r.criterion.scene_distance_mm)
    );
    if !d.scene_scan.is_empty() {
        md.push_str(&table(
            &["scene distance", "margin centre", "margin edge", "adapts"],
            d.scene_scan
                .iter()
                .map(|s| {
                    vec![
                        distance(s.distance_mm),
                        s.margin_centre.map_or("–".into(), pct),
                        s.margin_edge.map_or("not evaluated".into(), pct),
                        Verdict::of(s.pass).name().into(),
                    ]
                })
                .collect(),
        ));
        md.push('\n');
    }
}

/// The shortcuts the Monte Carlo took and their measured errors.
fn shortcuts(md: &mut String, r: &CheckReport) {
    md.push_str("## Shortcuts and their measured error\n\n");
    if r.shortcuts.is_empty() {
        md.push_str("Every sample went the full path (no shortcut).\n\n");
    } else {
        md.push_str(&table(
            &["rung", "replaces", "measured error", "measured on", "samples re-done on the full path"],
            r.shortcuts
                .iter()
                .map(|s| {
                    vec![
                        s.name.clone(),
                        s.replaces.clone(),
                        format!("{} {}", g(s.error), s.unit),
                        format!("{} samples", s.measured_on),
                        s.redone.to_string(),
                    ]
                })
                .collect(),
        ));
        md.push_str(
            "\nEach error is measured against the full path; a sample within a rung's error of the pass \
             line is re-done on the full path.\n\n",
        );
    }
}

fn methods(md: &mut String, r: &CheckReport) {
    md.push_str("## Front rungs and sampling\n\n");
    if r.methods.is_empty() {
        md.push_str("No lens was traced.\n\n");
        return;
    }
    let _ = writeln!(
        md,
        "Each traced lens goes through the cheapest front whose error on the footprint edges, measured \
         against the exact mapped front on the same rays, fits a quarter of the accuracy {} (half the budget \
         for the front, shared by the two lenses of a pair); the sampling gets the other half.\n",
        g(r.criterion.accuracy)
    );
    md.push_str(&table(
        &["lens", "κT", "front", "edge error (FOV_des)", "correction lo / hi", "machined error", "rel_tol"],
        r.methods
            .iter()
            .map(|m| {
                vec![
                    m.lens.clone(),
                    g(m.kappa_t),
                    if m.corrected { format!("{} corrected", m.front.name()) } else { m.front.name().into() },
                    g(m.front_error),
                    format!("{:+.4}° / {:+.4}°", m.correction_deg[0], m.correction_deg[1]),
                    g(m.machined_error),
                    format!("{:.1e}", m.rel_tol),
                ]
            })
            .collect(),
    ));
    md.push('\n');
}

/// The exported STL traced against the exact front.
fn mesh_trace(md: &mut String, r: &CheckReport) {
    md.push_str("## The exported mesh, traced\n\n");
    match &r.mesh_trace {
        Some(m) => {
            let d = m.fov_sim_mesh_deg - m.fov_sim_exact_deg;
            let _ = writeln!(
                md,
                "`lens-array.stl`, read back and traced through its facets at κT = {}: FOV_sim {:.4}° against \
                 {:.4}° for the exact front, a difference of {}°, {} the bound ±{}° that the mesh deviation \
                 implies.\n",
                g(m.kappa_t),
                m.fov_sim_mesh_deg,
                m.fov_sim_exact_deg,
                g(d),
                if d.abs() <= m.bound_deg { "within" } else { "OUTSIDE" },
                g(m.bound_deg)
            );
        }
        None => md.push_str("Not run in this check.\n\n"),
    }
}

/// The machined cavity's residual and what it does to each lens kind.
fn machined(md: &mut String, r: &CheckReport) {
    md.push_str("## The machined cavity\n\n");
    if r.machined.is_empty() {
        md.push_str(
            "Not in this check (`tolerance.scallop = false`, or no standard ball fits the dimples and no \
             programs were planned): the as-molded front carries only the random form error.\n\n",
        );
    } else {
        md.push_str(
            "The toolpaths of `lensmold build`, cut in its simulation, leave a residual on each lens's cell \
             (scallops included): the deterministic part of the as-molded front. Each lens kind's nominal is \
             traced on the exact front with and without it, on the same rays, at every κT; the shift of the \
             footprint's edges is added to every traced lens of that kind, and the random form error gets \
             the zone the largest residual leaves. At the largest κT:\n\n| lens | cell | κT | max / RMS \
             residual (mm) | FOV_sim ideal | machined | edge shift lo / hi | its error (FOV_des) | slope bound \
             |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for m in &r.machined {
            let _ = writeln!(
                md,
                "| {} | {}, {} | {} | {:.5} / {:.5} | {:.4}° | {:.4}° | {:+.4}° / {:+.4}° | {} | ±{}° |",
                m.lens,
                m.cell[0],
                m.cell[1],
                g(m.kappa_t),
                m.max_residual_mm,
                m.rms_residual_mm,
                m.fov_sim_ideal_deg,
                m.fov_sim_machined_deg,
                m.shift_deg[0],
                m.shift_deg[1],
                g(m.shift_error),
                g(m.bound_deg)
            );
        }
        md.push('\n');
    }
}

fn criterion(md: &mut String, r: &CheckReport) {
    let c = &r.criterion;
    md.push_str("## Criterion: what \"adapts\" means\n\n");
    let _ = writeln!(
        md,
        "The adaptation holds at a curvature κT when every adjacent lens pair satisfies \
         `1 − gap ≤ FOV_sim/FOV_des ≤ 1 + overlap`, here {} ≤ ratio ≤ {} (gap = {}, overlap = {}). The \
         ratio is how far the boundary between the two lenses' footprints is covered, in units of \
         FOV_des: FOV_sim/FOV_des for two identical centred lenses, and in general it also carries each \
         lens's pointing and the cast pitch. Below the lower limit adjacent lenses leave gaps between the scene segments they image \
         (aliasing); above the upper limit they overlap more than allowed (blur). FOV_des = wκ is the \
         field each lens must cover on the bent array; FOV_sim is the traced equal-tail interval that \
         holds {} of the PSF's energy, traced to resolve a margin of {} (the front rung and sampling of \
         each lens are in \"Front rungs and sampling\").\n",
        g(1.0 - c.gap),
        g(1.0 + c.overlap),
        g(c.gap),
        g(c.overlap),
        pct0(c.fov_energy),
        g(c.accuracy)
    );
    let _ = writeln!(
        md,
        "It is evaluated at κT = {} for the {} {}, at a scene distance of {}. A margin is the \
         ratio's distance to the nearer limit, in units of FOV_des; the worst margin is the least over \
         κT and lenses, and a design or a sample passes when it is ≥ 0.\n",
        c.kappa_t.iter().map(|&k| g(k)).collect::<Vec<_>>().join(", "),
        c.lenses.join(" and "),
        if c.lenses.len() == 1 { "lens" } else { "lenses" },
        distance(c.scene_distance_mm)
    );
    let _ = writeln!(
        md,
        "The tolerance verdict passes when the lower end of the yield's 95 % (Wilson score) interval is \
         at least min_yield = {}, fails when its upper end is below it, and is inconclusive when the \
         sample cap is reached in between. All random draws come from seed {}: the same spec and seed \
         give the same samples and the same report.\n",
        pct0(c.min_yield),
        r.seed
    );
}

/// The files of the check, with links to the plots.
fn files(md: &mut String, r: &CheckReport) {
    md.push_str("## Files\n\n");
    md.push_str("- `check.json`: every number of this report, field names documented\n");
    md.push_str("- `check.md`, `check.html`: this report (the HTML is self-contained, plots inline)\n");
    for Plot { stem, caption, .. } in &PLOTS {
        let _ = writeln!(md, "- [`{stem}.svg`]({stem}.svg) with its data `{stem}.json`: {caption}");
    }
    if r.render.is_some() {
        let _ = writeln!(md, "- [`{RENDER_PNG}`]({RENDER_PNG}): {RENDER_CAPTION}");
    }
}

fn overall_sentence(r: &CheckReport) -> String {
    let mut why = Vec::new();
    if !r.design.pass {
        why.push("the nominal design does not adapt".to_string());
    }
    match r.tolerance.status {
        Verdict::Pass => {}
        Verdict::Fail if r.tolerance.machined_exceeds_tolerance => {
            why.push("the simulated machined cavity alone exceeds mold.tolerance under the lenses".into())
        }
        Verdict::Fail => why.push("too few molds made inside the tolerances keep the adaptation".into()),
        Verdict::Inconclusive => {
            why.push("the Monte Carlo could not decide the tolerance verdict within its sample cap".into())
        }
    }
    if why.is_empty() {
        "The nominal design adapts, and molds made anywhere inside the tolerances keep the adaptation with \
         the required yield."
            .into()
    } else {
        let mut s = why.join("; and ");
        s[..1].make_ascii_uppercase();
        s + "."
    }
}

/// The lens row that limits the design.
fn limiting(r: &CheckReport) -> Option<&LensRow> {
    let d = &r.design;
    d.lenses
        .iter()
        .find(|l| l.lens == d.limiting_lens)
        .or_else(|| d.lenses.iter().min_by(|a, b| a.worst_margin.total_cmp(&b.worst_margin)))
}

/// Which limit a lens is nearer at its limiting κT: a short word and the ratio against its limit.
fn side(l: &LensRow, kappa_t: &[f64], c: &CriterionRow) -> (String, String) {
    let Some(i) = (0..kappa_t.len())
        .min_by(|&a, &b| (kappa_t[a] - l.limiting_kappa_t).abs().total_cmp(&(kappa_t[b] - l.limiting_kappa_t).abs()))
    else {
        return ("–".into(), "–".into());
    };
    let (Some(&lo), Some(&hi)) = (l.ratio_low.get(i), l.ratio_high.get(i)) else {
        return ("–".into(), "–".into());
    };
    if lo - (1.0 - c.gap) <= (1.0 + c.overlap) - hi {
        ("gap side".into(), format!("gaps: ratio {} against ≥ {}", g(lo), g(1.0 - c.gap)))
    } else {
        ("overlap side".into(), format!("overlap: ratio {} against ≤ {}", g(hi), g(1.0 + c.overlap)))
    }
}
