//! The file format's integrity rules (docs/format.md): the checksum over
//! the whole file in its canonical form, the body's identity against the
//! header, and the files of layout 6 that still load.

use serde_json::Value;
use utree::learn::{Sarsa, UTree};
use utree::policy::{peek, FileKind, Frozen, FrozenTable, FrozenTree, Policy, FORMAT};
use utree::split::AnyCriterion;
use utree::tree::UnbiasedStore;

type Learner = UTree<AnyCriterion, UnbiasedStore>;

fn fixture(path: &str) -> String {
    std::fs::read_to_string(format!("{}/tests/fixtures/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

const KINDS: [&str; 4] = ["frozen-tree", "frozen-table", "tree-checkpoint", "table-checkpoint"];

fn load_kind(kind: &str, text: &str) -> utree::Result<Frozen> {
    Ok(match kind {
        "frozen-tree" => Frozen::Tree(FrozenTree::from_json(text)?),
        "frozen-table" => Frozen::Table(FrozenTable::from_json(text)?),
        "tree-checkpoint" => Frozen::Tree(Learner::from_json(text)?.freeze()),
        _ => Frozen::Table(Sarsa::from_json(text)?.freeze()),
    })
}

fn save_kind(kind: &str, text: &str) -> String {
    match kind {
        "frozen-tree" => FrozenTree::from_json(text).unwrap().to_json(),
        "frozen-table" => FrozenTable::from_json(text).unwrap().to_json(),
        "tree-checkpoint" => Learner::from_json(text).unwrap().to_json(),
        _ => Sarsa::from_json(text).unwrap().to_json(),
    }
    .unwrap()
}

/// Every observation of the fixtures' spec (FrozenLake's 16 states).
fn actions(p: &Frozen) -> Vec<usize> {
    (0..16).map(|s| p.act(&[s as f64]).unwrap()).collect()
}

#[test]
fn layout_6_files_load_and_save_as_layout_7() {
    for kind in KINDS {
        let old = fixture(&format!("v6/{kind}.json"));
        assert_eq!(peek(&old).unwrap().format, 6);
        let policy = load_kind(kind, &old).unwrap_or_else(|e| panic!("{kind}: {e}"));
        let new = save_kind(kind, &old);
        let h = peek(&new).unwrap();
        assert_eq!((h.format, h.kind), (FORMAT, peek(&old).unwrap().kind));
        assert_eq!(actions(&load_kind(kind, &new).unwrap()), actions(&policy), "{kind}");
        // Saving a loaded file gives the same bytes.
        assert_eq!(save_kind(kind, &new), new, "{kind}");
        // A layout 6 file's checksum is over its body's bytes: an edit there is refused.
        let damaged = old.replacen("\"q\":[", "\"q\":[ ", 1);
        if damaged != old {
            assert!(
                load_kind(kind, &damaged)
                    .unwrap_err()
                    .to_string()
                    .contains("body's checksum"),
                "{kind}"
            );
        }
    }
}

#[test]
fn the_checksum_covers_the_header() {
    let text = save_kind("frozen-tree", &fixture("v6/frozen-tree.json"));
    let mut v: Value = serde_json::from_str(&text).unwrap();
    // Bounds, a unit, an action name, the method: each edit is refused.
    let edits: [(&str, Value); 4] = [
        ("/header/spec/features/0/kind/Discrete/max", 20.into()),
        ("/header/spec/features/0/unit", "cell".into()),
        ("/header/spec/actions/0", "west".into()),
        ("/header/params/alpha", 0.5.into()),
    ];
    for (path, value) in edits {
        let mut e = v.clone();
        *e.pointer_mut(path).unwrap_or_else(|| panic!("{path}")) = value;
        let err = FrozenTree::from_json(&e.to_string()).unwrap_err().to_string();
        assert!(err.contains("file's checksum"), "{path}: {err}");
    }
    // The same file with other spacing, and with the header's keys sorted
    // (the header is compared as values; the body's key order is kept), loads.
    let mut pretty = Vec::new();
    let mut de = serde_json::Deserializer::from_str(&text);
    serde_transcode::transcode(&mut de, &mut serde_json::Serializer::pretty(&mut pretty)).unwrap();
    let pretty = String::from_utf8(pretty).unwrap();
    assert!(pretty.len() > text.len() + 100);
    assert_eq!(
        actions(&Frozen::from_any_json(&pretty).unwrap()),
        actions(&Frozen::from_any_json(&text).unwrap())
    );
    let body = text[text.find("\"body\":").unwrap() + 7..text.len() - 1].to_string();
    let swapped = format!("{{\"body\":{body},\"header\":{}}}", v["header"]);
    assert!(FrozenTree::from_json(&swapped).is_ok());
    v["header"]["spec"]["name"] = "renamed".into();
    assert!(FrozenTree::from_json(&format!("{{\"body\":{body},\"header\":{}}}", v["header"])).is_err());
}

#[test]
fn a_file_rewritten_by_python_keeps_its_checksum() {
    // Written by this library, then `json.dump(json.load(f), g, indent=1)`
    // in Python: other spacing, and Python's spelling of the floats.
    let rewritten = fixture("v7/rewritten-by-python.json");
    assert!(
        rewritten.contains("e-0"),
        "the fixture spells some exponents as Python does"
    );
    let p = Frozen::from_any_json(&rewritten).unwrap();
    assert_eq!(p.spec().n_features(), 1);
    let h = peek(&rewritten).unwrap();
    assert_eq!((h.format, h.kind), (7, FileKind::TreeCheckpoint));
}

#[test]
fn a_body_under_another_header_is_refused() {
    let sands = save_kind("tree-checkpoint", &fixture("v6/tree-checkpoint.json"));
    let mut v: Value = serde_json::from_str(&sands).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    let method = v["header"]["method"].as_str().unwrap().to_string();
    let other = if method == "smgr" { "sands" } else { "smgr" };
    for (field, value) in [
        ("method", Value::from(other)),
        ("store", "biased".into()),
        ("kind", "frozen-tree".into()),
    ] {
        let mut e = v.clone();
        e["header"][field] = value;
        let err = Frozen::from_any_json(&e.to_string()).unwrap_err().to_string();
        assert!(
            err.contains("the file was put together from two files"),
            "{field}: {err}"
        );
    }
}
