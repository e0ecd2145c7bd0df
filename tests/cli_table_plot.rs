//! `plan`, `table` and `plot` through the binary: on the shipped modes
//! study, and on flutter and nonlinear result files written here by hand
//! (their kernels report through the same record fields, SPEC §3).

mod study_support;

use study_support::*;

#[test]
fn plan_shows_count_and_grid_without_work() {
    let dir = tmpdir("plan");
    let o = run_ok(&["plan", "studies/olson-fung-flutter.toml"]);
    let out = stdout(&o);
    assert!(out.contains("jobs: 52"), "{out}");
    assert!(out.contains("10..=35 step 1 (26 values)"), "{out}");
    assert!(out.contains("mach"), "{out}");
    assert!(out.contains("work:"), "{out}");
    let o = run_ok(&["plan", "studies/olson-fung-modes.toml", "--shard", "2/3"]);
    assert!(
        stdout(&o).contains("jobs: 27 (shard 2/3 of 80 in all)"),
        "{}",
        stdout(&o)
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn shipped_modes_study_gives_tables_and_a_plot() {
    let dir = tmpdir("modes-table");
    let out = dir.join("modes.jsonl");
    let o = run_ok(&[
        "run",
        "studies/olson-fung-modes.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("80 ok, 0 errors, 0 skipped of 80 jobs"),
        "{}",
        stderr(&o)
    );
    let recs = records(&[&out]);
    assert_eq!(recs.len(), 80);

    let md = stdout(&run_ok(&["table", out.to_str().unwrap()]));
    // The study names its units (in-lbf-s): the headings say them.
    assert!(md.contains("## pm = 0 psi, px = 0 lbf"), "{md}");
    assert!(md.contains("## pm = 0.5 psi, px = 0 lbf"), "{md}");
    assert!(
        md.contains("E = 1.6e7 psi, nu = 0.35, h = 0.004 in"),
        "{md}"
    );
    assert!(
        md.contains(
            "| n | f1 (Hz) | f2 (Hz) | f3 (Hz) | f4 (Hz) | f5 (Hz) | f6 (Hz) | elements | mesh_error | converged | note |"
        ),
        "{md}"
    );
    for n in 1..=40 {
        assert_eq!(md.matches(&format!("\n| {n} | ")).count(), 2, "row n = {n}");
    }
    assert!(md.contains("Lowest frequency:"), "{md}");

    let csv = stdout(&run_ok(&[
        "table",
        out.to_str().unwrap(),
        "--format",
        "csv",
    ]));
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 81);
    assert!(rows[0].starts_with("pm,px,n,status,f1_hz,"), "{}", rows[0]);
    // CSV keeps every digit: the first frequency reads back to the record's.
    let first: Vec<&str> = rows[1].split(',').collect();
    let id_row = recs
        .values()
        .find(|v| v["n"] == 1 && v["pm"] == 0.0)
        .unwrap();
    assert_eq!(
        first[4].parse::<f64>().unwrap(),
        id_row["freqs_hz"][0].as_f64().unwrap()
    );

    let svg = dir.join("fig/modes.svg");
    run_ok(&[
        "plot",
        out.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    let elements = svg_elements(&text);
    // Two curves (pm = 0, 0.5) of 40 points each, and a dot in each of
    // their legend entries.
    assert_eq!(elements.iter().filter(|e| *e == "circle").count(), 80 + 2);
    assert!(text.contains("pm = 0.5"), "legend");
    assert!(text.contains("Lowest natural frequency"));
}

fn flutter_line(id: &str, n: usize, pm: f64, crit: Option<f64>) -> String {
    serde_json::json!({
        "id": id, "analysis": "flutter", "n": n, "pm": pm, "px": 0.0, "mach": 3.0,
        "status": "ok", "p_inf_crit": crit, "flutter_freq_hz": crit.map(|c| 400.0 + c),
    })
    .to_string()
}

#[test]
fn flutter_boundary_table_and_stability_map() {
    let dir = tmpdir("flutter-table");
    // Two shards of one flutter study; one job failed, one found no flutter.
    let a = [
        flutter_line("a1", 20, 0.0, Some(1.5)),
        flutter_line("a2", 22, 0.0, Some(0.75)),
        flutter_line("a3", 20, 0.5, Some(2.0)),
        r#"{"id":"a4","analysis":"flutter","n":24,"pm":0.5,"px":0.0,"mach":3.0,"status":"error","error":"eigen solver failed: no convergence"}"#.to_string(),
    ];
    let b = [
        flutter_line("b1", 21, 0.0, Some(1.0)),
        flutter_line("b2", 21, 0.5, None),
        flutter_line("b3", 22, 0.5, Some(1.75)),
    ];
    let pa = write(&dir, "a.jsonl", &(a.join("\n") + "\n"));
    let pb = write(&dir, "b.jsonl", &(b.join("\n") + "\n{\"id\":\"b4\",\"anal"));
    let (sa, sb) = (pa.to_str().unwrap(), pb.to_str().unwrap());

    let o = run_ok(&["table", sa, sb]);
    let md = stdout(&o);
    assert!(stderr(&o).contains("skipped 1 lines"), "{}", stderr(&o));
    assert!(md.contains("## pm = 0, px = 0, mach = 3"), "{md}");
    assert!(
        md.contains("| 22 | 0.75 | 400.75 | - | - | - | - |  **critical** |"),
        "{md}"
    );
    assert!(
        // Records without a meta: how many jobs the plan has is not known.
        md.contains(
            "Critical n = 22 (least over the jobs present: completeness unknown): \
             p_inf_crit = 0.75, flutter_freq_hz = 400.75"
        ),
        "{md}"
    );
    assert!(md.contains("| 21 | none | none | - | - | - | - |"), "{md}");
    assert!(
        md.contains("| 24 | - | - | - | - | - | - | error: eigen solver failed: no convergence |"),
        "{md}"
    );
    assert!(md.contains("| 0.5 | 0 | 3 | 22 | 1.75 | 401.75 |"), "{md}");

    let csv = stdout(&run_ok(&["table", sa, sb, "--format", "csv"]));
    let expected = "pm,px,mach,n,status,p_inf_crit,flutter_freq_hz,critical,elements_used,mesh_error,basis_change,converged,unconverged,note
0,0,3,20,ok,1.5,401.5,false,,,,,,
0,0,3,21,ok,1,401,false,,,,,,
0,0,3,22,ok,0.75,400.75,true,,,,,,
0.5,0,3,20,ok,2,402,false,,,,,,
0.5,0,3,21,ok,,,false,,,,,,
0.5,0,3,22,ok,1.75,401.75,true,,,,,,
0.5,0,3,24,error,,,false,,,,,,error: eigen solver failed: no convergence
";
    assert_eq!(csv, expected);

    let svg = dir.join("map.svg");
    run_ok(&["plot", sa, sb, "--out", svg.to_str().unwrap()]);
    let text = std::fs::read_to_string(&svg).unwrap();
    svg_elements(&text);
    assert!(text.contains("p_inf_crit"));
    assert!(text.contains("pm = 0.5"), "legend names the curves");
}

#[test]
fn frequency_amplitude_plot() {
    let dir = tmpdir("nonlinear-plot");
    let mut lines = String::new();
    for n in [22, 23] {
        for (i, a) in [0.5, 1.0, 1.5, 2.0].iter().enumerate() {
            lines += &serde_json::json!({
                "id": format!("{n}-{i}"), "analysis": "nonlinear", "n": n, "pm": 0.0, "px": 0.0,
                "mach": 3.0, "p_inf": 1.2, "amplitude": a, "model": "uncoupled", "status": "ok",
                "omega_linear_hz": 500.0, "omega_ratio": 1.0 - 0.01 * a * a * (n as f64 - 21.0),
            })
            .to_string();
            lines.push('\n');
        }
    }
    let p = write(&dir, "nl.jsonl", &lines);
    let svg = dir.join("fa.svg");
    let o = run_ok(&["plot", p.to_str().unwrap(), "--out", svg.to_str().unwrap()]);
    assert!(stderr(&o).contains("2 curves"), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    svg_elements(&text);
    assert!(text.contains("n = 22") && text.contains("n = 23"));
    let md = stdout(&run_ok(&["table", p.to_str().unwrap()]));
    assert!(
        // omega_ratio − 1 = −0.01 · 2² · 2 = −0.08 (to round-off of the ratio); no omega_spread: "-".
        md.contains("| 23 | 0 | 0 | 3 | 1.2 | 2 | 500 | -8.000000e-2 | - |  |"),
        "{md}"
    );
}

#[test]
fn unreadable_results_exit_1() {
    let o = run(&["table", "/nonexistent/x.jsonl"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let dir = tmpdir("empty-results");
    let empty = write(&dir, "e.jsonl", "");
    let o = run(&[
        "plot",
        empty.to_str().unwrap(),
        "--out",
        dir.join("x.svg").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!dir.join("x.svg").exists());
}

#[test]
fn limit_cycle_table_and_bifurcation_plot() {
    let dir = tmpdir("lco");
    let mut lines = String::new();
    for (i, (p, status, a)) in [
        (1.2, "decayed", 0.0005),
        (1.5, "settled", 2.5),
        (1.8, "diverged", 1000.0),
    ]
    .iter()
    .enumerate()
    {
        lines += &serde_json::json!({
            "id": format!("lco-{i}"), "analysis": "nonlinear", "n": 23, "pm": 0.5, "px": 0.0,
            "mach": 3.0, "p_inf": p, "amplitude": null, "model": "coupled", "status": "ok",
            "omega_linear_hz": null, "omega_ratio": null, "lco_status": status,
            "lco_amplitude": a, "lco_freq_hz": 560.0, "beyond_linear_structure": *a > 1.0,
        })
        .to_string();
        lines.push('\n');
    }
    let p = write(&dir, "lco.jsonl", &lines);
    let md = stdout(&run_ok(&["table", p.to_str().unwrap()]));
    assert!(
        md.contains("| 23 | 0.5 | 0 | 3 | 1.5 | settled | 2.5 | 560 | true |  |"),
        "{md}"
    );
    assert!(md.contains("| 1.8 | diverged | 1000 |"), "{md}");
    let svg = dir.join("lco.svg");
    let o = run_ok(&["plot", p.to_str().unwrap(), "--out", svg.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("1 curve: Limit cycles"),
        "{}",
        stderr(&o)
    );
    svg_elements(&std::fs::read_to_string(&svg).unwrap());
}

/// A text or a circle of an SVG written by `plot`, as a box in pixels.
#[derive(Debug, Clone)]
struct Drawn {
    text: Option<String>,
    font: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

fn attribute(tag: &str, name: &str) -> Option<f64> {
    let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    tag[at..].split('"').next()?.parse().ok()
}

/// The boxes of the texts and circles of a `plot` SVG, and its size. A
/// text's width is taken as 0.6 of its font size a character (sans-serif
/// averages about 0.55; `plot` wraps its lines by the same measure);
/// plotters writes `y` at the top of the text (`dy="0.76em"`). Rotated
/// texts (the y axis' label) are turned about their anchor.
fn drawn_boxes(svg: &str) -> ((f64, f64), Vec<Drawn>) {
    let root = &svg[..svg.find('>').unwrap()];
    let size = (
        attribute(root, "width").unwrap(),
        attribute(root, "height").unwrap(),
    );
    let mut out = Vec::new();
    for piece in svg.split('<').skip(1) {
        let (tag, rest) = piece.split_once('>').unwrap_or((piece, ""));
        if tag.starts_with("text ") {
            let content = rest.trim().to_string();
            let font = attribute(tag, "font-size").unwrap();
            let (x, y) = (attribute(tag, "x").unwrap(), attribute(tag, "y").unwrap());
            let w = 0.6 * font * content.chars().count() as f64;
            let (x0, x1) = if tag.contains("text-anchor=\"middle\"") {
                (x - w / 2.0, x + w / 2.0)
            } else {
                (x, x + w)
            };
            let (x0, x1, y0, y1) = if tag.contains("rotate(270") {
                (x, x + font, y - (x1 - x), y + (x - x0))
            } else {
                (x0, x1, y, y + font)
            };
            out.push(Drawn {
                text: Some(content),
                font,
                x0,
                x1,
                y0,
                y1,
            });
        } else if tag.starts_with("circle ") {
            let (cx, cy, r) = (
                attribute(tag, "cx").unwrap(),
                attribute(tag, "cy").unwrap(),
                attribute(tag, "r").unwrap(),
            );
            out.push(Drawn {
                text: None,
                font: 0.0,
                x0: cx - r,
                x1: cx + r,
                y0: cy - r,
                y1: cy + r,
            });
        }
    }
    (size, out)
}

/// Every text of the shipped references' figures lies inside the canvas,
/// and no legend entry covers a point: the legend is under the chart. The
/// boxes are computed from the SVG (the default figure of the boundary
/// study with its footnotes; its 44-curve branch diagram, both waves; a
/// selection of it; the stability map).
#[test]
fn plot_text_fits_the_canvas_and_the_legend_covers_no_point() {
    let dir = tmpdir("plot-layout");
    let boundary = "results/reference/olson-fung-flutter-boundary.jsonl";
    let cases: [(&str, &[&str]); 4] = [
        (boundary, &[]),
        (boundary, &["--axes", "branches"]),
        (
            boundary,
            &["--axes", "branches", "--n", "24,25", "--pm", "0"],
        ),
        ("results/reference/olson-fung-flutter.jsonl", &[]),
    ];
    for (k, (input, extra)) in cases.iter().enumerate() {
        let svg = dir.join(format!("fig{k}.svg"));
        let mut args = vec!["plot", input, "--out", svg.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = run_ok(&args);
        let text = std::fs::read_to_string(&svg).unwrap();
        svg_elements(&text);
        let ((w, h), boxes) = drawn_boxes(&text);
        let at = format!("{input} {extra:?}: {}", stdout(&o));
        for b in boxes.iter().filter(|b| b.text.is_some()) {
            assert!(
                b.x0 >= 0.0 && b.x1 <= w && b.y0 >= 0.0 && b.y1 <= h,
                "{at}: text {b:?} outside the {w} x {h} canvas"
            );
        }
        // The legend's texts: 13 px nominal (plotters writes 0.806 of it).
        let legend: Vec<&Drawn> = boxes
            .iter()
            .filter(|b| b.text.is_some() && (b.font - 13.0 * 0.806).abs() < 0.05)
            .collect();
        assert!(!legend.is_empty(), "{at}: no legend");
        for l in &legend {
            for c in boxes.iter().filter(|b| b.text.is_none()) {
                let apart = c.x1 <= l.x0 || c.x0 >= l.x1 || c.y1 <= l.y0 || c.y0 >= l.y1;
                assert!(apart, "{at}: legend text {l:?} covers the point {c:?}");
            }
        }
        if k == 1 {
            // Both waves of every record: 22 records, 44 curves.
            for wave in ["standing", "travelling"] {
                let entries = legend
                    .iter()
                    .filter(|l| l.text.as_deref().unwrap().contains(wave))
                    .count();
                assert_eq!(entries, 22, "{at}: {wave} legend entries");
            }
        }
        if k == 2 {
            assert!(text.contains("selected: --n 24,25 --pm 0"), "{at}");
            assert_eq!(legend.len(), 4, "{at}: n = 24, 25 at pm = 0, two waves");
        }
    }
    // A selection of nothing is refused, naming the option and what the
    // files hold.
    let o = run(&[
        "plot",
        boundary,
        "--out",
        dir.join("none.svg").to_str().unwrap(),
        "--n",
        "99",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--n 99 selects no record: the files hold n = 20, 21"),
        "{}",
        stderr(&o)
    );
}
