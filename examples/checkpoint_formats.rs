//! A checkpoint in both forms: its size, and the time to save and to load
//! it, as JSON and as the binary form (MessagePack and zstd,
//! `utree::policy::binary`), with a check that the binary form is lossless
//! (loaded back, it saves to the same JSON bytes).
//!
//! ```text
//! cargo run --release --example deploy -- --train --episodes 20000 --out out/deploy   # the default job's SANDS checkpoint
//! cargo run --release --example checkpoint_formats -- out/deploy/checkpoint.json
//! ```

use std::time::Instant;
use utree::learn::{Sarsa, UTree};
use utree::policy::{peek, FileKind};
use utree::split::AnyCriterion;
use utree::tree::{BiasedStore, SampleStore, UnbiasedStore};

type Out = Result<(), Box<dyn std::error::Error>>;

/// Load, save and reload `json` in both forms and print the table.
fn measure<T>(
    json: &str,
    from_json: impl Fn(&str) -> utree::Result<T>,
    to_json: impl Fn(&T) -> utree::Result<String>,
    from_bytes: impl Fn(&[u8]) -> utree::Result<T>,
    to_bytes: impl Fn(&T) -> utree::Result<Vec<u8>>,
) -> Out {
    let t = Instant::now();
    let learner = from_json(json)?;
    let load_json = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let again = to_json(&learner)?;
    let save_json = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let bytes = to_bytes(&learner)?;
    let save_bin = t.elapsed().as_secs_f64();
    drop(learner);
    let t = Instant::now();
    let back = from_bytes(&bytes)?;
    let load_bin = t.elapsed().as_secs_f64();
    let lossless = to_json(&back)? == again && again == json;
    println!("| form | bytes | save s | load s |\n|---|---|---|---|");
    println!("| JSON | {} | {save_json:.2} | {load_json:.2} |", json.len());
    println!(
        "| binary (MessagePack + zstd) | {} | {save_bin:.2} | {load_bin:.2} |",
        bytes.len()
    );
    println!(
        "\nbinary / JSON: {:.3}x the bytes; save {:.1}x faster, load {:.1}x faster, save + load {:.1}x faster; lossless: {lossless}",
        bytes.len() as f64 / json.len() as f64,
        save_json / save_bin,
        load_json / load_bin,
        (save_json + load_json) / (save_bin + load_bin)
    );
    if !lossless {
        return Err("the binary form did not give the same JSON back".into());
    }
    Ok(())
}

/// [`measure`] for a tree checkpoint keeping store `S`.
fn tree<S: SampleStore>(json: &str) -> Out {
    measure(
        json,
        UTree::<AnyCriterion, S>::from_json,
        |l| l.to_json(),
        UTree::<AnyCriterion, S>::from_bytes,
        |l| l.to_bytes(),
    )
}

fn main() -> Out {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: checkpoint_formats CHECKPOINT.json")?;
    let json = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {path}: {e}"))?;
    let h = peek(&json)?;
    println!("{path}: {} (method `{}`)\n", h.kind.describe(), h.method);
    match (h.kind, h.store.as_deref()) {
        (FileKind::TreeCheckpoint, Some("unbiased")) => tree::<UnbiasedStore>(&json),
        (FileKind::TreeCheckpoint, Some("biased")) => tree::<BiasedStore>(&json),
        (FileKind::TableCheckpoint, _) => measure(
            &json,
            Sarsa::from_json,
            |l| l.to_json(),
            Sarsa::from_bytes,
            |l| l.to_bytes(),
        ),
        _ => Err("give a U-Tree or flat SARSA checkpoint (JSON)".into()),
    }
}
