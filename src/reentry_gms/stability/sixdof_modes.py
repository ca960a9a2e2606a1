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
            cands = [j for j in idx if j not in used and j != i and lam[j].imag != 0.0]
            ci = lam[i].conjugate()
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
    lam = [complex(x) for x in np.asarray(eigenvalues).tolist()]
    rows = (_WEIGHTS @ np.asarray(participation, dtype=float)).tolist()
    score = dict(zip(_SCORED, rows, strict=True))
    lon, lat = _split(_units(list(range(len(lam))), lam), score["lateral"])
    names = [""] * len(lam)
    modes: dict[str, ModeResult] = {}
    lon_pairs, lon_single = _assign(lon, score, ("short_period", "phugoid"), ("height",))
    lat_pairs, lat_single = _assign(lat, score, ("dutch_roll",), ("roll", "spiral"))
    for name, u in zip(("short_period", "phugoid"), lon_pairs, strict=True):
        modes[name] = pair_figures(name, lam[u[0]], lam[u[1]], tol)
        for i in u:
            names[i] = name
    (dr,) = lat_pairs
    modes["dutch_roll"] = pair_figures("dutch_roll", complex(lam[dr[0]]), complex(lam[dr[1]]), tol)
    for i in dr:
        names[i] = "dutch_roll"
    h = lon_single[0][0]
    modes["height"] = single_figures("height", complex(lam[h].real), False, math.nan)
    names[h] = "height"
    if len(lat_single) == 1:  # a coupled roll-spiral oscillation
        u = lat_single[0]
        rs = pair_figures("roll", complex(lam[u[0]]), complex(lam[u[1]]), tol)
        coupled = dict(rs.__dict__)
        coupled.update(name="spiral", criteria={})
        modes["roll"], modes["spiral"] = rs, ModeResult(**coupled)
        for i in u:
            names[i] = "roll_spiral"
    else:
        k_roll, k_spiral = lam[lat_single[0][0]].real, lam[lat_single[1][0]].real
        sep = separation(complex(k_roll), complex(k_spiral))
        near = abs(sep) < tol
        modes["roll"] = single_figures("roll", complex(k_roll), near, sep)
        modes["spiral"] = single_figures("spiral", complex(k_spiral), near, sep)
        names[lat_single[0][0]], names[lat_single[1][0]] = "roll", "spiral"
    return {k: modes[k] for k in SIXDOF_MODE_NAMES}, tuple(names)


def identify_names(eigenvalues: np.ndarray, participation: np.ndarray) -> np.ndarray:
    """The mode name of every eigenvalue of N states (eigenvalues (N, 9), participation
    (N, 9, 9)): identify()'s names, array-at-a-time for the common structure (three conjugate
    pairs, LAPACK-adjacent, and three real roots, split into two pairs and the height root
    longitudinal, one pair and two real roots lateral; the same decisions, sums in the same
    order), identify() per state for every other structure. Non-finite states: "" names."""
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
    covered = real | pair_start | np.concatenate([np.zeros((n, 1), bool), pair_start[:, :-1]], 1)
    fast = (
        finite
        & covered.all(axis=1)
        & (pair_start.sum(axis=1) == 3)
        & (real.sum(axis=1) == 3)
        & ~(im < 0)[:, 0]
    )
    rows = np.flatnonzero(fast)
    if rows.size:
        _fast_names(rows, lam, score, pair_start, real, names)
    for i in np.flatnonzero(finite & ~_assigned(names)):
        names[i] = identify(lam[i], part[i])[1]
    return names


def _assigned(names: np.ndarray) -> np.ndarray:
    return (names != "").all(axis=1)


