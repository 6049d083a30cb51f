//! Readers for time-series gesture data that arrive as sequences of vectors rather than video.
//!
//! - The UEA/UCR archive's `.ts` format (sktime, aeon): `#` comment lines, `@` header lines
//!   (`@problemName`, `@timeStamps`, `@missing`, `@univariate`, `@dimensions`, `@equalLength`,
//!   `@seriesLength`, `@classLabel true c1 c2 ...`), `@data`, then one case a line: channels
//!   separated by `:`, values by `,`, the class label last. Each case becomes a [`Sequence`] with
//!   one row per time step and one column per channel.
//!   Missing values (`?`, or `NaN` as some archive files write them) are filled by linear
//!   interpolation between the nearest known values of the same channel, and by the nearest known
//!   value at either end; a channel with no known value at all is an error. Time-stamped data
//!   (`@timeStamps true`) and regression files (`@classLabel false`) are refused with an error.
//! - Plain text series: one vector a line, numbers separated by whitespace and/or commas (for
//!   example EgoGestAR's `x y` fingertip positions).
//!
//! Every error names the file and, for a malformed line, its 1-based line number.

use std::path::{Path, PathBuf};

use crate::classify::Labelled;
use crate::sequence::Sequence;
use crate::{Error, Result};

/// Labelled series read from one `.ts` file (or one split of a dataset).
#[derive(Clone, Debug, PartialEq)]
pub struct TsData {
    /// `@problemName`, if the file gives one.
    pub problem: Option<String>,
    /// Class names, in the order of `@classLabel` (label `i` is `classes[i]`).
    pub classes: Vec<String>,
    /// One sequence per case: rows are time steps, columns channels.
    pub sequences: Vec<Sequence>,
    /// Class index of every case.
    pub labels: Vec<usize>,
}

impl TsData {
    /// The data as the classifiers take it.
    pub fn labelled(&self) -> Labelled<'_> {
        Labelled { classes: &self.classes, sequences: &self.sequences, labels: &self.labels }
    }
}

/// Reads one `.ts` file.
pub fn read_ts_file(path: impl AsRef<Path>) -> Result<TsData> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_ts(&text, path)
}

