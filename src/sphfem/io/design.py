"""Barrier design numbers: what an engineer sizes an obstacle for, for every rigid obstacle and FEM solid.

During the run (:class:`DesignTracker`, sampled with the probes, written to ``design.csv``), per target (an
obstacle, or a solid by the box of its reference mesh) -- the flow is taken along +x, the tank's length:

NAME_F{x,y,z}
    the total fluid force on its boundary particles (N; N/m in 2-D);
NAME_{face}_p, NAME_{face}_pmax
    per box face (x0 the upstream face, x1 the downstream one, y0 ... the top z1 in 3-D) that does not lie on a
    tank wall: the face-averaged pressure, the normal force of the fluid on the particles nearest that face over
    the face's area (Pa), and the largest particle pressure on it (Pa);
NAME_runup
    the run-up on the upstream face: the highest fluid particle within 2h upstream of it (and within its span
    across the flow), + dx/2, above the floor (m);
NAME_overflow
    the volume of fluid that passed over the top: particles seen above the top inside the box's footprint that are
    now downstream of it (m^3; m^2 = m^3 per metre in 2-D).

At the end (:func:`design_numbers`, into ``summary.json``'s ``design``): the peak force along the flow and its time;
the impact, from the first to the last time that force exceeds :data:`IMPACT_FRACTION` of the peak;
the impulse (integral of the force over the impact, trapezoidal rule over the probe rows); the impact-mean force
and the quasi-static force (the mean over the later half of the impact); per face the peak and the impact-mean of
the face pressure and the peak particle pressure; the largest run-up; the overflow volume; and, with an
``approach`` velocity probe, the approach speed v and flow depth h averaged over the impact (and over its later
half), the Froude number v / sqrt(g h) and the impact coefficients alpha = F / (rho0 v^2 h w) of the peak, the
impact-mean and the quasi-static force (w the target's width across the flow; 1 m in 2-D; rho0 that of
[physics]), the form of the hydrodynamic design model of debris-flow barriers (e.g. Hubl et al. 2009).
"""

from __future__ import annotations

import math

import numpy as np

AXES = "xyz"
IMPACT_FRACTION = 0.05


def _faces(dim: int) -> list[tuple[int, int, str]]:
    return [(a, side, f"{AXES[a]}{side}") for a in range(dim) for side in (0, 1)]


