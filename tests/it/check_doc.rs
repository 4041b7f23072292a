//! `check.html` in a real browser: headless Chromium (Debian's `chromium`, installed by `tests/run`)
//! renders the page written from the example report (`report::check_doc::example`, the one the unit
//! tests read back too), and `tests/interop/check_html_shot.py`
//! measures the screenshot with Pillow. Each plot carries a colour no other plot uses (the centre
//! lens's Monte Carlo band, the histogram bars, the nominal PSF's fill, the tornado bars), so the
//! pixels tell that every plot was drawn, and where. The report's values are plausible, not physics:
//! this is about rendering. The same check run on a page with two plots broken must fail on exactly
//! those two, or it would prove nothing.

use lensmold::report::check_doc::example::report;
use lensmold::report::check_doc::{colour, html};
use lensmold::report::plot::FILL_OPACITY;
use serde_json::Value;

use crate::cli_util::Dir;
use crate::interop::run_python_check;

/// Tall enough for the whole page at 1400 px wide (with this report it ends near 5 000 px).
const WINDOW: (u32, u32) = (1400, 6000);

/// The plots' identifying colours, in page order, each with the opacity it is drawn at and the fewest
/// pixels that count as drawn. Chromium 156 drew, with this report: the centre band alone 4 299 px,
/// histogram bars 127 442, the PSF fill 34 268, tornado bars 4 665 and 4 258; the minimums are a
/// third of those or less, and above what a legend swatch (24 x 12 = 288 px) shows on its own (the
/// broken band below leaves 300).
const PLOT_COLOURS: [(&str, &str, f64, u64); 5] = [
    ("fov band", colour::CENTRE, FILL_OPACITY, 1400),
    ("margin histogram", colour::HISTOGRAM, 1.0, 10_000),
    ("psf fill", colour::PSF_NOMINAL, FILL_OPACITY, 8000),
    ("tornado low", colour::TORNADO_LOW, 1.0, 1400),
    ("tornado high", colour::TORNADO_HIGH, 1.0, 1400),
];

/// Chromium's screenshot of `page` (written into `dir`), measured for every plot colour.
fn shoot(dir: &Dir, page: &str) -> Value {
    let html = dir.create("check.html", page);
    let png = dir.path().join("shot.png");
    let mut args = vec![
        html.display().to_string(),
        png.display().to_string(),
        "--window".into(),
        format!("{},{}", WINDOW.0, WINDOW.1),
    ];
    for (name, c, alpha, _) in PLOT_COLOURS {
        args.extend(["--colour".into(), format!("{name}={c}@{alpha}")]);
    }
    run_python_check("check_html_shot.py", &args)
}

/// What is wrong with a screenshot: blank, too little text, or a plot's colour (nearly) missing.
fn render_failures(shot: &Value) -> Vec<String> {
    let mut bad = Vec::new();
    if shot["width"] != WINDOW.0 || shot["height"] != WINDOW.1 {
        bad.push(format!("screenshot is {}x{}", shot["width"], shot["height"]));
    }
    if shot["non_white"].as_f64().unwrap_or(0.0) < 0.02 {
        bad.push(format!("blank page: non-white fraction {}", shot["non_white"]));
    }
    if shot["dark"].as_u64().unwrap_or(0) < 20_000 {
        bad.push(format!("almost no text: {} dark pixels", shot["dark"]));
    }
    for (name, _, _, min) in PLOT_COLOURS {
        let count = shot["colours"][name]["count"].as_u64().unwrap_or(0);
        if count < min {
            bad.push(format!("{name}: {count} pixels < {min}"));
        }
    }
    bad
}

#[test]
fn check_html_renders_every_plot_in_chromium() {
    let dir = Dir::new();
    let shot = shoot(&dir, &html(&report(), None));
    let bad = render_failures(&shot);
    assert!(bad.is_empty(), "{bad:?}\n{shot:#}");
    let ink = shot["last_ink_row"].as_u64().unwrap();
    assert!(
        ink + 100 < u64::from(WINDOW.1),
        "the page runs past the window (ink down to row {ink}): make WINDOW taller"
    );
    // Each plot is drawn in its own place, in the page's order: FOV, margins, PSF, tornado.
    let bbox = |name: &str| -> [u64; 4] {
        let b = &shot["colours"][name]["bbox"];
        [0, 1, 2, 3].map(|i| b[i].as_u64().unwrap_or_else(|| panic!("{name} has no bbox: {shot:#}")))
    };
    let order: Vec<[u64; 4]> = ["fov band", "margin histogram", "psf fill", "tornado low"].map(bbox).to_vec();
    for pair in order.windows(2) {
        assert!(pair[0][3] < pair[1][1], "plots overlap or are out of order: {order:?}");
    }
    // A plot is at least half its drawn size on screen (720 x 460 px; its plot area 452 x 364).
    for [x0, y0, x1, y1] in &order[..3] {
        assert!(x1 - x0 > 200 && y1 - y0 > 100, "a plot drawn too small: {order:?}");
    }
}

#[test]
fn a_page_whose_plots_do_not_render_fails_the_screenshot_check() {
    let page = html(&report(), None);
    // Break two plots the ways an SVG writer can: the FOV band's outline unparsable (NaN points), and
    // the tornado chart's root element misspelt, so the browser draws none of its children.
    let fov_band = page.find(r#"<polygon"#).expect("the FOV band");
    let points = fov_band + page[fov_band..].find(r#"points=""#).unwrap() + r#"points=""#.len();
    let end = points + page[points..].find('"').unwrap();
    let mut broken = format!("{}NaN,NaN NaN,NaN{}", &page[..points], &page[end..]);
    let tornado = broken.rfind("<svg ").expect("the tornado chart is the last plot");
    broken.replace_range(tornado..tornado + 4, "<svgx");
    let dir = Dir::new();
    let bad = render_failures(&shoot(&dir, &broken));
    let names: Vec<&str> = bad.iter().map(|b| b.split(':').next().unwrap()).collect();
    assert_eq!(names, ["fov band", "tornado low", "tornado high"], "{bad:?}");
}