/// Parses the text of a `.ts` file; `path` is only used in error messages.
pub fn parse_ts(text: &str, path: &Path) -> Result<TsData> {
    let err = |line: usize, msg: String| Error::input(path, format!("line {line}: {msg}"));
    let mut problem = None;
    let mut classes: Option<Vec<String>> = None;
    let mut dims: Option<usize> = None;
    let mut series_len: Option<usize> = None;
    let mut equal_length = false;
    // `@missing false` and `@univariate true` are promises about the data: a case that breaks one
    // is an error rather than read as something else.
    let mut missing = true;
    let mut univariate = false;
    let mut in_data = false;
    let mut sequences = Vec::new();
    let mut labels = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !in_data {
            let Some(header) = line.strip_prefix('@') else {
                return Err(err(line_no, "a data line before @data (is the header complete?)".into()));
            };
            let mut words = header.split_whitespace();
            let key = words.next().unwrap_or("").to_ascii_lowercase();
            let rest: Vec<&str> = words.collect();
            let flag = |rest: &[&str]| -> Result<bool> {
                match rest.first().map(|w| w.to_ascii_lowercase()).as_deref() {
                    Some("true") => Ok(true),
                    Some("false") => Ok(false),
                    _ => Err(err(line_no, format!("@{key} needs true or false"))),
                }
            };
            let number = |rest: &[&str]| -> Result<usize> {
                rest.first()
                    .and_then(|w| w.parse().ok())
                    .ok_or_else(|| err(line_no, format!("@{key} needs a whole number")))
            };
            match key.as_str() {
                "problemname" => problem = rest.first().map(|s| s.to_string()),
                "timestamps" if flag(&rest)? => {
                    return Err(err(line_no, "time-stamped .ts data is not supported".into()));
                }
                "timestamps" => {
                    flag(&rest)?;
                }
                "missing" => missing = flag(&rest)?,
                "univariate" => univariate = flag(&rest)?,
                "dimensions" => dims = Some(number(&rest)?),
                "equallength" => equal_length = flag(&rest)?,
                "serieslength" => series_len = Some(number(&rest)?),
                "classlabel" => {
                    if !flag(&rest)? {
                        return Err(err(
                            line_no,
                            "@classLabel false (regression data) is not supported".into(),
                        ));
                    }
                    let names: Vec<String> = rest[1..].iter().map(|s| s.to_string()).collect();
                    if names.is_empty() {
                        return Err(err(line_no, "@classLabel true lists no class names".into()));
                    }
                    if let Some(k) = (1..names.len()).find(|&k| names[..k].contains(&names[k])) {
                        return Err(err(
                            line_no,
                            format!("@classLabel names class {:?} twice; give every class once", names[k]),
                        ));
                    }
                    classes = Some(names);
                }
                "targetlabel" => {
                    return Err(err(line_no, "regression .ts data is not supported".into()));
                }
                "data" => {
                    if classes.is_none() {
                        return Err(err(
                            line_no,
                            "@data before @classLabel: the class names are unknown".into(),
                        ));
                    }
                    in_data = true;
                }
                // Unknown headers (newer archive versions add some) carry nothing we need.
                _ => {}
            }
            continue;
        }
        let Some(classes) = classes.as_ref() else {
            return Err(err(line_no, "@data before @classLabel: the class names are unknown".into()));
        };
        let (seq, label) = parse_case(line, classes, missing).map_err(|m| err(line_no, m))?;
        if let Some(d) = dims
            && seq.dim() != d
        {
            return Err(err(line_no, format!("{} channels, but @dimensions is {d}", seq.dim())));
        }
        if univariate && seq.dim() != 1 {
            return Err(err(
                line_no,
                format!("{} channels, but @univariate is true (set it to false)", seq.dim()),
            ));
        }
        if let Some(first) = sequences.first().map(Sequence::dim)
            && seq.dim() != first
        {
            return Err(err(line_no, format!("{} channels, the first case has {first}", seq.dim())));
        }
        if equal_length
            && let Some(n) = series_len
            && seq.len() != n
        {
            return Err(err(line_no, format!("{} time steps, but @seriesLength is {n}", seq.len())));
        }
        if equal_length
            && let Some(first) = sequences.first().map(Sequence::len)
            && seq.len() != first
        {
            return Err(err(
                line_no,
                format!("{} time steps, the first case has {first}, but @equalLength is true", seq.len()),
            ));
        }
        sequences.push(seq);
        labels.push(label);
    }
    if !in_data {
        return Err(Error::input(path, "no @data line: not a .ts file?"));
    }
    if sequences.is_empty() {
        return Err(Error::input(path, "no cases after @data"));
    }
    Ok(TsData { problem, classes: classes.unwrap_or_default(), sequences, labels })
}

