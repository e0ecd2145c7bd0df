//! `Study::from_table` (what the Python module validates its keywords with)
//! gives the study `Study::from_toml` gives for the same text, and leaves a
//! table that does not match the schema to the text path, whose message
//! names the key. Equality is of the whole validated study (its Debug form:
//! every field) for every shipped study file.

use shellflutter::study::Study;

#[test]
fn every_shipped_study_validates_the_same_from_its_table() {
    let mut checked = 0;
    for entry in std::fs::read_dir("studies").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let file = path.display().to_string();
        let from_text = Study::from_toml(&text, &file).unwrap();
        let table: toml::Table = toml::from_str(&text).unwrap();
        let from_table = Study::from_table(table, &file)
            .expect("matches the schema")
            .unwrap();
        assert_eq!(
            format!("{from_table:?}"),
            format!("{from_text:?}"),
            "{file}"
        );
        checked += 1;
    }
    assert!(checked >= 9, "{checked} studies");
}

#[test]
fn bad_tables_are_left_to_the_text_or_named() {
    let text = r#"name = "t"
analysis = "modes"
[shell]
E = 16.0e6
nu = 0.7
h = 0.004
L = 15.4
R = 8.0
rho = 0.000833
ends = ["simply-supported", "simply-supported"]
elements = "auto"
[grid]
n = [3]
"#;
    // Out of range: the validator's message, the same from either form.
    let table: toml::Table = toml::from_str(text).unwrap();
    let e = Study::from_table(table, "t")
        .unwrap()
        .unwrap_err()
        .to_string();
    assert_eq!(e, Study::from_toml(text, "t").unwrap_err().to_string());
    assert_eq!(e, "t: shell.nu = 0.7: must lie in (0, 0.5)");
    // A wrong type and an unknown key: no study from the table.
    let wrong = text.replace("nu = 0.7", "nu = \"0.35\"");
    assert!(Study::from_table(toml::from_str(&wrong).unwrap(), "t").is_none());
    let unknown = text.replace("nu = 0.7", "nu = 0.35\nmu = 1.0");
    assert!(Study::from_table(toml::from_str(&unknown).unwrap(), "t").is_none());
}
