//! The kernel-row cache: rows of `Q` in f32, least recently used first out, under a
//! memory budget; rows grow on demand to the length asked for (libsvm's `Cache`).

/// An LRU cache of `l` rows of f32, each computed up to some length.
#[derive(Debug)]
pub(crate) struct Cache {
    rows: Vec<Vec<f32>>,
    /// Doubly linked LRU list over rows `0..l` with sentinel `l`: `next[l]` is the
    /// least recently used row, `prev[l]` the most recent.
    prev: Vec<usize>,
    next: Vec<usize>,
    /// Entries that may still be allocated.
    free: usize,
}

impl Cache {
    /// A cache for `l` rows with a budget of `budget_entries` f32 values (raised to
    /// two full rows so that two rows can be held at once).
    pub(crate) fn new(l: usize, budget_entries: usize) -> Self {
        let mut prev = vec![usize::MAX; l + 1];
        let mut next = vec![usize::MAX; l + 1];
        prev[l] = l;
        next[l] = l;
        Self {
            rows: vec![Vec::new(); l],
            prev,
            next,
            free: budget_entries.max(2 * l),
        }
    }

    fn sentinel(&self) -> usize {
        self.rows.len()
    }

    fn unlink(&mut self, h: usize) {
        let (p, n) = (self.prev[h], self.next[h]);
        self.next[p] = n;
        self.prev[n] = p;
    }

    fn push_recent(&mut self, h: usize) {
        let s = self.sentinel();
        let last = self.prev[s];
        self.next[last] = h;
        self.prev[h] = last;
        self.next[h] = s;
        self.prev[s] = h;
    }

    fn drop_row(&mut self, h: usize) {
        self.unlink(h);
        self.free += self.rows[h].len();
        self.rows[h] = Vec::new();
    }

    /// Makes row `i` at least `len` long, marks it most recently used, and returns
    /// the length it had (entries from there to `len` must be filled by the caller).
    pub(crate) fn request(&mut self, i: usize, len: usize) -> usize {
        let have = self.rows[i].len();
        if have > 0 {
            self.unlink(i);
        }
        if have < len {
            let more = len - have;
            while self.free < more {
                let oldest = self.next[self.sentinel()];
                if oldest == self.sentinel() {
                    break;
                }
                self.drop_row(oldest);
            }
            self.rows[i].resize(len, 0.0);
            self.free = self.free.saturating_sub(more);
        }
        if !self.rows[i].is_empty() {
            self.push_recent(i);
        }
        have
    }

    /// Row `i` (as computed so far).
    pub(crate) fn row(&self, i: usize) -> &[f32] {
        &self.rows[i]
    }

    /// Row `i`, writable.
    pub(crate) fn row_mut(&mut self, i: usize) -> &mut [f32] {
        &mut self.rows[i]
    }

    /// Exchanges indices `i` and `j` everywhere (rows and entries), dropping rows
    /// that hold one of the two entries but not the other.
    pub(crate) fn swap_index(&mut self, i: usize, j: usize) {
        if i == j {
            return;
        }
        let (li, lj) = (!self.rows[i].is_empty(), !self.rows[j].is_empty());
        if li {
            self.unlink(i);
        }
        if lj {
            self.unlink(j);
        }
        self.rows.swap(i, j);
        if lj {
            self.push_recent(i);
        }
        if li {
            self.push_recent(j);
        }
        let (lo, hi) = if i < j { (i, j) } else { (j, i) };
        let s = self.sentinel();
        let mut h = self.next[s];
        while h != s {
            let following = self.next[h];
            let len = self.rows[h].len();
            if len > lo {
                if len > hi {
                    self.rows[h].swap(lo, hi);
                } else {
                    self.drop_row(h);
                }
            }
            h = following;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evicts_least_recently_used() {
        let mut c = Cache::new(4, 8); // two full rows of 4
        assert_eq!(c.request(0, 4), 0);
        assert_eq!(c.request(1, 4), 0);
        assert_eq!(c.request(0, 4), 4); // hit, now most recent
        assert_eq!(c.request(2, 4), 0); // evicts row 1
        assert_eq!(c.request(0, 4), 4);
        assert_eq!(c.request(1, 4), 0);
        assert_eq!(c.request(0, 4), 4);
    }

    #[test]
    fn rows_grow_and_swap() {
        let mut c = Cache::new(4, 100);
        c.request(0, 2);
        c.row_mut(0).copy_from_slice(&[1.0, 2.0]);
        assert_eq!(c.request(0, 4), 2);
        c.row_mut(0)[2..].copy_from_slice(&[3.0, 4.0]);
        c.request(1, 4);
        c.row_mut(1).copy_from_slice(&[5.0, 6.0, 7.0, 8.0]);
        c.request(2, 1);
        c.row_mut(2)[0] = 9.0;
        c.swap_index(0, 3);
        // Row 0's data moved to row 3 with its entries 0 and 3 exchanged.
        assert_eq!(c.row(3), &[4.0, 2.0, 3.0, 1.0]);
        assert_eq!(c.row(1), &[8.0, 6.0, 7.0, 5.0]);
        assert!(c.row(0).is_empty());
        // Row 2 held entry 0 but not entry 3: dropped.
        assert!(c.row(2).is_empty());
    }
}
