"""Named modes of the 6-DOF linear model from its eigenvectors (state participation).

Each eigenvalue's participation factors (rigid_body.participation_factors: |l_ik r_ki|, summing
to 1 over the nine states; invariant to the scaling of the states) say which states make the
mode. The nine eigenvalues are assigned to six modes by the best total score over every
assignment that keeps conjugate pairs together:

    short_period: alpha + q     phugoid: V + gamma    height: h          (longitudinal)
    dutch_roll:   beta + r      roll: p               spiral: mu         (lateral)

short period, phugoid and dutch roll take two roots each (a conjugate pair or two real roots:
past a turning point), height, roll and spiral one real root each; a conjugate pair whose score
is best as roll + spiral is the coupled roll-spiral oscillation (reported for both, as
modes.identify_lateral does). The assignment is first split into the five most longitudinal and
the four most lateral roots (participation of V, gamma, h, alpha, q against beta, mu, p, r;
coupled in banked flight, but each root is dominated by one side at every sample of the entry).
Stateless (one sample's roots and eigenvectors), so the batch and the live paths agree; the
turning points come from each pair's separation (modes.py), continuous along the entry.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from reentry_gms.stability.modes import ModeResult, pair_figures, separation, single_figures

#: state indices (rigid_body.STATE_NAMES: V, gamma, h, alpha, beta, mu, p, q, r)
LONGITUDINAL_STATES = (0, 1, 2, 3, 7)
LATERAL_STATES = (4, 5, 6, 8)
SIGNATURE = {
    "short_period": (3, 7),
    "phugoid": (0, 1),
    "height": (2,),
    "dutch_roll": (4, 8),
    "roll": (6,),
    "spiral": (5,),
}
SIXDOF_MODE_NAMES = ("short_period", "phugoid", "height", "roll", "spiral", "dutch_roll")
_SCORED = ("short_period", "phugoid", "height", "dutch_roll", "roll", "spiral", "lateral")
#: (7, 9) state weights: each mode's signature states, and all lateral states (last row)
_WEIGHTS = np.zeros((len(_SCORED), 9))
for _k, _name in enumerate(_SCORED[:-1]):
    _WEIGHTS[_k, list(SIGNATURE[_name])] = 1.0
_WEIGHTS[-1, list(LATERAL_STATES)] = 1.0
TURNING_POINT_TOLERANCE = 0.01


def _units(idx: list[int], lam: list[complex]) -> list[tuple[int, ...]]:
    """Group eigenvalue indices into conjugate pairs (i, j) and single real roots (i,)."""
    out, used = [], set()
    for i in idx:
        if i in used:
            continue
        if lam[i].imag != 0.0:
            ci = lam[i].conjugate()
            nxt = i + 1  # LAPACK's order: the exact conjugate next (the nearest, and first)
            if nxt in idx and nxt not in used and lam[nxt] == ci:
                j = nxt
            else:
                cands = [j for j in idx if j not in used and j != i and lam[j].imag != 0.0]
                j = min(cands, key=lambda j: abs(lam[j] - ci))
            out.append((i, j))
            used.update((i, j))
        else:
            out.append((i,))
            used.add(i)
    return out


def _pairings(units: list[tuple[int, ...]], n_pairs: int, n_single: int):
    """Every way to form n_pairs pair-slots and n_single single-slots (in order) from units:
    a pair slot takes a conjugate pair or two real roots, a single slot one real root, and a
    conjugate pair may fill two consecutive single slots (the coupled oscillation)."""
    pairs = [u for u in units if len(u) == 2]
    reals = [u[0] for u in units if len(u) == 1]

    def fill(slots_left: int, pool_pairs, pool_reals):
        if slots_left == 0:
            yield [], pool_pairs, pool_reals
            return
        for k, cp in enumerate(pool_pairs):
            for rest, pp, pr in fill(
                slots_left - 1, pool_pairs[:k] + pool_pairs[k + 1 :], pool_reals
            ):
                yield [cp] + rest, pp, pr
        for a, b in itertools.combinations(range(len(pool_reals)), 2):
            left = [r for m, r in enumerate(pool_reals) if m not in (a, b)]
            for rest, pp, pr in fill(slots_left - 1, pool_pairs, left):
                yield [(pool_reals[a], pool_reals[b])] + rest, pp, pr

    for pair_slots, pp, pr in fill(n_pairs, pairs, reals):
        if n_single == 0 and not pp and not pr:
            yield pair_slots, []
        elif n_single == 2 and len(pp) == 1 and not pr:
            yield pair_slots, [pp[0]]  # one conjugate pair shared by both single slots
        elif not pp and len(pr) == n_single:
            for perm in itertools.permutations(pr):
                yield pair_slots, [(i,) for i in perm]


def _candidates(units, pair_names, single_names):
    """The assignments to score: the two common structures written out (two conjugate pairs
    and one real root, longitudinal; one pair and two real roots, lateral), else every one."""
    pairs = [u for u in units if len(u) == 2]
    reals = [u for u in units if len(u) == 1]
    if len(pair_names) == 2 and len(single_names) == 1 and len(pairs) == 2 and len(reals) == 1:
        return [((pairs[0], pairs[1]), reals), ((pairs[1], pairs[0]), reals)]
    if len(pair_names) == 1 and len(single_names) == 2 and len(pairs) == 1 and len(reals) == 2:
        r2 = (reals[0][0], reals[1][0])
        return [
            ((pairs[0],), [reals[0], reals[1]]),
            ((pairs[0],), [reals[1], reals[0]]),
            ((r2,), [pairs[0]]),
        ]
    return _pairings(units, len(pair_names), len(single_names))


def _assign(units, score, pair_names, single_names):
    """The best-scoring assignment of units (conjugate pairs, real roots); score[name][i]:
    participation of the mode's states in eigenvalue i."""
    best, best_score = None, -math.inf
    for pair_slots, single_slots in _candidates(units, pair_names, single_names):
        total = 0.0
        for name, u in zip(pair_names, pair_slots, strict=True):
            sc = score[name]
            total += sc[u[0]] + sc[u[1]]
        if len(single_slots) == 1 and len(single_names) == 2:  # coupled pair for both
            u = single_slots[0]
            total += sum(score[n][i] for n in single_names for i in u)
        else:
            for name, u in zip(single_names, single_slots, strict=True):
                total += score[name][u[0]]
        if total > best_score:
            best, best_score = (pair_slots, single_slots), total
    return best


