//! measurements.csv: every point of a bench run, one line each, and the reader that brings
//! a run back (to redraw its figures on a machine other than the one that measured it).

use std::fmt::Write as _;
use std::path::Path;

use super::thesis_numbers::{table_6_2, table_6_3, APPENDIX};
use super::{Backend, Measurement, Series};
use crate::scene::RenderSettings;
use crate::{Error, Result};

/// The header line; the reader insists on it, so a file from elsewhere is not misread.
pub const HEADER: &str = "series,scene,objects,lights,width,height,depth,backend,ms,thesis_s";

/// No bench writes more points than this; a longer file is not one of ours.
const MAX_ROWS: usize = 100_000;

/// The thesis's number for a point, where the thesis gives one.
fn thesis_seconds(m: &Measurement) -> Option<f64> {
    match (m.series, m.backend) {
        (Series::Objects, _) => table_6_2(m.objects, m.settings.depth),
        (Series::CpuGpuObjects, Backend::Cpu) => {
            table_6_3(m.objects, m.settings.depth).map(|t| t.0)
        }
        (Series::CpuGpuObjects, Backend::Gpu) => {
            table_6_3(m.objects, m.settings.depth).map(|t| t.1)
        }
        (Series::Appendix, _) => APPENDIX
            .iter()
            .find(|(n, _)| *n == m.scene)
            .map(|(_, t)| *t),
        _ => None,
    }
}

/// Every point, one line each.
pub fn write(all: &[Measurement]) -> String {
    let mut out = format!("{HEADER}\n");
    for m in all {
        let _ = writeln!(
            out,
            "{},\"{}\",{},{},{},{},{},{},{:.6},{}",
            m.series.name(),
            m.scene.replace('"', "\"\""),
            m.objects,
            m.lights,
            m.settings.width,
            m.settings.height,
            m.settings.depth,
            m.backend.name(),
            m.ms,
            thesis_seconds(m).map_or(String::new(), |t| t.to_string())
        );
    }
    out
}

/// One field of a line, with the 1-based column it starts at.
struct Field {
    text: String,
    column: usize,
}

/// Splits a line at commas outside quotes; `""` inside quotes is one quote.
fn split(line: &str) -> std::result::Result<Vec<Field>, (usize, &'static str)> {
    let mut fields = Vec::new();
    let mut chars = line.char_indices().peekable();
    let mut text = String::new();
    let mut column = 1;
    let mut quoted = false;
    while let Some((i, c)) = chars.next() {
        match (c, quoted) {
            ('"', false) if text.is_empty() => quoted = true,
            ('"', true) if chars.peek().is_some_and(|&(_, n)| n == '"') => {
                chars.next();
                text.push('"');
            }
            ('"', true) => {
                quoted = false;
                if chars.peek().is_some_and(|&(_, n)| n != ',') {
                    return Err((i + 2, "a comma after the closing quote"));
                }
            }
            (',', false) => {
                fields.push(Field {
                    text: std::mem::take(&mut text),
                    column,
                });
                column = i + 2;
            }
            (c, _) => text.push(c),
        }
    }
    if quoted {
        return Err((line.len() + 1, "a closing quote"));
    }
    fields.push(Field { text, column });
    Ok(fields)
}

fn series_named(name: &str) -> Option<Series> {
    [
        Series::Objects,
        Series::Lights,
        Series::CpuGpuObjects,
        Series::CpuGpuLights,
        Series::Appendix,
    ]
    .into_iter()
    .find(|s| s.name() == name)
}

fn backend_named(name: &str) -> Option<Backend> {
    [Backend::Gpu, Backend::Cpu]
        .into_iter()
        .find(|b| b.name() == name)
}

