//! `utree`: look inside a saved policy or checkpoint and ship it.
//!
//! ```text
//! utree inspect FILE                 what the file is: kind, method, spec, size, act mode, splits per feature
//! utree rules FILE [--top N|--all]   the most visited leaves as readable rules
//! utree dot FILE [--depth D]         Graphviz DOT of the tree (its top D levels)
//! utree export --lang rust|c FILE    the policy (tree or table) as standalone Rust or C
//! utree slice FILE --x F --y G       the greedy action over a 2-D slice, as SVG
//! utree act FILE OBS                 the greedy action of every observation (one per line) of OBS
//! ```
//!
//! Every file kind is read: frozen trees and tables, and checkpoints (their
//! learner's greedy policy). A file that is not what it claims ends the
//! command with a one-line error and exit code 1.

mod act;
mod slice;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use utree::policy::{binary, peek, table_to_c, table_to_rust, to_c, to_rust, FileKind, Frozen, FrozenTree};
use utree::tree::export::{to_dot, to_dot_top, to_rules_top};
use utree::tree::TreeView;

#[derive(Parser)]
#[command(
    name = "utree",
    version,
    about = "Inspect, draw and export utree policies and checkpoints"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Lang {
    Rust,
    C,
}

#[derive(Subcommand)]
enum Command {
    /// What the file is: kind, method, spec, leaves (kept and learned), depth, act mode, splits per feature.
    Inspect {
        /// A saved policy or checkpoint (JSON).
        file: PathBuf,
    },
    /// The leaves as rules (one interval per feature), the most visited first.
    Rules {
        /// A saved tree policy or checkpoint.
        file: PathBuf,
        /// How many rules to print.
        #[arg(long, default_value_t = 20, conflicts_with = "all")]
        top: usize,
        /// Print every leaf.
        #[arg(long)]
        all: bool,
    },
    /// Graphviz DOT of the tree.
    Dot {
        /// A saved tree policy or checkpoint.
        file: PathBuf,
        /// Draw the top levels only, down to this depth (the root is 0).
        #[arg(long)]
        depth: Option<u32>,
    },
    /// The policy as standalone code (no dependencies): a tree, or a flat table with its discretiser;
    /// C as a header-only library (include guard, extern "C", static inline), Rust as no_std source.
    Export {
        /// Target language.
        #[arg(long, value_enum)]
        lang: Lang,
        /// A saved policy (tree or table) or checkpoint.
        file: PathBuf,
        /// Name of the generated function.
        #[arg(long, default_value = "act")]
        name: String,
        /// Write here instead of to standard output.
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// The greedy action over a 2-D slice of two features (the others fixed), as SVG.
    Slice {
        /// A saved policy or checkpoint.
        file: PathBuf,
        /// Feature on the horizontal axis.
        #[arg(long)]
        x: String,
        /// Feature on the vertical axis.
        #[arg(long)]
        y: String,
        /// Fix another feature: `name=value` (repeatable); unnamed features sit at the middle of their range.
        #[arg(long = "at", value_name = "NAME=VALUE")]
        at: Vec<String>,
        /// Cells per axis.
        #[arg(long, default_value_t = 160, value_parser = clap::value_parser!(u32).range(2..=2000))]
        resolution: u32,
        /// Output SVG.
        #[arg(long, short, default_value = "slice.svg")]
        out: PathBuf,
    },
    /// The greedy action of every observation of a text file, one per line (features in the policy's order,
    /// separated by commas or spaces; `-` reads standard input).
    Act {
        /// A saved policy or checkpoint.
        file: PathBuf,
        /// The observations: a text file, or `-` for standard input.
        obs: PathBuf,
    },
}

fn read(path: &PathBuf) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// A saved policy or checkpoint, JSON or binary.
fn load(path: &PathBuf) -> Result<Frozen, String> {
    Frozen::from_any_bytes(&read(path)?).map_err(|e| format!("{}: {e}", path.display()))
}

fn load_tree(path: &PathBuf) -> Result<FrozenTree, String> {
    match load(path)? {
        Frozen::Tree(t) => Ok(t),
        Frozen::Table(_) => Err(format!(
            "{}: a flat table policy has no tree; `inspect` and `slice` read it",
            path.display()
        )),
    }
}

fn inspect(path: &PathBuf) -> Result<String, String> {
    let text = read(path)?;
    let h = if binary::is_binary(&text) {
        binary::peek(&text)
    } else {
        std::str::from_utf8(&text)
            .map_err(|e| utree::Error::Load(format!("not a utree file: neither binary nor UTF-8 JSON ({e})")))
            .and_then(peek)
    }
    .map_err(|e| format!("{}: {e}", path.display()))?;
    let frozen = Frozen::from_any_bytes(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = format!(
        "{}: {} ({} bytes), method `{}`{}, written by utree {} (layout version {})\n",
        path.display(),
        h.kind.describe(),
        text.len(),
        h.method,
        h.store.map(|s| format!(", {s} sample store")).unwrap_or_default(),
        h.utree,
        h.format
    );
    let spec = &h.spec;
    out += &format!(
        "environment `{}`: {} features, {} actions\n",
        spec.name,
        spec.n_features(),
        spec.n_actions()
    );
    let splits = match &frozen {
        Frozen::Tree(t) => {
            let visits: u64 = (0..t.n_leaves() as u32).fold(0u64, |s, l| s.saturating_add(t.visits(l)));
            out += &format!(
                "tree: {} leaves, {} nodes, depth {}, {} visits counted\n",
                t.n_leaves(),
                t.nodes().len(),
                t.max_depth(),
                visits
            );
            out += &if t.learned_leaves() > t.n_leaves() {
                format!(
                    "learned with {} leaves, compacted at freeze to these {} (sibling leaves of one greedy action merged)\n",
                    t.learned_leaves(),
                    t.n_leaves()
                )
            } else {
                format!(
                    "learned with {} leaves (nothing merged at freeze)\n",
                    t.learned_leaves()
                )
            };
            Some(t.split_counts())
        }
        Frozen::Table(t) => {
            out += &format!(
                "table: {} visited cells, {} bins per continuous feature\n",
                t.n_cells(),
                t.bins()
            );
            None
        }
    };
    out += &match h.kind {
        FileKind::FrozenTree | FileKind::FrozenTable => format!(
            "act mode: {} (recorded in the file: the mode the policy recommends acting in)\n",
            frozen.mode()
        ),
        FileKind::TreeCheckpoint | FileKind::TableCheckpoint => {
            format!("act mode: {} (a checkpoint records none)\n", frozen.mode())
        }
    };
    out += "features (index, name [unit], kind, splits):\n";
    for (i, f) in spec.features.iter().enumerate() {
        let kind = match f.kind {
            utree::env::FeatureKind::Discrete { min, max } => format!("discrete {min}..={max}"),
            utree::env::FeatureKind::Continuous { low, high } => format!("continuous [{low}, {high}]"),
        };
        let s = splits
            .as_ref()
            .map(|c| format!(", {} splits", c[i]))
            .unwrap_or_default();
        out += &format!("  {i:>3}  {}  {kind}{s}\n", f.label());
    }
    out += &format!("actions: {}\n", spec.actions.join(", "));
    Ok(out)
}

fn run(cli: Cli) -> Result<String, String> {
    match cli.command {
        Command::Inspect { file } => inspect(&file),
        Command::Rules { file, top, all } => {
            let t = load_tree(&file)?;
            let limit = (!all).then_some(top);
            let mut out = to_rules_top(&t, limit);
            if let Some(k) = limit.filter(|&k| k < t.n_leaves()) {
                out += &format!("({k} of {} leaves; --all lists every one)\n", t.n_leaves());
            }
            Ok(out)
        }
        Command::Dot { file, depth } => {
            let t = load_tree(&file)?;
            Ok(match depth {
                Some(d) => to_dot_top(&t, d),
                None => to_dot(&t),
            })
        }
        Command::Export { lang, file, name, out } => {
            let code = match (load(&file)?, lang) {
                (Frozen::Tree(t), Lang::Rust) => to_rust(&t, &name),
                (Frozen::Tree(t), Lang::C) => to_c(&t, &name),
                (Frozen::Table(t), Lang::Rust) => table_to_rust(&t, &name),
                (Frozen::Table(t), Lang::C) => table_to_c(&t, &name),
            }
            .map_err(|e| e.to_string())?;
            match out {
                Some(p) => {
                    std::fs::write(&p, &code).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
                    Ok(format!("wrote {} ({} bytes)\n", p.display(), code.len()))
                }
                None => Ok(code),
            }
        }
        Command::Act { file, obs } => act::act(&load(&file)?, &obs),
        Command::Slice {
            file,
            x,
            y,
            at,
            resolution,
            out,
        } => {
            let f = load(&file)?;
            let s = slice::Slice::new(f.policy().spec(), &x, &y, &at, resolution as usize)?;
            let name = file
                .file_name()
                .map_or_else(|| file.display().to_string(), |n| n.to_string_lossy().into_owned());
            s.draw(f.policy(), &out, &name)?;
            Ok(format!("wrote {}\n", out.display()))
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("utree: {e}");
            ExitCode::FAILURE
        }
    }
}