def _split(units: list[tuple[int, ...]], lat_share: list[float]):
    """Five longitudinal and four lateral eigenvalues (as units), conjugate pairs together:
    of the ways to make four roots from k conjugate pairs and 4 - 2k real roots, the one with
    the largest lateral participation (the most lateral pairs and real roots of each kind)."""
    pairs = sorted((u for u in units if len(u) == 2), key=lambda u: -sum(lat_share[i] for i in u))
    reals = sorted((u for u in units if len(u) == 1), key=lambda u: -lat_share[u[0]])
    best, best_share = None, -1.0
    for k in range(3):
        if k > len(pairs) or 4 - 2 * k > len(reals):
            continue
        pick = pairs[:k] + reals[: 4 - 2 * k]
        share = sum(lat_share[i] for u in pick for i in u)
        if share > best_share:
            best, best_share = pick, share
    return [u for u in units if u not in best], best


def identify(
    eigenvalues: np.ndarray, participation: np.ndarray, tol: float = TURNING_POINT_TOLERANCE
) -> tuple[dict[str, ModeResult], tuple[str, ...]]:
    """Modes of one linear model (module docstring): name -> ModeResult, and the mode name of
    each eigenvalue (in the order given)."""
    lam = np.asarray(eigenvalues, dtype=complex).tolist()
    rows = (_WEIGHTS @ np.asarray(participation, dtype=float)).tolist()
    score = dict(zip(_SCORED, rows, strict=True))
    lon, lat = _split(_units(list(range(len(lam))), lam), score["lateral"])
    names = [""] * len(lam)
    lon_pairs, lon_single = _assign(lon, score, ("short_period", "phugoid"), ("height",))
    lat_pairs, lat_single = _assign(lat, score, ("dutch_roll",), ("roll", "spiral"))
    for name, u in zip(
        ("short_period", "phugoid", "dutch_roll"), [*lon_pairs, *lat_pairs], strict=True
    ):
        for i in u:
            names[i] = name
    names[lon_single[0][0]] = "height"
    if len(lat_single) == 1:  # a coupled roll-spiral oscillation
        for i in lat_single[0]:
            names[i] = "roll_spiral"
    else:
        names[lat_single[0][0]], names[lat_single[1][0]] = "roll", "spiral"
    return modes_of_names(lam, names, tol), tuple(names)


