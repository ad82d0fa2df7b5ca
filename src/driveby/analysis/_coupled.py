"""The frequencies a drive-by test identifies: those of the coupled bridge-vehicle system.

A vehicle standing on the bridge at x adds its mass and its contact springs to the bridge,
so the bridge-like modes of the coupled system differ from the bare bridge's. Two coupled
oscillators repel: a vehicle whose frequency lies below the bridge's (the paper's Case 1,
f_v = 2.07 Hz under f_b,1 = 3.83 Hz) pushes the bridge-like frequency up, most at
midspan; one above pulls it down. The vehicle moves, so the identified peak is that of the
coupled frequency *averaged over the crossing* (the record sweeps through these values).

For frozen positions x_j the coupled eigenproblem is

    [K_b + sum_j k_j N_j N_j^T    -sum_j k_j N_j a_j^T ] [q_b]         [M_b  0 ] [q_b]
    [-sum_j k_j a_j N_j^T         K_v + sum_j k_j a_j a_j^T] [q  ] = w^2 [0   M_v] [q  ]

(undamped; N_j the Hermite shape functions at x_j, a_j the attachments), and its n-th
bridge-like mode is the one whose bridge part is closest (modal assurance criterion) to
the bare bridge's n-th mode. ``coupled_frequencies`` evaluates it along the crossing and
``expected_identified_frequencies`` averages it in time. Checked against the free
vibration of the FE model with the vehicle parked [`test_coupled_frequency_of_a_parked_vehicle`].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..model import DENSE_EIGEN_LIMIT, Bridge, Vehicle, convoy
from ..validation import InputError, finite_array, positive_int

__all__ = ["CoupledCrossing", "coupled_crossing", "coupled_damping", "coupled_frequencies",
           "coupled_frequency_band",
           "expected_identified_frequencies"]


def coupled_frequencies(bridge: Bridge, vehicles: Vehicle | Sequence[Vehicle], positions,
                        n_modes: int = 3) -> np.ndarray:
    """Bridge-like frequencies (Hz) of the bridge with the vehicles standing still.

    Parameters
    ----------
    bridge : Bridge
    vehicles : Vehicle or sequence of Vehicle
    positions : array_like
        Front-contact x (m) of each vehicle: (n_vehicles,) for one configuration or
        (n_vehicles, n_positions) for many. Contacts off the bridge do not couple.
    n_modes : int

    Returns
    -------
    ndarray
        (n_modes,) or (n_positions, n_modes) frequencies (Hz), mode n the one closest to
        the bare bridge's mode n.

    Raises
    ------
    InputError
        A position array of the wrong shape.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    >>> light = db.SprungMass(1.0, 170.0)        # 1 kg, same frequency: the bare bridge
    >>> round(float(db.coupled_frequencies(bridge, light, [15.0])[0]), 3)
    3.829
    """
    from scipy import sparse

    fleet = convoy(vehicles)
    n = positive_int("n_modes", n_modes)
    if n > bridge.flexural_dofs.size:
        raise InputError(f"`n_modes` must be <= {bridge.flexural_dofs.size} (the mesh's flexural "
                         f"modes), got {n}.")
    xs = finite_array("positions", positions)
    single = xs.ndim == 1
    xs = np.atleast_2d(xs.T).T if not single else xs[:, None]
    if xs.shape[0] != len(fleet):
        raise InputError(f"`positions` must hold one row per vehicle ({len(fleet)}), got shape "
                         f"{np.shape(positions)}.")
    kb, mb, _ = bridge.matrices("flexural", sparse=True)
    nb = kb.shape[0]
    nv = sum(v.n_dof for v in fleet)
    # a large mesh takes the sparse path: the lowest modes by shift-invert Lanczos
    large = nb + nv > DENSE_EIGEN_LIMIT
    n_eig = min(n + nv + 2, nb + nv - 1)  # the n bridge-like modes lie among these
    if large:
        from scipy.sparse.linalg import eigsh

        def lowest(k, m, count):
            lam, vec = eigsh(k.tocsc(), k=count, M=m.tocsc(), sigma=0.0, which="LM")
            order = np.argsort(lam)
            return lam[order], vec[:, order]
    else:
        from scipy.linalg import eigh

        def lowest(k, m, count):
            return eigh(k.toarray(), m.toarray())

    # bare modes as flexural DOF vectors, for the mode matching
    _, phi = lowest(kb, mb, n)
    phi = phi[:, :n]
    mass_blocks, stiff_blocks, blocks = [mb], [kb], []
    start = nb
    for v in fleet:
        m_v, _, k_v = v.internal_matrices()
        mass_blocks.append(sparse.csr_matrix(m_v))
        stiff_blocks.append(sparse.csr_matrix(k_v))
        blocks.append((slice(start, start + v.n_dof), v))
        start += v.n_dof
    mass = sparse.block_diag(mass_blocks, format="csr")
    stiff0 = sparse.block_diag(stiff_blocks, format="csr")
    out = np.zeros((xs.shape[1], n))
    for p in range(xs.shape[1]):
        rows, cols, vals = [], [], []
        for (sl, v), x_front in zip(blocks, xs[:, p], strict=True):
            xc = x_front - v.contact_offsets
            elem, nw, _, _ = bridge.shape_functions(xc[:, None])
            for j in range(v.n_contacts):
                a = np.zeros(nb + nv)
                a[sl] = v.contact_attachment[j]
                if elem[j, 0] >= 0:
                    dofs = bridge.element_dofs[elem[j, 0]]
                    ok = dofs >= 0
                    a[dofs[ok]] -= nw[j, 0][ok]
                idx = np.flatnonzero(a)  # spring on (a q - N q_b): k a a^T
                rows.append(np.repeat(idx, idx.size))
                cols.append(np.tile(idx, idx.size))
                vals.append((v.contact_stiffness[j] * np.outer(a[idx], a[idx])).ravel())
        springs = sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                            np.concatenate(cols))),
                                    shape=stiff0.shape)
        lam, vec = lowest(stiff0 + springs, mass, n_eig)
        freq = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        vb = vec[:nb]
        # modal assurance of each coupled mode's bridge part with each bare mode
        mvb = mb @ vb
        num = (phi.T @ mvb) ** 2
        den = np.einsum("ij,ij->j", vb, mvb)[None, :] * np.ones((n, 1))
        mac = num / np.where(den > 0, den, np.inf)
        out[p] = freq[np.argmax(mac, axis=1)]
    return out[0] if single else out


def expected_identified_frequencies(bridge: Bridge, vehicles: Vehicle | Sequence[Vehicle],
                                    offsets: Sequence[float] | None = None, n_modes: int = 3,
                                    n_positions: int = 41) -> np.ndarray:
    """The coupled bridge-like frequencies (Hz) averaged over a constant-speed crossing.

    Parameters
    ----------
    bridge : Bridge
    vehicles : Vehicle or sequence of Vehicle
        Rear first.
    offsets : sequence of float, optional
        Front-contact offset (m) of each vehicle ahead of the rear one (default 0).
    n_modes : int
    n_positions : int
        Positions of the rear vehicle's front contact, from x = 0 to x = L (its on-bridge
        record), over which the coupled frequencies are averaged (trapezoidal rule).

    Returns
    -------
    ndarray
        (n_modes,) Hz.

    Raises
    ------
    InputError
        Offsets of the wrong length, bad counts.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    >>> f = db.expected_identified_frequencies(bridge, db.SprungMass(1000.0, 170e3))
    >>> bool(f[0] > bridge.frequencies(1)[0])
    True
    """
    return coupled_crossing(bridge, vehicles, offsets, n_modes, n_positions).mean


def coupled_frequency_band(bridge: Bridge, vehicles: Vehicle | Sequence[Vehicle],
                           offsets: Sequence[float] | None = None, n_modes: int = 3,
                           n_positions: int = 41) -> tuple[np.ndarray, np.ndarray]:
    """The lowest and highest coupled bridge-like frequencies (Hz) during a crossing.

    The carrier of mode n sweeps through this band as the vehicle crosses; the peak of the
    record lies in it, to the record's resolution (the accepted band of an
    identification, driveby.analysis._methods).

    Parameters
    ----------
    bridge : Bridge
    vehicles : Vehicle or sequence of Vehicle
        Rear first.
    offsets : sequence of float, optional
        Front-contact offset (m) of each vehicle ahead of the rear one (default 0).
    n_modes : int
    n_positions : int
        Positions of the rear vehicle's front contact, from x = 0 to x = L, at which the
        coupled frequencies are evaluated.

    Returns
    -------
    low, high : ndarray
        (n_modes,) the lowest and highest coupled frequency of each mode (Hz).

    Raises
    ------
    InputError
        Offsets of the wrong length, bad counts.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    >>> low, high = db.analysis.coupled_frequency_band(bridge, db.SprungMass(1000.0, 170e3))
    >>> [round(float(low[0]), 3), round(float(high[0]), 3)]   # bare at the ends, up at midspan
    [3.829, 3.881]
    """
    along = coupled_crossing(bridge, vehicles, offsets, n_modes, n_positions)
    return along.low, along.high


@dataclass(frozen=True)
class CoupledCrossing:
    """The coupled bridge-like frequencies along a crossing.

    Attributes
    ----------
    positions : ndarray
        (n_positions,) the rear vehicle's front contact, from x = 0 to x = L (m).
    frequencies : ndarray
        (n_positions, n_modes) the coupled frequencies there (Hz).
    """

    positions: np.ndarray
    frequencies: np.ndarray

    @property
    def mean(self) -> np.ndarray:
        """(n_modes,) the trapezoidal mean over the crossing (uniform in time at constant
        speed), Hz: `expected_identified_frequencies`."""
        x = self.positions
        return np.trapezoid(self.frequencies, x, axis=0) / (x[-1] - x[0])

    @property
    def low(self) -> np.ndarray:
        """(n_modes,) the lowest value of each mode during the crossing (Hz)."""
        return self.frequencies.min(axis=0)

    @property
    def high(self) -> np.ndarray:
        """(n_modes,) the highest value of each mode during the crossing (Hz)."""
        return self.frequencies.max(axis=0)


def coupled_crossing(bridge: Bridge, vehicles: Vehicle | Sequence[Vehicle],
                     offsets: Sequence[float] | None = None, n_modes: int = 3,
                     n_positions: int = 41) -> CoupledCrossing:
    """The coupled frequencies at ``n_positions`` positions of a crossing (arguments as for
    `expected_identified_frequencies`): its mean and band in one evaluation."""
    fleet = convoy(vehicles)
    off = np.zeros(len(fleet)) if offsets is None else finite_array("offsets", offsets, ndim=1)
    if off.size != len(fleet):
        raise InputError(f"`offsets` must hold one value per vehicle ({len(fleet)}).")
    x = np.linspace(0.0, bridge.length, positive_int("n_positions", n_positions))
    pos = off[:, None] + x[None, :]
    return CoupledCrossing(x, coupled_frequencies(bridge, fleet, pos, n_modes))


def coupled_damping(bridge: Bridge, vehicles: Vehicle | Sequence[Vehicle], positions,
                    n_modes: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Damping ratios and damped frequencies of the bridge-like modes of the coupled system
    with the vehicles standing at ``positions`` (what a drive-by estimate of damping
    measures: the vehicle's dampers and mass change the bridge's).

    The damped coupled system (the undamped one of `coupled_frequencies` with the bridge's
    Rayleigh damping, the vehicles' internal dampers and the tyre dashpots c_j on
    a_j^T q - N_j^T q_b) is solved as a state-space eigenproblem; its mode n is the one
    whose bridge part is closest to the bare bridge's mode n.

    Parameters
    ----------
    bridge, vehicles, positions, n_modes
        As for `coupled_frequencies` (one configuration: ``positions`` (n_vehicles,)).

    Returns
    -------
    ratio, frequency : ndarray
        (n_modes,) damping ratios (fraction of critical) and damped frequencies (Hz).

    Raises
    ------
    InputError
        A bridge too large for the dense eigenproblem, positions of the wrong shape.
    """
    from scipy.linalg import eig, eigh

    fleet = convoy(vehicles)
    n = positive_int("n_modes", n_modes)
    xs = finite_array("positions", positions, ndim=1)
    if xs.size != len(fleet):
        raise InputError(f"`positions` must hold one value per vehicle ({len(fleet)}), got "
                         f"{xs.size}.")
    kb, mb, cb = bridge.matrices("flexural", sparse=True)
    nb = kb.shape[0]
    nv = sum(v.n_dof for v in fleet)
    if nb + nv > DENSE_EIGEN_LIMIT:
        raise InputError(f"coupled_damping solves a dense eigenproblem of {2 * (nb + nv)} "
                         f"states; at most {2 * DENSE_EIGEN_LIMIT} (use fewer elements).")
    size = nb + nv
    k = np.zeros((size, size))
    m = np.zeros((size, size))
    c = np.zeros((size, size))
    k[:nb, :nb], m[:nb, :nb], c[:nb, :nb] = kb.toarray(), mb.toarray(), cb.toarray()
    start = nb
    for v, x_front in zip(fleet, xs, strict=True):
        sl = slice(start, start + v.n_dof)
        m_v, c_v, k_v = v.internal_matrices()
        m[sl, sl], c[sl, sl], k[sl, sl] = m_v, c_v, k_v
        elem, nw, _, _ = bridge.shape_functions((x_front - v.contact_offsets)[:, None])
        for j in range(v.n_contacts):
            a = np.zeros(size)
            a[sl] = v.contact_attachment[j]
            if elem[j, 0] >= 0:
                dofs = bridge.element_dofs[elem[j, 0]]
                ok = dofs >= 0
                a[dofs[ok]] -= nw[j, 0][ok]
            k += v.contact_stiffness[j] * np.outer(a, a)
            c += v.contact_damping[j] * np.outer(a, a)
        start += v.n_dof
    _, phi = eigh(kb.toarray(), mb.toarray())
    phi = phi[:, :n]
    minv = np.linalg.inv(m)
    state = np.block([[np.zeros((size, size)), np.eye(size)], [-minv @ k, -minv @ c]])
    lam, vec = eig(state)
    keep = lam.imag > 0  # one of each conjugate pair
    lam, vec = lam[keep], vec[:size, keep]
    vb = vec[:nb]
    # modal assurance of each mode's bridge part (complex) with each bare mode
    mvb = mb.toarray() @ vb
    num = np.abs(phi.T @ mvb) ** 2
    den = np.real(np.einsum("ij,ij->j", np.conj(vb), mvb))[None, :]
    match = num / den
    ratio = np.zeros(n)
    freq = np.zeros(n)
    for i in range(n):
        j = int(np.argmax(match[i]))
        ratio[i] = -lam[j].real / abs(lam[j])
        freq[i] = lam[j].imag / (2 * np.pi)
    return ratio, freq
