"""Reference for the long-wave test: Peregrine's (1967) Boussinesq equations on a flat bed,

    eta_t + ((h + eta) u)_x = 0,    u_t + u u_x + g eta_x = (h^2 / 3) u_xxt,

solved pseudo-spectrally on the tank mirrored about its left wall (walls at x = 0 and x = L:
eta even, u odd, so a periodic domain of length 2 L) with classical RK4. Initial state: the
scene's water column at rest, eta = A for x < W (edge smoothed over ~1 cm), u = 0. The linear
dispersion, omega^2 = g h k^2 / (1 + (kh)^2 / 3), is within 2% of the exact g k tanh(kh) for
kh < 1: the waves of the column release (length ~1 m in h = 0.2 m) are well inside that.

Used to check that a measurement rule of tests/validation/test_long_wave_celerity.py is one
the physics obeys: for this release the crest of the leading hump still slows by dispersion
between the gauges (0.93-0.95 sqrt(g (h + a)), columns 0.05-0.15 m x 0.3 m), while the front
at half crest height runs at 0.98-1.00 sqrt(g (h + a)).
"""

from __future__ import annotations

import numpy as np

G = 9.81


def column_release(height, width, depth, length, t_end, gauges, n=1024, dt=4e-4, interval=0.01):
    """Gauge records eta(t) (m above still water) of a column ``height`` x ``width`` released at
    the left wall of a tank ``length`` long and ``depth`` deep; returns (times, records[t, gauge])."""
    m = 2 * n
    dx = 2 * length / m
    x = (np.arange(m) + 0.5) * dx - length
    k = 2 * np.pi * np.fft.fftfreq(m, dx)
    cut = np.exp(-36 * (np.abs(k) / np.abs(k).max()) ** 36)  # spectral filter against aliasing
    eta = np.real(np.fft.ifft(np.fft.fft(np.where(np.abs(x) < width, height, 0.0)) * np.exp(-(k * 0.01) ** 2)))
    u = np.zeros(m)
    inv_d = cut / (1 + (depth * k) ** 2 / 3)

    def ddx(f):
        return np.real(np.fft.ifft(1j * k * np.fft.fft(f)))

    def rhs(eta, u):
        d_eta = np.real(np.fft.ifft(np.fft.fft(-ddx((depth + eta) * u)) * cut))
        d_u = np.real(np.fft.ifft(np.fft.fft(-u * ddx(u) - G * ddx(eta)) * inv_d))
        return d_eta, d_u

    at = [int(np.argmin(np.abs(x - xg))) for xg in gauges]
    every = int(round(interval / dt))
    times, records = [], []
    for step in range(int(round(t_end / dt)) + 1):
        if step % every == 0:
            times.append(step * dt)
            records.append(eta[at].copy())
        k1 = rhs(eta, u)
        k2 = rhs(eta + 0.5 * dt * k1[0], u + 0.5 * dt * k1[1])
        k3 = rhs(eta + 0.5 * dt * k2[0], u + 0.5 * dt * k2[1])
        k4 = rhs(eta + dt * k3[0], u + dt * k3[1])
        eta = eta + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        u = u + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return np.asarray(times), np.asarray(records)