def modes_of_names(lam: list[complex], names, tol: float = TURNING_POINT_TOLERANCE):
    """The six modes (name -> ModeResult) of one linear model from its eigenvalues [1/s]
    (Python complex) and the mode name of each (identify, identify_names): the figures of each
    mode's roots (modes.py; a pair's figures do not depend on the order of its roots); a
    "roll_spiral" pair is the coupled roll-spiral oscillation, reported for both."""
    at: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        at.setdefault(name, []).append(i)
    modes: dict[str, ModeResult] = {}
    for name in ("short_period", "phugoid", "dutch_roll"):
        i, j = at[name]
        modes[name] = pair_figures(name, lam[i], lam[j], tol)
    (h,) = at["height"]
    modes["height"] = single_figures("height", complex(lam[h].real), False, math.nan)
    if "roll_spiral" in at:
        i, j = at["roll_spiral"]
        rs = pair_figures("roll", lam[i], lam[j], tol)
        coupled = dict(rs.__dict__)
        coupled.update(name="spiral", criteria={})
        modes["roll"], modes["spiral"] = rs, ModeResult(**coupled)
    else:
        k_roll, k_spiral = lam[at["roll"][0]].real, lam[at["spiral"][0]].real
        sep = separation(complex(k_roll), complex(k_spiral))
        near = abs(sep) < tol
        modes["roll"] = single_figures("roll", complex(k_roll), near, sep)
        modes["spiral"] = single_figures("spiral", complex(k_spiral), near, sep)
    return {k: modes[k] for k in SIXDOF_MODE_NAMES}


def identify_names(eigenvalues: np.ndarray, participation: np.ndarray) -> np.ndarray:
    """The mode name of every eigenvalue of N states (eigenvalues (N, 9), participation
    (N, 9, 9)): identify()'s names, array-at-a-time where the conjugate pairs are adjacent (as
    LAPACK returns them) and the longitudinal roots are two pairs and the height root (the lateral
    ones a pair and two real roots, four real roots, or two pairs): the same candidates in the
    same order, the sums in the same order; identify() per state for any other structure.
    Non-finite states: "" names."""
    lam = np.asarray(eigenvalues, dtype=complex)
    part = np.asarray(participation, dtype=float)
    n = lam.shape[0]
    names = np.full((n, 9), "", dtype=object)
    finite = np.isfinite(lam).all(axis=1) & np.isfinite(part).all(axis=(1, 2))
    score = np.matmul(_WEIGHTS, np.where(finite[:, None, None], part, 0.0))  # (N, 7, 9)
    im = lam.imag
    # unit starts: a real root, or Im > 0 followed by its exact conjugate
    nxt = np.concatenate([lam[:, 1:], np.full((n, 1), complex(np.nan, np.nan))], axis=1)
    pair_start = (im > 0) & (nxt == np.conj(lam))
    real = im == 0
    second = np.concatenate([np.zeros((n, 1), bool), pair_start[:, :-1]], 1)
    regular = finite & (real | pair_start | second).all(axis=1)
    n_pairs = pair_start.sum(axis=1)
    for k_pairs in (2, 3, 4):
        rows = np.flatnonzero(regular & (n_pairs == k_pairs))
        if rows.size:
            _fast_names(rows, k_pairs, score, pair_start, real, names)
    for i in np.flatnonzero(finite & ~(names != "").all(axis=1)):
        names[i] = identify(lam[i], part[i])[1]
    return names


