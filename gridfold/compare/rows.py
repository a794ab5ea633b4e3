"""The report of a comparison: its rows (one measure or field each) and the whole."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass
class Row:
    """One line of the report.

    For a measure (wavelength, amplitude, ...): ``gridfold`` and ``reference`` are the two
    values, ``max_difference`` their absolute difference, ``relative`` that over the gridfold
    value. For a field: the two are the L2 norms, ``l2_difference`` and ``max_difference``
    those of the difference, ``relative`` the L2 difference over ``scale``.
    """

    quantity: str
    kind: str
    gridfold: float | None
    reference: float | None
    l2_difference: float | None
    max_difference: float | None
    relative: float | None
    scale: float | None
    agree: bool


@dataclass
class Comparison:
    """The result of :func:`compare_run`.

    Attributes
    ----------
    rows : list of Row
    tau : float
        The gridfold snapshot compared.
    reference_tau : float or None
        The reference step's time (series only).
    points : str
        ``"reference"``, ``"deformed"`` (mesh) or ``"profile"``.
    missing : list of str
        gridfold fields the reference does not have.
    coverage : float
        Fraction of the gridfold points that lie inside the reference (or whose normal
        crosses the reference profile).
    rtol : float
    """

    rows: list[Row]
    tau: float
    reference_tau: float | None
    points: str
    missing: list[str]
    coverage: float
    rtol: float
    reference_path: str = ""
    run_dir: str = ""
    surface: dict = field(default_factory=dict, repr=False)

    @property
    def agree(self) -> bool:
        return all(row.agree for row in self.rows)

    def row(self, quantity: str) -> Row:
        return next(r for r in self.rows if r.quantity == quantity)

    def to_dict(self) -> dict:
        out = asdict(self)
        out.pop("surface")
        out["agree"] = self.agree
        return out

    def table(self) -> str:
        """The report as an aligned text table."""

        def fmt(v):
            if v is None:
                return "-"
            if isinstance(v, bool):
                return "yes" if v else "NO"
            return f"{v:.4g}"

        head = ("quantity", "gridfold", "reference", "L2 diff", "max diff", "relative", "agree")
        lines = [head] + [
            (
                r.quantity,
                fmt(r.gridfold),
                fmt(r.reference),
                fmt(r.l2_difference),
                fmt(r.max_difference),
                fmt(r.relative),
                fmt(r.agree),
            )
            for r in self.rows
        ]
        widths = [max(len(line[c]) for line in lines) for c in range(len(head))]
        text = [
            "  ".join(
                s.rjust(w) if c else s.ljust(w)
                for c, (s, w) in enumerate(zip(line, widths, strict=True))
            )
            for line in lines
        ]
        text.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(text)


def _weighted(diff: np.ndarray, weights: np.ndarray) -> float:
    return float(np.sqrt(np.sum(weights * diff**2) / np.sum(weights)))


def field_row(name, kind, ours, theirs, weights, rtol, ungrown=0.0) -> Row:
    ours, theirs = np.asarray(ours, float), np.asarray(theirs, float)
    diff = ours - theirs
    if diff.ndim == 2:  # vectors: pointwise norms
        size = np.linalg.norm(diff, axis=1)
        norm_ours, norm_theirs = np.linalg.norm(ours, axis=1), np.linalg.norm(theirs, axis=1)
        scale = float(np.max(np.linalg.norm(ours - ungrown, axis=1)))
    else:
        size, norm_ours, norm_theirs = np.abs(diff), np.abs(ours), np.abs(theirs)
        scale = float(np.max(np.abs(ours - ungrown)))
    l2 = _weighted(size, weights)
    scale = scale if scale > 0 else 1.0
    relative = l2 / scale
    return Row(
        name,
        kind,
        _weighted(norm_ours, weights),
        _weighted(norm_theirs, weights),
        l2,
        float(np.max(size)),
        relative,
        scale,
        bool(relative <= rtol),
    )


def measure_row(name, ours, theirs, rtol, exact=False) -> Row:
    if ours is None or theirs is None:
        same = ours is None and theirs is None
        return Row(name, "measure", ours, theirs, None, None, None, None, same)
    ours, theirs = float(ours), float(theirs)
    diff = abs(theirs - ours)
    relative = diff / abs(ours) if ours else (0.0 if diff == 0 else math.inf)
    agree = diff == 0 if exact else relative <= rtol
    return Row(name, "measure", ours, theirs, None, diff, relative, abs(ours), bool(agree))
