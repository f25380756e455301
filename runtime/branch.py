"""Branch-aware interpolation of a table, the one implementation behind the flights'
guidance and :func:`eclimb.lookup` (docs/method.md: Flying a mission).

Two stages, both compiled kernels:

* **At a fuel-volume weight K** (:func:`resolve_node`): a node's value on each of its two
  stored maxima, interpolated linearly between the two K nodes around K on the maximum
  that lies on the same stretch of path (counted by the jumps below the node, with the
  jump energies interpolated in K, :func:`jump_energies_at_k`); labels (throttles, active
  constraint) from the nearer K node. :func:`~eclimb.runtime.guide.resolve_guide` runs it
  at every node, once per flight K; :func:`lookup_points` at the nodes around each query.
* **Between the nodes** in E and 1/m: node by node, the maximum on the query's stretch of
  path (:func:`~eclimb.runtime.guidance.node_branch`), never across a jump. A flight's
  :func:`~eclimb.runtime.guidance.guide_at` interpolates bilinearly on the nodes resolved
  at its K; :func:`lookup_points` does the same with ``cubic=False`` (then it is the
  flight's guidance, variable for variable). With ``cubic=True`` it interpolates on each
  of the two K nodes around K and then linearly in K: cubic in E along each mass node's
  column where its four nodes hold the query's maximum with one label (else linear,
  extrapolated from the side that holds it), then cubic in 1/m across four columns that
  agree (else linear) (:func:`_cubic_point`).
"""

from __future__ import annotations

import math

import numpy as np

from .guidance import _PA, _PR, _VALID, Guide, _bits, _cell, _query_slots, jump_between, node_branch
from .jit import jit, kernel
from .schema import LABELS

__all__ = ["k_cell", "jump_energies_at_k", "resolve_node", "resolve_nodes", "lookup_points", "LABEL_VARIABLES"]

#: Variables taken from a node as they are (the nearer K node, the heaviest-weighted
#: node in E and m), never averaged: the schema's labels but ``valid``, which a node's
#: resolution sets itself.
LABEL_VARIABLES = tuple(name for name in LABELS if name != "valid")

_FLOAT_MAX = np.finfo(np.float64).max


@kernel
def k_cell(Ks, K):
    """The K nodes around K and the weight of the upper one: (ka, kb, wk), wk in [0, 1]
    (a table with one K node: (0, 0, 0.0))."""
    if Ks.shape[0] == 1:
        return 0, 0, 0.0
    ka, _ = _cell(Ks, K)
    kb = ka + 1
    return ka, kb, min(max((K - Ks[ka]) / (Ks[kb] - Ks[ka]), 0.0), 1.0)


@kernel
def jump_energies_at_k(jE, ka, kb, wk, out):
    """Every jump's Ē at K (:func:`~eclimb.runtime.guidance.jump_between` of the two K
    nodes), ``jE`` (n_s, n_m, n_k) into ``out`` (n_s, n_m). [m]"""
    for s in range(jE.shape[0]):
        for j in range(jE.shape[1]):
            out[s, j] = jump_between(jE[s, j, ka], jE[s, j, kb], wk)


