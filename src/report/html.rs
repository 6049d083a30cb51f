//! The report page: one self-contained HTML file (inline CSS, no scripts) beside its PNGs. Every
//! string from the input goes through [`escape_html`].

use std::fmt::Write;

use super::{ReportInput, ResultEntry};
use crate::util::stats::median_p95;
use crate::{Error, Result};

/// One figure on the page: its file name beside the page, and its caption.
pub(super) struct Figure {
    pub(super) file: String,
    pub(super) caption: String,
}

/// The figures, by section.
#[derive(Default)]
pub(super) struct Figures {
    pub(super) confusion: Vec<Figure>,
    pub(super) timing: Vec<Figure>,
    pub(super) polar: Vec<Figure>,
    pub(super) distances: Vec<Figure>,
}

/// `s` with `&`, `<`, `>`, `"` and `'` replaced by character references, safe in text and in
/// quoted attribute values.
pub fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:2em auto;max-width:1100px;\
padding:0 1em;color:#212121;line-height:1.45}\
h1{font-size:1.7em;margin-bottom:.2em}h2{font-size:1.3em;margin-top:2em;border-bottom:1px solid #ddd}\
h3{font-size:1.05em;margin-bottom:.3em}\
table{border-collapse:collapse;margin:.5em 0 1em}th,td{border:1px solid #ccc;padding:.3em .7em}\
th{background:#f2f5f9;text-align:left}td.n{text-align:right;font-variant-numeric:tabular-nums}\
figure{margin:1em 0;display:inline-block;vertical-align:top;max-width:100%}\
figure img{max-width:100%;height:auto;border:1px solid #eee}\
figcaption{font-size:.9em;color:#555;max-width:800px}\
.grid figure{max-width:48%;margin-right:1%}\
pre{background:#f7f7f7;border:1px solid #e3e3e3;padding:.8em;overflow:auto;font-size:.85em}\
.empty{color:#777;font-style:italic}";

/// The whole page.
pub(super) fn page(input: &ReportInput, figures: &Figures) -> Result<String> {
    let mut h = String::new();
    let title = if input.title.trim().is_empty() { "mudra evaluation report" } else { input.title.as_str() };
    let t = escape_html(title);
    // Writing into a String cannot fail; the unwraps below are on `fmt::Write for String`.
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n"
    );

    h.push_str("<h2>Data set</h2>\n");
    if input.dataset.trim().is_empty() {
        h.push_str("<p class=\"empty\">No description given.</p>\n");
    } else {
        let _ = writeln!(h, "<pre>{}</pre>", escape_html(&input.dataset));
    }

    h.push_str("<h2>Accuracy and time</h2>\n");
    if input.results.is_empty() {
        h.push_str("<p class=\"empty\">No results: nothing was evaluated.</p>\n");
    } else {
        accuracy_table(&mut h, &input.results);
    }
    section(&mut h, "Recognition time per test gesture", &figures.timing, false);

    if !input.results.is_empty() {
        h.push_str("<h2>Per-class precision, recall and F1</h2>\n");
        for r in &input.results {
            per_class_table(&mut h, r);
        }
    }
    section(&mut h, "Confusion matrices", &figures.confusion, false);
    section(&mut h, "Angle histograms on polar axes", &figures.polar, true);
    section(&mut h, "Scores of test gestures against every class", &figures.distances, false);

    h.push_str("<h2>Configuration</h2>\n");
    let config = serde_json::to_string_pretty(&input.configuration)
        .map_err(|e| Error::data(format!("writing the configuration as JSON: {e}")))?;
    let _ = writeln!(h, "<pre>{}</pre>", escape_html(&config));

    if !input.notes.is_empty() {
        h.push_str("<h2>Notes</h2>\n");
        for n in &input.notes {
            let _ = writeln!(h, "<p>{}</p>", escape_html(n));
        }
    }

    // The input itself, for programs that read the page. serde_json writes NaN as null; `<` and
    // `&` are escaped so that no string can close the script element.
    let data = serde_json::to_string(input)
        .map_err(|e| Error::data(format!("writing the report data as JSON: {e}")))?;
    let data = data.replace('<', "\\u003c").replace('>', "\\u003e").replace('&', "\\u0026");
    let _ =
        write!(h, "<script type=\"application/json\" id=\"report-data\">{data}</script>\n</body>\n</html>\n");
    Ok(h)
}

fn section(h: &mut String, title: &str, figures: &[Figure], grid: bool) {
    if figures.is_empty() {
        return;
    }
    let _ = writeln!(h, "<h2>{}</h2>", escape_html(title));
    if grid {
        h.push_str("<div class=\"grid\">\n");
    }
    for f in figures {
        let _ = writeln!(
            h,
            "<figure><img src=\"{file}\" alt=\"{cap}\"><figcaption>{cap}</figcaption></figure>",
            file = escape_html(&f.file),
            cap = escape_html(&f.caption)
        );
    }
    if grid {
        h.push_str("</div>\n");
    }
}

fn accuracy_table(h: &mut String, results: &[ResultEntry]) {
    h.push_str(
        "<table>\n<tr><th>features</th><th>classifier</th><th>accuracy</th><th>with rejection</th>\
         <th>test gestures</th><th>median ms</th><th>p95 ms</th><th>feature ms (median)</th>\
         <th>classify ms (median)</th></tr>\n",
    );
    for r in results {
        let tests: usize = r.confusion.iter().flatten().sum();
        let (median, p95) = median_p95(&r.test_times_ms).map_or((None, None), |(m, p)| (Some(m), Some(p)));
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{tests}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            escape_html(&r.features),
            escape_html(&r.classifier),
            percent(Some(r.accuracy)),
            percent(r.accuracy_with_rejection),
            ms(median),
            ms(p95),
            ms(r.feature_ms_median),
            ms(r.classify_ms_median),
        );
    }
    h.push_str("</table>\n");
}

fn per_class_table(h: &mut String, r: &ResultEntry) {
    let _ = writeln!(h, "<h3>{} + {}</h3>", escape_html(&r.features), escape_html(&r.classifier));
    if r.per_class.is_empty() {
        h.push_str("<p class=\"empty\">No per-class figures given.</p>\n");
        return;
    }
    h.push_str(
        "<table>\n<tr><th>class</th><th>precision</th><th>recall</th><th>F1</th><th>support</th></tr>\n",
    );
    for m in &r.per_class {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td></tr>",
            escape_html(&m.class),
            fixed(m.precision),
            fixed(m.recall),
            fixed(m.f1),
            m.support
        );
    }
    h.push_str("</table>\n");
}

fn percent(x: Option<f64>) -> String {
    match x {
        Some(x) if x.is_finite() => format!("{:.1}%", 100.0 * x),
        Some(_) => "n/a".to_string(),
        None => "&ndash;".to_string(),
    }
}

fn ms(x: Option<f64>) -> String {
    match x {
        Some(x) if x.is_finite() => {
            if x.abs() >= 100.0 {
                format!("{x:.0}")
            } else if x.abs() >= 1.0 {
                format!("{x:.2}")
            } else {
                format!("{x:.3}")
            }
        }
        Some(_) => "n/a".to_string(),
        None => "&ndash;".to_string(),
    }
}

fn fixed(x: f64) -> String {
    if x.is_finite() { format!("{x:.3}") } else { "n/a".to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_every_special_character() {
        assert_eq!(escape_html(r#"<b>&"x"'"#), "&lt;b&gt;&amp;&quot;x&quot;&#39;");
        assert_eq!(escape_html("plain"), "plain");
    }

    #[test]
    fn non_finite_numbers_read_n_a() {
        assert_eq!(percent(Some(f64::NAN)), "n/a");
        assert_eq!(ms(Some(f64::INFINITY)), "n/a");
        assert_eq!(fixed(f64::NAN), "n/a");
        assert_eq!(percent(Some(0.9333)), "93.3%");
    }
}
