//! Parsers that cannot be crashed: every reader of a file a user hands mudra (`.ts` archives,
//! text series, Webots motion CSVs, model JSON, the lexicon) is fed mutated valid files and
//! arbitrary bytes. Whatever comes in, the reader returns: never a panic; an error names the file
//! (and the line, when a number on a line is not finite); a series it accepts holds only finite
//! numbers.
//!
//! Seeds are real files: a few cases of `../shared`'s GunPoint and EgoGestAR trajectories when
//! `../shared` is there (small literals of the same shape otherwise), a motion CSV written by
//! `mudra mimic`, models written by `mudra train`, and the built-in lexicon. The number of cases
//! per property is `MUDRA_PARSER_CASES` (default 256).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use mudra::classify::Classifier;
use mudra::dataset::timeseries::{read_text_series, read_ts_file};
use mudra::lexicon::Lexicon;
use mudra::model::Model;
use mudra::robot::webots::MotionFile;
use mudra::{Error, Sequence};
use proptest::prelude::*;
use proptest::sample::{Index, select};
use proptest::test_runner::{Config, TestCaseError, TestRunner};

// ---------------------------------------------------------------------------------------------
// Seeds

/// A small two-channel `.ts` file with the archive's full header (used beside GunPoint's).
const TOY_TS: &str = "\
# A two-channel toy problem.
@problemName Toy
@timeStamps false
@missing false
@univariate false
@dimensions 2
@equalLength true
@seriesLength 3
@classLabel true up down
@data
1,2,3:10,20,30:up
3,2.5,1e-3:30,20,-10:down
4,5,6:40,50,60:up
";

/// Another, with missing values where the header allows them.
const GAPPY_TS: &str = "\
@problemName Gappy
@missing true
@classLabel true a b
@data
1,?,3:?,5,?:b
NaN,2,3,4:1,2,3,4:a
";

/// EgoGestAR's trajectory format: `x y` fingertip positions.
const TOY_SERIES: &str = "\
1.650000e+02 3.390000e+02
1.655000e+02 3.384000e+02
1.665000e+02 3.372000e+02
1.700000e+02,3.300000e+02
";

/// A shared file's lines up to `@data` (all of them for a file without one), then `cases` more,
/// when `../shared` is there.
fn shared_head(rel: &str, cases: usize) -> Option<String> {
    let p = common::shared(rel)?;
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let data = text.lines().position(|l| l.trim().eq_ignore_ascii_case("@data")).map_or(0, |k| k + 1);
    Some(text.lines().take(data + cases).map(|l| format!("{l}\n")).collect())
}

