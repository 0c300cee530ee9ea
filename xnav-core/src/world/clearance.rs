//! Distance from every cell of an occupancy grid to the nearest blocked cell: what a path
//! tracker's proximity regulation reads (Nav2 reads the same off its inflated costmap).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::paths::Occupancy;

/// The distance [m] from each cell's centre to the nearest blocked cell's centre, through the
/// grid (a 16-neighbour stencil: within 3% of the straight-line distance).
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    cell: f64,
    nx: usize,
    ny: usize,
    origin: (f64, f64),
    distance: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open(f64, usize);

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

const STENCIL: [(i64, i64); 16] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
    (1, 2),
    (2, 1),
    (-1, 2),
    (-2, 1),
    (1, -2),
    (2, -1),
    (-1, -2),
    (-2, -1),
];

impl Clearance {
    /// The clearance of every cell of `grid` (infinite everywhere when nothing is blocked).
    pub fn of(grid: &Occupancy) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut distance = vec![f64::INFINITY; nx * ny];
        let mut open = BinaryHeap::new();
        for j in 0..ny {
            for i in 0..nx {
                if grid.is_blocked((i, j)) {
                    distance[j * nx + i] = 0.0;
                    open.push(Open(0.0, j * nx + i));
                }
            }
        }
        while let Some(Open(d, k)) = open.pop() {
            if d > distance[k] {
                continue;
            }
            let (i, j) = ((k % nx) as i64, (k / nx) as i64);
            for (di, dj) in STENCIL {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a as usize >= nx || b as usize >= ny {
                    continue;
                }
                let next = b as usize * nx + a as usize;
                let via = d + ((di * di + dj * dj) as f64).sqrt() * grid.cell;
                if via < distance[next] {
                    distance[next] = via;
                    open.push(Open(via, next));
                }
            }
        }
        Self { cell: grid.cell, nx, ny, origin: grid.origin, distance }
    }

    /// The clearance at the cell holding (x, y) [m]; a point off the grid takes the nearest
    /// edge cell's.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let i = (((x - self.origin.0) / self.cell).floor().max(0.0) as usize).min(self.nx - 1);
        let j = (((y - self.origin.1) / self.cell).floor().max(0.0) as usize).min(self.ny - 1);
        self.distance[j * self.nx + i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clearance_grows_with_distance_from_a_wall() {
        // A wall of two columns of cells (centres x = ±0.05) on a 0.1 m grid from -2 to 2 m.
        let grid = Occupancy::from_fn((-2.0, -2.0), 40, 40, 0.1, |x, _| x.abs() < 0.06);
        let c = Clearance::of(&grid);
        assert_eq!(c.at(0.01, 0.3), 0.0);
        assert!((c.at(1.05, 0.3) - 1.0).abs() < 1e-9, "{}", c.at(1.05, 0.3));
        assert!((c.at(-0.55, 1.0) - 0.5).abs() < 1e-9);
        // Diagonal distances stay within the stencil's error of the straight line.
        let dot = Occupancy::from_fn((-2.0, -2.0), 40, 40, 0.1, |x, y| x.abs() < 0.06 && y.abs() < 0.06);
        let c = Clearance::of(&dot);
        let exact = (1.0f64.powi(2) + 0.7f64.powi(2)).sqrt();
        assert!((c.at(1.05, 0.75) - exact).abs() < 0.03 * exact, "{} against {exact}", c.at(1.05, 0.75));
        let empty = Occupancy::from_fn((0.0, 0.0), 4, 4, 0.1, |_, _| false);
        assert!(Clearance::of(&empty).at(0.2, 0.2).is_infinite());
    }
}
