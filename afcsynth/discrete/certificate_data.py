"""The data of a discrete certificate: what it stores, its seal, and its strict reading.

:class:`DiscreteCertificate` holds the continuous plant, the basis, the sampling, the gain,
the Lyapunov matrix P of ‖K_L‖∞ < γ with spectral radius < ρ, and optionally two further
claims, each with its own Lyapunov matrix so the verifier
(:mod:`afcsynth.discrete.certificate`) can re-prove it from the file alone:

* :class:`WeightedClaim` — ‖W K_L‖∞ < γ_W on the unit circle: the weight W(z)
  (A_w, B_w, C_w, D_w, dt = T_s), γ_W and the cascade's P_W
  (:mod:`afcsynth.discrete.weighted`);
* :class:`DiskClaim` — every pole of A_z − LC_z in |z − c| < r: (c, r) and P_disk of the
  Stein condition of the disk (:func:`afcsynth.discrete.proofs.disk_lmi`).

Files are read by the rules of :mod:`afcsynth.jsonfile` (exact types, unknown keys
refused, each error naming its dotted field); the sha256 seal covers every field, and a
certificate without the optional claims has the content (and hash) it had before they
existed, so older files still read and still verify.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from afcsynth import jsonfile as jf
from afcsynth._checks import readonly
from afcsynth.errors import SpecError
from afcsynth.lti.source import PlantSource

__all__ = ["DISCRETE_CERTIFICATE_KIND", "DiscreteCertificate", "DiskClaim", "WeightedClaim"]

DISCRETE_CERTIFICATE_KIND = "afcsynth-discrete-certificate"

_FIELDS = ("A", "B", "C", "D", "period", "harmonics", "dc", "sample_time", "delay", "form",
           "L", "P", "gamma", "radius", "method")  # fmt: skip
_OPTIONAL = ("kind", "sha256", "source", "weighted", "disk")
_WEIGHT_FIELDS = ("A_w", "B_w", "C_w", "D_w", "dt", "gamma", "P")
_DISK_FIELDS = ("center", "radius", "P")
_FORMS = ("predictor", "current")


def _sym(p: ArrayLike) -> NDArray[np.float64]:
    q = np.asarray(p, dtype=float)
    return readonly((q + q.T) / 2)


@dataclass(frozen=True, eq=False)
class WeightedClaim:
    """‖W K_L‖∞ < γ_W on the unit circle, with the Lyapunov matrix of the cascade's BRL.

    Attributes
    ----------
    A_w, B_w, C_w : ndarray
        W(z)'s state space (m×m, m×1, 1×m; m = 0 for a constant weight).
    D_w : float
        Its feedthrough.
    dt : float
        W's sample time (must be the certificate's T_s).
    gamma : float
        The claimed level γ_W (robust to |Δ̄| ≤ |W| on the unit circle when γ_W ≤ 1).
    P : ndarray
        P_W, (n + m)×(n + m), exactly symmetric, states (x_d, x_w).
    """

    A_w: NDArray[np.float64]
    B_w: NDArray[np.float64]
    C_w: NDArray[np.float64]
    D_w: float
    dt: float
    gamma: float
    P: NDArray[np.float64]

    @classmethod
    def of(cls, weight: tuple[NDArray[np.float64], ...], dt: float, gamma: float,
           P: ArrayLike) -> WeightedClaim:  # fmt: skip
        """The claim for the weight matrices ``(A_w, B_w, C_w, D_w)``.

        Parameters
        ----------
        weight : tuple of ndarray
            (A_w, B_w, C_w, D_w) of :func:`afcsynth.discrete.weighted.discrete_weight`.
        dt : float
            The weight's sample time T_s.
        gamma : float
            γ_W.
        P : array_like
            The cascade's Lyapunov matrix (symmetrised here).
        """
        aw, bw, cw, dw = (np.asarray(w, dtype=float) for w in weight)
        m = aw.shape[0] if aw.size else 0
        return cls(readonly(aw.reshape(m, m)), readonly(bw.reshape(m, 1)),
                   readonly(cw.reshape(1, m)), float(dw.reshape(-1)[0]), float(dt),
                   float(gamma), _sym(P))  # fmt: skip

    @property
    def matrices(self) -> tuple[NDArray[np.float64], ...]:
        """(A_w, B_w, C_w, D_w) with D_w as a 1×1 array."""
        return self.A_w, self.B_w, self.C_w, np.array([[self.D_w]])

    def content(self) -> dict[str, Any]:
        """JSON-ready data."""
        return {"A_w": self.A_w.tolist(), "B_w": self.B_w[:, 0].tolist(),
                "C_w": self.C_w[0].tolist(), "D_w": self.D_w, "dt": self.dt,
                "gamma": self.gamma, "P": self.P.tolist()}  # fmt: skip

    @classmethod
    def read(cls, value: Any, path: str) -> WeightedClaim:
        """Read :meth:`content` strictly.

        Parameters
        ----------
        value : Any
            The parsed value.
        path : str
            Its dotted name, used in messages.
        """
        d = jf.table(value, path, required=_WEIGHT_FIELDS)
        aw = jf.matrix(d["A_w"], f"{path}.A_w")
        m = aw.shape[0]
        if aw.shape != (m, m):
            raise SpecError(f"must be square, got {aw.shape[0]}×{aw.shape[1]}", f"{path}.A_w")
        bw, cw = jf.numbers(d["B_w"], f"{path}.B_w"), jf.numbers(d["C_w"], f"{path}.C_w")
        for name, vec in (("B_w", bw), ("C_w", cw)):
            if vec.size != m:
                raise SpecError(f"has {vec.size} entries for {m} weight states", f"{path}.{name}")
        return cls(readonly(aw.reshape(m, m)), readonly(bw.reshape(m, 1)),
                   readonly(cw.reshape(1, m)), jf.number(d["D_w"], f"{path}.D_w"),
                   jf.number(d["dt"], f"{path}.dt", positive=True),
                   jf.number(d["gamma"], f"{path}.gamma", positive=True),
                   readonly(jf.matrix(d["P"], f"{path}.P")))  # fmt: skip

    def words(self) -> str:
        """The claim in words."""
        robust = (" (robust stability for every stable sampled uncertainty with "
                  "|Δ̄(e^(jωT_s))| ≤ |W(e^(jωT_s))|: small gain)" if self.gamma <= 1.0
                  else " (≥ 1: no robustness claim against |Δ̄| ≤ |W|)")  # fmt: skip
        return f"||W K_L||inf < {self.gamma:.6g} on the unit circle{robust}"


@dataclass(frozen=True, eq=False)
class DiskClaim:
    """Every pole of A_z − LC_z in the disk |z − c| < r, with its Lyapunov matrix.

    Attributes
    ----------
    center : float
        c (real).
    radius : float
        r > 0.
    P : ndarray
        P_disk ≻ 0 with r²P − (A_L − cI)ᵀP(A_L − cI) ≻ 0 (exactly symmetric).
    """

    center: float
    radius: float
    P: NDArray[np.float64]

    def content(self) -> dict[str, Any]:
        """JSON-ready data."""
        return {"center": self.center, "radius": self.radius, "P": self.P.tolist()}

    @classmethod
    def read(cls, value: Any, path: str) -> DiskClaim:
        """Read :meth:`content` strictly.

        Parameters
        ----------
        value : Any
            The parsed value.
        path : str
            Its dotted name, used in messages.
        """
        d = jf.table(value, path, required=_DISK_FIELDS)
        return cls(jf.number(d["center"], f"{path}.center"),
                   jf.number(d["radius"], f"{path}.radius", positive=True),
                   readonly(jf.matrix(d["P"], f"{path}.P")))  # fmt: skip

    def words(self) -> str:
        """The claim in words."""
        return f"every pole of A_z - L C_z in |z - {self.center:.6g}| < {self.radius:.6g}"


@dataclass(frozen=True, eq=False)
class DiscreteCertificate:
    """The data that proves the discrete claim (:mod:`afcsynth.discrete.certificate`).

    Attributes
    ----------
    A, B, C : ndarray
        The continuous plant's state space (n×n, n×1, 1×n).
    D : float
        Its feedthrough.
    period : float
        T of the harmonic basis.
    harmonics : tuple of int
        The harmonic set.
    dc : bool
        Whether the DC term is modelled.
    sample_time, delay : float
        T_s and τ in seconds.
    form : str
        ``"predictor"`` or ``"current"``.
    L : ndarray
        The predictor gain (n_d×1).
    P : ndarray
        The Lyapunov matrix (exactly symmetric).
    gamma : float
        The claimed bound on ‖K_L‖∞ (unit circle).
    radius : float
        The claimed bound ρ on the spectral radius of A_z − LC_z.
    method : str
        The producing method.
    sha256 : str or None
        Content hash (set by :meth:`to_dict`, checked when present).
    source : PlantSource or None
        The plant's u → y path as the user described it (None in files written before it
        was stored: the claim is then about the realisation unless a spec supplies it).
    weighted : WeightedClaim or None
        The claim ‖W K_L‖∞ < γ_W with its P_W (None: no weighted claim).
    disk : DiskClaim or None
        The pole-region claim |z − c| < r with its P_disk (None: no disk claim).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: float
    period: float
    harmonics: tuple[int, ...]
    dc: bool
    sample_time: float
    delay: float
    form: str
    L: NDArray[np.float64]
    P: NDArray[np.float64]
    gamma: float
    radius: float
    method: str = "hinf"
    sha256: str | None = None
    source: PlantSource | None = None
    weighted: WeightedClaim | None = None
    disk: DiskClaim | None = None

    @classmethod
    def for_model(
        cls, model: Any, L: ArrayLike, *, P: ArrayLike, gamma: float, radius: float
    ) -> DiscreteCertificate:
        """The certificate of gain ``L`` on a :class:`~afcsynth.discrete.DiscreteModel`.

        Parameters
        ----------
        model : DiscreteModel
            The sampled model.
        L : array_like
            The predictor gain.
        P : array_like
            The Lyapunov matrix (symmetrised here).
        gamma : float
            The bound γ.
        radius : float
            The decay radius ρ.
        """
        pl, b = model.plant, model.basis
        source = getattr(pl, "source", None)
        return cls(
            readonly(pl.A), readonly(pl.B), readonly(pl.C), float(pl.D), b.period, b.harmonics,
            b.dc, model.sample_time, model.delay, model.form,
            readonly(np.asarray(L, dtype=float).reshape(-1, 1)), _sym(P),
            float(gamma), float(radius),
            source=source if isinstance(source, PlantSource) else None,
        )  # fmt: skip

    def _content(self) -> dict[str, Any]:
        extra: dict[str, Any] = {} if self.source is None else {"source": self.source.to_dict()}
        if self.weighted is not None:
            extra["weighted"] = self.weighted.content()
        if self.disk is not None:
            extra["disk"] = self.disk.content()
        return {
            "A": self.A.tolist(), "B": self.B[:, 0].tolist(), "C": self.C[0].tolist(),
            "D": self.D, "period": self.period, "harmonics": list(self.harmonics),
            "dc": self.dc, "sample_time": self.sample_time, "delay": self.delay,
            "form": self.form, "L": self.L[:, 0].tolist(), "P": self.P.tolist(),
            "gamma": self.gamma, "radius": self.radius, "method": self.method, **extra,
        }  # fmt: skip

    def content_hash(self) -> str:
        """SHA-256 of the canonical JSON of the content (floats exact)."""
        text = json.dumps(self._content(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form with ``kind`` and the content hash."""
        return {"kind": DISCRETE_CERTIFICATE_KIND, **self._content(), "sha256": self.content_hash()}

    def stored(self) -> DiscreteCertificate:
        """This certificate as a file stores it: :meth:`to_dict` written as JSON text and read
        back by :meth:`from_dict` (what ``afcsynth certify`` checks)."""
        return DiscreteCertificate.from_dict(jf.loads(json.dumps(self.to_dict())))

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], *, path: str = "certificate") -> DiscreteCertificate:
        """Read :meth:`to_dict` back strictly (the hash is kept for the check, not verified
        here; values such as γ > 0 and the sizes of P are left to the verifier).

        Parameters
        ----------
        doc : mapping
            The dictionary.
        path : str
            Its name in messages (``certificate`` inside a design file).

        Raises
        ------
        SpecError
            Naming the first missing, unknown or wrongly typed field.
        """
        d = jf.table(doc, path, required=_FIELDS, optional=_OPTIONAL)
        jf.string(d.get("kind", DISCRETE_CERTIFICATE_KIND), f"{path}.kind",
                  choices=(DISCRETE_CERTIFICATE_KIND,))  # fmt: skip
        a = jf.matrix(d["A"], f"{path}.A")
        n = a.shape[0]
        if a.shape != (n, n):
            raise SpecError(f"must be square, got {a.shape[0]}×{a.shape[1]}", f"{path}.A")
        vec = {k: jf.numbers(d[k], f"{path}.{k}") for k in ("B", "C")}
        for k, v in vec.items():
            if v.size != n:
                raise SpecError(f"has {v.size} entries for {n} plant states", f"{path}.{k}")
        sha, src = d.get("sha256"), d.get("source")
        w, disk = d.get("weighted"), d.get("disk")

        def num(key: str) -> float:
            return jf.number(d[key], f"{path}.{key}")

        return cls(
            readonly(a), readonly(vec["B"].reshape(n, 1)), readonly(vec["C"].reshape(1, n)),
            num("D"), num("period"), jf.integers(d["harmonics"], f"{path}.harmonics"),
            jf.boolean(d["dc"], f"{path}.dc"), num("sample_time"), num("delay"),
            jf.string(d["form"], f"{path}.form", choices=_FORMS),
            readonly(jf.numbers(d["L"], f"{path}.L").reshape(-1, 1)),
            readonly(jf.matrix(d["P"], f"{path}.P")), num("gamma"), num("radius"),
            jf.string(d["method"], f"{path}.method"),
            None if sha is None else jf.string(sha, f"{path}.sha256"),
            None if src is None else _read_source(src, f"{path}.source"),
            None if w is None else WeightedClaim.read(w, f"{path}.weighted"),
            None if disk is None else DiskClaim.read(disk, f"{path}.disk"),
        )  # fmt: skip

    def claim(self, about: str = "plant", source: PlantSource | None = None) -> str:
        """What the certificate proves, in words.

        Parameters
        ----------
        about : str
            Which plant was sampled: ``"plant"`` (unqualified), ``"source"`` (the plant as
            the user described it, named by its form) or ``"realisation"`` (the stored
            (A, B, C, D) only).
        source : PlantSource, optional
            The description named for ``"source"`` (default: :attr:`source`).
        """
        what = {
            "plant": "plant",
            "source": f"the plant as given ({form_name(source or self.source)})",
            "realisation": "the stored realisation (A, B, C, D) of the plant",
        }[about]
        extra = "".join(f"; {c.words()}" for c in (self.weighted, self.disk) if c is not None)
        return (
            f"||K_L||inf < {self.gamma:.6g} on the unit circle and spectral radius of "
            f"A_z - L C_z < {self.radius:.6g}{extra}: discrete DOB-AFC ({self.form} form), "
            f"{what} sampled by zero-order hold at T_s = {self.sample_time:g} s with input "
            f"delay {self.delay:g} s"
        )


def _read_source(value: Any, path: str) -> PlantSource:
    from afcsynth.certificate.data import _source

    return _source(value, path)


def form_name(source: PlantSource | None) -> str:
    """The form of a plant description, in words (``loop G/(1 + CG), modes/zpk``).

    Parameters
    ----------
    source : PlantSource or None
        The description.
    """
    if source is None:
        return "unknown form"
    if source.form == "loop":
        inner = "/".join(str(source.data[k]["form"]) for k in ("G", "C") if k in source.data)
        return f"loop G/(1 + CG), {inner}"
    return source.form
