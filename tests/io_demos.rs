//! Demonstration files: CSV folders and JSON, and every kind of bad input as an error
//! that names the file and the place.

use std::fs;
use std::path::Path;

use sdmp::io::demos::load;

fn csv(rows: usize, f: impl Fn(f64) -> (f64, f64)) -> String {
    let mut s = String::from("t,x,y\n");
    for i in 0..rows {
        let t = i as f64 * 0.1;
        let (x, y) = f(t);
        s.push_str(&format!("{t},{x},{y}\n"));
    }
    s
}

fn write(dir: &Path, name: &str, text: &str) {
    fs::write(dir.join(name), text).unwrap();
}

#[test]
fn folder_of_csv_in_file_name_order_ignoring_other_files() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "b.csv", &csv(12, |t| (t, 2.0 * t)));
    write(dir.path(), "a.csv", &csv(15, |t| (-t, t * t)));
    write(dir.path(), "manifest.json", "{\"not\": \"a demo\"}");
    write(dir.path(), "notes.txt", "hello");
    let demos = load(dir.path()).unwrap();
    assert_eq!(demos.dof_names(), ["x", "y"]);
    assert_eq!(demos.len(), 2);
    assert_eq!(demos.demos()[0].name(), "a");
    assert_eq!(demos.demos()[0].samples(), 15);
    assert_eq!(
        demos.demos()[1].position(3),
        [0.30000000000000004, 0.6000000000000001]
    );
}

#[test]
fn headerless_csv_gets_q_names_and_json_loads() {
    let dir = tempfile::tempdir().unwrap();
    let body = |k: f64| {
        (0..10)
            .map(|i| format!("{},{},{}\n", i as f64 * 0.5, k * i as f64, 1.0))
            .collect::<String>()
    };
    write(dir.path(), "1.csv", &body(1.0));
    write(dir.path(), "2.csv", &body(2.0));
    let demos = load(dir.path()).unwrap();
    assert_eq!(demos.dof_names(), ["q1", "q2"]);
    assert_eq!(demos.demos()[1].position(9), [18.0, 1.0]);

    let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
    let pos: Vec<Vec<f64>> = t.iter().map(|v| vec![*v, -v]).collect();
    let json = serde_json::json!({"dof_names": ["a", "b"], "demos": [{"name": "one", "t": t, "positions": pos}, {"t": t, "positions": pos}]});
    let file = dir.path().join("demos.json");
    fs::write(&file, json.to_string()).unwrap();
    let demos = load(&file).unwrap();
    assert_eq!(demos.dof_names(), ["a", "b"]);
    assert_eq!(demos.demos()[0].name(), "one");
    assert_eq!(demos.demos()[1].name(), "demo_2");
}

/// Each bad folder gives an error mentioning the file and the expected thing.
#[test]
fn bad_csv_inputs_are_errors_naming_file_and_line() {
    let good = csv(12, |t| (t, t));
    let cases: Vec<(&str, String, &[&str])> = vec![
        ("short", csv(5, |t| (t, t)), &["bad.csv", "at least 10"]),
        (
            "nan",
            good.replace("0.5,0.5", "0.5,NaN"),
            &["bad.csv", "line 7", "not finite"],
        ),
        (
            "text",
            good.replace("0.5,0.5", "0.5,abc"),
            &["bad.csv", "line 7", "column 2", "not a number"],
        ),
        (
            "time order",
            good.replace("0.5,0.5,0.5", "0.3,0.5,0.5"),
            &["bad.csv", "line 7", "increase"],
        ),
        (
            "ragged",
            good.replace("0.5,0.5,0.5", "0.5,0.5"),
            &["bad.csv", "line 7", "expected 3"],
        ),
        (
            "no t column",
            good.replace("t,x,y", "x,y,z"),
            &["bad.csv", "line 1", "time"],
        ),
        (
            "other dofs",
            good.replace("t,x,y", "t,x,z"),
            &["bad.csv", "differ"],
        ),
        ("empty", String::new(), &["bad.csv", "empty"]),
        (
            "duplicate",
            good.replace("t,x,y", "t,x,x"),
            &["bad.csv", "duplicate"],
        ),
    ];
    for (what, text, needles) in cases {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "a.csv", &good);
        write(dir.path(), "bad.csv", &text);
        let e = load(dir.path()).expect_err(what).to_string();
        for n in needles {
            assert!(e.contains(n), "{what}: `{e}` lacks `{n}`");
        }
    }
    // fewer than 2 demos; missing path; a file that is neither folder nor json
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "a.csv", &good);
    assert!(load(dir.path())
        .unwrap_err()
        .to_string()
        .contains("at least 2"));
    assert!(load(dir.path().join("nope")).is_err());
    assert!(load(dir.path().join("a.csv"))
        .unwrap_err()
        .to_string()
        .contains("folder"));
}

#[test]
fn bad_json_inputs_are_errors_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("d.json");
    let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
    let pos: Vec<Vec<f64>> = t.iter().map(|v| vec![*v]).collect();
    let mut short = pos.clone();
    short[3] = vec![1.0, 2.0];
    let cases = [
        (
            serde_json::json!({"demos": [{"t": t, "positions": pos}]}),
            "at least 2",
        ),
        (
            serde_json::json!({"demos": [{"t": t, "positions": pos}, {"t": t, "positions": short}]}),
            "demos[1].positions[3]",
        ),
        (
            serde_json::json!({"demos": [{"t": t, "positions": pos}, {"t": [0.0, 1.0], "positions": pos}]}),
            "demos[1].positions",
        ),
        (
            serde_json::json!({"demos": [{"t": t, "positions": pos}, {"t": t, "positions": pos, "extra": 1}]}),
            "extra",
        ),
    ];
    for (json, needle) in cases {
        fs::write(&file, json.to_string()).unwrap();
        let e = load(&file).unwrap_err().to_string();
        assert!(
            e.contains(needle) && e.contains("d.json"),
            "`{e}` lacks `{needle}`"
        );
    }
    fs::write(&file, "{\"demos\": [").unwrap();
    assert!(load(&file).unwrap_err().to_string().contains("line 1"));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Arbitrary bytes in a demo file (CSV or JSON) give Ok or an error, never a panic.
    #[test]
    fn arbitrary_files_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400), numeric in proptest::collection::vec(-1e3f64..1e3, 0..60)) {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("a.csv"), &bytes).unwrap();
        let mut text = String::from("t,q\n");
        for (i, v) in numeric.iter().enumerate() {
            text.push_str(&format!("{},{v}\n", if i % 7 == 3 { *v } else { i as f64 }));
        }
        fs::write(dir.path().join("b.csv"), text).unwrap();
        let _ = load(dir.path());
        let file = dir.path().join("d.json");
        fs::write(&file, &bytes).unwrap();
        let _ = load(&file);
    }
}
