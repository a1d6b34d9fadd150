//! The top levels of a learned tree as an SVG picture, drawn with plotters
//! (no Graphviz needed): the same cut as
//! [`to_dot_top`](crate::api::to_dot_top), laid out top-down.
//!
//! Every internal node down to the asked depth is a box with its test
//! (`feature [unit]` over `<= threshold`), its left edge labelled `yes`
//! (the test holds) and its right edge `no`. A leaf is a blue box with its
//! greedy action, its index and that action's Q-value; a subtree below the
//! asked depth is one grey box with its leaf count and the greedy actions
//! most common among its leaves (with their share).
//!
//! The layout is a tidy tree: every box gets a horizontal interval at least
//! as wide as itself and as wide as its children's intervals side by side,
//! so boxes never overlap; the picture's width follows from the boxes at
//! the bottom of the drawing, and the text widths are estimated from the
//! character count.

use crate::api::{argmax, Node, NodeId, SampleStore, SubtreeActions, Tree};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Font size of the boxes' text, pixels.
const FONT: f64 = 13.0;
/// Estimated width of one character of [`FONT`] (a sans-serif average,
/// rounded up so that wide fonts still fit).
const CHAR_W: f64 = FONT * 0.62;
/// Height of one text line.
const LINE_H: f64 = FONT * 1.35;
/// Padding inside a box.
const PAD: f64 = 7.0;
/// Horizontal space between neighbouring boxes.
const GAP: f64 = 14.0;
/// Vertical space between levels (where the edges and their labels go).
const V_GAP: f64 = 46.0;
/// Margin around the drawing; the title sits in the top one.
const MARGIN: f64 = 16.0;
/// Height of the title band.
const TITLE_H: f64 = 28.0;

/// What a drawn box stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Split,
    Leaf,
    Cut,
}

/// One drawn box and its place.
#[derive(Debug, Clone)]
struct Boxed {
    kind: Kind,
    lines: Vec<String>,
    depth: u32,
    /// The two children (empty for a leaf or a cut subtree).
    children: Vec<usize>,
    /// Box width.
    w: f64,
    /// Width of the interval the box and everything drawn below it take.
    span: f64,
    /// Centre of the box.
    x: f64,
}

impl Boxed {
    fn new(kind: Kind, lines: Vec<String>, depth: u32) -> Self {
        let chars = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0);
        Boxed {
            kind,
            w: chars as f64 * CHAR_W + 2.0 * PAD,
            lines,
            depth,
            children: Vec::new(),
            span: 0.0,
            x: 0.0,
        }
    }

    fn h(&self) -> f64 {
        self.lines.len() as f64 * LINE_H + 2.0 * PAD
    }
}