/// Reads what `write` wrote. `path` only names the file in errors, which read
/// `file:line:column: expected …, found …`.
pub fn read(text: &str, path: &Path) -> Result<Vec<Measurement>> {
    let bad = |line: usize, column: usize, expected: &str, found: &str| {
        Error::Invalid(format!(
            "{}:{line}:{column}: expected {expected}, found {found}",
            path.display()
        ))
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    match lines.next() {
        Some((_, header)) if header.trim_end() == HEADER => {}
        Some((_, header)) => {
            return Err(bad(
                1,
                1,
                &format!("the header `{HEADER}`"),
                &format!("`{header}`"),
            ))
        }
        None => return Err(bad(1, 1, "the header line", "an empty file")),
    }
    let mut out = Vec::new();
    for (n, line) in lines {
        let line = line.trim_end_matches('\r');
        if line.is_empty() {
            continue;
        }
        if out.len() == MAX_ROWS {
            return Err(bad(n, 1, &format!("at most {MAX_ROWS} points"), "more"));
        }
        let fields = split(line).map_err(|(col, what)| bad(n, col, what, "the end of the line"))?;
        if fields.len() != 10 {
            return Err(bad(
                n,
                1,
                "10 fields",
                &format!("{} field(s)", fields.len()),
            ));
        }
        let whole = |f: &Field| {
            f.text
                .parse::<u32>()
                .map_err(|_| bad(n, f.column, "a whole number", &format!("`{}`", f.text)))
        };
        let series = series_named(&fields[0].text)
            .ok_or_else(|| bad(n, 1, "a series name", &format!("`{}`", fields[0].text)))?;
        let backend = backend_named(&fields[7].text).ok_or_else(|| {
            bad(
                n,
                fields[7].column,
                "`gpu` or `cpu`",
                &format!("`{}`", fields[7].text),
            )
        })?;
        let ms = fields[8]
            .text
            .parse::<f64>()
            .ok()
            .filter(|ms| ms.is_finite() && *ms >= 0.0)
            .ok_or_else(|| {
                bad(
                    n,
                    fields[8].column,
                    "a time in milliseconds, finite and not negative",
                    &format!("`{}`", fields[8].text),
                )
            })?;
        out.push(Measurement {
            series,
            scene: fields[1].text.clone(),
            objects: whole(&fields[2])?,
            lights: whole(&fields[3])?,
            settings: RenderSettings {
                width: whole(&fields[4])?,
                height: whole(&fields[5])?,
                depth: whole(&fields[6])?,
            },
            backend,
            ms,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(series: Series, scene: &str, backend: Backend, ms: f64) -> Measurement {
        Measurement {
            series,
            scene: scene.into(),
            objects: 20,
            lights: 3,
            settings: RenderSettings {
                width: 700,
                height: 700,
                depth: 2,
            },
            backend,
            ms,
        }
    }

    #[test]
    fn what_is_written_reads_back() {
        let all = vec![
            point(
                Series::Objects,
                "generated 20 objects 1 light(s)",
                Backend::Gpu,
                0.282048,
            ),
            point(
                Series::CpuGpuObjects,
                "a \"quoted\", name",
                Backend::Cpu,
                17.5,
            ),
            point(Series::Appendix, "time", Backend::Gpu, 6114.752),
        ];
        let text = write(&all);
        assert_eq!(read(&text, Path::new("m.csv")).unwrap(), all);
        // The thesis's number rides along for readers of the file, not for `read`.
        assert!(text.contains(",gpu,6114.752000,18.512\n"), "{text}");
    }

    fn error(text: &str) -> String {
        read(text, Path::new("m.csv")).unwrap_err().to_string()
    }

    #[test]
    fn bad_files_say_where_and_what() {
        assert_eq!(
            error(""),
            "m.csv:1:1: expected the header line, found an empty file"
        );
        assert!(error("a,b\n").starts_with("m.csv:1:1: expected the header"));
        let row = |r: &str| format!("{HEADER}\n{r}\n");
        assert_eq!(
            error(&row("objects,\"x\",20,1,700,700,0,gpu,0.5")),
            "m.csv:2:1: expected 10 fields, found 9 field(s)"
        );
        assert_eq!(
            error(&row("object,\"x\",20,1,700,700,0,gpu,0.5,")),
            "m.csv:2:1: expected a series name, found `object`"
        );
        assert_eq!(
            error(&row("objects,\"x\",2x,1,700,700,0,gpu,0.5,")),
            "m.csv:2:13: expected a whole number, found `2x`"
        );
        assert_eq!(
            error(&row("objects,\"x\",20,1,700,700,0,tpu,0.5,")),
            "m.csv:2:28: expected `gpu` or `cpu`, found `tpu`"
        );
        assert_eq!(
            error(&row("objects,\"x\",20,1,700,700,0,gpu,NaN,")),
            "m.csv:2:32: expected a time in milliseconds, finite and not negative, found `NaN`"
        );
        assert_eq!(
            error(&row("objects,\"x,20,1,700,700,0,gpu,0.5,")),
            "m.csv:2:35: expected a closing quote, found the end of the line"
        );
    }
}
