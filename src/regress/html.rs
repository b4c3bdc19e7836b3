//! The report of a run: a static `index.html` (no server, no network) with the cases that
//! changed first, each with its golden, its new render, a slider and a flip between the
//! two, the FLIP heat map with its colour scale and the absolute difference amplified, the
//! numbers, the settings and the driver; and every image beside it.

use std::path::{Path, PathBuf};

use super::run::{CaseResult, Outcome};
use super::suite::Suite;
use super::{summary, Summary};
use crate::compare::{difference_image, flip_image, flip_scale_image};
use crate::{Error, Result};

/// The gain of the absolute difference image: a difference of 1/8 shows as white.
const ABS_GAIN: f32 = 8.0;

/// `text` escaped for HTML.
fn html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A case's folder name in the report: its name with `/` as `__`.
fn folder(name: &str) -> String {
    name.replace('/', "__")
}

/// The order cases appear in: what needs a look first.
fn rank(outcome: &Outcome) -> u8 {
    match outcome {
        Outcome::Failed { .. } => 0,
        Outcome::Broken { .. } => 1,
        Outcome::Blessed { .. } => 2,
        Outcome::Passed => 3,
        Outcome::Skipped { .. } => 4,
    }
}

/// Writes the report into `dir` (made if missing) and returns its `index.html`.
pub fn write_report(dir: &Path, suite: &Suite, results: &[CaseResult]) -> Result<PathBuf> {
    let made = |e: std::io::Error, path: &Path| Error::Write {
        path: path.to_owned(),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| made(e, dir))?;
    flip_scale_image(256, 12).save(&dir.join("flip-scale.png"))?;
    let mut order: Vec<&CaseResult> = results.iter().collect();
    order.sort_by_key(|r| (rank(&r.outcome), r.name.clone()));
    let mut sections = String::new();
    for r in order {
        if let Some((new, golden)) = &r.images {
            let case_dir = dir.join(folder(&r.name));
            std::fs::create_dir_all(&case_dir).map_err(|e| made(e, &case_dir))?;
            new.save(&case_dir.join("new.png"))?;
            golden.save(&case_dir.join("golden.png"))?;
            if let Some(c) = &r.comparison {
                flip_image(c, new.width, new.height).save(&case_dir.join("flip.png"))?;
            }
            difference_image(golden, new, ABS_GAIN).save(&case_dir.join("abs.png"))?;
        }
        sections.push_str(&section(r));
    }
    let path = dir.join("index.html");
    let page = page(suite, &summary(results), &sections);
    crate::image::write_atomically(&path, |out| {
        std::io::Write::write_all(out, page.as_bytes()).map_err(|e| e.to_string())
    })?;
    Ok(path)
}

