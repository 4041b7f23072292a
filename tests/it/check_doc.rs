//! `check.html` in a real browser: headless Chromium (Debian's `chromium`, installed by `tests/run`)
//! renders the page written from the example report (`report::check_doc::example`, the one the unit
//! tests read back too), and `tests/interop/check_html_shot.py`
//! measures the screenshot with Pillow. Each plot carries a colour no other plot uses (the centre
//! lens's Monte Carlo band, the histogram bars, the nominal PSF's fill, the tornado bars), so the
//! pixels tell that every plot was drawn, and where. The report's values are plausible, not physics:
//! this is about rendering. The same check run on a page with two plots broken must fail on exactly
//! those two, or it would prove nothing. The real command's page gets the same screenshot check in
//! `check::the_same_seed_gives_the_same_report_apart_from_timings`, which has one at hand.

use lensmold::report::check_doc::example::report;
use lensmold::report::check_doc::{colour, html};
use lensmold::report::plot::FILL_OPACITY;
use serde_json::Value;

use crate::cli_util::Dir;
use crate::interop::run_python_check;

/// A screenshot's window and the fewest pixels of each of [`PLOT_COLOURS`] that count as drawn.
pub(crate) struct Screen {
    pub window: (u32, u32),
    pub mins: [u64; 6],
}

/// For the example report: tall enough for the whole page at 1400 px wide (it ends near 6 000 px).
const EXAMPLE: Screen = Screen { window: (1400, 7000), mins: [1400, 1400, 10_000, 8000, 1400, 1400] };

/// For a real command's page (a small check's ends near 6 000 px), whose plots have the data's shapes
/// (a centre lens's narrow PSF fills 7 766 px where the example's fills 34 268): three legend swatches'
/// worth of each colour, so a plot counts as drawn only if more than its legend is on the page.
/// The pairs plot is not required there: that check (`lenses = ["centre"]`) models no strip, so its page
/// has no boundaries along the bend (the example's page has them).
pub(crate) const REAL_PAGE: Screen =
    Screen { window: (1400, 12_000), mins: [3 * 288, 0, 3 * 288, 3 * 288, 3 * 288, 3 * 288] };

/// The plots' identifying colours, in page order, each with the opacity it is drawn at. Chromium 156
/// drew, with the example report: the centre band alone 4 299 px, histogram bars 127 442, the PSF fill
/// 34 268, tornado bars 4 665 and 4 258; [`EXAMPLE`]'s minimums are a third of those or less, and above
/// what a legend swatch (24 x 12 = 288 px) shows on its own (the broken band below leaves 300).
const PLOT_COLOURS: [(&str, &str, f64); 6] = [
    ("fov band", colour::CENTRE, FILL_OPACITY),
    ("pairs pass band", colour::PASS_BAND, FILL_OPACITY),
    ("margin histogram", colour::HISTOGRAM, 1.0),
    ("psf fill", colour::PSF_NOMINAL, FILL_OPACITY),
    ("tornado low", colour::TORNADO_LOW, 1.0),
    ("tornado high", colour::TORNADO_HIGH, 1.0),
];

/// Chromium's screenshot of `page` (written into `dir`) in `screen`'s window, measured for every plot
/// colour.
pub(crate) fn shoot(dir: &Dir, page: &str, screen: &Screen) -> Value {
    let html = dir.create("check.html", page);
    let png = dir.path().join("shot.png");
    let (w, h) = screen.window;
    let mut args = vec![html.display().to_string(), png.display().to_string(), "--window".into(), format!("{w},{h}")];
    for (name, c, alpha) in PLOT_COLOURS {
        args.extend(["--colour".into(), format!("{name}={c}@{alpha}")]);
    }
    run_python_check("check_html_shot.py", &args)
}

/// What is wrong with a screenshot: not the window's size, blank, too little text, a plot's colour
/// (nearly) missing, or the page running past the window.
pub(crate) fn render_failures(shot: &Value, screen: &Screen) -> Vec<String> {
    let mut bad = Vec::new();
    if shot["width"] != screen.window.0 || shot["height"] != screen.window.1 {
        bad.push(format!("screenshot is {}x{}", shot["width"], shot["height"]));
    }
    if shot["non_white"].as_f64().unwrap_or(0.0) < 0.02 {
        bad.push(format!("blank page: non-white fraction {}", shot["non_white"]));
    }
    if shot["dark"].as_u64().unwrap_or(0) < 20_000 {
        bad.push(format!("almost no text: {} dark pixels", shot["dark"]));
    }
    for ((name, _, _), &min) in PLOT_COLOURS.iter().zip(&screen.mins) {
        let count = shot["colours"][name]["count"].as_u64().unwrap_or(0);
        if count < min {
            bad.push(format!("{name}: {count} pixels < {min}"));
        }
    }
    if shot["last_ink_row"].as_u64().is_none_or(|ink| ink + 100 >= u64::from(screen.window.1)) {
        bad.push(format!("the page runs past the window (ink down to row {}): make it taller", shot["last_ink_row"]));
    }
    bad
}

#[test]
fn check_html_renders_every_plot_in_chromium() {
    let dir = Dir::new();
    let shot = shoot(&dir, &html(&report(), None), &EXAMPLE);
    let bad = render_failures(&shot, &EXAMPLE);
    assert!(bad.is_empty(), "{bad:?}\n{shot:#}");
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
    let bad = render_failures(&shoot(&dir, &broken, &EXAMPLE), &EXAMPLE);
    let names: Vec<&str> = bad.iter().map(|b| b.split(':').next().unwrap()).collect();
    assert_eq!(names, ["fov band", "tornado low", "tornado high"], "{bad:?}");
}
