# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Flat agglomerative clusters of a few 3D points: `fcluster(linkage(...), t, 'distance')`.

Proposals and initialisation cluster the triangulated points of every joint, up to 28 calls
a frame on a few dozen points each. Measured on Shelf, scipy's public `linkage` and
`fcluster` spent most of their time validating their input and the linkage matrix (array
API dispatch, a `nunique` over the matrix), not clustering. The points here are finite by
construction (triangulation drops non-finite ones) and the linkage matrix is scipy's own,
so the same compiled routines the public functions end in are called directly: the same
labels. Where a scipy release lacks them, the public functions are used.
"""
import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import pdist

try:    # the routines scipy's linkage and fcluster call after their checks (scipy >= 1.0)
    from scipy.cluster import _hierarchy
    from scipy.cluster.hierarchy import _LINKAGE_METHODS
    _COMPILED = all(hasattr(_hierarchy, name) for name in
                    ('nn_chain', 'mst_single_linkage', 'fast_linkage', 'cluster_dist'))
except ImportError:     # pragma: no cover (depends on the scipy release)
    _hierarchy, _LINKAGE_METHODS, _COMPILED = None, {}, False

_NN_CHAIN = ('complete', 'average', 'weighted', 'ward')


def flat_clusters(points: np.ndarray, method: str, threshold: float,
                  compiled: bool = True) -> np.ndarray:
    """Cluster labels (N,) from 1 of finite points (N, D), N >= 2, cut at `threshold`.

    The labels of `fcluster(linkage(points, method), threshold, criterion='distance')`;
    `compiled=False` calls those public functions (the reference the tests compare with).
    """
    if not (compiled and _COMPILED and method in _LINKAGE_METHODS):
        return fcluster(linkage(points, method=method), threshold, criterion='distance')
    n = len(points)
    distances = pdist(np.asarray(points, np.float64), 'euclidean')
    if method == 'single':
        tree = _hierarchy.mst_single_linkage(distances, n)
    elif method in _NN_CHAIN:
        tree = _hierarchy.nn_chain(distances, n, _LINKAGE_METHODS[method])
    else:
        tree = _hierarchy.fast_linkage(distances, n, _LINKAGE_METHODS[method])
    labels = np.zeros(n, dtype='i')
    _hierarchy.cluster_dist(np.ascontiguousarray(tree, np.float64), labels, float(threshold),
                            int(n))
    return labels
