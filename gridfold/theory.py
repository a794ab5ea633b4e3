"""Closed-form predictions of the linear stability analysis (paper appendix, eqs 11-12, A.7-A.17).

The cortex is a thin incompressible elastic plate (shear modulus ``mu``, thickness ``h``) on an
incompressible foundation (shear modulus ``mu_f``) that grows in response to stress with rate
constant ``R_f = 4 a mu_f`` (eq 8). The cortex grows tangentially at the rate ``G0``. Two
dimensionless groups control the prediction:

* ``gamma_g`` = Γ_G = G0 / R_f, the cortical growth rate relative to the foundation's
  stress-growth rate constant;
* ``beta`` = β = μ / μ_f, the ratio of the short-term elastic moduli of cortex and core.

The scaled operator Γ = R / R_f solves the quintic (eq 12 = eq A.15)::

    Γ^5 - (64/9) β² Γ_G³ (Γ² + 2Γ + 1) = 0,

and the wavelength and critical stress follow from eqs 11 / A.17 and A.16.

Checks of the printed equations (all re-derived in this module)
---------------------------------------------------------------
* **A.8 is misprinted.** Minimising A.7, σ_P(x) = (μ/3) x² + 2μ_f / x with x = hγ, gives
  x³ = 3μ_f/μ and σ_cr = μ x² = 3 μ_f (μ / (3 μ_f))^{1/3}. The printed A.8,
  3 μ (μ / (3 μ_f))^{1/3}, has μ instead of μ_f in the prefactor and is too large by the
  factor β = μ/μ_f. :func:`elastic_critical_stress` implements the true minimum.
* A.9 (λ/h = 2π (β/3)^{1/3}) is correct.
* A.12 is correct: it is the minimum of A.7 with μ_f replaced by μ_f R/(R + R_f) (eq A.11),
  and it reduces to the *corrected* A.8 (not the printed one) as R/R_f → ∞. A.13 likewise
  reduces to A.9.
* A.14 / A.15 / eq 12 follow exactly from A.12 with σ_P = 4 μ G0 / R, and A.16 / A.17 / eq 11
  are A.12 / A.13 written with Γ = R/R_f. So everything downstream of A.8 is consistent.
* For every Γ_G > 0 and β > 0 the quintic has **exactly one** positive real root (proof in
  :func:`quintic_positive_root`). The paper's folding criterion "at least one positive real
  root exists" is therefore always met for physical parameters; "largest" in eq 12 is moot.
  :func:`folding_predicted` still reports it explicitly, and no root gives NaN, never a
  made-up number.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "QUINTIC_PREFACTOR",
    "TheoryPrediction",
    "critical_stress_over_mu",
    "elastic_critical_stress",
    "elastic_critical_wavenumber",
    "elastic_wavelength_over_thickness",
    "folding_predicted",
    "growth_operator_ratio",
    "maxwell_critical_stress",
    "maxwell_wavelength_over_thickness",
    "plate_critical_stress",
    "predict",
    "quintic_coefficient",
    "quintic_positive_root",
    "wavelength_over_thickness",
]

#: The constant 64/9 of eq 12 / A.15 (from (4 G0 / R)³ = (3 μ_f R / (μ (R + R_f)))²).
QUINTIC_PREFACTOR = 64.0 / 9.0

_LOG_PREFACTOR = math.log(QUINTIC_PREFACTOR)
_LOG3 = math.log(3.0)
_TWO_PI = 2.0 * math.pi
_MAX_NEWTON = 60


# --------------------------------------------------------------------------------------
# input handling
# --------------------------------------------------------------------------------------
def _as_float_array(value, name: str) -> np.ndarray:
    """Convert ``value`` to a float64 array, raising ValueError (naming ``name``) if impossible."""
    raw = np.asarray(value)
    if np.iscomplexobj(raw):
        raise ValueError(f"{name} must be real; got a complex value")
    if raw.dtype.kind not in "biuf":
        try:
            raw = raw.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be a real number or array of real numbers") from exc
    return raw.astype(np.float64, copy=False)


def _positive(value, name: str, *, allow_inf: bool = False) -> np.ndarray:
    """Validate that every element of ``value`` lies in (0, inf) (or (0, inf] if allowed)."""
    arr = _as_float_array(value, name)
    bad = np.isnan(arr) | (arr <= 0.0)
    if not allow_inf:
        bad |= np.isinf(arr)
    if np.any(bad):
        first = arr[bad].flat[0]
        allowed = "0 < {0} <= inf" if allow_inf else "0 < {0} < inf (finite)"
        raise ValueError(
            f"{name} must satisfy {allowed.format(name)}; got {first!r}"
            + (f" ({int(np.count_nonzero(bad))} invalid element(s))" if arr.ndim else "")
        )
    return arr


def _out(arr: np.ndarray):
    """Return a NumPy scalar for 0-d results and the array otherwise (NumPy ufunc convention)."""
    return arr[()]


# --------------------------------------------------------------------------------------
# the quintic (eq 12 / A.15)
# --------------------------------------------------------------------------------------
def _log_quintic_root(log_c: np.ndarray) -> np.ndarray:
    """Solve h(u) = 5u - 2 log(1 + e^u) - log c = 0 for u = log Γ (vectorised Newton).

    h is strictly increasing (3 < h' < 5) and concave (h'' = -2 s(1 - s) <= 0 with s the
    logistic function). Since max(0, u) <= log(1 + e^u) <= max(0, u) + log 2, the root lies in
    [u_lo, u_lo + 2 log(2)/3] where 5 u_lo - 2 max(0, u_lo) = log c, and h(u_lo) <= 0. Newton
    started left of the root of an increasing concave function never overshoots and increases
    monotonically; with |h''| <= 1/2 and h' >= 3 the error obeys e_{n+1} <= e_n² / 12, so five
    steps reach machine precision from e_0 <= 0.47. Working in log space avoids overflow and
    underflow of c = (64/9) β² Γ_G³ for extreme parameters.
    """
    u = np.where(log_c < 0.0, log_c / 5.0, log_c / 3.0)
    for _ in range(_MAX_NEWTON):
        softplus = np.logaddexp(0.0, u)
        h = 5.0 * u - 2.0 * softplus - log_c
        dh = 5.0 - 2.0 * np.exp(u - softplus)  # 5 - 2 * logistic(u), in (3, 5)
        step = h / dh
        u = u - step
        if np.all(np.abs(step) <= 4.0 * np.finfo(np.float64).eps * np.maximum(1.0, np.abs(u))):
            break
    return u


def quintic_coefficient(gamma_g, beta):
    """Coefficient c = (64/9) β² Γ_G³ of the quintic Γ^5 - c (Γ + 1)² = 0 (eq 12 / A.15).

    Parameters
    ----------
    gamma_g : array_like
        Γ_G = G0 / R_f, finite and > 0.
    beta : array_like
        β = μ / μ_f, finite and > 0.

    Returns
    -------
    numpy.ndarray or numpy.float64
        c, broadcast over ``gamma_g`` and ``beta``. May overflow to inf for absurd inputs;
        the solvers in this module work with log c instead.
    """
    g = _positive(gamma_g, "gamma_g")
    b = _positive(beta, "beta")
    return _out(np.asarray(QUINTIC_PREFACTOR * b**2 * g**3))


def quintic_positive_root(c):
    """Positive real root of f(Γ) = Γ^5 - c (Γ² + 2Γ + 1), the form of eq 12 / A.15.

    Uniqueness. For Γ > 0, f(Γ) = 0 is equivalent to g(Γ) = Γ^5 / (Γ + 1)² = c. The function
    g is strictly increasing on (0, inf), because g'/g = 5/Γ - 2/(Γ + 1) = (3Γ + 5)/(Γ(Γ + 1))
    > 0, with g(0+) = 0 and g(Γ) -> inf. Hence for c > 0 there is exactly one positive real
    root (Descartes' rule agrees: the coefficients 1, 0, 0, -c, -2c, -c change sign once),
    and it is in particular the largest positive real root asked for by eq 12. For c = 0 the
    only root is Γ = 0 (five-fold), and for c < 0, f(Γ) > 0 for all Γ > 0: no positive root.

    Parameters
    ----------
    c : array_like
        Real coefficient (not NaN). +inf is rejected.

    Returns
    -------
    numpy.ndarray or numpy.float64
        The root Γ where c > 0 and NaN where c <= 0 (no positive real root exists).

    Raises
    ------
    ValueError
        If ``c`` is NaN, infinite, complex or not numeric.
    """
    arr = _as_float_array(c, "c")
    if np.any(~np.isfinite(arr)):
        raise ValueError("c must be a finite real number (-inf < c < inf); got NaN or inf")
    out = np.full(arr.shape, np.nan)
    pos = arr > 0.0
    if np.any(pos):
        out[pos] = np.exp(_log_quintic_root(np.log(arr[pos])))
    return _out(out)


def _log_gamma(gamma_g, beta) -> tuple[np.ndarray, np.ndarray]:
    """(log Γ, β array) for validated inputs (log c computed without forming c)."""
    g = _positive(gamma_g, "gamma_g")
    b = _positive(beta, "beta")
    log_c = _LOG_PREFACTOR + 2.0 * np.log(b) + 3.0 * np.log(g)
    return _log_quintic_root(np.asarray(log_c, dtype=np.float64)), b


def growth_operator_ratio(gamma_g, beta):
    """Scaled growth operator Γ = R / R_f: the largest positive real root of eq 12 / A.15.

    Solves Γ^5 - (64/9) β² Γ_G³ (Γ² + 2Γ + 1) = 0. That equation is A.12 with the ad hoc
    closure σ_P = 4 μ G0 / R (appendix A.1, leading to A.14). The positive root is unique for
    every Γ_G > 0, β > 0 (see :func:`quintic_positive_root`), so the result is always finite
    for valid input; NaN is reserved for "no positive root" and cannot occur here.

    Asymptotics: Γ ≈ c^{1/5} for c -> 0 and Γ ≈ c^{1/3} + 2/3 for c -> inf, with
    c = (64/9) β² Γ_G³.

    Parameters
    ----------
    gamma_g : array_like
        Γ_G = G0 / R_f, finite and > 0.
    beta : array_like
        β = μ / μ_f, finite and > 0. Broadcast against ``gamma_g``.

    Returns
    -------
    numpy.ndarray or numpy.float64
        Γ with the broadcast shape of the inputs (a NumPy scalar for scalar inputs).

    Raises
    ------
    ValueError
        If any element of ``gamma_g`` or ``beta`` is <= 0, NaN, infinite or non-numeric; the
        message names the argument and the allowed range.
    """
    log_gamma, _ = _log_gamma(gamma_g, beta)
    return _out(np.exp(log_gamma))


def folding_predicted(gamma_g, beta):
    """Whether eq 12 / A.15 has a positive real root, i.e. whether folding is predicted.

    The appendix (after A.15) states that folding occurs when at least one positive real root
    exists. As proved in :func:`quintic_positive_root`, this is true for all Γ_G > 0, β > 0,
    so for valid input the result is always True; it is computed from the root rather than
    assumed.

    Parameters
    ----------
    gamma_g, beta : array_like
        As in :func:`growth_operator_ratio`.

    Returns
    -------
    numpy.ndarray of bool or numpy.bool_
        True where a finite positive root was found.
    """
    gamma = np.asarray(growth_operator_ratio(gamma_g, beta))
    return _out(np.isfinite(gamma) & (gamma > 0.0))


def wavelength_over_thickness(gamma_g, beta):
    """Fold wavelength over cortical thickness, λ/h = 2π (β (Γ + 1) / (3Γ))^{1/3} (eq 11, A.17).

    Γ is :func:`growth_operator_ratio`. λ/h decreases strictly with Γ_G, with
    d log(λ/h) / d log Γ_G = -1/(3Γ + 5) in (-1/5, 0) (figure 4a trend), and tends to the
    elastic value 2π (β/3)^{1/3} (A.9) as Γ_G -> inf, with relative excess
    (1 + 1/Γ)^{1/3} - 1 <= 1/(3Γ).

    Parameters
    ----------
    gamma_g : array_like
        Γ_G = G0 / R_f, finite and > 0.
    beta : array_like
        β = μ / μ_f, finite and > 0. Broadcast against ``gamma_g``.

    Returns
    -------
    numpy.ndarray or numpy.float64
        λ/h with the broadcast shape of the inputs.

    Raises
    ------
    ValueError
        For invalid ``gamma_g`` or ``beta`` (see :func:`growth_operator_ratio`).
    """
    log_gamma, b = _log_gamma(gamma_g, beta)
    # log((Γ + 1)/Γ) = log(1 + e^{-u}) evaluated stably for any u = log Γ.
    log_s = np.log(b) + np.logaddexp(0.0, -log_gamma) - _LOG3
    return _out(np.asarray(_TWO_PI * np.exp(log_s / 3.0)))


def critical_stress_over_mu(gamma_g, beta):
    """Critical cortical stress over cortical modulus (eq A.16).

    σ_cr/μ = (3Γ / (β (Γ + 1))) (β (Γ + 1) / (3Γ))^{1/3} = (β (Γ + 1) / (3Γ))^{-2/3}.

    Because Γ solves eq 12, which encodes the closure σ_P = 4 μ G0 / R, this also equals
    4 Γ_G / Γ. As Γ_G -> inf it tends to (β/3)^{-2/3} = σ_cr/μ of the corrected A.8 (the
    printed A.8 would give 3 (β/3)^{1/3} instead; see :func:`elastic_critical_stress`).

    Parameters
    ----------
    gamma_g : array_like
        Γ_G = G0 / R_f, finite and > 0.
    beta : array_like
        β = μ / μ_f, finite and > 0. Broadcast against ``gamma_g``.

    Returns
    -------
    numpy.ndarray or numpy.float64
        σ_cr / μ (dimensionless, compressive stress taken positive).

    Raises
    ------
    ValueError
        For invalid ``gamma_g`` or ``beta`` (see :func:`growth_operator_ratio`).
    """
    log_gamma, b = _log_gamma(gamma_g, beta)
    log_s = np.log(b) + np.logaddexp(0.0, -log_gamma) - _LOG3
    return _out(np.asarray(np.exp(-2.0 * log_s / 3.0)))


# --------------------------------------------------------------------------------------
# elastic plate on an elastic foundation (A.7 - A.9)
# --------------------------------------------------------------------------------------
def plate_critical_stress(h_gamma, mu, mu_f):
    """Compressive stress at which the mode of scaled wavenumber hγ is neutrally stable (A.7).

    σ_P(hγ) = (μ/3) (hγ)² + 2 μ_f / (hγ), from A.6 for an incompressible plate
    (E/(1 - ν²) = 4μ) on an incompressible half-space (E_f/(1 - ν_f²) = 4μ_f), without
    tangential traction.

    Parameters
    ----------
    h_gamma : array_like
        hγ = 2π h / λ, finite and > 0.
    mu, mu_f : array_like
        Shear moduli of plate and foundation, finite and > 0 (same units as the result).

    Returns
    -------
    numpy.ndarray or numpy.float64
        σ_P, broadcast over the inputs.
    """
    x = _positive(h_gamma, "h_gamma")
    m = _positive(mu, "mu")
    mf = _positive(mu_f, "mu_f")
    return _out(np.asarray(m * x**2 / 3.0 + 2.0 * mf / x))


def elastic_critical_wavenumber(beta):
    """Scaled wavenumber minimising A.7: (hγ)³ = 3 μ_f / μ = 3/β.

    Parameters
    ----------
    beta : array_like
        β = μ / μ_f, finite and > 0.

    Returns
    -------
    numpy.ndarray or numpy.float64
        hγ_cr = (3/β)^{1/3}.
    """
    b = _positive(beta, "beta")
    return _out(np.asarray(np.cbrt(3.0 / b)))


def elastic_critical_stress(mu, mu_f):
    """Minimum over hγ of A.7: the elastic critical stress (corrected A.8).

    Derivation: dσ_P/dx = (2μ/3) x - 2μ_f/x² = 0 gives x³ = 3μ_f/μ (x = hγ). There
    2μ_f/x = 2μ_f x²/x³ = (2μ/3) x², so σ_min = (μ/3) x² + (2μ/3) x² = μ x²
    = μ (3μ_f/μ)^{2/3}, i.e.

        σ_cr = 3 μ_f (μ / (3 μ_f))^{1/3} = 3^{2/3} μ^{1/3} μ_f^{2/3}.

    Discrepancy: the paper prints A.8 as σ_cr = 3 μ (μ / (3 μ_f))^{1/3}, which is larger than
    the minimum of A.7 by the factor μ/μ_f = β (they agree only for β = 1). The printed form is
    a typo: A.12 of the paper, whose limit R/R_f -> inf must be the elastic case, has the
    prefactor 3 μ_f and agrees with the corrected expression implemented here.

    Parameters
    ----------
    mu, mu_f : array_like
        Shear moduli of cortex and foundation, finite and > 0.

    Returns
    -------
    numpy.ndarray or numpy.float64
        σ_cr in the units of the moduli.
    """
    m = _positive(mu, "mu")
    mf = _positive(mu_f, "mu_f")
    return _out(np.asarray(3.0 * mf * np.cbrt(m / (3.0 * mf))))


def elastic_wavelength_over_thickness(beta):
    """Elastic-foundation wavelength λ/h = 2π (β/3)^{1/3} (A.9), β = μ/μ_f.

    λ = 2π/γ with the minimiser (hγ)³ = 3/β of A.7; the printed A.9 is correct. It is the
    Γ_G -> inf limit of eq 11 / A.17.

    Parameters
    ----------
    beta : array_like
        β = μ / μ_f, finite and > 0.

    Returns
    -------
    numpy.ndarray or numpy.float64
        λ/h.
    """
    b = _positive(beta, "beta")
    return _out(np.asarray(_TWO_PI * np.cbrt(b / 3.0)))


# --------------------------------------------------------------------------------------
# Maxwell (growing) foundation (A.10 - A.13)
# --------------------------------------------------------------------------------------
def _relaxation_factor(rate_ratio: np.ndarray) -> np.ndarray:
    """R / (R + R_f) = 1 / (1 + R_f/R) from the operator ratio R/R_f (A.11); 1 at R/R_f = inf."""
    return 1.0 / (1.0 + 1.0 / rate_ratio)


def maxwell_critical_stress(rate_ratio, mu, mu_f):
    """Critical stress on a Maxwell foundation for a given operator ratio R/R_f (A.12).

    σ_cr = 3 μ_f ρ (μ / (3 μ_f ρ))^{1/3}, ρ = R / (R + R_f).

    Check: by A.11 the Maxwell foundation is the elastic one with μ_f replaced by μ_f ρ. The
    minimum of A.7 with that substitution is 3 μ_f ρ (μ/(3 μ_f ρ))^{1/3} (see
    :func:`elastic_critical_stress`), which is exactly the printed A.12. As R/R_f -> inf,
    ρ -> 1 and A.12 reduces to 3 μ_f (μ/(3 μ_f))^{1/3}, the true minimum of A.7, and not to
    the printed A.8 (which has 3 μ in front). Equivalently σ_cr = ρ^{2/3} σ_cr,elastic.

    Parameters
    ----------
    rate_ratio : array_like
        R / R_f > 0; ``inf`` is allowed and gives the elastic limit exactly.
    mu, mu_f : array_like
        Shear moduli of cortex and foundation, finite and > 0.

    Returns
    -------
    numpy.ndarray or numpy.float64
        σ_cr in the units of the moduli, broadcast over the inputs.
    """
    rho = _relaxation_factor(_positive(rate_ratio, "rate_ratio", allow_inf=True))
    m = _positive(mu, "mu")
    mf = _positive(mu_f, "mu_f")
    mf_eff = mf * rho
    return _out(np.asarray(3.0 * mf_eff * np.cbrt(m / (3.0 * mf_eff))))


def maxwell_wavelength_over_thickness(rate_ratio, beta):
    """Wavelength on a Maxwell foundation for a given R/R_f (A.13).

    λ/h = 2π (β (R + R_f) / (3 R))^{1/3} = 2π (β / (3ρ))^{1/3}, ρ = R/(R + R_f); this is A.9
    with μ_f -> μ_f ρ and reduces to A.9 as R/R_f -> inf. With R/R_f = Γ it is eq 11 / A.17.

    Parameters
    ----------
    rate_ratio : array_like
        R / R_f > 0; ``inf`` is allowed and gives A.9 exactly.
    beta : array_like
        β = μ / μ_f, finite and > 0.

    Returns
    -------
    numpy.ndarray or numpy.float64
        λ/h, broadcast over the inputs.
    """
    rho = _relaxation_factor(_positive(rate_ratio, "rate_ratio", allow_inf=True))
    b = _positive(beta, "beta")
    return _out(np.asarray(_TWO_PI * np.cbrt(b / (3.0 * rho))))


# --------------------------------------------------------------------------------------
# JSON-friendly summary
# --------------------------------------------------------------------------------------
def _json_float(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class TheoryPrediction:
    """Closed-form prediction (eqs 11-12, A.16) for one parameter pair.

    Attributes
    ----------
    gamma_g, beta : float
        The inputs Γ_G = G0/R_f and β = μ/μ_f.
    gamma : float or None
        Γ = R/R_f, root of eq 12; None if no positive real root exists.
    wavelength_over_thickness : float or None
        λ/h from eq 11; None without a root.
    critical_stress_over_mu : float or None
        σ_cr/μ from eq A.16; None without a root.
    folds : bool
        Whether folding is predicted (a positive real root of eq 12 exists).
    """

    gamma_g: float
    beta: float
    gamma: float | None
    wavelength_over_thickness: float | None
    critical_stress_over_mu: float | None
    folds: bool

    @classmethod
    def compute(cls, gamma_g: float, beta: float) -> TheoryPrediction:
        """Evaluate the prediction for scalar ``gamma_g`` and ``beta`` (both finite, > 0)."""
        g = _positive(gamma_g, "gamma_g")
        b = _positive(beta, "beta")
        if g.ndim or b.ndim:
            raise ValueError("gamma_g and beta must be scalars for a TheoryPrediction")
        gamma = _json_float(growth_operator_ratio(g, b))
        folds = gamma is not None and gamma > 0.0
        return cls(
            gamma_g=float(g),
            beta=float(b),
            gamma=gamma if folds else None,
            wavelength_over_thickness=_json_float(wavelength_over_thickness(g, b))
            if folds
            else None,
            critical_stress_over_mu=_json_float(critical_stress_over_mu(g, b)) if folds else None,
            folds=bool(folds),
        )

    def to_dict(self) -> dict:
        """Plain dict with Python floats, None for missing values (``json.dumps``-safe)."""
        d = asdict(self)
        for key in ("gamma", "wavelength_over_thickness", "critical_stress_over_mu"):
            if d[key] is not None:
                d[key] = _json_float(d[key])
        return d


def predict(gamma_g: float, beta: float) -> dict:
    """JSON-safe dict with Γ (eq 12), λ/h (eq 11), σ_cr/μ (A.16) and ``folds``.

    Parameters
    ----------
    gamma_g : float
        Γ_G = G0 / R_f, finite and > 0.
    beta : float
        β = μ / μ_f, finite and > 0.

    Returns
    -------
    dict
        Keys ``gamma_g``, ``beta``, ``gamma``, ``wavelength_over_thickness``,
        ``critical_stress_over_mu`` (floats, or None where eq 12 has no positive root) and
        ``folds`` (bool).
    """
    return TheoryPrediction.compute(gamma_g, beta).to_dict()


def _main() -> None:  # pragma: no cover - convenience printout
    print("beta = 1")
    print(f"{'Gamma_G':>10} {'Gamma':>14} {'lambda/h':>12} {'sigma_cr/mu':>12}")
    for gamma_g in (2.5e-2, 2.5e-3, 2.5e-4, 2.5e-5):
        p = predict(gamma_g, 1.0)
        print(
            f"{gamma_g:>10.1e} {p['gamma']:>14.8e} {p['wavelength_over_thickness']:>12.6f}"
            f" {p['critical_stress_over_mu']:>12.6e}"
        )
    print(f"{'inf':>10} {'inf':>14} {float(elastic_wavelength_over_thickness(1.0)):>12.6f}")


if __name__ == "__main__":  # pragma: no cover
    _main()