class DesignTracker:
    """Samples the design quantities of every obstacle and solid (see the module docstring).

    ``targets``: (name, body id of its boundary particles, lo (dim,), hi (dim,)).
    """

    def __init__(self, dim: int, dx: float, h: float, targets: list[tuple[str, int, np.ndarray, np.ndarray]],
                 size):
        """``size``: the tank's; a face lying on a tank wall (a block standing on the floor) is closed: its
        particles count for the open faces and it gets no columns."""
        self.dim = dim
        self.dx = dx
        self.h = h
        self.targets = targets
        tol = 0.25 * dx
        self.faces = [[(a, side, name) for a, side, name in _faces(dim)
                       if not ((side == 0 and abs(lo[a]) <= tol) or (side == 1 and abs(hi[a] - size[a]) <= tol))]
                      for _, _, lo, hi in targets]
        self.rows: list[list[float]] = []
        # by particle id, per target: seen above its top; then downstream of it
        self._over_k = [np.zeros(0, dtype=bool) for _ in targets]
        self._passed_k = [np.zeros(0, dtype=bool) for _ in targets]

    @property
    def columns(self) -> list[str]:
        cols = ["t"]
        for (name, _, _, _), faces in zip(self.targets, self.faces):
            cols += [f"{name}_F{AXES[a]}" for a in range(self.dim)]
            for _, _, face in faces:
                cols += [f"{name}_{face}_p", f"{name}_{face}_pmax"]
            cols += [f"{name}_runup", f"{name}_overflow"]
        return cols

    def sample(self, t: float, s, rho0: np.ndarray) -> None:
        """One row of design.csv from the fluid state ``s`` (``rho0`` by phase, for fluid volumes)."""
        dim, vert = self.dim, self.dim - 1
        row = [t]
        fluid = s.fluid == 1
        for k, (_, body, lo, hi) in enumerate(self.targets):
            sel = (s.fluid == 0) & (s.body == body)
            x = s.pos[sel, :dim]
            f = s.mass[sel, None] * s.acc[sel, :dim]
            row += [float(v) for v in f.sum(axis=0)]
            # each particle belongs to the open face it is nearest (the particles lie on or inside the box)
            faces = self.faces[k]
            depth = np.concatenate([x - lo, hi - x], axis=1)  # (n, 2 dim): columns a0.., a1..
            order = [a + dim * side for a, side, _ in faces]
            nearest = np.argmin(depth[:, order], axis=1) if len(x) and faces else np.zeros(len(x), int)
            extent = hi - lo
            for j, (a, side, _) in enumerate(faces):
                on = nearest == j
                area = float(np.prod([extent[b] for b in range(dim) if b != a])) if dim > 1 else 1.0
                sign = 1.0 if side == 0 else -1.0  # the fluid pushes a lower face along +a, an upper one along -a
                row.append(sign * float(f[on, a].sum()) / area if area > 0 else 0.0)
                row.append(float(s.p[sel][on].max()) if on.any() else 0.0)
            # run-up: the highest fluid particle within 2h upstream of the x0 face, inside the span across the flow
            xf = s.pos[fluid, :dim]
            near = (xf[:, 0] >= lo[0] - 2.0 * self.h) & (xf[:, 0] <= lo[0])
            for b in range(1, vert):
                near &= (xf[:, b] >= lo[b]) & (xf[:, b] <= hi[b])
            row.append(float(xf[near, vert].max() + 0.5 * self.dx) if near.any() else 0.0)
            row.append(self._overflow(k, s, fluid, lo, hi, rho0))
        self.rows.append(row)

    def _overflow(self, k: int, s, fluid: np.ndarray, lo: np.ndarray, hi: np.ndarray, rho0: np.ndarray) -> float:
        n = int(s.pid.max()) + 1 if s.n else 0
        for flags in (self._over_k, self._passed_k):
            if flags[k].shape[0] < n:
                grown = np.zeros(max(n, 2 * flags[k].shape[0]), dtype=bool)
                grown[: flags[k].shape[0]] = flags[k]
                flags[k] = grown
        dim, vert = self.dim, self.dim - 1
        x = s.pos[:, :dim]
        above = fluid & (x[:, vert] > hi[vert]) & (x[:, 0] >= lo[0]) & (x[:, 0] <= hi[0])
        for b in range(1, vert):
            above &= (x[:, b] >= lo[b]) & (x[:, b] <= hi[b])
        over, passed = self._over_k[k], self._passed_k[k]
        over[s.pid[above]] = True
        passed[s.pid[fluid & (x[:, 0] > hi[0]) & over[s.pid]]] = True
        here = fluid & passed[s.pid]
        return float(np.sum(s.mass[here] / rho0[s.phase[here]]))

    def checkpoint(self) -> dict:
        rows = np.array(self.rows, dtype=np.float64).reshape(len(self.rows), len(self.columns))
        tree = {"rows": rows}
        for k in range(len(self.targets)):
            tree[f"over_{k}"] = self._over_k[k]
            tree[f"passed_{k}"] = self._passed_k[k]
        return tree

    def restore(self, tree: dict) -> None:
        self.rows = [[float(v) for v in row] for row in tree["rows"]]
        for k in range(len(self.targets)):
            self._over_k[k] = np.array(tree[f"over_{k}"], dtype=bool)
            self._passed_k[k] = np.array(tree[f"passed_{k}"], dtype=bool)


def impact_window(t: np.ndarray, f: np.ndarray, fraction: float = IMPACT_FRACTION) -> tuple[int, int]:
    """Indices [i0, i1] of the first and the last row where f exceeds ``fraction`` of its peak (a dip below it
    between, as after the first spike of an impact, does not end the impact)."""
    loaded = np.nonzero(f > fraction * f.max())[0]
    return (int(loaded[0]), int(loaded[-1])) if loaded.size else (0, 0)


