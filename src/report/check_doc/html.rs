//! `check.html`: `check.md` through pulldown-cmark, every plot's image replaced by its SVG inline and
//! `render.png` by its bytes as a data URI, in one inline style sheet; no script, no font, no URL.

use std::collections::BTreeMap;

use pulldown_cmark::{html::push_html, CowStr, Event, Options, Parser, Tag, TagEnd};

use super::plots::plots;
use super::sections::markdown;
use super::text::escape;
use super::{RENDER_CAPTION, RENDER_PNG};
use crate::report::check::CheckReport;
use crate::report::plot::inline_svg;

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
