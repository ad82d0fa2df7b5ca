"""Finite-element bridge: 2D Euler-Bernoulli frame elements on point supports.

Sign conventions: x (m) along the bridge from its left end; vertical displacement w (m)
positive upward; rotation theta = dw/dx (rad), counter-clockwise positive; axial
displacement u (m) positive in +x. Each node carries (u, w, theta): 3 DOF per node,
6 per element, as in the paper (Section 3).

The first support is a pin (u and w restrained), every other support a roller (w
restrained). The beam is straight and horizontal and its loads are vertical, so the
axial DOFs are exactly uncoupled from the flexural ones in K, M and the Rayleigh damping
(a test checks this); the time integration therefore carries only the flexural DOFs
(w, theta), on which the axial ones have no influence. Modal analysis reports flexural
modes only; axial modes exist in the full model and are excluded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..validation import (
    InputError,
    MeshWarning,
    finite_array,
    non_negative,
    per_element,
    positive,
    positive_int,
)

__all__ = ["DEFAULT_ELEMENTS", "DENSE_EIGEN_LIMIT", "DENSE_LIMIT", "FINE_MESH", "MAX_ELEMENTS_PER_SPAN",
           "MIN_MASS_PER_LENGTH", "ON_BRIDGE_TOLERANCE", "Bridge", "ModalResult",
           "hermite", "on_bridge", "vehicle_on_bridge"]

#: Elements per span unless told otherwise: the paper's mesh (every default mesh of
#: driveby, its scenario and sweep files and the named models, is this one).
DEFAULT_ELEMENTS = 20


#: Largest number of DOFs returned as dense matrices by ``Bridge.matrices`` (0.6 GB for K,
#: M and C together); beyond it pass ``sparse=True``.
DENSE_LIMIT = 5_000
#: Round-off allowance (m) at the bridge's ends when deciding whether x is on the bridge:
#: one tolerance for the solver (Bridge.locate) and the results (Crossing.on_bridge).
ON_BRIDGE_TOLERANCE = 1e-9


def on_bridge(x, length: float) -> np.ndarray:
    """True where x (m) is on a bridge of ``length`` (m), ends included within
    ``ON_BRIDGE_TOLERANCE``."""
    xa = np.asarray(x, dtype=float)
    return (xa >= -ON_BRIDGE_TOLERANCE) & (xa <= length + ON_BRIDGE_TOLERANCE)


def vehicle_on_bridge(front_x, rear_x, length: float) -> np.ndarray:
    """True while a vehicle is on a bridge of ``length`` (m): from its front contact
    (at ``front_x``, m) reaching x = 0 to its rear contact (``rear_x``) reaching x = L —
    the one definition of a vehicle's record "on the bridge" (results, sweeps, reproduce);
    ends within ``ON_BRIDGE_TOLERANCE``."""
    front = np.asarray(front_x, dtype=float)
    rear = np.asarray(rear_x, dtype=float)
    return (front >= -ON_BRIDGE_TOLERANCE) & (rear <= length + ON_BRIDGE_TOLERANCE)


#: Elements per span beyond which a MeshWarning says that round-off dominates (the static
#: deflection's relative error measured ~0.02 eps n^4: 5e-6 at 1000, 1e-3 at 5000).
FINE_MESH = 2000
#: Most elements per span accepted: at 20 000 the static deflection is off by ~0.5 (measured,
#: docs/conventions.md "Mesh size"), so a finer mesh cannot give a result; refused before
#: anything is allocated.
MAX_ELEMENTS_PER_SPAN = 20_000
#: Mass per length (kg/m) below which a beam is not a bridge (its frequencies overflow the
#: time step): a footbridge has ~100 kg/m.
MIN_MASS_PER_LENGTH = 1.0
#: Up to this many DOFs the modes come from a dense eigensolver; beyond, from sparse
#: shift-invert Lanczos (scipy.sparse.linalg.eigsh).
DENSE_EIGEN_LIMIT = 600


@dataclass(frozen=True)
class ModalResult:
    """Flexural modes of a bridge.

    Attributes
    ----------
    frequencies : ndarray
        Natural frequencies f_n (Hz), ascending.
    angular_frequencies : ndarray
        omega_n = 2 pi f_n (rad/s).
    node_positions : ndarray
        x of the nodes (m).
    vertical_shapes : ndarray
        (n_modes, n_nodes) vertical displacement of each mode at the nodes, from the
        mass-normalised eigenvectors (phi^T M phi = 1).
    """

    frequencies: np.ndarray
    angular_frequencies: np.ndarray
    node_positions: np.ndarray
    vertical_shapes: np.ndarray


@dataclass(frozen=True, eq=False)
class Bridge:
    """A straight bridge of frame elements on point supports.

    Use [simply_supported][driveby.Bridge.simply_supported] or
    [continuous][driveby.Bridge.continuous]; the constructor takes the mesh directly.

    Parameters
    ----------
    node_positions : array_like
        x of the nodes (m), strictly increasing, first at 0.
    flexural_rigidity : array_like
        EI of each element (N m^2).
    axial_rigidity : array_like
        EA of each element (N).
    mass_per_length : array_like
        Mass per unit length of each element (kg/m).
    support_positions : sequence of float
        x of the supports (m); each must be a node. The first is a pin, the rest rollers.
    damping_ratio : float or (float, float)
        Rayleigh damping: the damping ratios of the two flexural modes ``damping_modes``
        (default 0: undamped).
    damping_modes : (int, int)
        1-based numbers of the flexural modes that get ``damping_ratio``.
    support_springs : sequence of float, optional
        A rotational spring at each support (N m/rad, in the order of
        ``support_positions``; 0: a free rotation, the default): a stiffened or seized
        bearing. The supports' moments k theta are not in the internal-force recovery.
    """

    node_positions: np.ndarray
    flexural_rigidity: np.ndarray
    axial_rigidity: np.ndarray
    mass_per_length: np.ndarray
    support_positions: tuple[float, ...]
    damping_ratio: float | tuple[float, float] = (0.0, 0.0)
    damping_modes: tuple[int, int] = (1, 2)
    support_springs: tuple[float, ...] = ()
    _support_nodes: tuple[int, ...] = field(default=(), repr=False)

    def __post_init__(self) -> None:
        x = np.asarray(self.node_positions, dtype=float)
        if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)):
            raise InputError("`node_positions` must be a finite 1-D array of at least 2 nodes.")
        if np.any(np.diff(x) <= 0):
            raise InputError("`node_positions` must be strictly increasing.")
        if x[0] != 0.0:
            raise InputError(f"`node_positions` must start at 0, got {x[0]}.")
        n_el = x.size - 1
        object.__setattr__(self, "node_positions", x)
        for name in ("flexural_rigidity", "axial_rigidity", "mass_per_length"):
            object.__setattr__(self, name, per_element(name, getattr(self, name), n_el))
        if np.min(self.mass_per_length) < MIN_MASS_PER_LENGTH:
            raise InputError(f"`mass_per_length` must be >= {MIN_MASS_PER_LENGTH:g} kg/m (a "
                             f"bridge's is 10^2-10^5), got {np.min(self.mass_per_length):.3g}.")
        sup = tuple(float(s) for s in self.support_positions)
        if len(sup) < 2:
            raise InputError(f"`support_positions` must hold at least 2 supports, got {sup}.")
        nodes = []
        for s in sup:
            i = int(np.argmin(np.abs(x - s)))
            if abs(x[i] - s) > 1e-9 * x[-1]:
                raise InputError(f"`support_positions` entry {s} m is not at a node.")
            nodes.append(i)
        if len(set(nodes)) != len(nodes):
            raise InputError(f"`support_positions` must be distinct, got {sup}.")
        object.__setattr__(self, "support_positions", sup)
        object.__setattr__(self, "_support_nodes", tuple(nodes))
        springs = tuple(self.support_springs)
        if springs and len(springs) != len(sup):
            raise InputError(f"`support_springs` must hold one stiffness per support "
                             f"({len(sup)}), got {len(springs)}.")
        object.__setattr__(self, "support_springs",
                           tuple(non_negative("support_springs", k) for k in springs))
        given = self.damping_ratio
        ratio = (given, given) if np.ndim(given) == 0 else tuple(given)  # type: ignore[arg-type]
        if len(ratio) != 2:
            raise InputError(f"`damping_ratio` must be a number or a pair, got {self.damping_ratio!r}.")
        ratio = (non_negative("damping_ratio", ratio[0]), non_negative("damping_ratio", ratio[1]))
        if max(ratio) >= 1.0:  # Rayleigh damping of an overdamped mode: no vibration to see
            raise InputError(f"`damping_ratio` {given!r}: a damping ratio must be < 1 (a "
                             "fraction of critical; bridges have 0.005-0.05).")
        object.__setattr__(self, "damping_ratio", ratio)
        modes = tuple(positive_int("damping_modes", m) for m in self.damping_modes)
        if len(modes) != 2 or modes[0] == modes[1]:
            raise InputError(f"`damping_modes` must be two distinct mode numbers, got {modes}.")
        object.__setattr__(self, "damping_modes", modes)

    # ---------------------------------------------------------------- constructors
    @classmethod
    def simply_supported(
        cls,
        length: float,
        E: float,
        I: float,
        mass_per_length: float,
        area: float,
        n_elements: int = DEFAULT_ELEMENTS,
        *,
        damping_ratio: float | tuple[float, float] = 0.0,
        damping_modes: tuple[int, int] = (1, 2),
    ) -> Bridge:
        """Single simply supported span.

        Parameters
        ----------
        length : float
            Span L (m).
        E : float or array_like
            Young's modulus (Pa), per element if an array.
        I : float or array_like
            Second moment of area (m^4), per element if an array.
        mass_per_length : float or array_like
            Mass per unit length (kg/m).
        area : float or array_like
            Cross-sectional area (m^2), for the axial stiffness EA.
        n_elements : int
            Number of equal elements: the whole bridge's, as the `n_elements` property
            counts them (one span, so also its elements per span, `continuous`'s
            ``elements_per_span``). In a file, ``elements_per_span`` or, for one span,
            ``n_elements`` (docs/conventions.md).
        """
        return cls.continuous(
            [positive("length", length)], E, I, mass_per_length, area, elements_per_span=n_elements,
            damping_ratio=damping_ratio, damping_modes=damping_modes,
        )

    @classmethod
    def continuous(
        cls,
        spans,
        E: float,
        I: float,
        mass_per_length: float,
        area: float,
        elements_per_span: int = DEFAULT_ELEMENTS,
        *,
        damping_ratio: float | tuple[float, float] = 0.0,
        damping_modes: tuple[int, int] = (1, 2),
    ) -> Bridge:
        """Multi-span continuous beam with supports at both ends and between spans.

        ``spans`` are the span lengths (m); other parameters as
        [simply_supported][driveby.Bridge.simply_supported],
        ``elements_per_span`` equal elements in each span (the whole bridge has
        ``len(spans) * elements_per_span``: the `n_elements` property).
        """
        spans_a = np.atleast_1d(finite_array("spans", spans))
        if spans_a.ndim != 1 or spans_a.size == 0:
            raise InputError(f"`spans` must be a non-empty list of lengths, got {spans!r}.")
        for i, s in enumerate(spans_a):
            positive(f"spans[{i}]" if spans_a.size > 1 else "length", s)
        ne = positive_int("elements_per_span" if spans_a.size > 1 else "n_elements",
                          elements_per_span)
        if ne > MAX_ELEMENTS_PER_SPAN:
            raise InputError(f"`{'elements_per_span' if spans_a.size > 1 else 'n_elements'}` "
                             f"must be <= {MAX_ELEMENTS_PER_SPAN} per span (round-off makes a "
                             f"finer beam wrong by ~50 %), got {ne}; 20-50 converge the modes.")
        if ne > FINE_MESH:
            import warnings

            warnings.warn(
                f"{ne} elements per span: beam stiffness round-off grows as n^4 (static "
                f"deflection off by ~{0.02 * 2.2e-16 * ne**4:.1g} relative at this mesh, 5e-6 at "
                "1000 elements) while 20-50 elements already converge the flexural modes of "
                "interest to < 1e-4; a coarser mesh is both faster and more accurate.",
                MeshWarning, stacklevel=3)
        supports = np.concatenate([[0.0], np.cumsum(spans_a)])
        x = np.concatenate(
            [np.linspace(a, b, ne + 1)[:-1] for a, b in zip(supports[:-1], supports[1:], strict=True)]
            + [[supports[-1]]]
        )
        n_el = x.size - 1
        e = per_element("E", E, n_el)
        i_ = per_element("I", I, n_el)
        a = per_element("area", area, n_el)
        m = per_element("mass_per_length", mass_per_length, n_el)
        return cls(
            node_positions=x, flexural_rigidity=e * i_, axial_rigidity=e * a,
            mass_per_length=m, support_positions=tuple(supports),
            damping_ratio=damping_ratio, damping_modes=damping_modes,
        )

    def with_stiffness_factor(self, factor: float, *, x_range: tuple[float, float]) -> Bridge:
        """A copy whose elements with midpoints in ``x_range`` (m) have EI scaled by ``factor``.

        A damaged zone is a factor < 1.
        """
        f = positive("factor", factor)
        mid = 0.5 * (self.node_positions[1:] + self.node_positions[:-1])
        sel = (mid >= x_range[0]) & (mid <= x_range[1])
        if not np.any(sel):
            raise InputError(f"`x_range` {x_range} contains no element midpoint.")
        ei = self.flexural_rigidity.copy()
        ei[sel] *= f
        return self.with_rigidity(ei)

    def with_rigidity(self, flexural_rigidity, axial_rigidity=None, *,
                      support_springs=None) -> Bridge:
        """A copy with another EI per element (N m^2), optionally another EA (N) and other
        support springs (N m/rad); everything else (mesh, mass, supports, damping ratios)
        kept."""
        return Bridge(self.node_positions, flexural_rigidity,
                      self.axial_rigidity if axial_rigidity is None else axial_rigidity,
                      self.mass_per_length, self.support_positions, self.damping_ratio,
                      self.damping_modes,
                      self.support_springs if support_springs is None else support_springs)

    # ---------------------------------------------------------------- geometry
    @property
    def length(self) -> float:
        """Total length (m)."""
        return float(self.node_positions[-1])

    @property
    def n_elements(self) -> int:
        return self.node_positions.size - 1

    @property
    def spans(self) -> np.ndarray:
        """Span lengths (m)."""
        return np.diff(np.sort(np.asarray(self.support_positions)))

    @property
    def midspans(self) -> np.ndarray:
        """x (m) of the middle of every span."""
        s = np.sort(np.asarray(self.support_positions))
        return 0.5 * (s[1:] + s[:-1])

    # ---------------------------------------------------------------- matrices
    @cached_property
    def _full_matrices(self):
        """Full K and M (3 DOF per node, order u, w, theta per node), unconstrained, as
        scipy.sparse CSR matrices (assembled from all element matrices at once)."""
        from scipy.sparse import coo_matrix

        n = 3 * self.node_positions.size
        ke, me = self._elements
        idx = 3 * np.arange(self.n_elements)[:, None] + np.arange(6)[None, :]
        rows = np.repeat(idx, 6, axis=1).ravel()
        cols = np.tile(idx, (1, 6)).ravel()
        k = coo_matrix((ke.ravel(), (rows, cols)), shape=(n, n))
        if any(self.support_springs):  # rotational springs on the supports' theta DOFs
            from scipy.sparse import diags

            spring = np.zeros(n)
            spring[3 * np.array(self._support_nodes) + 2] = self.support_springs
            k = k + diags(spring)
        m = coo_matrix((me.ravel(), (rows, cols)), shape=(n, n)).tocsr()
        return k.tocsr(), m

    @cached_property
    def free_dofs(self) -> np.ndarray:
        """Indices (into the 3-per-node numbering) of the unrestrained DOFs."""
        fixed = {3 * self._support_nodes[0]}  # pin: u
        fixed |= {3 * i + 1 for i in self._support_nodes}  # every support: w
        return np.array([d for d in range(3 * self.node_positions.size) if d not in fixed])

    @cached_property
    def flexural_dofs(self) -> np.ndarray:
        """Indices of the free flexural DOFs (w and theta), in node order."""
        f = self.free_dofs
        return f[f % 3 != 0]

    def matrices(self, which: str = "flexural", *, sparse: bool = False):
        """Constrained stiffness, mass and damping matrices (K, M, C).

        ``which="flexural"`` (w, theta DOFs: what the solver integrates) or ``"free"``
        (every unrestrained DOF, axial included). SI units (N/m, kg, N s/m and the
        rotational equivalents). Dense arrays, or scipy.sparse CSR matrices with
        ``sparse=True`` (what the solver uses: a 5000-element bridge's dense matrices
        would take 2.4 GB).
        """
        if which not in ("flexural", "free"):
            raise InputError(f"`which` must be 'flexural' or 'free', got {which!r}.")
        kk, mm = self._constrained(which)
        d = self.flexural_dofs if which == "flexural" else self.free_dofs
        alpha, beta = self.rayleigh_coefficients
        cc = alpha * mm + beta * kk
        if sparse:
            return kk.copy(), mm.copy(), cc.tocsr()  # copies: the cached ones stay the bridge's
        if d.size > DENSE_LIMIT:
            raise InputError(f"`matrices(sparse=False)` of {d.size} DOFs would take "
                             f"{3 * 8 * d.size**2 / 1e9:.1f} GB; pass sparse=True.")
        return kk.toarray(), mm.toarray(), cc.toarray()

    def _constrained(self, which: str):
        """K and M (CSR) on the flexural or free DOFs, sliced once per bridge (the solver's
        assembly and the modal analysis both ask for them)."""
        if which not in self._constrained_cache:
            k, m = self._full_matrices
            d = self.flexural_dofs if which == "flexural" else self.free_dofs
            self._constrained_cache[which] = (k[d][:, d], m[d][:, d])
        return self._constrained_cache[which]

    @cached_property
    def _constrained_cache(self) -> dict:
        return {}

    @cached_property
    def _elements(self) -> tuple[np.ndarray, np.ndarray]:
        """(n_elements, 6, 6) stiffness and consistent mass of every frame element."""
        return _frame_elements(np.diff(self.node_positions), self.flexural_rigidity,
                               self.axial_rigidity, self.mass_per_length)

    @cached_property
    def _flexural_elements(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ke, me = self._elements
        b = np.array([1, 2, 4, 5])
        kf, mf = ke[:, b[:, None], b[None, :]], me[:, b[:, None], b[None, :]]
        alpha, beta = self.rayleigh_coefficients
        return kf, mf, alpha * mf + beta * kf

    def element_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Flexural stiffness, mass and damping matrices of every element, (n_elements, 4,
        4) each, for the element DOFs (w_1, theta_1, w_2, theta_2) (N/m, kg, N s/m and
        rotational equivalents); C_e = alpha M_e + beta K_e (Rayleigh, as the global C).
        Computed once per bridge (the internal-force recovery asks for them per section)."""
        return self._flexural_elements

    @property
    def support_nodes(self) -> tuple[int, ...]:
        """Node index of every support, in the order of ``support_positions``."""
        return self._support_nodes

    @cached_property
    def rayleigh_coefficients(self) -> tuple[float, float]:
        """(alpha, beta) of C = alpha M + beta K from the damping ratios of two modes."""
        z1, z2 = self.damping_ratio  # type: ignore[misc]  # a pair after __post_init__
        if z1 == 0.0 and z2 == 0.0:
            return 0.0, 0.0
        i, j = self.damping_modes
        w = self.modal_analysis(max(i, j)).angular_frequencies
        wi, wj = w[i - 1], w[j - 1]
        # zeta = alpha / (2 omega) + beta omega / 2 at both modes
        a = np.array([[1 / (2 * wi), wi / 2], [1 / (2 * wj), wj / 2]])
        alpha, beta = np.linalg.solve(a, [z1, z2])
        return float(alpha), float(beta)

    # ---------------------------------------------------------------- modal analysis
    def modal_analysis(self, n_modes: int = 3) -> ModalResult:
        """The first ``n_modes`` flexural modes (frequencies and mass-normalised shapes)."""
        n = positive_int("n_modes", n_modes)
        if n not in self._modes:  # a bridge is immutable: its modes are computed once
            self._modes[n] = self._modal_analysis(n)
        omega, shapes = self._modes[n]
        return ModalResult(omega / (2 * np.pi), omega.copy(), self.node_positions.copy(),
                           shapes.copy())

    @cached_property
    def _modes(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """Angular frequencies (rad/s) and shapes of the first n modes, per n computed."""
        return {}

    def _modal_analysis(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        d = self.flexural_dofs
        if n > d.size:
            raise InputError(f"`n_modes` must be <= {d.size} for this mesh, got {n}.")
        kk, mm = self._constrained("flexural")
        if d.size <= DENSE_EIGEN_LIMIT or n > d.size // 4:
            from scipy.linalg import eigh

            lam, vec = eigh(kk.toarray(), mm.toarray(), subset_by_index=[0, n - 1])
        else:
            # the lowest modes of a large mesh: shift-invert Lanczos about 0 (K is positive
            # definite once supported), O(n_dof * bandwidth) per iteration
            from scipy.sparse.linalg import eigsh

            lam, vec = eigsh(kk.tocsc(), k=n, M=mm.tocsc(), sigma=0.0, which="LM")
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
        omega = np.sqrt(np.maximum(lam, 0.0))
        shapes = np.zeros((n, self.node_positions.size))
        w_rows = d % 3 == 1
        shapes[:, d[w_rows] // 3] = vec[w_rows].T
        # sign convention: the largest vertical displacement of each mode is positive
        peak = shapes[np.arange(n), np.argmax(np.abs(shapes), axis=1)]
        shapes *= np.where(peak < 0, -1.0, 1.0)[:, None]
        return omega, shapes

    def frequencies(self, n_modes: int = 3) -> np.ndarray:
        """Natural frequencies (Hz) of the first ``n_modes`` flexural (vertical) modes."""
        n = positive_int("n_modes", n_modes)
        if n not in self._modes:  # computed once (`modal_analysis`), no shapes copied
            self._modes[n] = self._modal_analysis(n)
        return self._modes[n][0] / (2 * np.pi)

    # ---------------------------------------------------------------- interpolation
    def locate(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Element index and local coordinate xi in [0, 1] of positions x on the bridge.

        A position is on the bridge in [-tol, L + tol], tol = ON_BRIDGE_TOLERANCE (round-off
        in a travelled distance must not take the last sample off the bridge); positions
        outside get element -1.
        """
        xa = np.asarray(x, dtype=float)
        xn = self.node_positions
        e = np.clip(np.searchsorted(xn, xa, side="right") - 1, 0, xn.size - 2)
        le = xn[e + 1] - xn[e]
        xi = np.clip((xa - xn[e]) / le, 0.0, 1.0)
        on = on_bridge(xa, self.length)
        return np.where(on, e, -1), np.where(on, xi, 0.0)

    def shape_functions(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Cubic Hermite interpolation at positions x.

        Returns
        -------
        element : ndarray of int
            Element under each x (-1 off the bridge).
        n, dn, ddn : ndarray
            (..., 4) values of N, dN/dx (1/m) and d2N/dx2 (1/m^2) for the element DOFs
            (w_i, theta_i, w_j, theta_j); zero off the bridge.
        """
        e, xi = self.locate(x)
        le = np.where(e < 0, 0.0, np.diff(self.node_positions)[np.maximum(e, 0)])
        n, dn, ddn = hermite(xi, le)  # a zero length: zero rows off the bridge
        return e, n, dn, ddn

    @cached_property
    def element_dofs(self) -> np.ndarray:
        """(n_elements, 4) index of each element's (w_i, theta_i, w_j, theta_j) among the
        flexural DOFs, -1 where the DOF is restrained."""
        pos = -np.ones(3 * self.node_positions.size, dtype=np.int64)
        pos[self.flexural_dofs] = np.arange(self.flexural_dofs.size)
        e = np.arange(self.n_elements)
        return np.stack([pos[3 * e + 1], pos[3 * e + 2], pos[3 * e + 4], pos[3 * e + 5]], axis=1)


def hermite(xi, le) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite shape functions of a beam element of length ``le`` at local xi.

    Returns N, dN/dx and d2N/dx2, each (..., 4), for DOFs (w_i, theta_i, w_j, theta_j):
    N = (1 - 3 xi^2 + 2 xi^3, le (xi - 2 xi^2 + xi^3), 3 xi^2 - 2 xi^3, le (xi^3 - xi^2)),
    and their derivatives with d/dx = (1/le) d/dxi. A length <= 0 gives a zero row
    (what `Bridge.shape_functions` returns off the bridge).
    """
    from ._hermite_kernel import tables

    xi = np.asarray(xi, dtype=float)
    shape = np.broadcast_shapes(xi.shape, np.shape(le))
    flat_xi = np.ascontiguousarray(np.broadcast_to(xi, shape)).ravel()
    flat_le = np.ascontiguousarray(np.broadcast_to(np.asarray(le, dtype=float), shape)).ravel()
    n, dn, ddn = (np.empty((flat_xi.size, 4)) for _ in range(3))
    tables(flat_xi, flat_le, n, dn, ddn)
    return n.reshape(*shape, 4), dn.reshape(*shape, 4), ddn.reshape(*shape, 4)


def _frame_elements(le, ei, ea, mbar) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of 2D frame elements (u, w, theta at both ends):
    (n_elements, 6, 6) each, from arrays of element lengths and properties."""
    n = le.size
    one, l2 = np.ones(n), le * le
    k = np.zeros((n, 6, 6))
    m = np.zeros((n, 6, 6))
    ax = np.array([0, 3])
    k[:, ax[:, None], ax[None, :]] = (ea / le)[:, None, None] * np.array([[1.0, -1.0],
                                                                          [-1.0, 1.0]])
    m[:, ax[:, None], ax[None, :]] = (mbar * le / 6)[:, None, None] * np.array([[2.0, 1.0],
                                                                                 [1.0, 2.0]])
    b = np.array([1, 2, 4, 5])
    kb = np.stack([np.stack(r, -1) for r in (
        [12 * one, 6 * le, -12 * one, 6 * le], [6 * le, 4 * l2, -6 * le, 2 * l2],
        [-12 * one, -6 * le, 12 * one, -6 * le], [6 * le, 2 * l2, -6 * le, 4 * l2])], 1)
    mb = np.stack([np.stack(r, -1) for r in (
        [156 * one, 22 * le, 54 * one, -13 * le], [22 * le, 4 * l2, 13 * le, -3 * l2],
        [54 * one, 13 * le, 156 * one, -22 * le], [-13 * le, -3 * l2, -22 * le, 4 * l2])], 1)
    k[:, b[:, None], b[None, :]] = kb * (ei / le**3)[:, None, None]
    m[:, b[:, None], b[None, :]] = mb * (mbar * le / 420)[:, None, None]
    return k, m
