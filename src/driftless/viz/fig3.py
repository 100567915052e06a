"""Fig. 3: the mesh over B_R (19), the fixed points z*_p, the sub-level sets M_p(kappa) whose union
is the trapping set M-bar(kappa) of Theorem 1, and the certified domains."""

from __future__ import annotations

import numpy as np

from .figure import FigureResult, new_figure

COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def plot_fig3(cert, names=None, mesh_n: int = 20) -> FigureResult:
    """Fig. 3 of the paper for a certificate.

    Args:
        cert: the ``Certificate``.
        names: the primitives' names (default R1, R2, ...).
        mesh_n: nodes per axis of the mesh drawn on B_R.
    Returns:
        FigureResult.
    """
    fig = new_figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(111)
    zb, R = np.asarray(cert.z_bar), cert.R
    g = np.linspace(-R, R, mesh_n)
    G1, G2 = np.meshgrid(zb[0] + g, zb[1] + g)
    ax.plot(G1.ravel(), G2.ravel(), "*", color="0.6", ms=4, label="mesh nodes", zorder=1)
    ax.plot(zb[0] + R * np.array([-1, 1, 1, -1, -1]), zb[1] + R * np.array([-1, -1, 1, 1, -1]), "k-", lw=1,
            label=r"$\mathcal{B}_R$")
    names = names or [f"R{p + 1}" for p in range(len(cert.z_stars))]
    for p, z in enumerate(cert.z_stars):
        c = COLORS[p % len(COLORS)]
        M = cert.boundary(p, "M", 200)
        ax.plot(M[:, 0], M[:, 1], "-", color=c, lw=1.5, label=rf"$\mathcal{{M}}_{p + 1}$ ({names[p]})")
        D = cert.boundary(p, "D", 200)
        ax.plot(D[:, 0], D[:, 1], ":", color=c, lw=1)
        ax.plot(*z, "o", color=c, ms=6, mec="k")
        ax.annotate(rf"$z^*_{p + 1}$", z, textcoords="offset points", xytext=(5, 5), fontsize=9)
    ax.set_xlabel(r"$\dot q_1$ [rad/s]")
    ax.set_ylabel(r"$\dot\theta$ [rad/s]")
    ax.set_title(rf"Fig. 3: $\kappa$ = {cert.kappa:g}, $N_d$ = {cert.N_d}, R = {R:.3g} (dotted: certified domains)",
                 fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.set_aspect("auto")
    return FigureResult(fig, ax)