/// One data line: `v,v,...:v,v,...:label`. `missing`: whether `?` / `NaN` may stand for a value.
fn parse_case(
    line: &str,
    classes: &[String],
    missing: bool,
) -> std::result::Result<(Sequence, usize), String> {
    let mut parts: Vec<&str> = line.split(':').collect();
    let label_text = parts.pop().unwrap_or("").trim();
    if parts.is_empty() {
        return Err("no ':' before the class label".into());
    }
    let label = classes
        .iter()
        .position(|c| c == label_text)
        .ok_or_else(|| format!("class label {label_text:?} is not one of @classLabel's {classes:?}"))?;
    let mut channels = Vec::with_capacity(parts.len());
    for (c, part) in parts.iter().enumerate() {
        let mut values = Vec::new();
        for tok in part.split(',') {
            let tok = tok.trim();
            if tok == "?" || tok.eq_ignore_ascii_case("nan") {
                if !missing {
                    return Err(format!(
                        "channel {}: a missing value {tok:?}, but @missing is false (set it to true if \
                         the data has gaps)",
                        c + 1
                    ));
                }
                values.push(None);
            } else {
                match tok.parse::<f64>() {
                    Ok(v) if v.is_finite() => values.push(Some(v)),
                    _ => return Err(format!("channel {}: {tok:?} is not a number", c + 1)),
                }
            }
        }
        channels.push(fill_missing(values).ok_or_else(|| format!("channel {} has no known value", c + 1))?);
    }
    let n = channels[0].len();
    if let Some((c, ch)) = channels.iter().enumerate().find(|(_, ch)| ch.len() != n) {
        return Err(format!("channel {} has {} values, channel 1 has {n}", c + 1, ch.len()));
    }
    let d = channels.len();
    let mut data = vec![0.0; n * d];
    for (c, ch) in channels.iter().enumerate() {
        for (t, v) in ch.iter().enumerate() {
            data[t * d + c] = *v;
        }
    }
    Sequence::from_vec(d, data).map(|s| (s, label)).map_err(|e| e.to_string())
}

/// Linear interpolation over missing values; the nearest known value at the ends. `None` when no
/// value is known.
fn fill_missing(values: Vec<Option<f64>>) -> Option<Vec<f64>> {
    let known: Vec<usize> = (0..values.len()).filter(|&i| values[i].is_some()).collect();
    let (&first, &last) = (known.first()?, known.last()?);
    let mut out = Vec::with_capacity(values.len());
    let mut next = 0;
    for (i, v) in values.iter().enumerate() {
        if let Some(v) = v {
            out.push(*v);
            next += 1;
            continue;
        }
        let value = if i < first {
            values[first]?
        } else if i > last {
            values[last]?
        } else {
            let (a, b) = (known[next - 1], known[next]);
            let (va, vb) = (values[a]?, values[b]?);
            va + (vb - va) * (i - a) as f64 / (b - a) as f64
        };
        out.push(value);
    }
    Some(out)
}

/// Reads a dataset folder holding `NAME_TRAIN.ts` and `NAME_TEST.ts` (NAME is the folder's name,
/// or the only such pair in it). The test split's classes are mapped onto the training split's
/// order, so that a label means the same class in both; a class only in the test split is
/// appended to both lists.
pub fn read_ts_dataset(dir: impl AsRef<Path>) -> Result<(TsData, TsData)> {
    let dir = dir.as_ref();
    let (train_path, test_path) = find_pair(dir)?;
    let mut train = read_ts_file(&train_path)?;
    let mut test = read_ts_file(&test_path)?;
    let mut merged = train.classes.clone();
    for c in &test.classes {
        if !merged.contains(c) {
            merged.push(c.clone());
        }
    }
    let map: Vec<usize> =
        test.classes.iter().map(|c| merged.iter().position(|m| m == c).unwrap_or(0)).collect();
    test.labels.iter_mut().for_each(|l| *l = map[*l]);
    train.classes = merged.clone();
    test.classes = merged;
    Ok((train, test))
}

fn find_pair(dir: &Path) -> Result<(PathBuf, PathBuf)> {
    let named = dir
        .file_name()
        .and_then(|n| n.to_str())
        .map(|name| (dir.join(format!("{name}_TRAIN.ts")), dir.join(format!("{name}_TEST.ts"))));
    if let Some((a, b)) = named
        && a.is_file()
        && b.is_file()
    {
        return Ok((a, b));
    }
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut trains = Vec::new();
    for e in entries {
        let p = e.map_err(|e| Error::io(dir, e))?.path();
        if let Some(stem) = p.file_name().and_then(|n| n.to_str()).and_then(|n| n.strip_suffix("_TRAIN.ts")) {
            let test = dir.join(format!("{stem}_TEST.ts"));
            if test.is_file() {
                trains.push((p.clone(), test));
            }
        }
    }
    match trains.len() {
        1 => Ok(trains.remove(0)),
        0 => Err(Error::input(dir, "no NAME_TRAIN.ts and NAME_TEST.ts pair in this folder")),
        k => Err(Error::input(
            dir,
            format!("{k} NAME_TRAIN.ts / NAME_TEST.ts pairs: name the folder after one"),
        )),
    }
}

