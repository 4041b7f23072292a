//! What a designer reads and hands on from `lensmold check`: `check.md`, the self-contained
//! `check.html` and the plots (`check-fov`, `check-tornado`, `check-margins`, `check-psf`, each as SVG
//! with its JSON data), all rendered from one [`CheckReport`].
//!
//! The content is written once, as the Markdown of `check.md`; `check.html` is that Markdown rendered by
//! pulldown-cmark with every plot image replaced by the plot's SVG inline, inside one inline style
//! sheet: no script, no font, no URL of any kind, so it opens offline and prints. Everything here is
//! deterministic (no timings: `timings_ms` is the one run-dependent part of the report and stays in
//! `check.json`), so the same report gives the same bytes.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use pulldown_cmark::{html::push_html, CowStr, Event, Options, Parser, Tag, TagEnd};

use super::check::{CheckReport, CriterionRow, LensRow, SensitivityRow, Verdict};
use super::plot::{inline_svg, BarChart, BarSeries, Histogram, LinePlot, Mark, Series, Style};
use crate::num::trimmed;
use crate::run::OutputFile;

/// The fixed colours of the check plots (`#rrggbb`). Each plot has one colour no other plot on the
/// page uses (the centre lens's band, the tornado bars, the histogram bars, the nominal PSF's fill), so
/// the screenshot test can tell from the pixels that every plot was drawn.
pub mod colour {
    pub const CENTRE: &str = "#1f77b4";
    pub const EDGE: &str = "#d62728";
    /// Lenses other than the centre and the edge, in order.
    pub const OTHER_LENSES: [&str; 3] = ["#9467bd", "#17becf", "#e377c2"];
    pub const CORRIDOR: &str = "#7f7f7f";
    pub const DESIGN: &str = "#222222";
    pub const RIGID: &str = "#8c564b";
    pub const TORNADO_LOW: &str = "#4a78b5";
    pub const TORNADO_HIGH: &str = "#e3a33b";
    pub const HISTOGRAM: &str = "#7a68a6";
    pub const PSF_NOMINAL: &str = "#2ca02c";
    pub const PSF_WORST: &str = "#ff7f0e";
}

/// The plot files, in the order [`plots`] returns them and the report shows them: (stem, caption).
pub const PLOTS: [(&str, &str); 4] = [
    ("check-fov", "FOV_sim against κT: nominal per lens, the Monte Carlo 95 % band, FOV_des and its pass corridor, the rigid array's FOV_fix"),
    ("check-margins", "Worst margin of every Monte Carlo sample, with the pass line at 0"),
    ("check-psf", "PSF of the limiting pair's first lens at the limiting κT: nominal and the worst sample"),
    ("check-tornado", "Sensitivity: change of the worst margin at the low and high end of each deviation's bound"),
];

/// `check.md`: the verdicts with their numbers, the three most damaging deviations, the sensitivity
/// table, the scene-distance scan, the shortcuts, the mesh trace and the criterion, with links to the
/// plots (relative file names).
pub fn markdown(r: &CheckReport) -> String {
    let mut md = String::new();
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

    design_section(&mut md, r);
    tolerance_section(&mut md, r);
    render_section(&mut md, r);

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
    figure(&mut md, 3);

    scene_section(&mut md, r);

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

    methods_section(&mut md, r);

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

    criterion_section(&mut md, r);

    md.push_str("## Files\n\n");
    md.push_str("- `check.json`: every number of this report, field names documented\n");
    md.push_str("- `check.md`, `check.html`: this report (the HTML is self-contained, plots inline)\n");
    for (stem, caption) in PLOTS {
        let _ = writeln!(md, "- [`{stem}.svg`]({stem}.svg) with its data `{stem}.json`: {caption}");
    }
    if r.render.is_some() {
        let _ = writeln!(md, "- [`{RENDER_PNG}`]({RENDER_PNG}): {RENDER_CAPTION}");
    }
    md
}

/// The render's sheet beside `check.json` (embedded in `check.html` as a data URI) and its caption.
pub const RENDER_PNG: &str = "render.png";
const RENDER_CAPTION: &str =
    "What the sheet captures: the scene, then the nominal design and the worst sample, adaptive left, rigid right";

