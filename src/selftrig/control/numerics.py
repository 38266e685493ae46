"""The numerical constants of the online decision (one place; the C export repeats them).

Every constant is a relative tolerance; the direction of each is toward safety (a tighter
row or a smaller accepted set), never toward a looser guarantee.
"""

from __future__ import annotations

__all__ = ["BOUNDARY_SLACK", "MEMBER_FEAS", "RADIUS_CAP", "SHRINK", "SLACK_CAP", "SMALL_NU",
           "TIGHTEN"]

#: Membership slack of the initial check ``x in X*_k`` (relative to ``1 + max |b|``, the
#: policy of selftrig.tolerance): a state outside by more is refused; a state outside by
#: less is accepted only if an input satisfying the exact rows exists.
MEMBER_FEAS = 1e-6
#: Inward shrink of the scalar closed-form interval, relative to ``1 + max(|lo|, |hi|)``:
#: the chosen input then satisfies every row with a strictly positive slack despite the
#: round-off of ``b / a`` (a few ulps), so the exact check needs no tolerance.
SHRINK = 1e-9
#: Tightening of the right-hand sides of the LP/QP input choices, relative to ``1 + |b|``:
#: above HiGHS's primal feasibility tolerance (1e-7), so a point HiGHS calls feasible for
#: the tightened rows satisfies the exact rows.
TIGHTEN = 1e-6
#: Relative slack accepted at states on the boundary of X*_k by a tube without a margin
#: (``tube.margin == 0``; no floating-point guarantee then).
BOUNDARY_SLACK = 1e-9
#: Cap of the slack variable of the max-slack LP (keeps it bounded; one row weight is far
#: beyond any allowance).
SLACK_CAP = 1.0
#: Cap of the radius of the Chebyshev-centre LPs (keeps them bounded).
RADIUS_CAP = 1e6
#: Largest input dimension of the small dense kernel (its algebra is O(nu^3) Python floats).
SMALL_NU = 3
#: feasibility tolerance of the small dense kernel's steps (its `_VIOL`; the C export reads it)
SMALL_KERNEL_VIOL = 1e-11