/// A number with 3 significant digits (integers of more digits whole),
/// without trailing zeros and never `-0`.
pub fn fmt_sig(v: f64) -> String {
    // Float noise around zero (a midpoint between opposite values) reads as 0.
    if v.abs() < 1e-9 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (2 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The leaf count of the subtree at `node` and its most common greedy
/// actions (at most two, with their share).
fn cut_lines<S: SampleStore>(tree: &Tree<S>, node: NodeId) -> Vec<String> {
    let sub = SubtreeActions::of(tree, node);
    let mut lines = vec![format!("{} leaves:", sub.leaves)];
    lines.extend(sub.top(&tree.spec().actions, 2));
    lines
}

/// The boxes of the top `max_depth` levels below `node`, children after
/// their parent; returns the index of `node`'s box.
fn collect<S: SampleStore>(tree: &Tree<S>, node: NodeId, depth: u32, max_depth: u32, out: &mut Vec<Boxed>) -> usize {
    let i = out.len();
    match tree.nodes()[node as usize] {
        Node::Split {
            feature,
            threshold,
            left,
            right,
            ..
        } if depth < max_depth => {
            let lines = vec![
                tree.spec().features[feature as usize].label(),
                format!("<= {}", fmt_sig(threshold)),
            ];
            out.push(Boxed::new(Kind::Split, lines, depth));
            let l = collect(tree, left, depth + 1, max_depth, out);
            let r = collect(tree, right, depth + 1, max_depth, out);
            out[i].children = vec![l, r];
        }
        Node::Split { .. } => out.push(Boxed::new(Kind::Cut, cut_lines(tree, node), depth)),
        Node::Leaf { leaf } => {
            let q = tree.q(leaf);
            let a = argmax(q);
            let lines = vec![tree.spec().actions[a].clone(), format!("L{leaf} Q={}", fmt_sig(q[a]))];
            out.push(Boxed::new(Kind::Leaf, lines, depth));
        }
    }
    i
}

/// Interval widths, bottom-up (children come after their parent).
fn measure(boxes: &mut [Boxed]) {
    for i in (0..boxes.len()).rev() {
        let below: f64 = boxes[i].children.iter().map(|&c| boxes[c].span).sum();
        boxes[i].span = (boxes[i].w + GAP).max(below);
    }
}

/// Box centres, top-down: the box `i` takes the interval from `x0`, its
/// children side by side in its middle, itself over their centres (kept
/// inside its interval).
fn place(boxes: &mut [Boxed], i: usize, x0: f64) {
    let children = boxes[i].children.clone();
    let below: f64 = children.iter().map(|&c| boxes[c].span).sum();
    let mut x = x0 + (boxes[i].span - below) / 2.0;
    for &c in &children {
        place(boxes, c, x);
        x += boxes[c].span;
    }
    let half = (boxes[i].w + GAP) / 2.0;
    let centre = match (children.first(), children.last()) {
        (Some(&a), Some(&b)) => (boxes[a].x + boxes[b].x) / 2.0,
        _ => x0 + boxes[i].span / 2.0,
    };
    let lo = x0 + half;
    boxes[i].x = centre.clamp(lo, (x0 + boxes[i].span - half).max(lo));
}

/// The top `max_depth` levels of `tree` (the root is depth 0; a tree no
/// deeper than that is drawn whole) as an SVG document, with `title` and
/// the tree's size above the drawing.
pub fn tree_svg<S: SampleStore>(tree: &Tree<S>, max_depth: u32, title: &str) -> Result<String, String> {
    let mut boxes = Vec::new();
    collect(tree, 0, 0, max_depth, &mut boxes);
    measure(&mut boxes);
    place(&mut boxes, 0, MARGIN);
    let levels = boxes.iter().map(|b| b.depth).max().unwrap_or(0) as usize + 1;
    let mut row_h = vec![0.0f64; levels];
    for b in &boxes {
        row_h[b.depth as usize] = row_h[b.depth as usize].max(b.h());
    }
    let mut row_y = vec![MARGIN + TITLE_H; levels];
    for d in 1..levels {
        row_y[d] = row_y[d - 1] + row_h[d - 1] + V_GAP;
    }
    let stats = tree.stats();
    let shown = (levels - 1) as u32;
    let mut header = format!(
        "{title}{}{} {}, depth {}",
        if title.is_empty() { "" } else { ": " },
        stats.leaves,
        if stats.leaves == 1 { "leaf" } else { "leaves" },
        stats.max_depth
    );
    if shown == 0 && stats.max_depth > 0 {
        header += "; drawn as one box";
    } else if stats.max_depth > shown {
        header += &format!("; top {shown} levels shown");
    }
    if boxes.len() > 1 {
        header += "; left branch (yes): the test holds";
    }
    let width = (boxes[0].span + 2.0 * MARGIN).max(header.chars().count() as f64 * CHAR_W + 2.0 * MARGIN);
    // A title wider than the tree: centre the tree under it.
    let shift = (width - boxes[0].span - 2.0 * MARGIN) / 2.0;
    let height = row_y[levels - 1] + row_h[levels - 1] + MARGIN;
    let mut svg = String::new();
    draw(
        &boxes,
        &row_y,
        shift,
        &header,
        (width.ceil() as u32, height.ceil() as u32),
        &mut svg,
    )
    .map_err(|e| e.to_string())?;
    Ok(svg)
}

/// Draw the placed boxes, their edges and the title.
fn draw(
    boxes: &[Boxed],
    row_y: &[f64],
    shift: f64,
    header: &str,
    size: (u32, u32),
    svg: &mut String,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    root.fill(&WHITE)?;
    let px = |v: f64| v.round() as i32;
    // Plotters' SVG writes a font size divided by 1.24: ask for that much
    // more to get `size` pixels.
    let text = |size: f64, pos: Pos, color: RGBColor| ("sans-serif", size * 1.24).into_font().color(&color).pos(pos);
    let centre = Pos::new(HPos::Center, VPos::Center);
    root.draw(&Text::new(
        header.to_string(),
        (px(MARGIN), px(MARGIN + TITLE_H / 2.0 - 4.0)),
        text(FONT + 1.0, Pos::new(HPos::Left, VPos::Center), BLACK),
    ))?;
    let edge_color = RGBColor(90, 90, 90);
    for b in boxes {
        let top = row_y[b.depth as usize];
        let x = b.x + shift;
        for (k, &c) in b.children.iter().enumerate() {
            let child = &boxes[c];
            let (x1, y1) = (x, top + b.h());
            let (x2, y2) = (child.x + shift, row_y[child.depth as usize]);
            root.draw(&PathElement::new(
                vec![(px(x1), px(y1)), (px(x2), px(y2))],
                edge_color.stroke_width(1),
            ))?;
            // The label a third of the way down, above the edge on its
            // outer side (where the edge never runs).
            let (lx, ly) = (x1 + (x2 - x1) * 0.35, y1 + (y2 - y1) * 0.35 - 2.0);
            let (label, pos, dx) = if k == 0 {
                ("yes", Pos::new(HPos::Right, VPos::Bottom), -3.0)
            } else {
                ("no", Pos::new(HPos::Left, VPos::Bottom), 3.0)
            };
            root.draw(&Text::new(
                label,
                (px(lx + dx), px(ly)),
                text(FONT - 2.0, pos, edge_color),
            ))?;
        }
    }
    for b in boxes {
        let top = row_y[b.depth as usize];
        let x = b.x + shift;
        let (fill, stroke) = match b.kind {
            Kind::Split => (WHITE, RGBColor(60, 60, 60)),
            Kind::Leaf => (RGBColor(232, 240, 254), RGBColor(90, 130, 210)),
            Kind::Cut => (RGBColor(236, 236, 236), RGBColor(150, 150, 150)),
        };
        let corners = [(px(x - b.w / 2.0), px(top)), (px(x + b.w / 2.0), px(top + b.h()))];
        root.draw(&Rectangle::new(corners, fill.filled()))?;
        root.draw(&Rectangle::new(corners, stroke.stroke_width(1)))?;
        for (k, line) in b.lines.iter().enumerate() {
            let y = top + PAD + (k as f64 + 0.5) * LINE_H;
            root.draw(&Text::new(line.clone(), (px(x), px(y)), text(FONT, centre, BLACK)))?;
        }
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::fmt_sig;

    #[test]
    fn numbers_have_three_significant_digits() {
        assert_eq!(fmt_sig(0.123456), "0.123");
        assert_eq!(fmt_sig(-1.23456), "-1.23");
        assert_eq!(fmt_sig(12.345), "12.3");
        assert_eq!(fmt_sig(1234.6), "1235");
        assert_eq!(fmt_sig(0.5), "0.5");
        assert_eq!(fmt_sig(0.000123456), "0.000123");
        assert_eq!(fmt_sig(-0.0), "0");
        assert_eq!(fmt_sig(-1.5e-17), "0");
        assert_eq!(fmt_sig(2.0), "2");
    }
}
