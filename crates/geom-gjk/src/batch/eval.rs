//! One batch: the bounds of the lanes' states against the environment and between
//! self pairs.

use super::bounds::*;
use super::ops::*;
use super::{BatchChecker, PlacedBoxStore, Scratch, SimdPath};

impl BatchChecker {
    /// Evaluates the lanes of `s.q`: lower bounds per bound into `s.lo` (at most
    /// `s.caps`), the least upper bound into `s.up`.
    pub(super) fn eval(&self, s: &mut Scratch) {
        static ARCH: std::sync::LazyLock<pulp::Arch> = std::sync::LazyLock::new(pulp::Arch::new);
        let path = self.path;
        let op = Eval {
            checker: self,
            s,
            portable: path == SimdPath::Portable,
        };
        #[cfg(target_arch = "x86_64")]
        if path == SimdPath::Avx2
            && let Some(simd) = self.v3
        {
            return pulp::Simd::vectorize(simd, op);
        }
        ARCH.dispatch(op);
    }

    #[inline(always)]
    pub(super) fn eval_impl<O: Ops>(&self, o: O, s: &mut Scratch) {
        s.generation += 1;
        let generation = s.generation;
        self.forward(o, s);
        for (li, l) in self.links.iter().enumerate() {
            let c = mat_vec(o, &s.rot[l.link], &l.center);
            s.lc[li] = arr3(|k| o.add(c[k], s.pos[l.link][k]));
        }
        let mut up = splat(f32::INFINITY);
        // the environment, link by link from the tip (where collisions are likeliest;
        // the batch stops at the first lane proven in collision)
        s.invalid = false;
        for (li, l) in self.links.iter().enumerate().rev() {
            // a sphere's bound is kept where it is beyond what the piece needs (`cap`)
            // or beyond the best so far; only closer ones are looked into
            let cap = splat(s.caps[li]);
            let mut best = splat(f32::INFINITY);
            if l.moving && bit(&s.active, li) {
                for ei in 0..self.env.len() {
                    self.link_env(o, s, li, ei, cap, &mut best, &mut up, generation);
                    if !all_ge(up, splat(s.early)) {
                        s.up = up;
                        s.invalid = true;
                        return;
                    }
                }
            }
            s.lo[li] = best;
        }
        // self pairs, link pair by link pair
        let nl = self.links.len();
        for (pi, &(la, lb, p0, p1)) in self.link_pairs.iter().enumerate() {
            let b = nl + pi;
            let cap = splat(s.caps[b]);
            if !bit(&s.active, b) {
                s.lo[b] = cap;
                continue;
            }
            let (la, lb) = (la as usize, lb as usize);
            let d = o.sub(
                norm3(o, &sub3(o, &s.lc[la], &s.lc[lb])),
                splat(self.links[la].radius + self.links[lb].radius),
            );
            let mut best = d;
            if !all_ge(d, cap) {
                best = splat(f32::INFINITY);
                for &(i, k) in &self.self_pairs[p0 as usize..p1 as usize] {
                    let (i, k) = (i as usize, k as usize);
                    let (pa, pb) = (&self.parts[i], &self.parts[k]);
                    let (lia, lib) = (
                        self.links[self.part_link[i]].link,
                        self.links[self.part_link[k]].link,
                    );
                    let ca = self.part_center(o, s, i, lia);
                    let cb = self.part_center(o, s, k, lib);
                    let d = o.sub(norm3(o, &sub3(o, &ca, &cb)), splat(pa.radius + pb.radius));
                    if all_ge(d, o.vmin(best, cap)) {
                        best = o.vmin(best, d);
                        continue;
                    }
                    let (lo, u) = match (pa.boxed, pb.boxed) {
                        (Some(x), Some(y)) => {
                            let bx = self.placed_box(o, s, x, lia);
                            let by = self.placed_box(o, s, y, lib);
                            let axes: [V3; 3] = arr3(|j| [by.rot[j], by.rot[3 + j], by.rot[6 + j]]);
                            (sat(o, &bx, &by.c, &axes, &by.h), splat(f32::INFINITY))
                        }
                        (Some(x), None) => self.box_spheres(o, s, x, lia, k, lib, generation),
                        (None, Some(y)) => self.box_spheres(o, s, y, lib, i, lia, generation),
                        (None, None) if pa.seg.is_some() && pb.seg.is_some() => {
                            let (Some((a0, a1, ra, ea)), Some((b0, b1, rb, eb))) = (pa.seg, pb.seg)
                            else {
                                unreachable!("both segments checked")
                            };
                            let (p1, q1) = self.part_segment(o, s, i, lia, &a0, &a1);
                            let (p2, q2) = self.part_segment(o, s, k, lib, &b0, &b1);
                            let d = segment_segment(o, &p1, &q1, &p2, &q2);
                            let lo = o.sub(d, splat(ra + rb));
                            (lo, if ea && eb { lo } else { splat(f32::INFINITY) })
                        }
                        (None, None) => {
                            self.place_spheres(o, s, i, lia, generation);
                            self.place_spheres(o, s, k, lib, generation);
                            let (mut lo, mut u) = (splat(f32::INFINITY), splat(f32::INFINITY));
                            for x in pa.s0..pa.s1 {
                                for y in pb.s0..pb.s1 {
                                    let d = norm3(o, &sub3(o, &s.sc[x], &s.sc[y]));
                                    lo = o.vmin(
                                        lo,
                                        o.sub(d, splat(self.sphere_r[x] + self.sphere_r[y])),
                                    );
                                    u = o.vmin(
                                        u,
                                        o.sub(d, splat(self.sphere_in[x] + self.sphere_in[y])),
                                    );
                                }
                            }
                            (lo, u)
                        }
                    };
                    best = o.vmin(best, lo);
                    up = o.vmin(up, u);
                }
            }
            s.lo[b] = best;
        }
        s.up = up;
    }

