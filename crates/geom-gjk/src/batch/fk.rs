//! Forward kinematics of the lanes, compiled from the kinematic tree.

use super::BatchChecker;
use super::Scratch;
use super::ops::*;

/// One compiled link of the kinematic tree.
#[derive(Debug, Clone)]
pub(super) struct FkLink {
    pub(super) parent: usize,
    /// Joint-frame rotation (row-major) and the Rodrigues terms `r0 [a]x`, `r0 [a]x^2`.
    pub(super) r0: [f32; 9],
    pub(super) b1: [f32; 9],
    pub(super) b2: [f32; 9],
    pub(super) t0: [f32; 3],
    /// `r0 a`: the prismatic direction in the parent frame.
    pub(super) dir: [f32; 3],
    pub(super) joint: Joint,
    /// Whether `r0` is the identity (a fixed link then only translates).
    pub(super) ident: bool,
    /// Whether it or a link below it carries a primitive (else it is not computed).
    pub(super) needed: bool,
}

#[derive(Debug, Clone, Copy)]
pub(super) enum Joint {
    Fixed,
    Revolute(usize),
    Prismatic(usize),
}

impl BatchChecker {
    /// Forward kinematics of every lane into `s.rot`, `s.pos` (the portable lane
    /// loops).
    #[inline(always)]
    pub(super) fn forward<O: Ops>(&self, o: O, s: &mut Scratch) {
        for (i, l) in self.fk.iter().enumerate() {
            if !l.needed {
                continue;
            }
            if i > 0 && l.ident && matches!(l.joint, Joint::Fixed) {
                let (pr, pp) = (s.rot[l.parent], s.pos[l.parent]);
                s.rot[i] = pr;
                let t = mat_vec(o, &pr, &l.t0);
                s.pos[i] = arr3(|k| o.add(t[k], pp[k]));
                continue;
            }
            let (rl, tl): (M3, V3) = match l.joint {
                Joint::Fixed => (arr9(|k| splat(l.r0[k])), v3s(&l.t0)),
                Joint::Revolute(j) => {
                    let (sn, cs) = o.sin_cos(s.q[j]);
                    let omc = o.sub(splat(1.0), cs);
                    (
                        arr9(|k| {
                            o.mad(
                                sn,
                                splat(l.b1[k]),
                                o.mad(omc, splat(l.b2[k]), splat(l.r0[k])),
                            )
                        }),
                        v3s(&l.t0),
                    )
                }
                Joint::Prismatic(j) => {
                    let x = s.q[j];
                    (
                        arr9(|k| splat(l.r0[k])),
                        arr3(|k| o.mad(x, splat(l.dir[k]), splat(l.t0[k]))),
                    )
                }
            };
            if i == 0 {
                s.rot[0] = rl;
                s.pos[0] = tl;
            } else {
                let (pr, pp) = (s.rot[l.parent], s.pos[l.parent]);
                s.rot[i] = mat_mat(o, &pr, &rl);
                let m = &pr;
                s.pos[i] = arr3(|k| {
                    o.mad(
                        m[3 * k],
                        tl[0],
                        o.mad(m[3 * k + 1], tl[1], o.mad(m[3 * k + 2], tl[2], pp[k])),
                    )
                });
            }
        }
    }
}
