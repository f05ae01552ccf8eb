"""Two-colouring of a graph from pairwise "same" / "opposite" relations.

Used twice in extraction: pseudo-signs of grid corners (two corners whose UDF gradients point
against each other lie on opposite sides of the surface) and orientation of faces (two faces that
traverse their shared edge in the same direction disagree). Around an opening of an open surface
the relations cannot all hold, so the colouring follows a maximum-confidence spanning forest:
every relation left unsatisfied is the least confident one on its cycle, and the seam where the
colouring breaks runs where the relations are weakest, not through the sheet.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, minimum_spanning_tree


class ParityError(ValueError):
    """The edges, relations or confidences given to propagate_parity do not fit together."""


_ID_RANGE = 2**27
"""Edge ids ride in the low bits of the spanning-tree weights (exact in float64 up to 2^53)."""
_LEVELS = 2**20
"""Confidence is quantised to this many steps above the id bits."""


def propagate_parity(
    n_nodes: int, edges: np.ndarray, flip: np.ndarray, confidence: np.ndarray
) -> np.ndarray:
    """Give every node a parity so that the most trusted relations hold.

    Each edge (a, b) says whether a and b should have the same parity (flip False) or opposite
    parities (flip True), trusted by its confidence. The relations of a maximum-confidence
    spanning forest are all satisfied; every other edge holds only if it agrees with them. One
    node of each connected piece gets parity False. Repeated edges keep their most confident copy.

    Args:
        n_nodes: number of nodes N.
        edges: (E, 2) int array of node pairs, a != b.
        flip: (E,) bool, True where the two ends should differ.
        confidence: (E,) float in [0, 1] (values outside are clipped), higher is more trusted.

    Returns:
        (N,) bool parity of every node.

    Raises:
        ParityError: mismatched shapes, indices out of range, self-loops, or non-finite
            confidence.
    """
    if not isinstance(n_nodes, int | np.integer) or n_nodes < 0:
        raise ParityError(f"n_nodes must be a non-negative integer, got {n_nodes!r}")
    edges = np.asarray(edges)
    flip = np.asarray(flip, dtype=bool)
    confidence = np.asarray(confidence, dtype=np.float64)
    if edges.ndim != 2 or edges.shape[1] != 2 or not np.issubdtype(edges.dtype, np.integer):
        raise ParityError(f"edges must be an (E, 2) integer array, got {edges.shape} {edges.dtype}")
    if flip.shape != (len(edges),) or confidence.shape != (len(edges),):
        raise ParityError(
            f"flip {flip.shape} and confidence {confidence.shape} must both have shape "
            f"({len(edges)},), one value per edge"
        )
    if len(edges) and (edges.min() < 0 or edges.max() >= n_nodes):
        raise ParityError(
            f"edge indices must lie in [0, {n_nodes}), got {edges.min()}..{edges.max()}"
        )
    if np.any(edges[:, 0] == edges[:, 1]):
        raise ParityError("edges must join two different nodes (a self-loop was given)")
    if not np.isfinite(confidence).all():
        raise ParityError("confidence must be finite")
    if len(edges) == 0:
        return np.zeros(n_nodes, dtype=bool)

    lo = np.minimum(edges[:, 0], edges[:, 1]).astype(np.int64)
    hi = np.maximum(edges[:, 0], edges[:, 1]).astype(np.int64)
    graph = _weighted_graph(n_nodes, lo, hi, confidence)
    if graph.nnz < len(edges):
        # Repeated edges were summed: keep the most confident copy of each and start again.
        keys = lo * n_nodes + hi
        order = np.lexsort((-confidence, keys))
        pick = order[np.r_[True, keys[order][1:] != keys[order][:-1]]]
        lo, hi, flip, confidence = lo[pick], hi[pick], flip[pick], confidence[pick]
        graph = _weighted_graph(n_nodes, lo, hi, confidence)
    tree = minimum_spanning_tree(graph).tocoo()
    tree_flip = flip[(tree.data.astype(np.int64) % _ID_RANGE)]

    # A virtual root joined to one node of every piece turns the forest into one tree.
    n_pieces, labels = connected_components(tree, directed=False)
    representatives = np.empty(n_pieces, dtype=np.int64)
    representatives[labels] = np.arange(n_nodes)  # any member of each piece will do
    root = n_nodes
    rows = np.r_[tree.row, np.full(len(representatives), root)]
    cols = np.r_[tree.col, representatives]
    forest = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_nodes + 1,) * 2).tocsr()
    _, parent = breadth_first_order(forest, root, directed=False, return_predecessors=True)
    parent[root] = root

    # Relation of every node to its parent, then pointer jumping: after step k each node knows
    # its parity relative to its 2^k-th ancestor, so log2(depth) vectorised steps reach the root.
    to_parent = np.zeros(n_nodes + 1, dtype=bool)
    # Each tree edge joins a node to its parent: whichever end has the other as parent.
    tail_is_child = parent[tree.col] == tree.row
    to_parent[np.where(tail_is_child, tree.col, tree.row)] = tree_flip
    ancestor = parent.copy()
    while np.any(ancestor != root):
        to_parent ^= to_parent[ancestor]
        ancestor = ancestor[ancestor]
    return to_parent[:n_nodes]



def _weighted_graph(
    n_nodes: int, lo: np.ndarray, hi: np.ndarray, confidence: np.ndarray
) -> csr_matrix:
    """CSR graph whose weight orders edges by confidence (most trusted smallest) and carries
    each edge's index: weight = (1 + round((1 - c) * _LEVELS)) * _ID_RANGE + index."""
    if len(lo) >= _ID_RANGE:
        raise ParityError(f"at most {_ID_RANGE - 1} edges are supported, got {len(lo)}")
    steps = np.rint((1.0 - np.clip(confidence, 0.0, 1.0)) * _LEVELS)
    weight = (1.0 + steps) * _ID_RANGE + np.arange(len(lo), dtype=np.float64)
    return coo_matrix((weight, (lo, hi)), shape=(n_nodes, n_nodes)).tocsr()
