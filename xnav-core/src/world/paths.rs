//! Geodesic shortest paths for SPL: an occupancy grid of a world, inflated by the robot's
//! footprint radius, searched with Theta* (any-angle A*: a node's parent may be any visible
//! ancestor, so paths follow straight lines between obstacle corners instead of grid edges).
//! An unreachable goal is reported as such, never as a length of 0 or infinity.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::field::Field;

/// Blocked cells on a regular grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Occupancy {
    /// Cell side [m].
    pub cell: f64,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// World position of cell (0, 0)'s lower-left corner [m].
    pub origin: (f64, f64),
    blocked: Vec<bool>,
}

impl Occupancy {
    /// A grid over `[x0, x0 + nx·cell] × [y0, y0 + ny·cell]`; a cell is blocked when `blocked`
    /// holds at its centre.
    pub fn from_fn(origin: (f64, f64), nx: usize, ny: usize, cell: f64, blocked: impl Fn(f64, f64) -> bool) -> Self {
        let mut cells = vec![false; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (origin.0 + (i as f64 + 0.5) * cell, origin.1 + (j as f64 + 0.5) * cell);
                cells[j * nx + i] = blocked(x, y);
            }
        }
        Self { cell, nx, ny, origin, blocked: cells }
    }

    /// The field's obstacles grown by `radius` (the robot's footprint radius) on a `cell` grid.
    pub fn of_field(field: &Field, radius: f64, cell: f64) -> Self {
        let nx = (field.size.x / cell).ceil() as usize;
        let ny = (field.size.y / cell).ceil() as usize;
        let origin = (-0.5 * field.size.x, -0.5 * field.size.y);
        let mut grid = Self { cell, nx, ny, origin, blocked: vec![false; nx * ny] };
        // Each obstacle tests only the cells near its bounding circle (a cell further away
        // cannot be covered; one cell of slack absorbs rounding), so a reset costs the
        // obstacles' area rather than obstacles × field: the same cells as testing all of them.
        for o in &field.obstacles {
            let reach = o.bounding_radius() + radius + cell;
            let span = |centre: f64, origin: f64, n: usize| {
                let lo = ((centre - reach - origin) / cell - 0.5).floor().max(0.0) as usize;
                let hi = (((centre + reach - origin) / cell - 0.5).ceil().max(0.0) as usize).min(n.saturating_sub(1));
                lo..=hi
            };
            for j in span(o.y, origin.1, ny) {
                for i in span(o.x, origin.0, nx) {
                    let k = j * nx + i;
                    if !grid.blocked[k] {
                        let (x, y) = grid.centre((i, j));
                        grid.blocked[k] = o.covers(x, y, radius);
                    }
                }
            }
        }
        grid
    }

    /// These blocked cells grown by `radius` (a disc), for a robot's footprint.
    pub fn inflated(&self, radius: f64) -> Self {
        let r = (radius / self.cell).ceil() as i64;
        let mut out = self.clone();
        for j in 0..self.ny as i64 {
            for i in 0..self.nx as i64 {
                if !self.blocked[j as usize * self.nx + i as usize] {
                    continue;
                }
                for dj in -r..=r {
                    for di in -r..=r {
                        let (x, y) = (i + di, j + dj);
                        if x >= 0
                            && y >= 0
                            && (x as usize) < self.nx
                            && (y as usize) < self.ny
                            && ((di * di + dj * dj) as f64) * self.cell * self.cell <= radius * radius
                        {
                            out.blocked[y as usize * self.nx + x as usize] = true;
                        }
                    }
                }
            }
        }
        out
    }

    /// Number of free cells.
    pub fn free_cells(&self) -> usize {
        self.blocked.iter().filter(|b| !**b).count()
    }

    /// The cell holding world point (x, y), if inside the grid.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let i = ((x - self.origin.0) / self.cell).floor();
        let j = ((y - self.origin.1) / self.cell).floor();
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.nx && (j as usize) < self.ny).then_some((i as usize, j as usize))
    }

    /// The world position of a cell's centre [m].
    pub fn centre(&self, (i, j): (usize, usize)) -> (f64, f64) {
        (self.origin.0 + (i as f64 + 0.5) * self.cell, self.origin.1 + (j as f64 + 0.5) * self.cell)
    }

    /// Whether a cell is blocked.
    pub fn is_blocked(&self, (i, j): (usize, usize)) -> bool {
        self.blocked[j * self.nx + i]
    }

    /// Whether the straight segment from a to b crosses only free cells (sampled at a quarter
    /// cell).
    pub fn line_of_sight(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let steps = (length / (0.25 * self.cell)).ceil().max(1.0) as usize;
        (0..=steps).all(|k| {
            let t = k as f64 / steps as f64;
            match self.cell_of(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)) {
                Some(c) => !self.is_blocked(c),
                None => false,
            }
        })
    }
}