@kernel
def resolve_node(raw, is_label, jE, energy, i, j, ka, kb, wk, out, oi, oj):
    """Node (energy i, mass j) of the table at K, written to ``out[:, :, oi, oj]``.

    Parameters
    ----------
    raw : ndarray, shape (n_var, 2, n_e, n_m, n_k)
        The table's variables per stored maximum (``valid`` at index ``_VALID`` and
        ``pi_a`` at ``_PA``, as :data:`~eclimb.runtime.guidance.GUIDE_VARIABLES`).
    is_label : ndarray of bool, shape (n_var,)
        Variables taken from the nearer K node (:data:`LABEL_VARIABLES`).
    jE : ndarray, shape (n_s, n_m, n_k)
        Jump energies (NaN: none). [m]
    energy : ndarray, shape (n_e,)
    i, j, ka, kb : int
        Node, and the K nodes around K (equal for a table of one K node).
    wk : float
        Weight of K node kb.
    out : ndarray, shape (n_var, 2, ...)
        Receives each variable on each maximum: 0 the one on the stretch of path K's
        jump energies put the node on, 1 the other; 0.0 where none (``valid`` 0).
    """
    near = kb if wk >= 0.5 else ka
    n_var = raw.shape[0]
    target = 0  # jumps at K at or below the node's energy
    for s in range(jE.shape[0]):
        e = jump_between(jE[s, j, ka], jE[s, j, kb], wk)
        if not math.isnan(e) and e <= energy[i]:
            target += 1
    for b in range(2):
        for v in range(n_var):
            out[v, b, oi, oj] = math.nan if is_label[v] else 0.0
        wsum = 0.0
        for step in range(2):
            k = ka if step == 0 else kb
            w = 1.0 - wk if step == 0 else wk
            if w == 0.0 and k != near:
                continue
            below = 0
            for s in range(jE.shape[0]):
                e = jE[s, j, k]
                if not math.isnan(e) and e <= energy[i]:
                    below += 1
            d = abs(target - below)
            src = b if d == 0 else 1 - b  # which stored maximum of K node k is ours
            usable = d <= 1 and raw[_VALID, src, i, j, k] > 0.0
            for v in range(n_var):
                x = raw[v, src, i, j, k]
                if is_label[v]:
                    if k == near:
                        out[v, b, oi, oj] = x if usable else math.nan
                elif usable:
                    out[v, b, oi, oj] += w * x
            if usable:
                wsum += w
        ok = wsum > 0.0
        for v in range(n_var):
            if not is_label[v]:
                out[v, b, oi, oj] = out[v, b, oi, oj] / wsum if ok else math.nan
        out[_VALID, b, oi, oj] = 1.0 if ok and not math.isnan(out[_PA, b, oi, oj]) else 0.0
        for v in range(n_var):  # as numpy.nan_to_num
            x = out[v, b, oi, oj]
            if math.isnan(x):
                out[v, b, oi, oj] = 0.0
            elif math.isinf(x):
                out[v, b, oi, oj] = _FLOAT_MAX if x > 0.0 else -_FLOAT_MAX


@kernel
def resolve_nodes(raw, is_label, jE, energy, ka, kb, wk, out):
    """:func:`resolve_node` at every node, into ``out`` (n_var, 2, n_e, n_m) with the
    mass axis reversed (a :class:`~eclimb.runtime.guidance.Guide`'s 1/m increases)."""
    n_m = raw.shape[3]
    for i in range(raw.shape[2]):
        for j in range(n_m):
            resolve_node(raw, is_label, jE, energy, i, j, ka, kb, wk, out, i, n_m - 1 - j)


@kernel
def _lagrange_s(x, nodes, n, a):
    """Weight of node a of the first n ``nodes`` in the Lagrange polynomial at x."""
    w = 1.0
    for c in range(n):
        if c != a:
            w *= (x - nodes[c]) / (nodes[a] - nodes[c])
    return w


@kernel
def _label_of(st, is_label, br, a, b, k):
    """The k-th label variable of node (a, b) on maximum br."""
    n = 0
    for v in range(st.values.shape[0]):
        if is_label[v]:
            if n == k:
                return st.values[v, br, a, b]
            n += 1
    return math.nan