def _ordered_sum(terms) -> np.ndarray:
    """0.0 + t0 + t1 + ... left to right (Python's sum(), the same rounding)."""
    total = 0.0
    for t in terms:
        total = total + t
    return total


def _fast_names(rows, n_pairs: int, score, pair_start, real, names) -> None:
    """identify()'s names for the rows with n_pairs adjacent conjugate pairs and 9 - 2 n_pairs
    real roots (identify_names); rows whose split or structure differs are left ""."""
    sc = {name: score[rows, k] for k, name in enumerate(_SCORED)}  # (m, 9) each
    m = rows.size
    ar = np.arange(m)[:, None]
    n_real = 9 - 2 * n_pairs
    pf = np.argsort(~pair_start[rows], axis=1, kind="stable")[:, :n_pairs]  # unit order
    rr = np.argsort(~real[rows], axis=1, kind="stable")[:, :n_real]
    lat = sc["lateral"]
    p_share = _ordered_sum([lat[ar, pf], lat[ar, pf + 1]])
    ps = np.take_along_axis(pf, np.argsort(-p_share, axis=1, kind="stable"), axis=1)
    rs = np.take_along_axis(rr, np.argsort(-lat[ar, rr], axis=1, kind="stable"), axis=1)
    # _split: k pairs and 4 - 2k real roots lateral, the first largest share
    best_k = np.full(m, -1)
    best_share = np.full(m, -1.0)
    for k in range(3):
        if k > n_pairs or 4 - 2 * k > n_real:
            continue
        terms = []
        for j in range(k):
            terms += [lat[ar[:, 0], ps[:, j]], lat[ar[:, 0], ps[:, j] + 1]]
        terms += [lat[ar[:, 0], rs[:, j]] for j in range(4 - 2 * k)]
        share = _ordered_sum(terms)
        better = share > best_share
        best_k = np.where(better, k, best_k)
        best_share = np.where(better, share, best_share)
    out = np.full((m, 9), "", dtype=object)
    done = np.zeros(m, dtype=bool)
    a0 = ar[:, 0]

    def s(name, i):
        return sc[name][a0, i]

    for k in range(3):
        sel = best_k == k
        lon_pairs = n_pairs - k
        lon_reals = n_real - (4 - 2 * k)
        if not sel.any() or (lon_pairs, lon_reals) not in ((2, 1), (1, 3)):
            continue
        lat_p = ps[:, :k]
        lat_r = rs[:, : 4 - 2 * k]
        # longitudinal: the pairs and the real roots not lateral, in unit order
        is_lat = (pf[:, :, None] == lat_p[:, None, :]).any(axis=2)
        lon_p = np.sort(np.where(is_lat, 99, pf), axis=1)[:, :lon_pairs]
        r_lat = (rr[:, :, None] == lat_r[:, None, :]).any(axis=2)
        lon_r = np.sort(np.where(r_lat, 99, rr), axis=1)[:, :lon_reals]
        lab = np.full((m, 9), "", dtype=object)
        _longitudinal_names(lon_p, lon_r, s, a0, lab)
        _lateral_names(k, lat_p, lat_r, s, a0, lab)
        out[sel] = lab[sel]
        done |= sel
    names[rows[done]] = out[done]


def _best(cands, a0, lab) -> None:
    """Label each row with the first best-scoring candidate (strictly greater wins, as
    _assign): cands = [(score (m,), ((index arrays..., name), ...))]."""
    best = np.zeros(a0.size, dtype=int)
    best_total = cands[0][0]
    for c, (total, _) in enumerate(cands[1:], start=1):
        better = total > best_total
        best = np.where(better, c, best)
        best_total = np.where(better, total, best_total)
    for c, (_, parts) in enumerate(cands):
        rows = best == c
        if not rows.any():
            continue
        for part in parts:
            *idx, name = part
            for i in idx:
                lab[a0[rows], i[rows]] = name


