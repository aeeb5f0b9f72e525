//! Every number README.md and docs/*.md quote from a case's run is today's: each such number
//! carries a marker right after it,
//!
//!     98<!-- quoted: filter_channel filtration.at_end.fed ±0 --> fed
//!
//! naming the case (`cases/<name>.toml`, run by the binary at its defaults as the docs'
//! command runs it), the value's path in its summary JSON, an optional scale (`×1000`: m to
//! mm) and the tolerance the text claims. The test runs each named case once and fails on
//! any quoted number that has drifted beyond its tolerance, or whose path is gone.
//!
//! A path is keys joined by dots; a key may select from an array: `[3]` its element 3,
//! `[-1]` its last, `[#]` how many it holds, `[t=5]` the element whose `t` is 5,
//! `[t=0.5..1]` the mean over the elements with 0.5 ≤ t ≤ 1.

mod common;

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// One marked number in a document.
#[derive(Debug)]
struct Quote {
    /// file:line, for the message.
    at: String,
    quoted: f64,
    case: String,
    path: String,
    scale: f64,
    tolerance: f64,
}

const OPEN: &str = "<!-- quoted:";

/// The markers of one document, each with the number just before it.
fn quotes(file: &Path) -> Vec<Quote> {
    let text = std::fs::read_to_string(file).unwrap();
    let name = file
        .strip_prefix(common::root())
        .unwrap()
        .display()
        .to_string();
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut rest = line;
        let mut before_len = 0;
        while let Some(k) = rest.find(OPEN) {
            let at = format!("{name}:{}", n + 1);
            let before = &line[..before_len + k];
            let body_start = k + OPEN.len();
            let end = rest[body_start..]
                .find("-->")
                .unwrap_or_else(|| panic!("{at}: an unclosed marker"));
            let body = &rest[body_start..body_start + end];
            out.push(parse(&at, before, body));
            before_len += body_start + end + 3;
            rest = &line[before_len..];
        }
    }
    out
}

/// The number that ends `before` and the marker's `body`: case, path, [×scale], ±tolerance.
fn parse(at: &str, before: &str, body: &str) -> Quote {
    // the last run of number characters, a typographic minus read as '-'
    let tail: String = before
        .trim_end()
        .chars()
        .rev()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E' | '−'))
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .map(|c| if c == '−' { '-' } else { c })
        .collect();
    // the longest suffix that parses ("8.6" reads 8.6, "−191" reads −191)
    let quoted = (0..tail.len())
        .filter(|&k| tail.is_char_boundary(k))
        .find_map(|k| tail[k..].parse::<f64>().ok())
        .unwrap_or_else(|| panic!("{at}: no number before the marker ({before:?})"));
    let words: Vec<&str> = body.split_whitespace().collect();
    let (case, path) = match words.as_slice() {
        [case, path, ..] => (case.to_string(), path.to_string()),
        _ => panic!("{at}: a marker is `{OPEN} CASE PATH [×SCALE] ±TOLERANCE -->`"),
    };
    let mut scale = 1.0;
    let mut tolerance = None;
    for w in &words[2..] {
        if let Some(s) = w.strip_prefix('×') {
            scale = s.parse().unwrap_or_else(|_| panic!("{at}: scale {w:?}"));
        } else if let Some(t) = w.strip_prefix('±') {
            tolerance = Some(
                t.parse()
                    .unwrap_or_else(|_| panic!("{at}: tolerance {w:?}")),
            );
        } else {
            panic!("{at}: {w:?} is neither ×scale nor ±tolerance");
        }
    }
    Quote {
        at: at.to_string(),
        quoted,
        case,
        path,
        scale,
        tolerance: tolerance.unwrap_or_else(|| panic!("{at}: a marker states its ±tolerance")),
    }
}

