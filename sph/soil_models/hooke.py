"""Jaumann-rate hypoelasticity in plane strain (paper Eq. 15): the elastic trial stress rate models share.

Tension positive; σ_yy kept out of plane with ε̇_yy = 0. A model that uses ``elastic_trial_rate`` packs
its constants with the shear modulus G and the bulk modulus K first (``prm[0]``, ``prm[1]``).
"""
from __future__ import annotations

from numba import prange

from sph._jit import njit
from sph.particles import PHASE_SOIL


@njit
def elastic_stress_rate(sxx, szz, sxz, syy, exx, ezz, exz, wxz, shear_mod, bulk_mod):
    """Trial dσ/dt: Jaumann spin terms + plane-strain Hooke (Eq. 15), the elastic part of Eq. 21."""
    ev = exx + ezz
    # Jaumann: σ^{αγ} ω^{βγ} + σ^{γβ} ω^{αγ} with ω^{xz} = wxz, ω^{zx} = -wxz
    third = ev / 3.0
    # elastic: 2G ė + K ε̇_kk δ  (ε̇_yy = 0, so ė_yy = -ε̇_kk/3)
    dsxx = 2.0 * sxz * wxz + 2.0 * shear_mod * (exx - third) + bulk_mod * ev
    dszz = -2.0 * sxz * wxz + 2.0 * shear_mod * (ezz - third) + bulk_mod * ev
    dsxz = (szz - sxx) * wxz + 2.0 * shear_mod * exz
    dsyy = -2.0 * shear_mod * third + bulk_mod * ev
    return dsxx, dszz, dsxz, dsyy


@njit(parallel=True)
def elastic_trial_rate(f, phase, isig, grad, prm, dsig):
    """``elastic_stress_rate`` of every soil particle from its velocity gradient into dsig[0:4]; returns their sum.

    grad[0:4] = (∂vx/∂x, ∂vx/∂z, ∂vz/∂x, ∂vz/∂z); strain rate ½(L + Lᵀ) (Eq. 16), spin ½(L − Lᵀ) (Eq. 17).
    """
    chk = 0.0
    for i in prange(phase.shape[0]):
        if phase[i] != PHASE_SOIL:
            continue
        lxz = grad[1, i]
        lzx = grad[2, i]
        d1, d2, d3, d4 = elastic_stress_rate(f[isig[0], i], f[isig[1], i], f[isig[2], i], f[isig[3], i],
                                             grad[0, i], grad[3, i], 0.5 * (lxz + lzx), 0.5 * (lxz - lzx),
                                             prm[0], prm[1])
        dsig[0, i] = d1
        dsig[1, i] = d2
        dsig[2, i] = d3
        dsig[3, i] = d4
        chk += d1 + d2 + d3 + d4
    return chk
