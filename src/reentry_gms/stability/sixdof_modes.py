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
TURNING_POINT_TOLERANCE = 0.01


def _units(idx: list[int], lam: np.ndarray) -> list[tuple[int, ...]]:
    """Group eigenvalue indices into conjugate pairs (i, j) and single real roots (i,)."""
    out, used = [], set()
    for i in idx:
        if i in used:
            continue
        if lam[i].imag != 0.0:
            cands = [j for j in idx if j not in used and j != i and lam[j].imag != 0.0]
            j = min(cands, key=lambda j: abs(lam[j] - lam[i].conjugate()))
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


def _assign(idx, lam, part, pair_names, single_names):
    units = _units(idx, lam)
    best, best_score = None, -np.inf
    for pair_slots, single_slots in _pairings(units, len(pair_names), len(single_names)):
        score = 0.0
        for name, u in zip(pair_names, pair_slots, strict=True):
            score += sum(part[list(SIGNATURE[name]), i].sum() for i in u)
        if len(single_slots) == 1 and len(single_names) == 2:  # coupled pair for both
            u = single_slots[0]
            rows = [k for n in single_names for k in SIGNATURE[n]]
            score += sum(part[rows, i].sum() for i in u)
        else:
            for name, u in zip(single_names, single_slots, strict=True):
                score += part[list(SIGNATURE[name]), u[0]].sum()
        if score > best_score:
            best, best_score = (pair_slots, single_slots), score
    return best


def _split(lam: np.ndarray, part: np.ndarray) -> tuple[list[int], list[int]]:
    """Five longitudinal and four lateral eigenvalue indices, conjugate pairs kept together:
    of the ways to make four roots from k conjugate pairs and 4 - 2k real roots, the one with
    the largest lateral participation (the most lateral pairs and real roots of each kind)."""
    lat_share = part[list(LATERAL_STATES), :].sum(axis=0)
    units = _units(list(range(lam.size)), lam)
    pairs = sorted((u for u in units if len(u) == 2), key=lambda u: -lat_share[list(u)].sum())
    reals = sorted((u for u in units if len(u) == 1), key=lambda u: -lat_share[u[0]])
    best, best_share = None, -1.0
    for k in range(3):
        if k > len(pairs) or 4 - 2 * k > len(reals):
            continue
        pick = [i for u in pairs[:k] + reals[: 4 - 2 * k] for i in u]
        share = float(lat_share[pick].sum())
        if share > best_share:
            best, best_share = pick, share
    lat = best
    lon = [i for i in range(lam.size) if i not in lat]
    return lon, lat


def identify(
    eigenvalues: np.ndarray, participation: np.ndarray, tol: float = TURNING_POINT_TOLERANCE
) -> tuple[dict[str, ModeResult], tuple[str, ...]]:
    """Modes of one linear model (module docstring): name -> ModeResult, and the mode name of
    each eigenvalue (in the order given)."""
    lam = np.asarray(eigenvalues, dtype=complex)
    part = np.asarray(participation, dtype=float)
    lon, lat = _split(lam, part)
    names = [""] * lam.size
    modes: dict[str, ModeResult] = {}
    lon_pairs, lon_single = _assign(lon, lam, part, ("short_period", "phugoid"), ("height",))
    lat_pairs, lat_single = _assign(lat, lam, part, ("dutch_roll",), ("roll", "spiral"))
    for name, u in zip(("short_period", "phugoid"), lon_pairs, strict=True):
        modes[name] = pair_figures(name, complex(lam[u[0]]), complex(lam[u[1]]), tol)
        for i in u:
            names[i] = name
    (dr,) = lat_pairs
    modes["dutch_roll"] = pair_figures("dutch_roll", complex(lam[dr[0]]), complex(lam[dr[1]]), tol)
    for i in dr:
        names[i] = "dutch_roll"
    h = lon_single[0][0]
    modes["height"] = single_figures("height", complex(lam[h].real), False, np.nan)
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
