"""Kernels: ∫W = 1 in 2-D, F = W'/r matches a finite difference, lattice gradient moments (both kernels)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sph.kernels import kernel_f, kernel_w, lattice_gradient_factor, norm

KERNELS = ["cubic", "wendland"]


@pytest.mark.parametrize("kernel", KERNELS)
def test_normalisation_in_2d(kernel):
    # ∫ W dA = ∫0^2h W(r) 2πr dr by composite Simpson on a fine radial grid.
    h = 0.37
    r = np.linspace(0.0, 2.0 * h, 4001)
    y = kernel_w(r, h, kernel) * 2.0 * math.pi * r
    integral = (r[1] - r[0]) / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum())
    assert integral == pytest.approx(1.0, abs=1e-9)
    assert kernel_w(np.array([2.0 * h, 3.0 * h]), h, kernel) == pytest.approx([0.0, 0.0], abs=1e-15)


def test_cubic_spline_values_eq4():
    # Eq. 4 with α = 10/(7πh²): W(0) = α, W(h) = α/4, W(1.5h) = α (0.5)³/4.
    h = 0.5
    a = 10.0 / (7.0 * math.pi * h * h)
    assert norm("cubic", h) == pytest.approx(a)
    assert kernel_w(np.array([0.0, h, 1.5 * h]), h, "cubic") == pytest.approx([a, a / 4, a * 0.125 / 4])


@pytest.mark.parametrize("kernel", KERNELS)
def test_gradient_factor_is_derivative_over_r(kernel):
    h = 0.2
    r = np.linspace(0.01, 0.39, 77)
    e = 1e-6
    dwdr = (kernel_w(r + e, h, kernel) - kernel_w(r - e, h, kernel)) / (2 * e)
    assert kernel_f(r, h, kernel) * r == pytest.approx(dwdr, rel=1e-6, abs=1e-6 * np.abs(dwdr).max())


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("h_factor, tol", [(1.3, 0.03), (2.0, 0.002)])
def test_lattice_gradient_moments(kernel, h_factor, tol):
    # On an interior lattice point: Σ V_j ∇_i W_ij = 0 and Σ V_j (x_j - x_i) ⊗ ∇_i W_ij = I
    # (equivalently Σ V_j x_ij ⊗ ∇_i W_ij = -I), V_j = dx². The lattice sum differs from the
    # integral by a few per cent at h = 1.3 dx (Wendland 2.6 %, cubic 1.1 %) and converges as h/dx grows.
    dx = 0.01
    h = h_factor * dx
    x, z = (v.ravel() for v in np.meshgrid((np.arange(20) + 0.5) * dx, (np.arange(20) + 0.5) * dx))
    i = np.argmin((x - 10 * dx) ** 2 + (z - 10 * dx) ** 2)
    rx, rz = x[i] - x, z[i] - z
    f = kernel_f(np.hypot(rx, rz), h, kernel) * dx * dx
    gx, gz = rx * f, rz * f
    assert abs(gx.sum()) < 1e-10 / dx and abs(gz.sum()) < 1e-10 / dx
    moment = np.array([[(-rx * gx).sum(), (-rx * gz).sum()], [(-rz * gx).sum(), (-rz * gz).sum()]])
    assert moment == pytest.approx(np.eye(2), abs=tol)
    # the engine's ∇W scaled by sph.kernels.lattice_gradient_factor is exact on the lattice
    assert moment * lattice_gradient_factor(kernel, h_factor) == pytest.approx(np.eye(2), abs=1e-12)
    assert (kernel_w(np.hypot(rx, rz), h, kernel) * dx * dx).sum() == pytest.approx(1.0, abs=tol)