def _fast_names(rows, lam, score, pair_start, real, names) -> None:
    sc = {name: score[rows, k] for k, name in enumerate(_SCORED)}  # (m, 9) each
    m = rows.size
    ar = np.arange(m)
    # units in order: the three pairs (first index) and the three real roots, as positions
    p_first = np.argsort(~pair_start[rows], axis=1, kind="stable")[:, :3]  # (m, 3)
    r_idx = np.argsort(~real[rows], axis=1, kind="stable")[:, :3]
    lat = sc["lateral"]
    p_share = lat[ar[:, None], p_first] + lat[ar[:, None], p_first + 1]
    r_share = lat[ar[:, None], r_idx]
    p_order = np.argsort(-p_share, axis=1, kind="stable")
    r_order = np.argsort(-r_share, axis=1, kind="stable")
    lat_pair = p_first[ar, p_order[:, 0]]
    lat_r = np.take_along_axis(r_idx, r_order[:, :2], axis=1)  # sorted by lateral share
    # _split: k = 1 (one pair, two reals) unless k = 2 (two pairs) has a strictly larger share
    share1 = ((0.0 + lat[ar, lat_pair]) + lat[ar, lat_pair + 1]) + lat[ar, lat_r[:, 0]]
    share1 = share1 + lat[ar, lat_r[:, 1]]
    p2 = p_first[ar, p_order[:, 1]]
    share2 = (((0.0 + lat[ar, lat_pair]) + lat[ar, lat_pair + 1]) + lat[ar, p2]) + lat[ar, p2 + 1]
    ok = ~(share2 > share1)
    # longitudinal: the other two pairs in unit order, the remaining real root
    is_lat_pair = p_first == lat_pair[:, None]
    lon_p = np.where(is_lat_pair, 99, p_first)
    lon_p = np.sort(lon_p, axis=1)[:, :2]
    lon_r = np.where((r_idx == lat_r[:, :1]) | (r_idx == lat_r[:, 1:]), 99, r_idx).min(axis=1)
    a, b = lon_p[:, 0], lon_p[:, 1]

    def s(name, i):
        return sc[name][ar, i]

    t1 = (0.0 + (s("short_period", a) + s("short_period", a + 1))) + (
        s("phugoid", b) + s("phugoid", b + 1)
    )
    t1 = t1 + s("height", lon_r)
    t2 = (0.0 + (s("short_period", b) + s("short_period", b + 1))) + (
        s("phugoid", a) + s("phugoid", a + 1)
    )
    t2 = t2 + s("height", lon_r)
    swap = t2 > t1
    sp, ph = np.where(swap, b, a), np.where(swap, a, b)
    # lateral: pair = dutch roll with the reals as (roll, spiral) or (spiral, roll), or the
    # reals = dutch roll and the pair the coupled roll-spiral oscillation
    q, r0, r1 = lat_pair, lat_r[:, 0], lat_r[:, 1]
    dr_pair = 0.0 + (s("dutch_roll", q) + s("dutch_roll", q + 1))
    c1 = (dr_pair + s("roll", r0)) + s("spiral", r1)
    c2 = (dr_pair + s("roll", r1)) + s("spiral", r0)
    coupled = (((0.0 + s("roll", q)) + s("roll", q + 1)) + s("spiral", q)) + s("spiral", q + 1)
    c3 = (0.0 + (s("dutch_roll", r0) + s("dutch_roll", r1))) + coupled
    best = np.where(c2 > c1, 1, 0)
    best = np.where(c3 > np.maximum(c1, c2), 2, best)
    out = np.full((m, 9), "", dtype=object)
    for idx, name in ((sp, "short_period"), (ph, "phugoid")):
        out[ar, idx] = name
        out[ar, idx + 1] = name
    out[ar, lon_r] = "height"
    pair_dr = best < 2
    out[ar, q] = np.where(pair_dr, "dutch_roll", "roll_spiral")
    out[ar, q + 1] = np.where(pair_dr, "dutch_roll", "roll_spiral")
    out[ar, r0] = np.where(best == 0, "roll", np.where(best == 1, "spiral", "dutch_roll"))
    out[ar, r1] = np.where(best == 0, "spiral", np.where(best == 1, "roll", "dutch_roll"))
    names[rows[ok]] = out[ok]