/// Reads a text series: one vector a line, numbers separated by whitespace and/or commas. Blank
/// lines and `#` comments are skipped. A token that is not a finite number, rows of different
/// widths, or a file with no rows are errors naming the file (and the line and token).
pub fn read_text_series(path: impl AsRef<Path>) -> Result<Sequence> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_text_series(&text, path)
}

/// Parses the text of a series file; `path` is only used in error messages.
pub fn parse_text_series(text: &str, path: &Path) -> Result<Sequence> {
    let mut dim = 0;
    let mut data = Vec::new();
    let mut first_line = 0;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let before = data.len();
        for tok in line.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()) {
            match tok.parse::<f64>() {
                Ok(v) if v.is_finite() => data.push(v),
                _ => {
                    return Err(Error::input(path, format!("line {}: {tok:?} is not a number", k + 1)));
                }
            }
        }
        let width = data.len() - before;
        if width == 0 {
            return Err(Error::input(path, format!("line {}: no numbers", k + 1)));
        }
        if dim == 0 {
            dim = width;
            first_line = k + 1;
        } else if width != dim {
            return Err(Error::input(
                path,
                format!("line {}: {width} values, but line {first_line} has {dim}", k + 1),
            ));
        }
    }
    if dim == 0 {
        return Err(Error::input(path, "the series file is empty (no rows of numbers)"));
    }
    Sequence::from_vec(dim, data).map_err(|e| Error::input(path, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_values_interpolate() {
        let v = fill_missing(vec![None, Some(1.0), None, None, Some(4.0), None]).unwrap();
        assert_eq!(v, vec![1.0, 1.0, 2.0, 3.0, 4.0, 4.0]);
        assert!(fill_missing(vec![None, None]).is_none());
        let t = "@problemName X\n@classLabel true a b\n@data\n1,?,3:?,5,?:b\n";
        let d = parse_ts(t, Path::new("x.ts")).unwrap();
        assert_eq!(d.sequences[0].as_slice(), &[1.0, 5.0, 2.0, 5.0, 3.0, 5.0]);
        assert_eq!(d.labels, vec![1]);
    }

    #[test]
    fn header_errors() {
        let p = Path::new("h.ts");
        assert!(parse_ts("@classLabel true a\n1,2:a\n", p).is_err());
        assert!(parse_ts("@data\n1,2:a\n", p).is_err());
        let e = parse_ts("@timeStamps true\n@classLabel true a\n@data\n", p).unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
        assert!(parse_ts("@classLabel true a\n@data\n", p).is_err());
        let e = parse_ts("@classLabel true a\n@data\n1,2:c\n", p).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("\"c\""), "{e}");
        let e = parse_ts("@dimensions 2\n@classLabel true a\n@data\n1,2:a\n", p).unwrap_err().to_string();
        assert!(e.contains("@dimensions"), "{e}");
        let e = parse_ts("@classLabel true a\n@data\n1,2:1:a\n", p).unwrap_err().to_string();
        assert!(e.contains("channel 2 has 1 values"), "{e}");
    }

    #[test]
    fn text_series_errors() {
        let p = Path::new("s.txt");
        let s = parse_text_series("1 2\n3,4\n\n5\t6\n", p).unwrap();
        assert_eq!((s.len(), s.dim()), (3, 2));
        assert!(parse_text_series("\n# nothing\n", p).unwrap_err().to_string().contains("empty"));
        let e = parse_text_series("1 2\n1 2 3\n", p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("line 1 has 2"), "{e}");
    }
}