def impulse(t: np.ndarray, f: np.ndarray, i0: int, i1: int) -> float:
    """Trapezoidal integral of f over rows i0..i1 (N s; N s/m in 2-D)."""
    if i1 <= i0:
        return 0.0
    tt, ff = t[i0: i1 + 1], f[i0: i1 + 1]
    return float(np.sum(0.5 * (ff[1:] + ff[:-1]) * np.diff(tt)))


def design_numbers(case, columns: list[str], rows: list[list[float]], probe_columns: list[str],
                   probe_rows: list[list[float]], targets: dict[str, tuple[float, list[str]]]) -> dict:
    """The design numbers of every target from the design rows (and the approach probes' rows); see the module
    docstring. ``targets``: name -> (width across the flow (m; 1 in 2-D), its open faces' names)."""
    if not rows:
        return {}
    d = np.array(rows, dtype=np.float64)
    col = {c: d[:, k] for k, c in enumerate(columns)}
    pr = np.array(probe_rows, dtype=np.float64) if probe_rows else np.zeros((0, len(probe_columns)))
    pcol = {c: pr[:, k] for k, c in enumerate(probe_columns)}
    t = col["t"]
    g = float(np.linalg.norm(case.gravity))
    rho0 = case.physics.rho0
    approach = {o.name: o.approach for o in case.obstacle} | {b.name: b.approach for b in case.solid}
    out = {}
    for name, (width, face_names) in targets.items():
        fx = col[f"{name}_Fx"]
        fmag = np.sqrt(sum(col[f"{name}_F{AXES[a]}"] ** 2 for a in range(case.dim)))
        res = {"force_peak": float(fx.max()), "force_peak_t": float(t[np.argmax(fx)]),
               "force_magnitude_peak": float(fmag.max()), "force_magnitude_peak_t": float(t[np.argmax(fmag)])}
        wet = fx.max() > 0.0
        i0, i1 = impact_window(t, fx) if wet else (0, 0)
        half = (i0 + i1 + 1) // 2  # the later half of the impact: the quasi-static load after the peak
        res.update(impact_start=float(t[i0]), impact_end=float(t[i1]), impulse=impulse(t, fx, i0, i1) if wet else 0.0,
                   force_impact_mean=float(fx[i0: i1 + 1].mean()) if wet else 0.0,
                   force_quasi_static=float(fx[half: i1 + 1].mean()) if wet else 0.0)
        faces = {}
        for face in face_names:
            p = col[f"{name}_{face}_p"]
            faces[face] = {"pressure_peak": float(p.max()), "pressure_peak_t": float(t[np.argmax(p)]),
                           "pressure_impact_mean": float(p[i0: i1 + 1].mean()) if wet else 0.0,
                           "particle_pressure_peak": float(col[f"{name}_{face}_pmax"].max())}
        res["faces"] = faces
        runup = col[f"{name}_runup"]
        res.update(runup_max=float(runup.max()), runup_max_t=float(t[np.argmax(runup)]),
                   overflow_volume=float(col[f"{name}_overflow"][-1]))
        probe = approach.get(name)
        if probe is not None and wet and len(pr):
            # the approach probe's rows at the design rows' times (both are sampled together)
            pt = pcol["t"]
            res["approach"] = {"probe": probe}
            for part, a, b, force in (("impact", t[i0], t[i1], ("peak", "impact_mean")),
                                      ("quasi_static", t[half], t[i1], ("quasi_static",))):
                sel = (pt >= a - 1e-12) & (pt <= b + 1e-12)
                v = float(pcol[f"{probe}_x"][sel].mean()) if sel.any() else 0.0
                h = float(pcol[f"{probe}_depth"][sel].mean()) if sel.any() else 0.0
                q = rho0 * v * v * h * width
                res["approach"].update({
                    f"velocity_{part}": v, f"depth_{part}": h,
                    f"froude_{part}": v / math.sqrt(g * h) if g > 0 and h > 0 else None})
                for f in force:
                    res["approach"][f"alpha_{f}"] = res[f"force_{f}"] / q if q > 0 else None
        out[name] = res
    return out