/// The number at `path` in `v` (the module comment's language).
fn resolve(v: &Value, path: &str) -> Result<f64, String> {
    // dots inside a selector (`[t=0.5..1]`) do not separate keys
    let (mut segments, mut depth, mut start) = (Vec::new(), 0, 0);
    for (k, c) in path.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            '.' if depth == 0 => {
                segments.push(&path[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    segments.push(&path[start..]);
    walk(v, &segments)
}

fn walk(v: &Value, segments: &[&str]) -> Result<f64, String> {
    let Some((first, rest)) = segments.split_first() else {
        return v.as_f64().ok_or_else(|| format!("{v} is not a number"));
    };
    let (key, selector) = match first.find('[') {
        Some(k) if first.ends_with(']') => (&first[..k], Some(&first[k + 1..first.len() - 1])),
        _ => (*first, None),
    };
    let v = if key.is_empty() {
        v
    } else {
        v.get(key).ok_or_else(|| format!("no key {key:?}"))?
    };
    let Some(selector) = selector else {
        return walk(v, rest);
    };
    let items = v
        .as_array()
        .ok_or_else(|| format!("{key} is not an array"))?;
    if let Some(times) = selector.strip_prefix("t=") {
        let time = |x: &Value| x.get("t").and_then(Value::as_f64).unwrap_or(f64::NAN);
        let range: Vec<f64> = times
            .split("..")
            .map(|t| t.parse().map_err(|_| format!("time {t:?}")))
            .collect::<Result<_, _>>()?;
        let (lo, hi) = match range.as_slice() {
            [t] => (*t, *t),
            [lo, hi] => (*lo, *hi),
            _ => return Err(format!("selector [{selector}]")),
        };
        // frame times are sums of output intervals: match them to a microsecond
        let chosen: Vec<&Value> = items
            .iter()
            .filter(|x| time(x) >= lo - 1e-6 && time(x) <= hi + 1e-6)
            .collect();
        if chosen.is_empty() {
            return Err(format!("no element of {key} at t in [{lo}, {hi}]"));
        }
        let values: Vec<f64> = chosen
            .iter()
            .map(|x| walk(x, rest))
            .collect::<Result<_, _>>()?;
        return Ok(values.iter().sum::<f64>() / values.len() as f64);
    }
    if selector == "#" {
        return if rest.is_empty() {
            Ok(items.len() as f64)
        } else {
            Err(format!("{key}[#] is a count: nothing after it"))
        };
    }
    let index: i64 = selector
        .parse()
        .map_err(|_| format!("selector [{selector}]"))?;
    let k = if index < 0 {
        items.len() as i64 + index
    } else {
        index
    };
    let item = usize::try_from(k)
        .ok()
        .and_then(|k| items.get(k))
        .ok_or_else(|| format!("{key}[{index}] out of {} elements", items.len()))?;
    walk(item, rest)
}

#[test]
fn the_marker_reader_reads_numbers_paths_and_selections() {
    let q = parse("x:1", "rises from 119", "filter_channel a.b ×1000 ±2");
    assert_eq!(
        (
            q.quoted,
            q.case.as_str(),
            q.path.as_str(),
            q.scale,
            q.tolerance
        ),
        (119.0, "filter_channel", "a.b", 1000.0, 2.0)
    );
    assert_eq!(parse("x:1", "swings to −191", "c p ±1").quoted, -191.0);
    assert_eq!(parse("x:1", "d50 8.6", "c p ±0.05").quoted, 8.6);
    let v: Value = serde_json::json!({
        "frames": [{"t": 0.5, "p": 1.0}, {"t": 0.75, "p": 2.0}, {"t": 1.0, "p": 6.0}],
        "bins": [{"n": 3}, {"n": 4}]
    });
    assert_eq!(resolve(&v, "frames[t=0.5..1].p"), Ok(3.0));
    assert_eq!(resolve(&v, "frames[t=0.75].p"), Ok(2.0));
    assert_eq!(resolve(&v, "bins[-1].n"), Ok(4.0));
    assert_eq!(resolve(&v, "bins[0].n"), Ok(3.0));
    assert_eq!(resolve(&v, "frames[#]"), Ok(3.0));
    assert!(resolve(&v, "bins[2].n").is_err());
    assert!(resolve(&v, "frames[t=2].p").is_err());
    assert!(resolve(&v, "nothing").is_err());
}

/// Runs `cases/<name>.toml` to its end as the docs' command does; its summary.
fn summary_of(name: &str) -> Value {
    let dir = common::scratch(name);
    let out = dir.join(format!("{name}.json"));
    let case = common::case_path(name);
    let run = common::sieveflow(
        &dir,
        &[
            case.to_str().unwrap(),
            "--summary",
            out.to_str().unwrap(),
            "--out",
            dir.join(format!("{name}.mcap")).to_str().unwrap(),
            "--quiet",
        ],
    );
    assert!(
        run.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap()
}

#[test]
fn every_quoted_number_is_what_its_case_produces_today() {
    let root = common::root();
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<_> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let mut by_case: BTreeMap<String, Vec<Quote>> = BTreeMap::new();
    for f in &files {
        for q in quotes(f) {
            by_case.entry(q.case.clone()).or_default().push(q);
        }
    }
    assert!(
        !by_case.is_empty(),
        "no quoted numbers found: the markers' syntax changed?"
    );
    let mut drifted = Vec::new();
    for (case, quotes) in &by_case {
        assert!(
            common::case_path(case).is_file(),
            "{}: no cases/{case}.toml",
            quotes[0].at
        );
        let summary = summary_of(case);
        for q in quotes {
            match resolve(&summary, &q.path) {
                Ok(v) => {
                    let today = v * q.scale;
                    let ok = (today - q.quoted).abs() <= q.tolerance;
                    eprintln!(
                        "{} {}: quoted {} ± {}, today {today:.6} {}",
                        q.at,
                        q.path,
                        q.quoted,
                        q.tolerance,
                        if ok { "ok" } else { "DRIFTED" }
                    );
                    if !ok {
                        drifted.push(format!(
                            "{}: {} {} quotes {} ± {}, today's {case} gives {today}",
                            q.at, case, q.path, q.quoted, q.tolerance
                        ));
                    }
                }
                Err(e) => drifted.push(format!("{}: {case} {}: {e}", q.at, q.path)),
            }
        }
    }
    assert!(drifted.is_empty(), "\n{}", drifted.join("\n"));
}