@kernel
def _cubic_point(st, is_label, E, q, ia, jb, we, wm, q_exist, q_below, col, col_ok, col_label, wE, wM, out, p,
                 one_vertex):
    """The cubic of :func:`lookup_points` at one query, on its nodes ``st`` (a Guide):
    in E along each mass node's column, cubic on the column's 4 nodes where all hold the
    query's maximum with one label, else linear on the query's cell (extrapolated from
    the side that has the maximum where the other does not); then in 1/m across the
    columns, cubic where all 4 columns hold it with one label at E, else linear between
    the two around the query (renormalised over those that hold it). Labels from the
    nearest node. ``st`` is the table at one K node (``st.jump_E`` its jumps), the query's
    jump masks those at its own K. Writes ``out[:, p]`` (left alone where no node holds
    the query's maximum) and ``one_vertex[p]``."""
    n_var = st.values.shape[0]
    se = st.energy.shape[0]
    sm = st.inv_mass.shape[0]
    n_lab = col_label.shape[0]
    if se == 4:
        for a in range(se):
            wE[a] = _lagrange_s(E, st.energy, se, a)
    vertex_seen = math.nan
    one = True
    for b in range(sm):
        col_ok[b] = False
        for v in range(n_var):
            col[v, b] = math.nan
        for k in range(col_label.shape[0]):
            col_label[k, b] = math.nan
        br_a = node_branch(st, ia, b, q_exist, q_below)
        br_b = node_branch(st, ia + 1, b, q_exist, q_below)
        if br_a < 0 and br_b < 0:
            continue
        col_ok[b] = True
        # the column's label: the nearer of the cell's two nodes that holds the maximum
        near_a = (we < 0.5 and br_a >= 0) or br_b < 0
        na, nbr = (ia, br_a) if near_a else (ia + 1, br_b)
        for k in range(n_lab):
            col_label[k, b] = _label_of(st, is_label, nbr, na, b, k)
        # every node of the column on the query's maximum, with one label: the cubic
        full = se == 4
        if full:
            for a in range(se):
                br = node_branch(st, a, b, q_exist, q_below)
                if br < 0:
                    full = False
                    break
                for k in range(n_lab):
                    if _label_of(st, is_label, br, a, b, k) != col_label[k, b]:
                        full = False
                if not full:
                    break
        for v in range(n_var):
            if is_label[v]:
                col[v, b] = st.values[v, nbr, na, b]
            elif full:
                x = 0.0
                for a in range(se):
                    x += wE[a] * st.values[v, node_branch(st, a, b, q_exist, q_below), a, b]
                col[v, b] = x
            elif br_a >= 0 and br_b >= 0:
                v0 = st.values[v, br_a, ia, b]
                col[v, b] = v0 + we * (st.values[v, br_b, ia + 1, b] - v0)
            else:  # one end lacks the maximum: extrapolate from the side that has it
                if br_a >= 0:
                    i0, i1, b0, b1 = ia, ia - 1, br_a, node_branch(st, ia - 1, b, q_exist, q_below) if ia > 0 else -1
                else:
                    i0, i1, b0, b1 = ia + 1, ia + 2, br_b, \
                        node_branch(st, ia + 2, b, q_exist, q_below) if ia + 2 < se else -1
                x0 = st.values[v, b0, i0, b]
                slope = 0.0
                if b1 >= 0:
                    slope = (st.values[v, b1, i1, b] - x0) / (st.energy[i1] - st.energy[i0])
                col[v, b] = x0 + slope * (E - st.energy[i0])
        # the vertex of the column's two cell nodes (the ratio P/Phi needs one)
        for a in range(2):
            br = br_a if a == 0 else br_b
            if br >= 0 and (we != 1.0 if a == 0 else we != 0.0):
                vx = 2.0 * _label_of(st, is_label, br, ia + a, b, 0) + _label_of(st, is_label, br, ia + a, b, 1)
                if math.isnan(vertex_seen):
                    vertex_seen = vx
                elif vx != vertex_seen:
                    one = False
    # across the columns, in 1/m
    all4 = sm == 4
    if all4:
        for b in range(sm):
            if not col_ok[b]:
                all4 = False
                break
            for k in range(n_lab):
                if col_label[k, b] != col_label[k, 0]:
                    all4 = False
    if all4:
        for b in range(sm):
            wM[b] = _lagrange_s(q, st.inv_mass, sm, b)
    else:
        for b in range(sm):
            wM[b] = 0.0
        if sm == 1:
            wM[0] = 1.0
        else:
            wM[jb] = 1.0 - wm
            wM[jb + 1] = wm
    total = 0.0
    best = -1.0
    bb = -1
    for b in range(sm):
        if col_ok[b] and wM[b] != 0.0:
            total += wM[b]
            if abs(wM[b]) > best:
                best = abs(wM[b])
                bb = b
    if bb < 0:  # only columns of zero weight hold the maximum: the nearest of them
        for b in range(sm):
            if col_ok[b] and (bb < 0 or abs(b - (jb + wm)) < abs(bb - (jb + wm))):
                bb = b
        if bb < 0:
            return
        total = 0.0
    for v in range(n_var):
        if is_label[v]:
            out[v, p] = col[v, bb]
        elif total == 0.0:
            out[v, p] = col[v, bb]
        else:
            x = 0.0
            for b in range(sm):
                if col_ok[b] and wM[b] != 0.0:
                    x += wM[b] * col[v, b]
            out[v, p] = x / total if not all4 else x
    one_vertex[p] = one


