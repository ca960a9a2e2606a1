"""Atmosphere models: US Standard Atmosphere 1976 (pyatmos coesa76, 0..1000 km) and Betts'
exponential model. Vectorised; every model returns an :class:`AtmosphereState`.

USSA76 here is a cubic spline of ln(density) through pyatmos ``coesa76`` nodes (0.25 km spacing
up to 200 km, 2 km above), so that density and its altitude derivative d(rho)/dh are smooth and
exact derivatives exist for the optimiser (the same nodes feed a CasADi B-spline, see
:meth:`USSA76.casadi_density`). The spline interpolates coesa76 at the nodes; between them it
agrees with coesa76 to better than 1e-3 relative (tests/core/test_atmosphere.py measures it).
Temperature and pressure are pyatmos' own values. Above 86 km USSA76 defines no speed of sound;
we use sqrt(gamma R T) with the kinetic temperature and sea-level molecular weight (a nominal Mach
number for the thin upper atmosphere, stated, not hidden).

The stability model needs d(rho)/dh for delta' of thesis Eq. 4.10: use ``density_gradient``.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import importlib.util
import os
import sys
import types
import warnings
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from reentry_gms.units import FT, G0, SLUG_PER_FT3

GAMMA_AIR = 1.4  # [-] ratio of specific heats
R_AIR = 287.05287  # [J/(kg K)] specific gas constant of air (USSA76 sea-level M0)

# Betts (2010) Sec. 6.1 exponential atmosphere
BETTS_RHO0 = 0.002378 * SLUG_PER_FT3  # [kg/m^3]
BETTS_SCALE_HEIGHT = 23_800.0 * FT  # [m]
# Isothermal temperature implied by Betts' scale height, H = R T / g0 (Betts gives no T; used
# only for Mach/pressure when the exponential model is selected).
BETTS_TEMPERATURE = G0 * BETTS_SCALE_HEIGHT / R_AIR  # [K]

USSA76_MAX_ALTITUDE = 1_000_000.0  # [m]


@dataclass(frozen=True)
class AtmosphereState:
    """Atmospheric properties at an array of geometric altitudes.

    altitude [m], density [kg/m^3], temperature [K], pressure [Pa], speed_of_sound [m/s],
    density_gradient = d(density)/d(altitude) [kg/m^4]."""

    altitude: np.ndarray
    density: np.ndarray
    temperature: np.ndarray
    pressure: np.ndarray
    speed_of_sound: np.ndarray
    density_gradient: np.ndarray


class Atmosphere(Protocol):
    name: str

    def __call__(self, altitude: np.ndarray | float) -> AtmosphereState: ...

    def density(self, altitude: np.ndarray | float) -> np.ndarray: ...

    def casadi_density(self, altitude):  # CasADi SX/MX expression -> expression [kg/m^3]
        ...


@contextlib.contextmanager
def _coesa76_module():
    """pyatmos' ``standardatmos.coesa76`` module, without running ``pyatmos/__init__.py``.

    That file imports astropy, pandas and numba for pyatmos' NRLMSISE-00/JB2008 models and asks
    for an IERS download (measured 7-16 s on the loaded 2-core machine, paid by every node that
    builds a StabilityModel); coesa76 needs only numpy and pkg_resources (1.1 s). The package is
    registered unexecuted while the submodule is imported and called (coesa76 finds its data
    through ``resource_filename('pyatmos', ...)``, which imports the package), and removed after
    with its submodules, so a later ``import pyatmos`` elsewhere runs in full as usual.

    ``pkg_resources`` (setuptools' deprecated resource API) is the other 0.3-0.5 s: importing it
    scans every installed distribution, for one call, ``resource_filename('pyatmos', 'data/')``.
    Unless it is imported already, that call is answered from the package's directory
    (:func:`_package_file`, what pkg_resources returns for a package on the file system) by a
    module registered for the import and removed with pyatmos'."""
    # If pyatmos' __init__ does run: no IERS download (needed only by its NRLMSISE/JB2008
    # models, never by coesa76); this machine and CI run offline.
    os.environ.setdefault("ENABLE_IERS_LOAD", "false")
    name = "pyatmos.standardatmos.coesa76"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pkg_resources deprecation inside pyatmos
        if "pyatmos" in sys.modules:  # imported in full already
            yield importlib.import_module(name)
            return
        spec = importlib.util.find_spec("pyatmos")
        if spec is None:
            raise ModuleNotFoundError("pyatmos is not installed (requirements/lock.txt)")
        sys.modules["pyatmos"] = importlib.util.module_from_spec(spec)
        shim = "pkg_resources" not in sys.modules
        if shim:
            resources = types.ModuleType("pkg_resources")
            resources.resource_filename = _package_file
            sys.modules["pkg_resources"] = resources
        try:
            yield importlib.import_module(name)
        finally:
            for key in [k for k in sys.modules if k == "pyatmos" or k.startswith("pyatmos.")]:
                del sys.modules[key]
            if shim:
                del sys.modules["pkg_resources"]


def _package_file(package: str, resource: str) -> str:
    """The file-system path of ``resource`` ('/'-separated) inside installed ``package``, as
    ``pkg_resources.resource_filename`` gives it for a package unpacked on disk."""
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(f"{package} is not an installed package")
    return os.path.join(list(spec.submodule_search_locations)[0], *resource.split("/"))


def coesa76_raw(altitude_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """pyatmos coesa76 at geometric altitudes [m]: (density [kg/m^3], T [K], P [Pa])."""
    h = np.atleast_1d(np.asarray(altitude_m, dtype=float))
    with _coesa76_module() as module, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = module.coesa76(h / 1000.0)
    return np.asarray(a.rho, float), np.asarray(a.T, float), np.asarray(a.P, float)


@functools.lru_cache(maxsize=1)
def _ussa76_nodes() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    h = np.concatenate(
        [np.arange(0.0, 200_000.0, 250.0), np.arange(200_000.0, 1_000_001.0, 2000.0)]
    )
    rho, temp, p = coesa76_raw(h)
    return h, np.log(rho), temp, np.log(p)


@functools.lru_cache(maxsize=1)
def _ussa76_splines():
    from scipy.interpolate import CubicSpline

    h, lnrho, temp, lnp = _ussa76_nodes()
    return CubicSpline(h, lnrho, bc_type="natural"), CubicSpline(h, lnp, bc_type="natural")


@functools.lru_cache(maxsize=1)
def _ussa76_casadi():
    import casadi as ca

    h, lnrho, _, _ = _ussa76_nodes()
    return ca.interpolant("ussa76_lnrho", "bspline", [h.tolist()], lnrho.tolist())


class USSA76:
    """US Standard Atmosphere 1976 (COESA 1976 extension to 1000 km) via pyatmos coesa76."""

    name = "ussa76"

    def density(self, altitude: np.ndarray | float) -> np.ndarray:
        """[kg/m^3] at geometric altitude [m] (spline of ln rho through coesa76 nodes)."""
        lnrho, _ = _ussa76_splines()
        return np.exp(lnrho(np.asarray(altitude, dtype=float)))

    def density_gradient(self, altitude: np.ndarray | float) -> np.ndarray:
        """d(rho)/dh [kg/m^4] = rho * d(ln rho)/dh, analytic derivative of the spline."""
        lnrho, _ = _ussa76_splines()
        h = np.asarray(altitude, dtype=float)
        return np.exp(lnrho(h)) * lnrho(h, 1)

    def __call__(self, altitude: np.ndarray | float) -> AtmosphereState:
        h = np.atleast_1d(np.asarray(altitude, dtype=float))
        lnrho, lnp = _ussa76_splines()
        nodes_h, _, nodes_t, _ = _ussa76_nodes()
        rho = np.exp(lnrho(h))
        # T is piecewise linear in geopotential height below 86 km; linear interpolation on
        # the nodes reproduces coesa76 to < 0.1 K over 0..200 km (test_atmosphere.py).
        temp = np.interp(h, nodes_h, nodes_t)
        return AtmosphereState(
            altitude=h,
            density=rho,
            temperature=temp,
            pressure=np.exp(lnp(h)),
            speed_of_sound=np.sqrt(GAMMA_AIR * R_AIR * temp),
            density_gradient=rho * lnrho(h, 1),
        )

    def casadi_density(self, altitude):
        """CasADi expression of density [kg/m^3] (B-spline of ln rho on the same nodes)."""
        import casadi as ca

        return ca.exp(_ussa76_casadi()(altitude))


class BettsExponential:
    """Betts (2010) Sec. 6.1: rho = rho0 exp(-h / hr), rho0 = 0.002378 slug/ft^3, hr = 23,800 ft.

    Temperature is the isothermal value implied by hr (Betts states none)."""

    name = "betts_exponential"

    def density(self, altitude: np.ndarray | float) -> np.ndarray:
        return BETTS_RHO0 * np.exp(-np.asarray(altitude, dtype=float) / BETTS_SCALE_HEIGHT)

    def density_gradient(self, altitude: np.ndarray | float) -> np.ndarray:
        return -self.density(altitude) / BETTS_SCALE_HEIGHT

    def __call__(self, altitude: np.ndarray | float) -> AtmosphereState:
        h = np.atleast_1d(np.asarray(altitude, dtype=float))
        rho = self.density(h)
        temp = np.full_like(h, BETTS_TEMPERATURE)
        return AtmosphereState(
            altitude=h,
            density=rho,
            temperature=temp,
            pressure=rho * R_AIR * temp,
            speed_of_sound=np.sqrt(GAMMA_AIR * R_AIR * temp),
            density_gradient=-rho / BETTS_SCALE_HEIGHT,
        )

    def casadi_density(self, altitude):
        import casadi as ca

        return BETTS_RHO0 * ca.exp(-altitude / BETTS_SCALE_HEIGHT)


MODELS: dict[str, type] = {"ussa76": USSA76, "betts_exponential": BettsExponential}


def get_atmosphere(name: str) -> Atmosphere:
    """The atmosphere model called ``name`` (one of MODELS)."""
    try:
        return MODELS[name]()
    except KeyError:
        raise ValueError(f"unknown atmosphere {name!r}; known: {', '.join(MODELS)}") from None


def ussa76(altitude: np.ndarray | float) -> AtmosphereState:
    """US Standard Atmosphere 1976 at geometric altitude(s) [m]."""
    return USSA76()(altitude)