/// The result of a shortest-path query.
#[derive(Debug, Clone, PartialEq)]
pub enum PathResult {
    /// A path: its planar length [m] and its corner points from start to goal.
    Found {
        /// [m]
        length: f64,
        /// Corner points from start to goal [m].
        waypoints: Vec<(f64, f64)>,
    },
    /// No path: why.
    Unreachable {
        /// Why there is none.
        reason: String,
    },
}

impl PathResult {
    /// The path's length when one was found [m].
    pub fn length(&self) -> Option<f64> {
        match self {
            PathResult::Found { length, .. } => Some(*length),
            PathResult::Unreachable { .. } => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    cell: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.f.partial_cmp(&self.f).unwrap_or(Ordering::Equal).then(other.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The shortest path from `start` to `goal` through free cells (Theta*).
pub fn shortest_path(grid: &Occupancy, start: (f64, f64), goal: (f64, f64)) -> PathResult {
    let Some(s) = grid.cell_of(start.0, start.1) else {
        return PathResult::Unreachable { reason: "the start lies outside the map".into() };
    };
    let Some(g) = grid.cell_of(goal.0, goal.1) else {
        return PathResult::Unreachable { reason: "the goal lies outside the map".into() };
    };
    if grid.is_blocked(s) {
        return PathResult::Unreachable { reason: "the start lies inside an (inflated) obstacle".into() };
    }
    if grid.is_blocked(g) {
        return PathResult::Unreachable { reason: "the goal lies inside an (inflated) obstacle".into() };
    }
    let index = |(i, j): (usize, usize)| j * grid.nx + i;
    let unindex = |k: usize| (k % grid.nx, k / grid.nx);
    let n = grid.nx * grid.ny;
    let mut cost = vec![f64::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let position = |k: usize| {
        if k == index(s) {
            start
        } else if k == index(g) {
            goal
        } else {
            grid.centre(unindex(k))
        }
    };
    let distance = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0).hypot(b.1 - a.1);
    let (si, gi) = (index(s), index(g));
    cost[si] = 0.0;
    parent[si] = si;
    let mut open = BinaryHeap::new();
    open.push(Open { f: distance(start, goal), cell: si });
    while let Some(Open { cell, .. }) = open.pop() {
        if closed[cell] {
            continue;
        }
        if cell == gi {
            let mut waypoints = vec![goal];
            let mut k = gi;
            while k != si {
                k = parent[k];
                waypoints.push(position(k));
            }
            waypoints.reverse();
            return PathResult::Found { length: cost[gi], waypoints };
        }
        closed[cell] = true;
        let (ci, cj) = unindex(cell);
        for (di, dj) in [(-1i64, -1i64), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
            let (ni, nj) = (ci as i64 + di, cj as i64 + dj);
            if ni < 0 || nj < 0 || ni as usize >= grid.nx || nj as usize >= grid.ny {
                continue;
            }
            let next = index((ni as usize, nj as usize));
            if closed[next] || grid.is_blocked(unindex(next)) {
                continue;
            }
            // Diagonal moves may not cut the corner of a blocked cell.
            if di != 0 && dj != 0 && (grid.is_blocked((ci, nj as usize)) || grid.is_blocked((ni as usize, cj))) {
                continue;
            }
            let p = parent[cell];
            let (from, via) = if grid.line_of_sight(position(p), position(next)) {
                (p, cost[p] + distance(position(p), position(next)))
            } else {
                (cell, cost[cell] + distance(position(cell), position(next)))
            };
            if via < cost[next] {
                cost[next] = via;
                parent[next] = from;
                open.push(Open { f: via + distance(position(next), goal), cell: next });
            }
        }
    }
    PathResult::Unreachable { reason: "every route between start and goal is blocked".into() }
}

/// Geodesic distance to one goal from every cell of an occupancy grid (Dijkstra over a
/// 16-neighbour stencil, whose longest detour over a straight line is about 3%): the potential
/// of the progress-shaping reward. Blocked cells are crossed at `BLOCKED_COST` times their
/// length, so a robot brushing an inflated margin still sees a finite, steep potential pointing
/// out of it rather than a jump to infinity. The price: a blocked band thinner than about a
/// tenth of the detour around it is cheaper to cross than to go round. The thinnest obstacle of
/// the training grid (0.3 m) grows to at least 0.8 m with a footprint's inflation, which costs
/// 8 m to cross, more than any detour in a 10 × 10 m field.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceField {
    grid_cell: f64,
    nx: usize,
    ny: usize,
    origin: (f64, f64),
    distance: Vec<f64>,
}

/// How much more a step through a blocked cell costs than one through a free cell.
pub const BLOCKED_COST: f64 = 10.0;

/// The distance field's neighbours: the 8 adjacent cells and the 8 a knight's move away.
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

impl DistanceField {
    /// The distance of every cell to `goal` through free cells.
    pub fn to_goal(grid: &Occupancy, goal: (f64, f64)) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let n = nx * ny;
        let mut distance = vec![f64::INFINITY; n];
        let clamp_cell = |x: f64, y: f64| {
            let i = (((x - grid.origin.0) / grid.cell).floor().max(0.0) as usize).min(nx - 1);
            let j = (((y - grid.origin.1) / grid.cell).floor().max(0.0) as usize).min(ny - 1);
            (i, j)
        };
        let weight = |k: usize| if grid.blocked[k] { BLOCKED_COST } else { 1.0 };
        let (gi, gj) = clamp_cell(goal.0, goal.1);
        let start = gj * nx + gi;
        let (cx, cy) = grid.centre((gi, gj));
        distance[start] = (cx - goal.0).hypot(cy - goal.1) * weight(start);
        let mut open = BinaryHeap::new();
        open.push(Open { f: distance[start], cell: start });
        // A step's cost by stencil entry and by whether each end is blocked, precomputed by the
        // same arithmetic (so the same bits) as evaluating it at each step; cells two or more away
        // from the edge take the stencil without bounds checks.
        let weights = [1.0, BLOCKED_COST];
        let costs = STENCIL.map(|(di, dj)| {
            let length = ((di * di + dj * dj) as f64).sqrt() * grid.cell;
            weights.map(|here| weights.map(|next| length * 0.5 * (here + next)))
        });
        let offsets = STENCIL.map(|(di, dj)| dj as isize * nx as isize + di as isize);
        let blocked = &grid.blocked;
        while let Some(Open { f, cell }) = open.pop() {
            if f > distance[cell] {
                continue;
            }
            let (ci, cj) = (cell % nx, cell / nx);
            let here = usize::from(blocked[cell]);
            let mut relax = |k: usize, next: usize| {
                let via = f + costs[k][here][usize::from(blocked[next])];
                if via < distance[next] {
                    distance[next] = via;
                    open.push(Open { f: via, cell: next });
                }
            };
            if ci >= 2 && cj >= 2 && ci + 2 < nx && cj + 2 < ny {
                for (k, offset) in offsets.iter().enumerate() {
                    relax(k, cell.wrapping_add_signed(*offset));
                }
            } else {
                for (k, (di, dj)) in STENCIL.into_iter().enumerate() {
                    let (ni, nj) = (ci as i64 + di, cj as i64 + dj);
                    if ni < 0 || nj < 0 || ni as usize >= nx || nj as usize >= ny {
                        continue;
                    }
                    relax(k, nj as usize * nx + ni as usize);
                }
            }
        }
        Self { grid_cell: grid.cell, nx, ny, origin: grid.origin, distance }
    }

    /// The distance at a point, interpolated bilinearly between cell centres (points off the
    /// grid take the nearest edge's value).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let u = ((x - self.origin.0) / self.grid_cell - 0.5).clamp(0.0, (self.nx - 1) as f64);
        let v = ((y - self.origin.1) / self.grid_cell - 0.5).clamp(0.0, (self.ny - 1) as f64);
        let (i0, j0) = (u.floor() as usize, v.floor() as usize);
        let (i1, j1) = ((i0 + 1).min(self.nx - 1), (j0 + 1).min(self.ny - 1));
        let (fu, fv) = (u - i0 as f64, v - j0 as f64);
        let d = |i: usize, j: usize| self.distance[j * self.nx + i];
        (1.0 - fv) * ((1.0 - fu) * d(i0, j0) + fu * d(i1, j0)) + fv * ((1.0 - fu) * d(i0, j1) + fu * d(i1, j1))
    }
}

/// The directions a descent step tries: 32 around the circle.
const DESCENT_DIRECTIONS: usize = 32;

impl DistanceField {
    /// Points `distances` (ascending, [m]) along the way down the field from `from`: steps of
    /// one cell to the lowest of [`DESCENT_DIRECTIONS`] neighbours, stopping at the goal (the
    /// field's minimum, where no step goes lower) so later points repeat it.
    pub fn points_along_descent(&self, from: (f64, f64), distances: &[f64]) -> Vec<(f64, f64)> {
        let step = self.grid_cell;
        let mut points = Vec::with_capacity(distances.len());
        let (mut here, mut value, mut walked) = (from, self.at(from.0, from.1), 0.0);
        let mut stalled = false;
        for &target in distances {
            while walked + 0.5 * step < target && !stalled {
                let best = (0..DESCENT_DIRECTIONS)
                    .map(|k| {
                        let (s, c) = (std::f64::consts::TAU * k as f64 / DESCENT_DIRECTIONS as f64).sin_cos();
                        let next = (here.0 + step * c, here.1 + step * s);
                        (self.at(next.0, next.1), next)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .expect("directions are not empty");
                if best.0 >= value {
                    stalled = true;
                } else {
                    (value, here) = best;
                    walked += step;
                }
            }
            points.push(here);
        }
        points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(blocked: impl Fn(f64, f64) -> bool) -> Occupancy {
        Occupancy::from_fn((-5.0, -5.0), 200, 200, 0.05, blocked)
    }

    #[test]
    fn an_empty_map_gives_the_straight_line() {
        let g = grid(|_, _| false);
        let length = shortest_path(&g, (-4.0, -3.0), (4.0, 3.0)).length().unwrap();
        assert!((length - 10.0).abs() < 0.05, "{length}");
    }

    #[test]
    fn a_wall_with_a_gap_is_passed_through_the_gap() {
        // Wall at x ∈ [−0.1, 0.1] from y = −5 to y = 3; the gap is above y = 3.
        let g = grid(|x, y| x.abs() <= 0.1 && y <= 3.0);
        let path = shortest_path(&g, (-3.0, -3.0), (3.0, -3.0));
        // Around the wall's top corners: (−3,−3) → (−0.1, 3) → (0.1, 3) → (3, −3).
        let expected = 2.0 * (2.9f64).hypot(6.0) + 0.2;
        let length = path.length().unwrap();
        assert!((length - expected).abs() < 0.1, "{length} vs {expected}");
    }

    #[test]
    fn a_zig_zag_maze_has_its_known_length() {
        // Two walls: x = −1 open at the top, x = 1 open at the bottom.
        let g = grid(|x, y| ((x + 1.0).abs() <= 0.05 && y < 4.0) || ((x - 1.0).abs() <= 0.05 && y > -4.0));
        let length = shortest_path(&g, (-3.0, 0.0), (3.0, 0.0)).length().unwrap();
        // Around (−1, 4) and (1, −4), the walls 0.1 m thick: 2·hypot(1.95, 4) + hypot(1.9, 8) + 0.2.
        let expected = 2.0 * (1.95f64).hypot(4.0) + (1.9f64).hypot(8.0) + 0.2;
        // Theta* on cell centres is within a few cells of the true any-angle optimum.
        assert!(length >= expected - 0.05 && length - expected < 0.25, "{length} vs {expected}");
    }

    #[test]
    fn an_enclosed_goal_is_unreachable_not_zero_or_infinite() {
        let g = grid(|x, y| {
            let r = x.hypot(y - 2.0);
            (0.8..=1.0).contains(&r)
        });
        match shortest_path(&g, (-4.0, -4.0), (0.0, 2.0)) {
            PathResult::Unreachable { reason } => assert!(reason.contains("blocked")),
            other => panic!("{other:?}"),
        }
        match shortest_path(&g, (-4.0, -4.0), (0.9, 2.0)) {
            PathResult::Unreachable { reason } => assert!(reason.contains("goal lies inside")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn distance_field_is_euclidean_in_the_open_and_detours_around_a_wall() {
        let open = grid(|_, _| false);
        let field = DistanceField::to_goal(&open, (2.0, 1.0));
        for (x, y) in [(-3.0, -2.0), (0.0, 4.0), (2.0, -4.0)] {
            let euclid = (x - 2.0f64).hypot(y - 1.0);
            let d = field.at(x, y);
            assert!(d >= euclid - 0.05 && d <= 1.04 * euclid + 0.05, "{d} vs {euclid}");
        }
        // A wall x ∈ [−0.4, 0.4] (the thinnest inflated obstacle of the grid), y < 3: from
        // (−2, 0) to (2, 0) the way round passes the wall's corners near (±0.4, 3).
        let walled = grid(|x, y| x.abs() < 0.4 && y < 3.0);
        let field = DistanceField::to_goal(&walled, (2.0, 0.0));
        let around = 2.0 * 1.6f64.hypot(3.0) + 0.8;
        let d = field.at(-2.0, 0.0);
        assert!(d > 0.97 * around && d < 1.05 * around, "{d} vs {around}");
        // Inside the wall the potential is finite and falls toward its free side.
        assert!(field.at(0.0, 0.0).is_finite());
    }

    #[test]
    fn the_descent_follows_the_detour_and_stops_at_the_goal() {
        // The wall of the test above: from (−2, 0) to (2, 0) the way round passes (−0.4, 3).
        let walled = grid(|x, y| x.abs() < 0.4 && y < 3.0);
        let field = DistanceField::to_goal(&walled, (2.0, 0.0));
        let points = field.points_along_descent((-2.0, 0.0), &[1.0, 2.0, 20.0]);
        let towards_corner = ((-0.4f64 + 2.0), 3.0f64);
        let unit = (
            towards_corner.0 / towards_corner.0.hypot(towards_corner.1),
            towards_corner.1 / towards_corner.0.hypot(towards_corner.1),
        );
        for (point, along) in points[..2].iter().zip([1.0, 2.0]) {
            let (dx, dy) = (point.0 + 2.0, point.1);
            // Up and to the right, about `along` from the start, near the line to the corner.
            assert!(dy > 0.5 * along, "{point:?}");
            assert!((dx.hypot(dy) - along).abs() < 0.15 * along + 0.1, "{point:?}");
            assert!((dx * unit.1 - dy * unit.0).abs() < 0.25, "{point:?}");
        }
        let last = points[2];
        assert!((last.0 - 2.0).hypot(last.1) < 0.1, "{last:?}");
    }

    /// Dijkstra evaluated the plain way, every step's cost and every bound checked in the loop:
    /// what `DistanceField::to_goal`'s precomputed costs and interior fast path must equal.
    fn distances_the_plain_way(grid: &Occupancy, goal: (f64, f64)) -> Vec<f64> {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut distance = vec![f64::INFINITY; nx * ny];
        let i = (((goal.0 - grid.origin.0) / grid.cell).floor().max(0.0) as usize).min(nx - 1);
        let j = (((goal.1 - grid.origin.1) / grid.cell).floor().max(0.0) as usize).min(ny - 1);
        let weight = |k: usize| if grid.blocked[k] { BLOCKED_COST } else { 1.0 };
        let start = j * nx + i;
        let (cx, cy) = grid.centre((i, j));
        distance[start] = (cx - goal.0).hypot(cy - goal.1) * weight(start);
        let mut open = BinaryHeap::new();
        open.push(Open { f: distance[start], cell: start });
        while let Some(Open { f, cell }) = open.pop() {
            if f > distance[cell] {
                continue;
            }
            let (ci, cj) = ((cell % nx) as i64, (cell / nx) as i64);
            for (di, dj) in STENCIL {
                let (ni, nj) = (ci + di, cj + dj);
                if ni < 0 || nj < 0 || ni as usize >= nx || nj as usize >= ny {
                    continue;
                }
                let next = nj as usize * nx + ni as usize;
                let via = f + ((di * di + dj * dj) as f64).sqrt() * grid.cell * 0.5 * (weight(cell) + weight(next));
                if via < distance[next] {
                    distance[next] = via;
                    open.push(Open { f: via, cell: next });
                }
            }
        }
        distance
    }

    #[test]
    fn the_distance_field_equals_plain_dijkstra_to_the_bit() {
        let mut rng = crate::rng::Rng::new(11);
        for trial in 0..6 {
            let (nx, ny) = (37 + 11 * trial, 61 - 5 * trial);
            let discs: Vec<(f64, f64, f64)> =
                (0..8).map(|_| (rng.uniform(-2.0, 2.0), rng.uniform(-3.0, 3.0), rng.uniform(0.1, 0.6))).collect();
            let grid = Occupancy::from_fn((-2.0, -3.0), nx, ny, 0.1, |x, y| {
                discs.iter().any(|(cx, cy, r)| (x - cx).hypot(y - cy) <= *r)
            });
            // Goals inside, on the edge and outside the grid (clamped to its nearest cell).
            for goal in [(rng.uniform(-2.0, 2.0), rng.uniform(-3.0, 3.0)), (-2.0, -3.0), (5.0, 0.3)] {
                let fast = DistanceField::to_goal(&grid, goal).distance;
                let plain = distances_the_plain_way(&grid, goal);
                assert!(
                    fast.iter().zip(&plain).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "trial {trial}, goal {goal:?}"
                );
            }
        }
    }
}