/// One case's section.
fn section(r: &CaseResult) -> String {
    let name = html(&r.name);
    let outcome = r.outcome.name();
    let detail = match &r.outcome {
        Outcome::Passed => String::new(),
        Outcome::Failed { why } => html(why),
        Outcome::Skipped { reason } => html(reason),
        Outcome::Blessed { path } => format!("blessed as {}", html(&path.display().to_string())),
        Outcome::Broken { error } => html(error),
    };
    let driver = r.identity.as_ref().map_or(String::new(), |i| {
        format!("{} / {}", html(&i.device), html(&i.driver))
    });
    let settings = r.settings.map_or(String::new(), |s| {
        format!(
            "{}x{}, depth {}, {}",
            s.width,
            s.height,
            s.depth,
            r.backend.name()
        )
    });
    let mut out = format!(
        "<section class=\"case {outcome}\" id=\"{id}\">\n<h2>{name} <span class=\"badge\">{outcome}\
         </span></h2>\n<p class=\"detail\">{detail}</p>\n<p class=\"meta\">scene {scene}; {settings}; \
         {driver}; held to {held}</p>\n",
        id = html(&folder(&r.name)),
        scene = html(&r.scene.display().to_string()),
        held = r.expectation.unwrap_or("-"),
    );
    if r.images.is_some() {
        let f = html(&folder(&r.name));
        out.push_str(&format!(
            "<div class=\"pair\" data-case=\"{f}\">\n<div class=\"stack\"><img class=\"golden\" \
             src=\"{f}/golden.png\" alt=\"golden\"><img class=\"new\" src=\"{f}/new.png\" \
             alt=\"new render\"></div>\n<label>golden ◀ <input type=\"range\" min=\"0\" \
             max=\"100\" value=\"50\" class=\"slider\"> ▶ new</label> <button class=\"flip\">\
             flip</button>\n</div>\n<div class=\"diffs\"><figure><img src=\"{f}/flip.png\" \
             alt=\"FLIP error\"><figcaption>FLIP error <img class=\"scale\" \
             src=\"flip-scale.png\" alt=\"FLIP scale\"> 0 to 1</figcaption></figure><figure>\
             <img src=\"{f}/abs.png\" alt=\"absolute difference\"><figcaption>absolute \
             difference × {ABS_GAIN}</figcaption></figure></div>\n"
        ));
    }
    if let Some(c) = &r.comparison {
        out.push_str(&format!(
            "<table><tr><th>FLIP mean</th><th>FLIP 99th</th><th>pixels over 2/255</th>\
             <th>RMSE</th><th>largest difference</th></tr><tr><td>{:.5}</td><td>{:.5}</td>\
             <td>{:.4}%</td><td>{:.6}</td><td>{:.6}</td></tr></table>\n",
            c.flip_mean,
            c.flip_p99,
            100.0 * c.over_tolerance() as f64 / c.pixels.max(1) as f64,
            c.rmse,
            c.max_difference
        ));
    }
    out.push_str("</section>\n");
    out
}

/// The whole page around the sections.
fn page(suite: &Suite, s: &Summary, sections: &str) -> String {
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>paprsek test: {name}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; background: #fafafa; color: #222; }}
.case {{ background: white; border: 1px solid #ddd; padding: 1em; margin: 1em 0; }}
.case.failed, .case.broken {{ border-left: 6px solid #c0392b; }}
.case.passed {{ border-left: 6px solid #27ae60; }}
.badge {{ font-size: 0.6em; padding: 0.2em 0.5em; background: #eee; }}
.stack {{ position: relative; display: inline-block; }}
.stack img {{ display: block; image-rendering: pixelated; width: 480px; }}
.stack img.new {{ position: absolute; top: 0; left: 0; clip-path: inset(0 0 0 50%); }}
.diffs figure {{ display: inline-block; margin: 0.5em 1em 0 0; }}
.diffs img {{ width: 320px; image-rendering: pixelated; }}
.diffs img.scale {{ width: 128px; height: 10px; vertical-align: middle; }}
table {{ border-collapse: collapse; margin-top: 0.5em; }}
td, th {{ border: 1px solid #ccc; padding: 0.2em 0.6em; }}
</style></head><body>
<h1>paprsek test: {name}</h1>
<p id="summary">{s}</p>
<p id="images">images loading</p>
{sections}<script>
// Says how many of the page's images loaded: what a test in a browser checks.
window.addEventListener('load', function () {{
  var all = document.images, loaded = 0;
  for (var i = 0; i < all.length; i++) {{
    if (all[i].complete && all[i].naturalWidth > 0) loaded++;
  }}
  document.getElementById('images').textContent = loaded + ' of ' + all.length + ' images loaded';
}});
document.querySelectorAll('.pair').forEach(function (pair) {{
  var img = pair.querySelector('img.new');
  var slider = pair.querySelector('.slider');
  slider.addEventListener('input', function () {{
    img.style.clipPath = 'inset(0 0 0 ' + slider.value + '%)';
  }});
  pair.querySelector('.flip').addEventListener('click', function () {{
    slider.value = slider.value > 0 ? 0 : 100;
    img.style.clipPath = 'inset(0 0 0 ' + slider.value + '%)';
  }});
}});
</script>
</body></html>
"#,
        name = html(&suite.name()),
    )
}