def _longitudinal_names(lon_p, lon_r, s, a0, lab) -> None:
    """identify()'s longitudinal candidates (_candidates / _pairings order, the sums in
    _assign's order): two conjugate pairs and the height root, or one pair and three real
    roots (short period or phugoid past its turning point)."""

    def pair(name, i, j):
        return s(name, i) + s(name, j)

    cands = []
    if lon_p.shape[1] == 2:
        a, b = lon_p[:, 0], lon_p[:, 1]
        h = lon_r[:, 0]
        for sp, ph in ((a, b), (b, a)):
            total = _ordered_sum([pair("short_period", sp, sp + 1), pair("phugoid", ph, ph + 1)])
            cands.append((total + s("height", h), ((sp, sp + 1, "short_period"),
                          (ph, ph + 1, "phugoid"), (h, "height"))))  # fmt: skip
    else:
        q = lon_p[:, 0]
        combos = [(i, j, 3 - i - j) for i, j in itertools.combinations(range(3), 2)]
        for i, j, rest in combos:  # the pair is the short period, two reals the phugoid
            ri, rj, h = lon_r[:, i], lon_r[:, j], lon_r[:, rest]
            total = _ordered_sum([pair("short_period", q, q + 1), pair("phugoid", ri, rj)])
            cands.append((total + s("height", h), ((q, q + 1, "short_period"),
                          (ri, rj, "phugoid"), (h, "height"))))  # fmt: skip
        for i, j, rest in combos:  # two reals the short period, the pair the phugoid
            ri, rj, h = lon_r[:, i], lon_r[:, j], lon_r[:, rest]
            total = _ordered_sum([pair("short_period", ri, rj), pair("phugoid", q, q + 1)])
            cands.append((total + s("height", h), ((ri, rj, "short_period"),
                          (q, q + 1, "phugoid"), (h, "height"))))  # fmt: skip
    _best(cands, a0, lab)


def _lateral_names(k: int, lat_p, lat_r, s, a0, lab) -> None:
    """identify()'s lateral candidates (_candidates / _pairings order) for k lateral pairs."""

    def dr_of(i, j):
        return 0.0 + (s("dutch_roll", i) + s("dutch_roll", j))

    def coupled(q):
        return _ordered_sum([s("roll", q), s("roll", q + 1), s("spiral", q), s("spiral", q + 1)])

    cands = []  # (score, {index array: name})
    if k == 1:
        q, r0, r1 = lat_p[:, 0], lat_r[:, 0], lat_r[:, 1]
        d = dr_of(q, q + 1)
        cands.append(((d + s("roll", r0)) + s("spiral", r1), ((q, q + 1, "dutch_roll"),
                     (r0, "roll"), (r1, "spiral"))))  # fmt: skip
        cands.append(((d + s("roll", r1)) + s("spiral", r0), ((q, q + 1, "dutch_roll"),
                     (r1, "roll"), (r0, "spiral"))))  # fmt: skip
        cands.append((dr_of(r0, r1) + coupled(q), ((r0, r1, "dutch_roll"),
                     (q, q + 1, "roll_spiral"))))  # fmt: skip
    elif k == 0:
        for i, j in itertools.combinations(range(4), 2):
            left = [lat_r[:, x] for x in range(4) if x not in (i, j)]
            ri, rj = lat_r[:, i], lat_r[:, j]
            for s0, s1 in (left, left[::-1]):
                total = (dr_of(ri, rj) + s("roll", s0)) + s("spiral", s1)
                cands.append((total, ((ri, rj, "dutch_roll"), (s0, "roll"), (s1, "spiral"))))
    else:
        p0, p1 = lat_p[:, 0], lat_p[:, 1]
        cands.append((dr_of(p0, p0 + 1) + coupled(p1), ((p0, p0 + 1, "dutch_roll"),
                     (p1, p1 + 1, "roll_spiral"))))  # fmt: skip
        cands.append((dr_of(p1, p1 + 1) + coupled(p0), ((p1, p1 + 1, "dutch_roll"),
                     (p0, p0 + 1, "roll_spiral"))))  # fmt: skip
    _best(cands, a0, lab)