fn mudra(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_mudra")).args(args).output().expect("mudra runs");
    assert!(o.status.success(), "mudra {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
}

struct Seeds {
    ts: Vec<String>,
    series: Vec<String>,
    motion: Vec<String>,
    models: Vec<String>,
    lexicons: Vec<String>,
}

/// The seeds, made once for every property (running `mudra mimic` and `mudra train`).
fn seeds() -> &'static Seeds {
    static SEEDS: OnceLock<Seeds> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let path = |n: &str| tmp.path().join(n).to_string_lossy().into_owned();

        let mut ts = vec![TOY_TS.to_string(), GAPPY_TS.to_string()];
        // Keep three cases of each (a GunPoint case is one line of 150 values).
        ts.extend(shared_head("data/uea/GunPoint/GunPoint_TRAIN.ts", 3));
        ts.extend(shared_head("data/uea/BasicMotions/BasicMotions_TRAIN.ts", 3));

        let mut series = vec![TOY_SERIES.to_string()];
        for class in ["carret", "circlecc"] {
            series.extend(shared_head(&format!("data/egogestar/trajectories/train/{class}/1.txt"), 12));
        }

        // A motion file as `mudra mimic` writes it: the first 30 rows and the last.
        mudra(&["mimic", "ABOVE", "--csv", &path("above.csv")]);
        let text = std::fs::read_to_string(path("above.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() > 31, "mimic wrote {} rows", lines.len());
        let mut head: String = lines[..30].iter().map(|l| format!("{l}\n")).collect();
        head.push_str(lines[lines.len() - 1]);
        head.push('\n');
        let motion = vec![head];

        // Models as `mudra train` writes them, on a small series dataset of three classes.
        let data = tmp.path().join("paths");
        for (c, class) in ["LEFT", "RIGHT", "UP"].iter().enumerate() {
            std::fs::create_dir_all(data.join(class)).unwrap();
            for k in 0..3 {
                let rows: String = (0..8)
                    .map(|t| {
                        let s = (t as f64 + 0.3 * k as f64) * (c as f64 + 1.0);
                        format!("{:.3} {:.3}\n", s.sin() * 10.0, s.cos() * 5.0 + c as f64)
                    })
                    .collect();
                std::fs::write(data.join(class).join(format!("{k}.txt")), rows).unwrap();
            }
        }
        let mut models = Vec::new();
        for (features, classifier) in
            [("raw", "bhattacharyya"), ("znorm", "hmm"), ("path", "dtw"), ("raw", "nn-cityblock")]
        {
            let out = path(&format!("{features}-{classifier}.json"));
            let dir = data.to_string_lossy();
            mudra(&["train", &dir, "-o", &out, "--features", features, "--classifier", classifier, "-q"]);
            models.push(std::fs::read_to_string(&out).unwrap());
        }

        // The built-in lexicon, and two of its gestures on their own.
        let full =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/lexicon.json")).unwrap();
        let mut small = Lexicon::builtin();
        small.gestures.truncate(2);
        let lexicons = vec![full, serde_json::to_string_pretty(&small).unwrap()];

        Seeds { ts, series, motion, models, lexicons }
    })
}

// ---------------------------------------------------------------------------------------------
// Mutations

/// What the number replacements write: non-finite spellings, overflowing and huge counts, and a
/// few odd but finite ones.
const ODD_NUMBERS: [&str; 22] = [
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "Infinity",
    "1e999",
    "-1e999",
    "1e-999",
    "1e308",
    "99999999999999999999999",
    "18446744073709551616",
    "4294967296",
    "2147483648",
    "-2147483649",
    "-1",
    "0",
    "-0",
    "",
    "?",
    "0x1F",
    "1.5",
];

/// Spellings of a number that no format here accepts as a value.
const NON_FINITE: [&str; 7] = ["nan", "NaN", "inf", "-inf", "Infinity", "1e999", "-1e999"];