@jit
def lookup_points(raw, is_label, jE, energy, inv_mass, Ks, E, m, K, cubic, out, below, one_vertex):
    """The table at points (E, m, K) by the two stages of this module.

    ``raw``, ``is_label``, ``jE``, ``energy`` as :func:`resolve_node`; ``inv_mass`` the
    table's 1/m nodes increasing (its masses reversed), ``Ks`` its K nodes. Writes, per
    point p, ``out[:, p]`` (every variable; NaN where no node holds the query's maximum),
    ``below[p]`` (the jumps below E on the query's path) and ``one_vertex[p]`` (whether
    the nodes used share the throttle vertex)."""
    n_var = raw.shape[0]
    n_e, n_m, n_s = energy.shape[0], inv_mass.shape[0], jE.shape[0]
    se = min(4, n_e) if cubic else 2
    sm = min(4, n_m) if cubic else 2
    if n_m == 1:
        sm = 1
    # the nodes around a query, resolved at its K, as a Guide of se x sm nodes
    st_energy = np.empty(se)
    st_inv = np.empty(sm)
    st_values = np.zeros((n_var, 2, se, sm))
    st_jE = np.empty((n_s, sm))
    st = Guide(st_energy, st_inv, st_values, st_jE, np.zeros((n_s, sm), np.int64), np.zeros((n_s, sm, 4)))
    wE = np.empty(4)
    wM = np.empty(4)
    acc = np.empty(n_var)
    col = np.empty((n_var, sm))  # the cubic's columns: each mass node's value at E
    col_ok = np.empty(sm, np.bool_)
    n_lab = 0
    for v in range(n_var):
        if is_label[v]:
            n_lab += 1
    col_label = np.empty((n_lab, sm))  # the labels (LABEL_VARIABLES) of each column at E
    st_jK = np.empty((n_s, sm))  # the cubic's: the jumps of the K node being interpolated on
    st_k = Guide(st_energy, st_inv, st_values, st_jK, st.jump_kind, st.pairs)
    per_k = np.empty((n_var, 2))  # the cubic's result on each K node
    one_k = np.empty(2, np.bool_)
    for p in range(E.shape[0]):
        for v in range(n_var):
            out[v, p] = math.nan
        below[p] = 0
        one_vertex[p] = False
        ka, kb, wk = k_cell(Ks, K[p])
        i, _ = _cell(energy, E[p])
        i0 = min(max(i - 1, 0), n_e - se) if se > 2 else i
        q = 1.0 / m[p]
        jg = 0
        if n_m > 1:
            jg, _ = _cell(inv_mass, q)
        j0 = min(max(jg - 1, 0), n_m - sm) if sm > 2 else jg
        for a in range(se):
            st_energy[a] = energy[i0 + a]
        for b in range(sm):
            jt = n_m - 1 - (j0 + b)  # the table's mass index
            st_inv[b] = inv_mass[j0 + b]
            for s in range(n_s):
                st_jE[s, b] = jump_between(jE[s, jt, ka], jE[s, jt, kb], wk)
            if not cubic:
                for a in range(se):
                    resolve_node(raw, is_label, jE, energy, i0 + a, jt, ka, kb, wk, st_values, a, b)
        # the query's cell among those nodes, and its jump masks
        ia = i - i0
        jb = jg - j0
        we = min(max((E[p] - st_energy[ia]) / (st_energy[ia + 1] - st_energy[ia]), 0.0), 1.0)
        wm = 0.0
        if sm > 1:
            wm = min(max((q - st_inv[jb]) / (st_inv[jb + 1] - st_inv[jb]), 0.0), 1.0)
        q_exist, q_below = (0, 0)
        if sm > 1:
            q_exist, q_below = _query_slots(st, E[p], jb, wm, 0)
        else:  # one mass node: the jumps there
            for s in range(n_s):
                if not math.isnan(st_jE[s, 0]):
                    q_exist |= 1 << s
                    if st_jE[s, 0] <= E[p]:
                        q_below |= 1 << s
        below[p] = _bits(q_below)
        if cubic:
            # on each of the two K nodes, then linear in K (renormalised where one has no
            # maximum on the query's stretch), with the query's jump masks at its own K
            for c in range(2):
                kk = ka if c == 0 else kb
                for v in range(n_var):
                    per_k[v, c] = math.nan
                one_k[c] = True
                if (wk if c == 1 else 1.0 - wk) == 0.0:
                    continue
                for b in range(sm):
                    jt = n_m - 1 - (j0 + b)
                    for s in range(n_s):
                        st_jK[s, b] = jE[s, jt, kk]
                    for a in range(se):
                        resolve_node(raw, is_label, jE, energy, i0 + a, jt, kk, kk, 0.0, st_values, a, b)
                _cubic_point(st_k, is_label, E[p], q, ia, jb, we, wm, q_exist, q_below, col, col_ok, col_label, wE,
                             wM, per_k, c, one_k)
            have_a = not math.isnan(per_k[_VALID, 0])
            have_b = not math.isnan(per_k[_VALID, 1])
            if not (have_a or have_b):
                continue
            wa = 1.0 - wk if have_a else 0.0
            wb = wk if have_b else 0.0
            near = 1 if (wk >= 0.5 and have_b) or not have_a else 0
            for v in range(n_var):
                if is_label[v]:
                    out[v, p] = per_k[v, near]
                elif have_a and have_b:
                    out[v, p] = wa * per_k[v, 0] + wb * per_k[v, 1]
                else:
                    out[v, p] = per_k[v, near]
            one_vertex[p] = one_k[0] and one_k[1] and (not (have_a and have_b) or (
                per_k[_PA, 0] == per_k[_PA, 1] and per_k[_PR, 0] == per_k[_PR, 1]))
            continue
        # bilinear on the query's cell, as the flights' guide_at
        for v in range(n_var):
            acc[v] = 0.0
        wsum = 0.0
        best_w = -1.0
        bi, bj, bbr = 0, 0, 0
        first_pa, first_pr = math.nan, math.nan
        same_vertex = True
        for a in range(2):
            for b in range(2 if sm > 1 else 1):
                ii = ia + a
                jj = jb + b
                br = node_branch(st, ii, jj, q_exist, q_below)
                if br < 0:
                    continue
                wa = we if a == 1 else 1.0 - we
                wb = (wm if b == 1 else 1.0 - wm) if sm > 1 else 1.0
                w = wa * wb
                for v in range(n_var):
                    if not is_label[v]:
                        acc[v] += w * st_values[v, br, ii, jj]
                wsum += w
                if w > 0.0:
                    if math.isnan(first_pa):
                        first_pa, first_pr = st_values[_PA, br, ii, jj], st_values[_PR, br, ii, jj]
                    elif st_values[_PA, br, ii, jj] != first_pa or st_values[_PR, br, ii, jj] != first_pr:
                        same_vertex = False
                if w > best_w:
                    best_w = w
                    bi, bj, bbr = ii, jj, br
        if best_w < 0.0:
            continue
        for v in range(n_var):
            if is_label[v]:
                out[v, p] = st_values[v, bbr, bi, bj]
            elif wsum > 0.0:
                out[v, p] = acc[v] / wsum
            else:  # only nodes of zero weight: the first of them
                out[v, p] = st_values[v, bbr, bi, bj]
        one_vertex[p] = same_vertex
    return out