/// What the sheet captures, nominal and worst sample (`lensmold render`'s model at the check's scene).
fn render_section(md: &mut String, r: &CheckReport) {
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
    let kept = |c: &super::check::CaptureRow| c.contrast.iter().map(|k| g(k.kept)).collect::<Vec<_>>().join(" / ");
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

fn design_section(md: &mut String, r: &CheckReport) {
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
    figure(md, 0);
}

fn tolerance_section(md: &mut String, r: &CheckReport) {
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
    figure(md, 1);
    let _ = writeln!(
        md,
        "The PSF of the limiting pair's first lens at κT = {}, nominal and for the worst sample:\n",
        g(r.psf.kappa_t)
    );
    figure(md, 2);
}

fn scene_section(md: &mut String, r: &CheckReport) {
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

fn methods_section(md: &mut String, r: &CheckReport) {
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

fn criterion_section(md: &mut String, r: &CheckReport) {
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

/// Every plot of the report as `NAME.svg` and its data `NAME.json`, in [`PLOTS`] order.
pub fn plots(r: &CheckReport) -> Vec<OutputFile> {
    let name = |i: usize, ext: &str| format!("{}.{ext}", PLOTS[i].0);
    let mut files = Vec::new();
    files.extend(fov_plot(r).files(&name(0, "svg"), &name(0, "json")));
    files.extend(margins_plot(r).files(&name(1, "svg"), &name(1, "json")));
    files.extend(psf_plot(r).files(&name(2, "svg"), &name(2, "json")));
    files.extend(tornado_plot(r).files(&name(3, "svg"), &name(3, "json")));
    files
}

/// `check.html`: `check.md` rendered, each plot inline, `render.png`'s bytes (`render_png`) as a data
/// URI, one inline style sheet; no script and no URL.
pub fn html(r: &CheckReport, render_png: Option<&[u8]>) -> String {
    use base64::Engine as _;
    let svgs: BTreeMap<String, String> = plots(r)
        .into_iter()
        .filter_map(|f| {
            let stem = f.name.strip_suffix(".svg")?.to_string();
            let svg = String::from_utf8(f.bytes).expect("the plot writers write UTF-8");
            Some((format!("{stem}.svg"), inline_svg(&svg, &stem)))
        })
        .collect();
    let md = markdown(r);
    let mut events = Vec::new();
    let mut parser = Parser::new_ext(&md, Options::ENABLE_TABLES);
    while let Some(ev) = parser.next() {
        match ev {
            Event::Start(Tag::Image { dest_url, .. }) if svgs.contains_key(dest_url.as_ref()) => {
                let mut alt = String::new();
                for inner in parser.by_ref() {
                    match inner {
                        Event::End(TagEnd::Image) => break,
                        Event::Text(t) | Event::Code(t) => alt.push_str(&t),
                        _ => {}
                    }
                }
                events.push(Event::InlineHtml(CowStr::from(format!(
                    "<span class=\"figure\">{}<span class=\"caption\">{}</span></span>",
                    svgs[dest_url.as_ref()],
                    escape(&alt)
                ))));
            }
            Event::Start(Tag::Image { dest_url, .. }) if dest_url.as_ref() == RENDER_PNG && render_png.is_some() => {
                for inner in parser.by_ref() {
                    if let Event::End(TagEnd::Image) = inner {
                        break;
                    }
                }
                let data = base64::engine::general_purpose::STANDARD.encode(render_png.unwrap_or_default());
                events.push(Event::InlineHtml(CowStr::from(format!(
                    "<span class=\"figure\"><img alt=\"render\" src=\"data:image/png;base64,{data}\">\
                     <span class=\"caption\">{}</span></span>",
                    escape(RENDER_CAPTION)
                ))));
            }
            ev => events.push(ev),
        }
    }
    let mut body = String::new();
    push_html(&mut body, events.into_iter());
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}: tolerance check</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n<main>\n{body}</main>\n\
         </body>\n</html>\n",
        escape(&r.spec_name)
    )
}

/// System fonts only (a web font would be a URL); figures and tables are kept whole on a printed page.
const CSS: &str = r#"body { font: 15px/1.45 "DejaVu Sans", "Liberation Sans", Arial, sans-serif; color: #1a1a1a; background: #fff; margin: 0; }
main { max-width: 960px; margin: 0 auto; padding: 16px 32px 48px; }
h1 { font-size: 1.6em; border-bottom: 2px solid #333; padding-bottom: .2em; }
h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ccc; padding-bottom: .1em; }
main > p:first-of-type { font-size: 1.1em; border-left: 5px solid #333; padding: .4em .8em; background: #f6f6f6; }
table { border-collapse: collapse; margin: .6em 0 1em; font-size: .9em; }
th, td { border: 1px solid #bbb; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #eee; }
code { font-family: "DejaVu Sans Mono", "Liberation Mono", monospace; font-size: .9em; }
.figure { display: block; margin: 1em 0; break-inside: avoid; }
.figure svg, .figure img { display: block; max-width: 100%; height: auto; border: 1px solid #ddd; }
.caption { display: block; font-size: .88em; color: #444; margin-top: .3em; }
@page { size: A4; margin: 14mm; }
@media print {
  body { font-size: 10pt; }
  main { max-width: none; padding: 0; }
  h2 { break-after: avoid; }
  table, .figure { break-inside: avoid; }
}
"#;

fn fov_plot(r: &CheckReport) -> LinePlot {
    let d = &r.design;
    let c = &r.criterion;
    let k = &d.kappa_t;
    let scaled = |f: f64| d.fov_des_deg.iter().map(|v| v * f).collect::<Vec<_>>();
    let mut p = LinePlot::new("FOV_sim against κT", "κT", "FOV (deg)");
    for b in &r.tolerance.band {
        p = p.with(
            Series::band(format!("{}, MC 95 % band", b.lens), &b.kappa_t, &b.fov_lo_deg, &b.fov_hi_deg)
                .coloured(lens_colour(r, &b.lens)),
        );
    }
    p = p
        .with(
            Series::new("FOV_des·(1 − gap)", k.clone(), scaled(1.0 - c.gap), Style::Dashed).coloured(colour::CORRIDOR),
        )
        .with(
            Series::new("FOV_des·(1 + overlap)", k.clone(), scaled(1.0 + c.overlap), Style::Dashed)
                .coloured(colour::CORRIDOR),
        )
        .with(Series::new("FOV_des (design)", k.clone(), d.fov_des_deg.clone(), Style::Solid).coloured(colour::DESIGN))
        .with(
            Series::new("FOV_fix (rigid array)", k.clone(), vec![d.fov_fix_deg; k.len()], Style::Dotted)
                .coloured(colour::RIGID),
        );
    for l in &d.lenses {
        p = p.with(
            Series::new(format!("{}, nominal", l.lens), k.clone(), l.fov_sim_deg.clone(), Style::LinePoints)
                .coloured(lens_colour(r, &l.lens)),
        );
    }
    p
}

fn margins_plot(r: &CheckReport) -> Histogram {
    let n = r.tolerance.margins.len();
    Histogram {
        title: format!("Worst margin of {n} Monte Carlo samples"),
        x_label: "worst margin (% of FOV_des)".into(),
        values: r.tolerance.margins.iter().map(|m| 100.0 * m).collect(),
        // About √n bins: enough to show the shape without one sample per bin.
        bins: ((n as f64).sqrt().round() as usize).clamp(8, 40),
        colour: colour::HISTOGRAM.into(),
        marks: vec![Mark { label: "pass line (0)".into(), x: 0.0 }],
    }
}

fn psf_plot(r: &CheckReport) -> LinePlot {
    let p = &r.psf;
    let zero = vec![0.0; p.nominal.len()];
    // The lens is the first of the pair where the worst case's margin is lowest (tolerance::check), not
    // necessarily the centre lens; the report does not carry its name yet, so the title says what it is.
    LinePlot::new(
        format!("PSF of the worst case's limiting lens (first of its pair) at κT = {}", g(p.kappa_t)),
        "angle from the lens axis (deg)",
        "PSF",
    )
    .with(Series::band("nominal (area)", &p.angle_deg, &zero, &p.nominal).coloured(colour::PSF_NOMINAL))
    .with(Series::new("nominal", p.angle_deg.clone(), p.nominal.clone(), Style::Solid).coloured(colour::PSF_NOMINAL))
    .with(Series::new("worst sample", p.angle_deg.clone(), p.worst.clone(), Style::Solid).coloured(colour::PSF_WORST))
}

fn tornado_plot(r: &CheckReport) -> BarChart {
    let s = &r.sensitivity;
    BarChart {
        title: "Sensitivity of the worst margin".into(),
        x_label: "Δ worst margin (% of FOV_des)".into(),
        categories: s.iter().map(|s| format!("{} ({})", s.parameter, bound(s))).collect(),
        series: vec![
            BarSeries {
                label: "low end of bound".into(),
                values: s.iter().map(|s| 100.0 * s.delta_margin_low).collect(),
                colour: colour::TORNADO_LOW.into(),
            },
            BarSeries {
                label: "high end of bound".into(),
                values: s.iter().map(|s| 100.0 * s.delta_margin_high).collect(),
                colour: colour::TORNADO_HIGH.into(),
            },
        ],
    }
}

fn lens_colour(r: &CheckReport, lens: &str) -> &'static str {
    match lens {
        "centre" => colour::CENTRE,
        "edge" => colour::EDGE,
        _ => {
            let others = r.criterion.lenses.iter().filter(|l| *l != "centre" && *l != "edge");
            let i = others.take_while(|l| *l != lens).count();
            colour::OTHER_LENSES[i % colour::OTHER_LENSES.len()]
        }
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

/// A deviation's bound with its unit, e.g. `±0.05 mm`.
fn bound(s: &SensitivityRow) -> String {
    let unit = if s.unit.is_empty() { String::new() } else { format!(" {}", s.unit) };
    format!("±{}{unit}", g(s.bound))
}

/// One `figure` of [`PLOTS`]: a Markdown image on its own line (inline SVG in the HTML).
fn figure(md: &mut String, i: usize) {
    let (stem, caption) = PLOTS[i];
    let _ = writeln!(md, "![{caption}]({stem}.svg)\n");
}

/// A GitHub-flavoured Markdown table; `|` in a cell is escaped.
fn table(head: &[&str], rows: Vec<Vec<String>>) -> String {
    let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    let mut t = line(head.iter().map(|h| h.to_string()).collect());
    t += &line(head.iter().map(|_| "---".to_string()).collect());
    for row in rows {
        t += &line(row.into_iter().map(|c| c.replace('|', "\\|")).collect());
    }
    t
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn list_or(items: &[String], none: &str) -> String {
    if items.is_empty() {
        none.into()
    } else {
        items.join(", ")
    }
}

fn at(v: &[f64], i: usize, f: fn(f64) -> String) -> String {
    v.get(i).map_or("–".into(), |&x| f(x))
}

fn first(v: &[f64]) -> f64 {
    v.first().copied().unwrap_or(f64::NAN)
}

fn last(v: &[f64]) -> f64 {
    v.last().copied().unwrap_or(f64::NAN)
}

/// A number to about 4 significant digits, trailing zeros dropped; `∞`, `−∞`, `–` (NaN).
fn g(v: f64) -> String {
    if v.is_nan() {
        return "–".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞" } else { "−∞" }.into();
    }
    let a = v.abs();
    let digits = if a >= 1000.0 {
        0
    } else if a >= 100.0 {
        1
    } else if a >= 10.0 {
        2
    } else if a >= 0.01 || a == 0.0 {
        3
    } else {
        // Small numbers (a relative tolerance, a mesh bound): 3 significant digits.
        (2 - a.log10().floor() as i32).clamp(3, 12) as usize
    };
    // The typographic minus, as in the signed margins.
    trimmed(v, digits).replace('-', "−")
}

/// A signed number with `digits` decimals (`+1.2`, `−0.4`).
fn signed(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return g(v);
    }
    format!("{v:+.digits$}").replace('-', "−")
}

/// A margin (fraction of FOV_des) as a signed percentage of FOV_des, `+2.10 %`.
fn pct(m: f64) -> String {
    if m.is_finite() {
        format!("{} %", signed(100.0 * m, 2))
    } else {
        g(m)
    }
}

/// A fraction (a yield) as a percentage with one decimal, `96.2 %`.
fn pct0(y: f64) -> String {
    if y.is_finite() {
        format!("{:.1} %", 100.0 * y)
    } else {
        g(y)
    }
}

/// A scene distance: mm, or infinity.
fn distance(mm: Option<f64>) -> String {
    match mm {
        Some(d) if d.is_finite() => format!("{} mm", g(d)),
        _ => "infinity".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::FrontModel;
    use crate::report::check::*;

    /// A plausible passing report: gap 0.05, overlap 0.3; the edge lens limits at κT 0.5 on the
    /// overlap side (ratio 1.279 against ≤ 1.3: margin +0.021).
    fn report() -> CheckReport {
        let k = vec![0.1, 0.2, 0.3, 0.4, 0.5];
        let des: Vec<f64> = k.iter().map(|k| 57.3 * k).collect();
        let lens = |name: &str, ratio: [f64; 5]| {
            let margin: Vec<f64> = ratio.iter().map(|r| (r - 0.95).min(1.3 - r)).collect();
            let (i, worst) =
                margin.iter().enumerate().fold((0, f64::INFINITY), |b, (i, &m)| if m < b.1 { (i, m) } else { b });
            LensRow {
                lens: name.into(),
                fov_sim_deg: des.iter().zip(ratio).map(|(d, r)| d * r).collect(),
                ratio_low: ratio.to_vec(),
                ratio_high: ratio.to_vec(),
                margin,
                worst_margin: worst,
                limiting_kappa_t: k[i],
                pass: worst >= 0.0,
                margin_error: vec![0.004; 5],
                refined: vec![false; 5],
            }
        };
        let sens = |p: &str, b: f64, lo: f64, hi: f64| SensitivityRow {
            parameter: p.into(),
            unit: "mm".into(),
            bound: b,
            delta_margin_low: lo,
            delta_margin_high: hi,
            distribution: "uniform".into(),
        };
        CheckReport {
            spec_name: "sims2016".into(),
            verdict: Verdict::Pass,
            seed: 7,
            criterion: CriterionRow {
                scene_distance_mm: Some(500.0),
                kappa_t: k.clone(),
                gap: 0.05,
                overlap: 0.3,
                min_yield: 0.9,
                fov_energy: 0.85,
                lenses: vec!["centre".into(), "edge".into()],
                accuracy: 0.01,
            },
            design: DesignRow {
                pass: true,
                kappa_t: k.clone(),
                fov_des_deg: des.clone(),
                fov_fix_deg: 12.5,
                lenses: vec![
                    lens("centre", [1.10, 1.12, 1.15, 1.18, 1.20]),
                    lens("edge", [1.05, 1.10, 1.17, 1.24, 1.279]),
                ],
                limiting_lens: "edge".into(),
                scene_scan: vec![
                    SceneRow {
                        distance_mm: Some(100.0),
                        margin_centre: Some(-0.1),
                        margin_edge: Some(-0.2),
                        pass: false,
                    },
                    SceneRow {
                        distance_mm: Some(500.0),
                        margin_centre: Some(0.1),
                        margin_edge: Some(0.021),
                        pass: true,
                    },
                    SceneRow { distance_mm: None, margin_centre: Some(0.12), margin_edge: None, pass: true },
                ],
                adapts_mm: vec![[300.0, f64::INFINITY]],
            },
            tolerance: ToleranceRow {
                pass: true,
                status: Verdict::Pass,
                samples: 400,
                passed: 384,
                yield_: 0.96,
                yield_ci95: [0.9366, 0.9751],
                min_yield: 0.9,
                machined_max_mm: 0.0093,
                form_zone_mm: 0.0407,
                machined_exceeds_tolerance: false,
                margins: (0..400).map(|i| 0.05 - 0.0002 * (i as f64)).collect(),
                worst_case: WorstCaseRow {
                    margin_predicted: -0.031,
                    margin_traced: -0.027,
                    deviations: vec![DeviationValue { parameter: "aperture.hole_diameter".into(), value: 0.02 }],
                },
                compensated: CompensatedRow {
                    samples: 400,
                    passed: 398,
                    yield_: 0.995,
                    yield_ci95: [0.982, 0.9986],
                    compensators: vec!["sheet cut to the measured shrinkage".into()],
                },
                band: ["centre", "edge"]
                    .iter()
                    .map(|l| BandRow {
                        lens: l.to_string(),
                        kappa_t: k.clone(),
                        fov_lo_deg: des.iter().map(|d| d * 1.02).collect(),
                        fov_hi_deg: des.iter().map(|d| d * 1.27).collect(),
                    })
                    .collect(),
            },
            sensitivity: vec![
                sens("aperture.hole_diameter", 0.02, -0.018, 0.015),
                sens("material.refractive_index", 0.003, 0.009, -0.01),
                sens("shrinkage", 0.002, -0.004, 0.003),
                sens("position", 0.01, -0.001, -0.001),
            ],
            top_deviations: vec![
                "aperture.hole_diameter".into(),
                "material.refractive_index".into(),
                "shrinkage".into(),
            ],
            mesh_trace: Some(MeshTraceRow {
                kappa_t: 0.3,
                fov_sim_exact_deg: 19.77,
                fov_sim_mesh_deg: 19.781,
                bound_deg: 0.02,
            }),
            machined: Vec::new(),
            shortcuts: vec![ShortcutRow {
                name: "two-stop model".into(),
                replaces: "exact-front trace".into(),
                error: 0.004,
                unit: "margin".into(),
                measured_on: 24,
                redone: 3,
            }],
            methods: vec![MethodRow {
                lens: "interior".into(),
                kappa_t: 0.3,
                front: FrontModel::FittedSphere,
                corrected: true,
                correction_deg: [-0.01, 0.02],
                front_error: 0.002,
                machined_error: 0.0,
                rel_tol: 2.5e-3,
                why: "fitted-sphere corrected".into(),
            }],
            psf: PsfCompareRow {
                kappa_t: 0.5,
                angle_deg: (0..41).map(|i| -20.0 + i as f64).collect(),
                nominal: (0..41).map(|i| (-((i as f64 - 20.0) / 6.0).powi(2)).exp()).collect(),
                worst: (0..41).map(|i| 0.8 * (-((i as f64 - 21.0) / 7.0).powi(2)).exp()).collect(),
            },
            render: Some(CheckRenderRow {
                kappa_t: 0.5,
                scene_distance_mm: Some(120.0),
                unit: "mm".into(),
                frequencies: [0.0125, 0.0625],
                nyquist: 0.05,
                nominal: RenderedDesign { adaptive: capture(0.004, 0.3), rigid: capture(0.31, 0.7) },
                worst_sample: WorstSampleRender {
                    index: 7,
                    margin: -0.02,
                    adaptive: capture(0.006, 0.35),
                    rigid: capture(0.33, 0.72),
                },
                rays: 1000,
                png: RENDER_PNG.into(),
            }),
            timings_ms: vec![("trace".into(), 1234)],
        }
    }

    fn capture(aliasing: f64, high: f64) -> CaptureRow {
        let row = |frequency, kept| crate::report::render::ContrastRow { frequency, kept, appears_at: Some(frequency) };
        CaptureRow { aliasing, contrast: vec![row(0.0125, 0.97), row(0.0625, high)] }
    }

    /// A small PNG to embed (its bytes only matter as bytes).
    const PNG: &[u8] = b"\x89PNG\r\n\x1a\n-not-decoded-";

    #[test]
    fn markdown_carries_the_verdicts_and_their_numbers() {
        let md = markdown(&report());
        assert!(md.starts_with("# sims2016: tolerance check\n"));
        for want in [
            "**Verdict: PASS.** The nominal design adapts",
            // design: the edge lens limits at κT 0.5, margin 1.3 − 1.279 = 0.021, overlap side
            "worst margin +2.10 % at κT = 0.5 (edge lens, overlap side)",
            "overlap: ratio 1.279 against ≤ 1.3",
            "The limiting lens is the edge lens",
            // tolerance: yield, interval, min_yield, before and after compensation
            "yield 96.0 % of 400 samples, 95 % interval 93.7 %–97.5 %, against min_yield 90.0 %",
            "384 of 400 samples keep the adaptation",
            "its lower end 93.7 % is at least min_yield 90.0 %: **pass**",
            "yield 99.5 % of 400 samples, 95 % interval 98.2 %–99.9 % (sheet cut to the measured shrinkage)",
            "(+3.5 points over the uncompensated yield)",
            "margin −3.10 % predicted from the sensitivities, −2.70 % traced in full",
            // the three most damaging, in order, with their numbers
            "1. `aperture.hole_diameter` (±0.02 mm, uniform): the worst margin changes by −1.80 % at the low end of the bound, +1.50 % at the high end.",
            "2. `material.refractive_index`",
            "3. `shrinkage`",
            "| `position` | ±0.01 mm | uniform | −0.10 % | −0.10 % |",
            // scene scan
            "adapts at scene distances 300 mm to infinity",
            "| infinity | +12.00 % | not evaluated | pass |",
            // shortcuts, mesh trace, criterion
            "| two-stop model | exact-front trace | 0.004 margin | 24 samples | 3 |",
            "FOV_sim 19.7810° against 19.7700° for the exact front, a difference of 0.011°, within the bound ±0.02°",
            "`1 − gap ≤ FOV_sim/FOV_des ≤ 1 + overlap`, here 0.95 ≤ ratio ≤ 1.3",
            "for the centre and edge lenses, at a scene distance of 500 mm",
            "seed 7",
            "](check-fov.svg)",
            "](check-tornado.svg)",
            "](check-margins.svg)",
            "](check-psf.svg)",
            // what the sheet captures, nominal and worst sample
            "At κT = 0.5 and the scene at 120 mm, two sinusoids of 0.0125 and 0.0625 cycles/mm (the bent array's \
             Nyquist frequency is 0.0500)",
            "The worst sample is Monte Carlo draw 7 (margin −2.00 %), re-traced.",
            "| nominal | 0.004 | 0.31 | 0.97 / 0.3 | 0.97 / 0.7 |",
            "| worst sample | 0.006 | 0.33 | 0.97 / 0.35 | 0.97 / 0.72 |",
            "](render.png)",
        ] {
            assert!(md.contains(want), "check.md lacks {want:?}:\n{md}");
        }
        let top = md.find("## The three most damaging").unwrap();
        assert!(top < md.find("## Sensitivity").unwrap() && md.find("## Criterion").unwrap() > top);
        assert!(!md.contains("1234"), "timings make the document run-dependent");
    }

    #[test]
    fn a_failing_report_says_what_failed() {
        let mut r = report();
        r.verdict = Verdict::Inconclusive;
        r.design.pass = false;
        r.design.lenses[1].pass = false;
        r.tolerance.status = Verdict::Inconclusive;
        r.mesh_trace = None;
        r.design.adapts_mm.clear();
        let md = markdown(&r);
        let mut one = r.clone();
        one.design.adapts_mm = vec![[200.0, 200.0], [400.0, 600.0]];
        let one = markdown(&one);
        assert!(one.contains("the nominal design adapts at scene distances 200 mm, 400 mm to 600 mm."), "{one}");
        for want in [
            "**Verdict: INCONCLUSIVE.** The nominal design does not adapt; and the Monte Carlo could not decide",
            "The nominal design does NOT adapt over κT 0.1–0.5",
            "it straddles min_yield 90.0 % and the sample cap was reached: **inconclusive**",
            "the nominal design adapts at no scene distance in the scanned range.",
            "## The exported mesh, traced\n\nNot run in this check.",
        ] {
            assert!(md.contains(want), "check.md lacks {want:?}:\n{md}");
        }
        // A machined cavity beyond the tolerance fails the verdict by itself and says so.
        let mut over = report();
        over.verdict = Verdict::Fail;
        over.tolerance.status = Verdict::Fail;
        (over.tolerance.machined_max_mm, over.tolerance.form_zone_mm) = (0.41, 0.0);
        over.tolerance.machined_exceeds_tolerance = true;
        let md = markdown(&over);
        for want in [
            "**Verdict: FAIL.** The simulated machined cavity alone exceeds mold.tolerance under the lenses.",
            "- **fail before sampling**: the simulated machined cavity alone leaves 0.41 mm under the lenses",
            "against min_yield 90.0 % it does not decide the verdict here (above): **fail**",
        ] {
            assert!(md.contains(want), "check.md lacks {want:?}:\n{md}");
        }
    }

    #[test]
    fn html_is_self_contained_and_shows_the_same_content() {
        let r = report();
        let h = html(&r, Some(PNG));
        assert!(h.starts_with("<!DOCTYPE html>") && h.trim_end().ends_with("</html>"));
        for banned in ["http:", "https:", "<script", "@import", "<link", "xmlns"] {
            assert!(!h.contains(banned), "check.html contains {banned:?}");
        }
        // The one image is render.png's bytes as a data URI: no other source, no file reference.
        use base64::Engine as _;
        let uri = format!(
            "<img alt=\"render\" src=\"data:image/png;base64,{}\">",
            base64::engine::general_purpose::STANDARD.encode(PNG)
        );
        assert_eq!((h.matches("src=").count(), h.matches("<img").count(), h.matches(&uri).count()), (1, 1, 1));
        assert!(!h.contains("src=\"render.png\""));
        // Every url( is a reference to a clip path of the page itself, and every clip id is unique.
        assert_eq!(h.matches("url(").count(), h.matches("url(#").count());
        let ids: Vec<&str> = h.split("<clipPath id=\"").skip(1).map(|s| &s[..s.find('"').unwrap()]).collect();
        let mut unique = ids.clone();
        unique.dedup();
        assert_eq!(ids.len(), 2, "the two line plots clip");
        assert_eq!(unique.len(), ids.len(), "{ids:?}");
        assert_eq!(h.matches("<svg").count(), PLOTS.len());
        assert_eq!(h.matches("</svg>").count(), PLOTS.len());
        for want in [
            "<strong>Verdict: PASS.</strong>",
            "<table>",
            "worst margin +2.10 % at κT = 0.5 (edge lens, overlap side)",
            "<code>1 − gap ≤ FOV_sim/FOV_des ≤ 1 + overlap</code>",
            "<span class=\"caption\">Sensitivity: change of the worst margin",
        ] {
            assert!(h.contains(want), "check.html lacks {want:?}");
        }
        // The same text as check.md: every table row of it becomes a row here.
        let md = markdown(&r);
        let md_rows = md.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| ---")).count();
        assert_eq!(h.matches("<tr>").count(), md_rows);
    }

    #[test]
    fn every_plot_ships_with_its_json_data() {
        let files = plots(&report());
        let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(files.len(), 2 * PLOTS.len(), "{names:?}");
        for (stem, _) in PLOTS {
            let svg = files.iter().find(|f| f.name == format!("{stem}.svg")).unwrap_or_else(|| panic!("no {stem}.svg"));
            let json =
                files.iter().find(|f| f.name == format!("{stem}.json")).unwrap_or_else(|| panic!("no {stem}.json"));
            let text = std::str::from_utf8(&svg.bytes).unwrap();
            assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"), "{stem}.svg");
            let v: serde_json::Value = serde_json::from_slice(&json.bytes).unwrap();
            assert!(v["title"].is_string(), "{stem}.json: {v}");
        }
        let json = |name: &str| -> serde_json::Value {
            serde_json::from_slice(&files.iter().find(|f| f.name == name).unwrap().bytes).unwrap()
        };
        // The data are the report's numbers (in % of FOV_des where the axis says so).
        let tornado = json("check-tornado.json");
        assert!((tornado["series"][0]["values"][0].as_f64().unwrap() + 1.8).abs() < 1e-12, "{tornado}");
        assert_eq!(tornado["categories"][0], "aperture.hole_diameter (±0.02 mm)");
        let margins = json("check-margins.json");
        assert_eq!(margins["counts"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).sum::<u64>(), 400);
        assert_eq!(margins["bins"], 20);
        let fov = json("check-fov.json");
        assert_eq!(fov["series"][0]["style"], "fill");
        assert_eq!(fov["series"][0]["colour"], colour::CENTRE);
    }

    #[test]
    fn output_is_deterministic() {
        let r = report();
        assert_eq!(markdown(&r), markdown(&r));
        assert_eq!(html(&r, Some(PNG)), html(&r, Some(PNG)));
        assert_eq!(plots(&r), plots(&r));
        let mut later = r.clone();
        later.timings_ms = vec![("trace".into(), 99999)];
        assert_eq!(html(&r, Some(PNG)), html(&later, Some(PNG)), "timings must not reach the document");
    }

    #[test]
    fn an_empty_or_degenerate_report_still_renders() {
        let mut r = report();
        r.design.kappa_t.clear();
        r.design.lenses.clear();
        r.design.scene_scan.clear();
        r.sensitivity.clear();
        r.top_deviations.clear();
        r.shortcuts.clear();
        r.tolerance.band.clear();
        r.tolerance.margins = vec![f64::NAN, 0.01];
        r.tolerance.yield_ci95 = [f64::NAN, f64::INFINITY];
        r.psf = PsfCompareRow { kappa_t: f64::NAN, angle_deg: vec![], nominal: vec![], worst: vec![] };
        let md = markdown(&r);
        assert!(md.contains("No deviation was evaluated.") && md.contains("Every sample went the full path"));
        assert!(md.contains("no lens evaluated"), "{md}");
        assert_eq!(html(&r, Some(PNG)).matches("<svg").count(), PLOTS.len());
        assert_eq!(plots(&r).len(), 2 * PLOTS.len());
    }

    #[test]
    fn numbers_read_as_written() {
        assert_eq!(g(0.5), "0.5");
        assert_eq!(g(19.781), "19.78");
        assert_eq!(g(0.0004), "0.0004");
        assert_eq!(g(0.00123), "0.00123");
        assert_eq!(g(f64::INFINITY), "∞");
        assert_eq!(g(-0.0), "0");
        assert_eq!(g(-0.04), "−0.04");
        assert_eq!(pct(-0.031), "−3.10 %");
        assert_eq!(pct0(0.9366), "93.7 %");
        assert_eq!(distance(None), "infinity");
    }
}
