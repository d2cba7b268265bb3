//! States and segments: the exact fallback, and the certified rake of segments.

use super::{BATCH_EPSILON, BatchChecker, LANES, MAX_CAP, Scratch, with_scratch};
use crate::clearance::MIN_PIECE;
use crate::collider::FAST_PATH_EPSILON;
use tamp_core::{MotionCheck, MotionValidator, StateValidator};

impl BatchChecker {
    /// Bounds and validity of up to [`LANES`] states `a + t (b - a)` (`ts`), only for
    /// the bounds in `s.active`: appended to `s.arena` (f64, `num_bounds` each, `+inf`
    /// for the bounds not looked at; where only the exact check cleared a state, its
    /// bounds are raised to the padding, and with no padding the state is marked in
    /// `s.stepped`). Returns `false` as soon as one state is invalid.
    pub(super) fn states(&self, a: &[f64], b: &[f64], ts: &[f64], s: &mut Scratch) -> bool {
        use std::sync::atomic::Ordering::Relaxed;
        debug_assert!(!ts.is_empty() && ts.len() <= LANES);
        self.prepare(s);
        for j in 0..self.dof {
            let mut v = [0f32; LANES];
            for (i, x) in v.iter_mut().enumerate() {
                let t = ts[i.min(ts.len() - 1)];
                *x = self.lane_value(j, a[j] + t * (b[j] - a[j]));
            }
            s.q[j] = v;
        }
        s.early = (self.padding - 2.0 * BATCH_EPSILON) as f32;
        self.eval(s);
        self.counts.bounded.fetch_add(ts.len() as u64, Relaxed);
        if s.invalid {
            return false;
        }
        let nb = self.num_bounds();
        let stop = self.padding + FAST_PATH_EPSILON;
        for (i, &t) in ts.iter().enumerate() {
            if f64::from(s.up[i]) + 2.0 * BATCH_EPSILON < self.padding {
                return false;
            }
            let start = s.arena.len();
            s.arena.resize(start + nb, f64::INFINITY);
            let mut clear = true;
            for (wi, &word) in s.active.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let k = wi * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if k >= nb {
                        break;
                    }
                    let lo = f64::from(s.lo[k][i]) - BATCH_EPSILON;
                    clear &= lo > stop;
                    s.arena[start + k] = lo;
                }
            }
            s.ts.push(t);
            s.stepped.push(false);
            if clear {
                continue;
            }
            self.counts.exact.fetch_add(1, Relaxed);
            s.qf.clear();
            s.qf.extend(a.iter().zip(b).map(|(x, y)| x + t * (y - x)));
            if !self.exact.is_valid(&s.qf) {
                return false;
            }
            // valid with the padding in the exact model: every distance exceeds it
            if self.padding > 0.0 {
                for x in &mut s.arena[start..] {
                    *x = x.max(self.padding);
                }
            } else if let Some(last) = s.stepped.last_mut() {
                *last = true;
            }
        }
        true
    }

    pub(super) fn check_motion_in(&self, a: &[f64], b: &[f64], s: &mut Scratch) -> bool {
        if self.blocked || !self.exact.in_limits(a) || !self.exact.in_limits(b) {
            return false;
        }
        let dof = self.dof;
        let nb = self.num_bounds();
        let words = nb.div_ceil(64);
        s.travel.clear();
        s.dq.clear();
        s.dq.extend(a.iter().zip(b).map(|(x, y)| (y - x).abs()));
        for row in self.coef.chunks_exact(dof) {
            let d: f64 = row.iter().zip(&s.dq).map(|(c, d)| c * d).sum();
            s.travel.push(d);
        }
        s.arena.clear();
        s.ts.clear();
        s.stepped.clear();
        s.level.clear();
        s.next.clear();
        s.masks.clear();
        // caps for pieces of width w: half their travel, above the padding
        let set_caps = |s: &mut Scratch, w: f64| {
            for k in 0..nb {
                s.caps[k] = ((0.5 * s.travel[k] * w).min(MAX_CAP).max(self.padding)
                    + 2.0 * BATCH_EPSILON
                    + FAST_PATH_EPSILON) as f32;
            }
        };
        // the first batch: LANES states evenly spaced, both ends included, every bound
        // (a batch costs the same however many of its lanes are used)
        let ts0: [f64; LANES] = std::array::from_fn(|i| i as f64 / (LANES - 1) as f64);
        self.prepare(s);
        set_caps(s, 1.0 / (LANES - 1) as f64);
        s.active.clear();
        s.active.resize(words, u64::MAX);
        if !self.states(a, b, &ts0, s) {
            return false;
        }
        // every piece starts with every bound uncertified (mask 0)
        s.masks.resize(words, u64::MAX);
        for i in 0..LANES - 1 {
            s.level.push((i, i + 1, 0));
        }
        let slack = FAST_PATH_EPSILON;
        while !s.level.is_empty() {
            s.pending.clear();
            let level = std::mem::take(&mut s.level);
            for &(i0, i1, m0) in &level {
                let (t0, t1) = (s.ts[i0], s.ts[i1]);
                let w = t1 - t0;
                if s.stepped[i0] || s.stepped[i1] {
                    // an end the bounds cannot clear (no padding): every resolution
                    // step, exactly
                    if !self.exact.piece_steps_valid(a, b, (t0, t1), &mut s.qf) {
                        return false;
                    }
                    continue;
                }
                // the bounds this piece still has to certify, and how many sub-pieces
                // their ends suggest
                let (o0, o1) = (i0 * nb, i1 * nb);
                let mut need = 1.0f64;
                let mo = s.masks.len();
                for wi in 0..words {
                    let mut left = 0u64;
                    let mut bits = s.masks[m0 + wi];
                    while bits != 0 {
                        let k = wi * 64 + bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        if k >= nb {
                            break;
                        }
                        let sum = s.arena[o0 + k] + s.arena[o1 + k];
                        let tr = s.travel[k] * w + slack;
                        if sum <= tr {
                            need = need.max(tr / sum.max(1e-9));
                            left |= 1 << (k - wi * 64);
                        }
                    }
                    s.masks.push(left);
                }
                if need <= 1.0 {
                    s.masks.truncate(mo);
                    continue;
                }
                if w < MIN_PIECE {
                    // a graze closer than the padding can tell: not certified
                    return false;
                }
                let m = (need.ceil() as usize).clamp(2, LANES);
                let first = s.ts.len() + s.pending.len();
                for k in 1..m {
                    s.pending
                        .push((t0 + w * k as f64 / m as f64, w / m as f64, mo));
                }
                // the sub-pieces, by their states' indices once evaluated
                let mut prev = i0;
                for k in 0..m - 1 {
                    s.next.push((prev, first + k, mo));
                    prev = first + k;
                }
                s.next.push((prev, i1, mo));
            }
            let pending = std::mem::take(&mut s.pending);
            let mut k = 0;
            while k < pending.len() {
                let end = (k + LANES).min(pending.len());
                let mut ts = [0.0; LANES];
                let mut w = 0.0f64;
                s.active.clear();
                s.active.resize(words, 0);
                for (x, &(t, pw, mo)) in ts.iter_mut().zip(&pending[k..end]) {
                    *x = t;
                    w = w.max(pw);
                    for wi in 0..words {
                        s.active[wi] |= s.masks[mo + wi];
                    }
                }
                set_caps(s, w);
                if !self.states(a, b, &ts[..end - k], s) {
                    s.pending = pending;
                    s.level = level;
                    return false;
                }
                k = end;
            }
            s.pending = pending;
            s.level = std::mem::take(&mut s.next);
            s.next = level;
            s.next.clear();
        }
        true
    }
}

impl StateValidator for BatchChecker {
    fn dof(&self) -> usize {
        self.dof
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        if self.blocked || !self.exact.in_limits(q) {
            return false;
        }
        with_scratch(|s| {
            self.prepare(s);
            s.arena.clear();
            s.ts.clear();
            let cap = (self.padding + 2.0 * BATCH_EPSILON + 2.0 * FAST_PATH_EPSILON) as f32;
            s.caps.fill(cap);
            s.active.clear();
            s.active.resize(self.num_bounds().div_ceil(64), u64::MAX);
            s.stepped.clear();
            self.states(q, q, &[0.0], s)
        })
    }
}

impl MotionValidator for BatchChecker {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        if a.len() != self.dof || b.len() != self.dof {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        if with_scratch(|s| self.check_motion_in(a, b, s)) {
            MotionCheck::Valid
        } else {
            MotionCheck::Invalid { last_valid: 0.0 }
        }
    }
}