    /// Link `li` against environment item `ei`: lowers `best` (lower bounds, looked
    /// into only where below `cap` and `best`) and `up` (upper bounds).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn link_env<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        li: usize,
        ei: usize,
        cap: V,
        best: &mut V,
        up: &mut V,
        generation: u64,
    ) {
        let (l, e, (ec, er)) = (&self.links[li], &self.env[ei], &self.env_ball[ei]);
        let thr = o.vmin(*best, cap);
        let d = o.sub(norm3(o, &sub3s(o, &s.lc[li], ec)), splat(l.radius + er));
        if all_ge(d, thr) {
            *best = o.vmin(*best, d);
            return;
        }
        let d = o.sub(e.dist(o, &s.lc[li]), splat(l.radius));
        if all_ge(d, thr) {
            *best = o.vmin(*best, d);
            return;
        }
        let exact = e.exact();
        for p in l.p0..l.p1 {
            let part = &self.parts[p];
            let pc = self.part_center(o, s, p, l.link);
            let d = o.sub(e.dist(o, &pc), splat(part.radius));
            if all_ge(d, o.vmin(*best, cap)) {
                *best = o.vmin(*best, d);
                continue;
            }
            if let Some(bi) = part.boxed {
                let b = self.placed_box(o, s, bi, l.link);
                let (lo, u) = box_env(o, &b, e);
                *best = o.vmin(*best, lo);
                *up = o.vmin(*up, u);
                continue;
            }
            self.place_spheres(o, s, p, l.link, generation);
            for k in part.s0..part.s1 {
                let d = e.dist(o, &s.sc[k]);
                *best = o.vmin(*best, o.sub(d, splat(self.sphere_r[k])));
                if exact {
                    *up = o.vmin(*up, o.sub(d, splat(self.sphere_in[k])));
                }
            }
        }
    }

    /// A point of link `link`'s frame placed in every lane.
    #[inline(always)]
    pub(super) fn place_point<O: Ops>(&self, o: O, s: &Scratch, link: usize, p: &[f32; 3]) -> V3 {
        let c = mat_vec(o, &s.rot[link], p);
        arr3(|k| o.add(c[k], s.pos[link][k]))
    }

    /// Part `p`'s sphere centre (on link `link`), placed once per batch.
    #[inline(always)]
    pub(super) fn part_center<O: Ops>(&self, o: O, s: &mut Scratch, p: usize, link: usize) -> V3 {
        if s.pc_gen[p] != s.generation {
            s.pc_gen[p] = s.generation;
            s.pc[p] = self.place_point(o, s, link, &self.parts[p].center);
        }
        s.pc[p]
    }

    /// Part `p`'s segment end points `a`, `b` (on link `link`), placed once per batch.
    #[inline(always)]
    pub(super) fn part_segment<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        p: usize,
        link: usize,
        a: &[f32; 3],
        b: &[f32; 3],
    ) -> (V3, V3) {
        if s.pseg_gen[p] != s.generation {
            s.pseg_gen[p] = s.generation;
            s.pseg[p] = (
                self.place_point(o, s, link, a),
                self.place_point(o, s, link, b),
            );
        }
        s.pseg[p]
    }

    #[inline(always)]
    pub(super) fn place_spheres<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        part: usize,
        link: usize,
        generation: u64,
    ) {
        if s.placed[part] == generation {
            return;
        }
        s.placed[part] = generation;
        let p = &self.parts[part];
        for k in p.s0..p.s1 {
            s.sc[k] = self.place_point(o, s, link, &self.sphere_c[k]);
        }
    }

    #[inline(always)]
    pub(super) fn placed_box<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        bi: usize,
        link: usize,
    ) -> PlacedBox {
        let b = &self.boxes[bi];
        if s.box_gen[bi] != s.generation {
            s.box_gen[bi] = s.generation;
            s.boxes[bi] = PlacedBoxStore {
                c: self.place_point(o, s, link, &b.c),
                rot: mat_mat_s(o, &s.rot[link], &b.rot),
            };
        }
        let st = s.boxes[bi];
        PlacedBox {
            c: st.c,
            rot: st.rot,
            h: b.h,
        }
    }

    /// Box `bi` (on link `bl`) against part `part`'s spheres (on link `pl`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn box_spheres<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        bi: usize,
        bl: usize,
        part: usize,
        pl: usize,
        generation: u64,
    ) -> (V, V) {
        let b = self.placed_box(o, s, bi, bl);
        self.place_spheres(o, s, part, pl, generation);
        let p = &self.parts[part];
        let (mut lo, mut up) = (splat(f32::INFINITY), splat(f32::INFINITY));
        for k in p.s0..p.s1 {
            let d = point_placed_box(o, &s.sc[k], &b);
            lo = o.vmin(lo, o.sub(d, splat(self.sphere_r[k])));
            up = o.vmin(up, o.sub(d, splat(self.sphere_in[k])));
        }
        (lo, up)
    }
}

/// [`BatchChecker::eval_impl`] as a [`pulp::WithSimd`] operation: the whole batch is
/// compiled inside pulp's target-feature functions (AVX2 + FMA on x86-64 where the CPU
/// has them) and chosen once at run time.
pub(super) struct Eval<'a> {
    pub(super) checker: &'a BatchChecker,
    pub(super) s: &'a mut Scratch,
    /// The portable lane loops even where the CPU has AVX2.
    pub(super) portable: bool,
}

impl pulp::WithSimd for Eval<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = self.checker.v3
            && !self.portable
        {
            return self.checker.eval_impl(Avx2Ops(simd), self.s);
        }
        self.checker.eval_impl(Portable, self.s);
    }
}
