//! Cells, move directions and the learner's actions.
//!
//! A cell is `(x, y)` with `x in 1..=7` (columns, `+x` toward the right
//! goal) and `y in 1..=5` (rows, `+y` up); the goals `(0, 3)` and `(8, 3)`
//! are cells off the field (docs/rules/grid-football.md, "Field").

use super::{HEIGHT, WIDTH};
use serde::{Deserialize, Serialize};

/// A grid cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub struct Cell {
    /// Column, 1..=7 on the field.
    pub x: i8,
    /// Row, 1..=5 on the field.
    pub y: i8,
}

impl Cell {
    /// The cell `(x, y)`.
    pub const fn new(x: i8, y: i8) -> Self {
        Cell { x, y }
    }
    /// Whether the cell is on the field (goal cells are not).
    #[inline]
    pub fn on_field(self) -> bool {
        (1..=WIDTH).contains(&self.x) && (1..=HEIGHT).contains(&self.y)
    }
    /// Index `0..35` of a field cell.
    #[inline]
    pub fn index(self) -> usize {
        (self.y as usize - 1) * WIDTH as usize + (self.x as usize - 1)
    }
    /// The field cell of index `i`.
    #[inline]
    pub fn from_index(i: usize) -> Self {
        Cell::new((i % WIDTH as usize) as i8 + 1, (i / WIDTH as usize) as i8 + 1)
    }
    #[inline]
    pub(super) fn shifted(self, d: Dir) -> Self {
        let (dx, dy) = d.delta();
        Cell::new(self.x + dx, self.y + dy)
    }
}

/// A move direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// x - 1
    Left,
    /// x + 1
    Right,
    /// y + 1
    Up,
    /// y - 1
    Down,
}

impl Dir {
    pub(super) const ALL: [Dir; 4] = [Dir::Left, Dir::Right, Dir::Up, Dir::Down];
    #[inline]
    pub(super) fn delta(self) -> (i8, i8) {
        match self {
            Dir::Left => (-1, 0),
            Dir::Right => (1, 0),
            Dir::Up => (0, 1),
            Dir::Down => (0, -1),
        }
    }
}

/// The learner's actions, in index order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// 0: x - 1
    Left,
    /// 1: x + 1
    Right,
    /// 2: y + 1
    Up,
    /// 3: y - 1
    Down,
    /// 4: pick a free ball on the learner's cell
    Pick,
    /// 5: put down a picked ball
    Put,
}

impl Action {
    /// All actions in index order.
    pub const ALL: [Action; 6] = [
        Action::Left,
        Action::Right,
        Action::Up,
        Action::Down,
        Action::Pick,
        Action::Put,
    ];
    /// Names, in index order.
    pub const NAMES: [&'static str; 6] = ["Left", "Right", "Up", "Down", "Pick", "Put"];
}
