"""Footprint regularisation: an exact binary MRF by graph cut, then one closed wall loop.

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 6, "Postprocessing of raw predictions".
Kolmogorov and Zabih, "What energy functions can be minimized via graph cuts?", PAMI 2004.
"""

from __future__ import annotations

from dataclasses import dataclass

import maxflow
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid import FOUR_CONNECTED, largest_component

# Edges to the right and to the top neighbour only: with ``symmetric=True`` every 4-neighbour pair
# gets exactly one undirected edge of capacity ``gamma_border``.
_RIGHT_AND_UP = np.array([[0, 0, 0], [0, 0, 1], [0, 1, 0]], dtype=np.float64)


@dataclass(frozen=True, slots=True)
class FootprintRegParams:
    """Weights of the footprint MRF (paper Sec. 6).

    Attributes
    ----------
    gamma_in_to_out : cost of labelling OUT a cell the network predicted IN (paper: 4).
    gamma_out_to_in : cost of labelling IN a cell the network predicted OUT (paper: 1).
    gamma_border : Potts cost of every 4-neighbour pair with different labels (paper: 2).
    """

    gamma_in_to_out: float = 4.0
    gamma_out_to_in: float = 1.0
    gamma_border: float = 2.0

    def __post_init__(self) -> None:
        for name in ("gamma_in_to_out", "gamma_out_to_in", "gamma_border"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidInputError(f"{name}={v}; it must be a finite number >= 0")


def _prediction(pred: NDArray[np.generic]) -> NDArray[np.float64]:
    """The prediction as an (n, n) float64 probability of IN, validated."""
    a = np.asarray(pred)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InvalidInputError(f"pred has shape {a.shape}, expected a square (n, n)")
    if a.dtype == np.bool_:
        return a.astype(np.float64)
    if not np.issubdtype(a.dtype, np.number):
        raise InvalidInputError(f"pred has dtype {a.dtype}; pass a bool mask or probabilities in [0, 1]")
    p = a.astype(np.float64)
    if not np.all(np.isfinite(p)) or p.min(initial=0.0) < 0.0 or p.max(initial=0.0) > 1.0:
        raise InvalidInputError("pred holds values outside [0, 1] (or NaN); pass probabilities of IN")
    return p


def footprint_unary_costs(
    pred: NDArray[np.generic], params: FootprintRegParams = FootprintRegParams()
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The data term of the footprint MRF.

    For a probability ``p`` of IN (a hard mask is ``p`` in {0, 1}) the unary costs are the paper's
    swap penalties weighted by the probability of the label being swapped away from::

        cost_out = gamma_in_to_out * p          # labelling OUT what is IN with probability p
        cost_in  = gamma_out_to_in * (1 - p)    # labelling IN what is OUT with probability 1 - p

    With the paper's gammas a cell on its own is indifferent at ``p = 0.2`` (``4 p = 1 - p``): like the
    hard-label costs, the data term leans towards IN, so shrinking costs more than growing.

    Parameters
    ----------
    pred : (n, n) bool mask or float probabilities of IN in [0, 1].
    params : the MRF weights.

    Returns
    -------
    cost_in : (n, n) float64, cost of labelling each cell IN.
    cost_out : (n, n) float64, cost of labelling each cell OUT.

    Examples
    --------
    >>> import numpy as np
    >>> cin, cout = footprint_unary_costs(np.array([[True, False], [False, False]]))
    >>> cin.tolist(), cout.tolist()
    ([[0.0, 1.0], [1.0, 1.0]], [[4.0, 0.0], [0.0, 0.0]])
    """
    p = _prediction(pred)
    return params.gamma_out_to_in * (1.0 - p), params.gamma_in_to_out * p


def graph_cut_labels(
    cost_in: NDArray[np.floating], cost_out: NDArray[np.floating], gamma_border: float
) -> NDArray[np.bool_]:
    """The exact minimiser of a binary Potts MRF on the 4-connected grid, by one s-t min cut.

    Minimises ``sum_c cost(c, L_c) + gamma_border * #{4-neighbour pairs (c, d) with L_c != L_d}``
    (Kolmogorov and Zabih 2004: the Potts term is submodular, so the cut is a global optimum).
    Among several minimisers one is returned.

    Parameters
    ----------
    cost_in : (h, w) float, finite, >= 0; cost of labelling each cell IN.
    cost_out : (h, w) float, finite, >= 0; cost of labelling each cell OUT.
    gamma_border : float >= 0, cost of every neighbour pair with different labels.

    Returns
    -------
    (h, w) bool, True = IN.

    Examples
    --------
    >>> import numpy as np
    >>> graph_cut_labels(np.zeros((1, 3)), np.array([[4.0, 0.0, 4.0]]), 2.0).tolist()
    [[True, True, True]]
    """
    cin = np.asarray(cost_in, dtype=np.float64)
    cout = np.asarray(cost_out, dtype=np.float64)
    if cin.ndim != 2 or cin.shape != cout.shape:
        raise InvalidInputError(
            f"cost_in has shape {cin.shape} and cost_out {cout.shape}; expected the same (h, w)"
        )
    for name, c in (("cost_in", cin), ("cost_out", cout)):
        if not np.all(np.isfinite(c)) or c.min(initial=0.0) < 0.0:
            raise InvalidInputError(f"{name} must be finite and >= 0")
    if not (np.isfinite(gamma_border) and gamma_border >= 0):
        raise InvalidInputError(f"gamma_border={gamma_border}; it must be a finite number >= 0")
    if cin.size == 0:
        return np.zeros(cin.shape, dtype=bool)
    g = maxflow.Graph[float]()
    nodes = g.add_grid_nodes(cin.shape)
    if gamma_border > 0:
        g.add_grid_edges(nodes, weights=float(gamma_border), structure=_RIGHT_AND_UP, symmetric=True)
    # A node on the sink side (True) has its source edge cut, so it pays the source capacity.
    g.add_grid_tedges(nodes, cin, cout)
    g.maxflow()
    return np.asarray(g.get_grid_segments(nodes), dtype=bool)


def mrf_energy(
    labels: NDArray[np.bool_], pred: NDArray[np.generic], params: FootprintRegParams = FootprintRegParams()
) -> float:
    """The footprint MRF energy of a labelling.

    Parameters
    ----------
    labels : (n, n) bool, True = IN.
    pred : (n, n) bool mask or float probabilities of IN (see :func:`footprint_unary_costs`).
    params : the MRF weights.

    Returns
    -------
    float, data term plus ``gamma_border`` times the number of 4-neighbour pairs with different labels
    (the grid border itself costs nothing).

    Examples
    --------
    >>> import numpy as np
    >>> mrf_energy(np.zeros((2, 2), bool), np.array([[True, False], [False, False]]))
    4.0
    """
    lab = np.asarray(labels, dtype=bool)
    cost_in, cost_out = footprint_unary_costs(pred, params)
    if lab.shape != cost_in.shape:
        raise InvalidInputError(f"labels has shape {lab.shape}, expected {cost_in.shape} like pred")
    data = float(np.where(lab, cost_in, cost_out).sum())
    cuts = int(np.count_nonzero(lab[1:] != lab[:-1]) + np.count_nonzero(lab[:, 1:] != lab[:, :-1]))
    return data + params.gamma_border * cuts


def _bridge_diagonals(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Join 4-components that touch only at a corner by switching one of the two gap cells IN.

    Of the two OUT cells of the 2 x 2 window, the one with more IN cells among its 8 neighbours is
    taken (ties: the lower row, i.e. the first in row-major order). One bridge per pass, the first
    window in row-major order; repeated until no two different 4-components touch diagonally.
    """
    out = mask.copy()
    eight = np.ones((3, 3), dtype=np.int64)
    while True:
        labels, _ = ndimage.label(out, structure=FOUR_CONNECTED)
        a, b = labels[:-1, :-1], labels[:-1, 1:]  # (i, j), (i, j+1)
        c, d = labels[1:, :-1], labels[1:, 1:]  # (i+1, j), (i+1, j+1)
        # "slash": (i, j) and (i+1, j+1) IN, the other two OUT; "back": the anti-diagonal pair IN.
        slash = (a > 0) & (d > 0) & (a != d) & (b == 0) & (c == 0)
        back = (b > 0) & (c > 0) & (b != c) & (a == 0) & (d == 0)
        windows = np.argwhere(slash | back)
        if windows.size == 0:
            return out
        i, j = (int(v) for v in windows[0])
        if slash[i, j]:
            p, q = (i, j + 1), (i + 1, j)
        else:
            p, q = (i, j), (i + 1, j + 1)
        support = ndimage.convolve(out.astype(np.int64), eight, mode="constant")
        out[p if (support[p], -p[0]) >= (support[q], -q[0]) else q] = True


def close_wall_loop(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Make a footprint whose boundary is one closed, simple wall loop.

    Steps, in order:

    1. Diagonal gaps: two 4-components that touch only at a cell corner are joined by switching one
       of the two OUT cells of that 2 x 2 window IN (the one with more IN 8-neighbours; ties: the
       lower row). Repeated until no two components touch diagonally.
    2. The largest 4-connected component is kept (ties: the first in row-major order); everything
       else is dropped.
    3. Holes are filled, with the background 4-connected: an OUT region that reaches the grid border
       only through corners is a hole too. This also removes every remaining diagonal pinch, since
       the background cell enclosed by a pinch of a single 4-component cannot reach the border.

    One-cell-wide necks (a corridor or protrusion one cell wide) are kept as they are: they are
    4-connected, the loop passes along both sides one cell apart and stays simple, and whether such a
    neck is worth its border cost is the MRF's decision, not this function's.

    Parameters
    ----------
    mask : (n, n) bool, a footprint (True = IN).

    Returns
    -------
    (n, n) bool, 4-connected, without holes, with no diagonal pinch; ``extract_boundary_loop`` of it
    runs along every one of its wall segments.

    Raises
    ------
    EmptyGeometryError
        If the mask has no IN cell.

    Examples
    --------
    >>> import numpy as np
    >>> m = np.array([[1, 0, 0], [0, 1, 1], [0, 1, 1]], dtype=bool)
    >>> close_wall_loop(m).astype(int).tolist()
    [[1, 1, 0], [0, 1, 1], [0, 1, 1]]
    """
    a = np.asarray(mask)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InvalidInputError(f"mask has shape {a.shape}, expected a square (n, n)")
    a = a.astype(bool)
    if not a.any():
        raise EmptyGeometryError("the footprint mask has no IN cell; there is no wall loop to close")
    joined = _bridge_diagonals(a)
    comp = largest_component(joined)
    return np.asarray(ndimage.binary_fill_holes(comp, structure=FOUR_CONNECTED), dtype=bool)


def regularise_footprint(
    pred: NDArray[np.generic], params: FootprintRegParams = FootprintRegParams()
) -> NDArray[np.bool_]:
    """Regularise a predicted interior map: exact MRF minimum, then one closed wall loop.

    The energy (paper Sec. 6) is ``sum_c D_c(L_c) + gamma_border * #{4-neighbour pairs, L differs}``
    with the data term of :func:`footprint_unary_costs`; it is minimised exactly by
    :func:`graph_cut_labels` (the paper used an integer program; the optimum is the same). The
    minimiser is then passed through :func:`close_wall_loop`.

    Parameters
    ----------
    pred : (n, n) bool mask or float probabilities of IN in [0, 1].
    params : the MRF weights.

    Returns
    -------
    (n, n) bool, the regularised footprint (True = IN).

    Raises
    ------
    EmptyGeometryError
        If ``pred`` has no cell with a positive probability of IN, or the optimum labels every cell OUT.
    """
    p = _prediction(pred)
    if not np.any(p > 0):
        raise EmptyGeometryError(
            "the predicted interior map is empty (no cell predicted IN); nothing to regularise"
        )
    cost_in, cost_out = footprint_unary_costs(p, params)
    labels = graph_cut_labels(cost_in, cost_out, params.gamma_border)
    if not labels.any():
        raise EmptyGeometryError(
            "the footprint MRF labels every cell OUT: the predicted interior is too small or too "
            "uncertain to keep (lower gamma_border or raise gamma_in_to_out)"
        )
    return close_wall_loop(labels)