#[derive(Clone, Debug)]
enum Mutation {
    Truncate(Index),
    Flip(Index, u8),
    Insert(Index, u8),
    Delete(Index),
    DuplicateLine(Index),
    DropLine(Index),
    Number(Index, &'static str),
    Splice(Index, Vec<u8>),
    Empty,
    Garbage(Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let byte = prop_oneof![any::<u8>(), select(b"0123456789,:;.-+eE \t\r\n@#?\"{}[]\\\xff\x00".to_vec()),];
    prop_oneof![
        2 => any::<Index>().prop_map(Mutation::Truncate),
        3 => (any::<Index>(), 0u8..8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        3 => (any::<Index>(), byte).prop_map(|(i, b)| Mutation::Insert(i, b)),
        3 => any::<Index>().prop_map(Mutation::Delete),
        2 => any::<Index>().prop_map(Mutation::DuplicateLine),
        2 => any::<Index>().prop_map(Mutation::DropLine),
        5 => (any::<Index>(), select(&ODD_NUMBERS[..])).prop_map(|(i, s)| Mutation::Number(i, s)),
        1 => (any::<Index>(), prop::collection::vec(any::<u8>(), 1..32)).prop_map(|(i, b)| Mutation::Splice(i, b)),
        1 => Just(Mutation::Empty),
        1 => prop::collection::vec(any::<u8>(), 0..256).prop_map(Mutation::Garbage),
    ]
}

/// Byte ranges of the number tokens of `text` (outside JSON strings when `json`).
fn numbers(text: &[u8], json: bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let (mut i, mut in_string) = (0, false);
    while i < text.len() {
        let c = text[i];
        if json && in_string {
            match c {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        if json && c == b'"' {
            in_string = true;
            i += 1;
            continue;
        }
        let starts = c.is_ascii_digit() || (c == b'-' && text.get(i + 1).is_some_and(u8::is_ascii_digit));
        let glued =
            i > 0 && (text[i - 1].is_ascii_alphanumeric() || text[i - 1] == b'_' || text[i - 1] == b'.');
        if starts && !glued {
            let end = (i + 1..text.len())
                .find(|&j| !(text[j].is_ascii_digit() || b".eE+-".contains(&text[j])))
                .unwrap_or(text.len());
            out.push((i, end));
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

/// Start and end (after the newline) of every line.
fn lines(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &c) in text.iter().enumerate() {
        if c == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < text.len() {
        out.push((start, text.len()));
    }
    out
}

fn apply(text: &mut Vec<u8>, m: &Mutation, json: bool) {
    let at = |i: &Index, len: usize| if len == 0 { 0 } else { i.index(len) };
    match m {
        Mutation::Truncate(i) => text.truncate(at(i, text.len() + 1)),
        Mutation::Flip(i, bit) if !text.is_empty() => {
            let k = at(i, text.len());
            text[k] ^= 1 << bit;
        }
        Mutation::Insert(i, b) => text.insert(at(i, text.len() + 1), *b),
        Mutation::Delete(i) if !text.is_empty() => {
            text.remove(at(i, text.len()));
        }
        Mutation::DuplicateLine(i) | Mutation::DropLine(i) => {
            let ls = lines(text);
            if ls.is_empty() {
                return;
            }
            let (a, b) = ls[at(i, ls.len())];
            if matches!(m, Mutation::DropLine(_)) {
                text.drain(a..b);
            } else {
                let mut line = text[a..b].to_vec();
                if line.last() != Some(&b'\n') {
                    line.insert(0, b'\n');
                }
                text.splice(b..b, line);
            }
        }
        Mutation::Number(i, s) => {
            let ns = numbers(text, json);
            if !ns.is_empty() {
                let (a, b) = ns[at(i, ns.len())];
                text.splice(a..b, s.bytes());
            }
        }
        Mutation::Splice(i, bytes) => {
            let k = at(i, text.len() + 1);
            text.splice(k..k, bytes.iter().copied());
        }
        Mutation::Empty => text.clear(),
        Mutation::Garbage(bytes) => *text = bytes.clone(),
        Mutation::Flip(..) | Mutation::Delete(_) => {}
    }
}

// ---------------------------------------------------------------------------------------------
// The properties

/// One parser under test: reads a file, and checks what it accepted.
struct Parser {
    name: &'static str,
    file: &'static str,
    json: bool,
    seeds: fn(&Seeds) -> &[String],
    /// Reads the file; `Ok(())` when accepted and sound, `Err(message)` when refused; a panic or
    /// an accepted file that is unsound fails the property.
    read: fn(&Path) -> Result<Result<(), String>, TestCaseError>,
    /// Whether a number token at this line of a seed must stay numeric-only (a value the format
    /// checks): those replaced by a non-finite spelling must be refused with the line.
    checked: fn(line: &str, token_start_in_line: usize) -> bool,
}

fn refused<T>(r: mudra::Result<T>) -> Result<T, String> {
    r.map_err(|e: Error| e.to_string())
}

fn finite(seq: &Sequence) -> Result<(), TestCaseError> {
    prop_assert!(seq.as_slice().iter().all(|v| v.is_finite()), "a non-finite value was accepted");
    prop_assert!(!seq.is_empty() && seq.dim() > 0, "an empty series was accepted");
    Ok(())
}

fn read_ts(p: &Path) -> Result<Result<(), String>, TestCaseError> {
    match refused(read_ts_file(p)) {
        Ok(d) => {
            prop_assert!(!d.sequences.is_empty());
            prop_assert_eq!(d.sequences.len(), d.labels.len());
            for (s, &l) in d.sequences.iter().zip(&d.labels) {
                finite(s)?;
                prop_assert!(l < d.classes.len());
            }
            let mut names = d.classes.clone();
            names.sort();
            names.dedup();
            prop_assert_eq!(names.len(), d.classes.len(), "duplicate class names were accepted");
            Ok(Ok(()))
        }
        Err(e) => Ok(Err(e)),
    }
}

fn read_series(p: &Path) -> Result<Result<(), String>, TestCaseError> {
    match refused(read_text_series(p)) {
        Ok(s) => finite(&s).map(Ok),
        Err(e) => Ok(Err(e)),
    }
}

fn read_motion(p: &Path) -> Result<Result<(), String>, TestCaseError> {
    match refused(MotionFile::read(p)) {
        Ok(m) => {
            prop_assert!(!m.rows.is_empty() && (1..=1000).contains(&m.sampling));
            let traj = m.to_trajectory();
            prop_assert!(traj.dt_s.is_finite() && traj.dt_s > 0.0);
            prop_assert!(traj.rows.iter().flatten().all(|a| a.is_finite()));
            Ok(Ok(()))
        }
        Err(e) => Ok(Err(e)),
    }
}

fn read_model(p: &Path) -> Result<Result<(), String>, TestCaseError> {
    match refused(Model::load(p)) {
        Ok(m) => {
            prop_assert_eq!(&m.classes, &m.classifier.classes().to_vec());
            // A model that loads must also answer (or refuse) a gesture without panicking.
            let seq = Sequence::from_vec(2, (0..16).map(|v| (v as f64).sin()).collect()).unwrap();
            if let Ok(d) = m.decide_sequence(&seq, None) {
                let pred = d.prediction;
                prop_assert!(pred.best < m.classes.len());
                prop_assert_eq!(pred.scores.len(), m.classes.len());
            }
            Ok(Ok(()))
        }
        Err(e) => Ok(Err(e)),
    }
}

fn read_lexicon(p: &Path) -> Result<Result<(), String>, TestCaseError> {
    match refused(Lexicon::load(p)) {
        Ok(lex) => {
            for g in &lex.gestures {
                for i in 0..=8 {
                    let k = g.pose_at(i as f64 / 8.0);
                    prop_assert!(k.left.angles().iter().chain(&k.right.angles()).all(|a| a.is_finite()));
                }
            }
            Ok(Ok(()))
        }
        Err(e) => Ok(Err(e)),
    }
}

/// `.ts` data: every number on a data line (a class label that is a number included: it names
/// no class then) and in the counted headers; not free text, nor the class names themselves.
fn ts_checked(line: &str, _: usize) -> bool {
    let l = line.trim_start().to_ascii_lowercase();
    !l.starts_with('#') && !l.starts_with("@problemname") && !l.starts_with("@classlabel")
}

fn every_number(_: &str, _: usize) -> bool {
    true
}

/// Motion rows: fields 1..=23 are read; 24..=27 are unused text (`60,R,R,R`).
fn motion_checked(line: &str, at: usize) -> bool {
    line[..at].matches(',').count() < 23
}

const PARSERS: [Parser; 5] = [
    Parser { name: "ts", file: "seed.ts", json: false, seeds: |s| &s.ts, read: read_ts, checked: ts_checked },
    Parser {
        name: "text series",
        file: "seed.txt",
        json: false,
        seeds: |s| &s.series,
        read: read_series,
        checked: every_number,
    },
    Parser {
        name: "motion csv",
        file: "seed.csv",
        json: false,
        seeds: |s| &s.motion,
        read: read_motion,
        checked: motion_checked,
    },
    Parser {
        name: "model",
        file: "seed.json",
        json: true,
        seeds: |s| &s.models,
        read: read_model,
        checked: every_number,
    },
    Parser {
        name: "lexicon",
        file: "lexicon.json",
        json: true,
        seeds: |s| &s.lexicons,
        read: read_lexicon,
        checked: every_number,
    },
];

fn cases() -> u32 {
    std::env::var("MUDRA_PARSER_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config { cases, failure_persistence: None, ..Config::default() })
}

/// Writes `bytes` as the parser's file in `dir` and reads it; an error must name the file.
fn read_bytes(p: &Parser, dir: &Path, bytes: &[u8]) -> Result<Result<(), String>, TestCaseError> {
    let file: PathBuf = dir.join(p.file);
    std::fs::write(&file, bytes).unwrap();
    let r = (p.read)(&file)?;
    if let Err(e) = &r {
        prop_assert!(
            e.contains(&*file.to_string_lossy()),
            "{}: the error does not name the file: {e}",
            p.name
        );
        prop_assert!(!e.trim().is_empty());
    }
    Ok(r)
}

#[test]
fn every_seed_is_read() {
    let seeds = seeds();
    let dir = tempfile::tempdir().unwrap();
    for p in &PARSERS {
        for (k, s) in (p.seeds)(seeds).iter().enumerate() {
            let r = read_bytes(p, dir.path(), s.as_bytes()).unwrap();
            assert!(r.is_ok(), "{} seed {k} is refused: {r:?}\n{s}", p.name);
        }
    }
}

#[test]
fn mutated_files_never_crash_a_parser() {
    let seeds = seeds();
    let dir = tempfile::tempdir().unwrap();
    for p in &PARSERS {
        let n = (p.seeds)(seeds).len();
        let strategy = (0..n, prop::collection::vec(mutation(), 1..5));
        let started = std::time::Instant::now();
        runner(cases())
            .run(&strategy, |(seed, muts)| {
                let mut bytes = (p.seeds)(seeds)[seed].as_bytes().to_vec();
                for m in &muts {
                    apply(&mut bytes, m, p.json);
                }
                read_bytes(p, dir.path(), &bytes).map(|_| ())
            })
            .unwrap_or_else(|e| panic!("{}: {e}", p.name));
        eprintln!("{}: {} mutated files in {:.2?}", p.name, cases(), started.elapsed());
    }
}

#[test]
fn arbitrary_bytes_never_crash_a_parser() {
    let dir = tempfile::tempdir().unwrap();
    for p in &PARSERS {
        runner(cases())
            .run(&prop::collection::vec(any::<u8>(), 0..512), |bytes| {
                read_bytes(p, dir.path(), &bytes).map(|_| ())
            })
            .unwrap_or_else(|e| panic!("{}: {e}", p.name));
    }
}

/// A checked number replaced by `nan`, `inf` or `1e999` is refused, naming its line.
#[test]
fn non_finite_numbers_are_refused_with_their_line() {
    let seeds = seeds();
    let dir = tempfile::tempdir().unwrap();
    for p in &PARSERS {
        // Per seed, the checked number tokens: (start, end, 1-based line).
        let tokens: Vec<Vec<(usize, usize, usize)>> = (p.seeds)(seeds)
            .iter()
            .map(|seed| {
                let text = seed.as_bytes();
                let ls = lines(text);
                numbers(text, p.json)
                    .into_iter()
                    .filter_map(|(a, b)| {
                        let k = ls.partition_point(|&(_, end)| end <= a);
                        let (start, end) = ls[k];
                        let line = std::str::from_utf8(&text[start..end]).unwrap();
                        (p.checked)(line, a - start).then_some((a, b, k + 1))
                    })
                    .collect()
            })
            .collect();
        let strategy = (0..tokens.len(), any::<Index>(), select(&NON_FINITE[..]));
        runner(cases())
            .run(&strategy, |(seed, which, bad)| {
                let text = (p.seeds)(seeds)[seed].as_bytes();
                let checked = &tokens[seed];
                prop_assume!(!checked.is_empty());
                let (a, b, line_no) = checked[which.index(checked.len())];
                // `nan` is how some archive files write a missing value, where the header allows them.
                let gaps = String::from_utf8_lossy(text).to_ascii_lowercase().contains("@missing true");
                prop_assume!(!(p.name == "ts" && gaps && bad.eq_ignore_ascii_case("nan")));
                let mut bytes = text.to_vec();
                bytes.splice(a..b, bad.bytes());
                match read_bytes(p, dir.path(), &bytes)? {
                    Ok(()) => prop_assert!(false, "{}: {bad:?} on line {line_no} was accepted", p.name),
                    Err(e) => prop_assert!(
                        e.contains(&format!("line {line_no}")),
                        "{}: {bad:?} on line {line_no}: the error does not name the line: {e}",
                        p.name
                    ),
                }
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{}: {e}", p.name));
    }
}
