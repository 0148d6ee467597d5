"""Figure of ``shipland sea``: the input wave spectrum against the periodogram of the generated
sea, and the spectra of the deck's motion over the encounter frequency.

Built as a :class:`matplotlib.figure.Figure` directly (no pyplot state, no GUI backend)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from scipy import signal

from shipland.ship.sea import DeckMotion, SeaComponents, deck_motion
from shipland.ship.spectra import wave_spectrum


def _welch(x: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided spectral density over the angular frequency (unit^2 s/rad)."""
    nperseg = int(min(x.size, max(256, 2 ** int(math.log2(max(x.size // 8, 256))))))
    freq_hz, density_hz = signal.welch(x - np.mean(x), fs=rate_hz, nperseg=nperseg)
    return 2.0 * math.pi * freq_hz, density_hz / (2.0 * math.pi)


def plot_sea_spectra(cfg, components: SeaComponents, motion: DeckMotion) -> Figure:
    """Left: the input spectrum of each wave system and their sum against the Welch periodogram
    of the elevation at a fixed point of the generated sea; right: the periodograms of the
    deck's roll, pitch (deg^2 s/rad) and heave (m^2 s/rad) over the encounter frequency."""
    spec = cfg.ship.spectral
    t = motion.time_s
    rate = 1.0 / float(t[1] - t[0])
    fixed = deck_motion(components, t, speed_mps=0.0, lever_arm_m=(0.0, 0.0, 0.0))
    omega = np.linspace(0.05, 3.0, 2000)
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax_wave, ax_deck = fig.subplots(1, 2)
    total = np.zeros_like(omega)
    for label, system in (("wind sea", spec.wind_sea), ("swell", spec.swell)):
        if system is None:
            continue
        s = wave_spectrum(system.spectrum, omega, system.hs_m, system.tp_s, system.gamma)
        total += s
        ax_wave.plot(omega, s, lw=1.0, ls="--", label=f"{label}: {system.spectrum}, "
                     f"Hs {system.hs_m:g} m, Tp {system.tp_s:g} s")
    ax_wave.plot(omega, total, color="k", lw=1.6, label="input spectrum")
    w, p = _welch(fixed.wave_elevation_m, rate)
    keep = (w >= omega[0]) & (w <= omega[-1])
    ax_wave.plot(w[keep], p[keep], color="C3", lw=1.0, alpha=0.8,
                 label=f"periodogram of the sea ({components.omega_radps.size} components)")
    ax_wave.set_xlabel("wave frequency $\\omega$ (rad/s)")
    ax_wave.set_ylabel("$S(\\omega)$ (m$^2$ s/rad)")
    ax_wave.set_title("wave elevation at a fixed point")
    ax_wave.legend(fontsize=8)
    for label, x, scale in (("roll (deg$^2$ s/rad)", motion.euler_rad[:, 0], math.degrees(1.0)),
                            ("pitch (deg$^2$ s/rad)", motion.euler_rad[:, 1], math.degrees(1.0)),
                            ("heave (m$^2$ s/rad)", motion.position_m[:, 2], 1.0)):
        w, p = _welch(x * scale, rate)
        keep = w <= 3.0
        ax_deck.plot(w[keep], p[keep], lw=1.1, label=label)
    ax_deck.set_xlabel("encounter frequency $\\omega_e$ (rad/s)")
    ax_deck.set_ylabel("spectral density")
    ax_deck.set_title(f"deck motion, {spec.speed_kn:g} kn, heading {spec.heading_deg:g} deg")
    ax_deck.legend(fontsize=8)
    return fig
