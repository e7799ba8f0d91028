"""The CUDA driver of the fluid step (numba-cuda): the particles live on the GPU between steps.

The physics is not written here: each kernel is one thread per particle calling the same plain functions the
CPU drivers call in their parallel loops (:func:`sphfem.sph.terms.particle_rates`,
:func:`sphfem.sph.integrator.particle_kick_drift`, :func:`sphfem.sph.integrator.particle_kick`, the cell walk of
:mod:`sphfem.sph.neighbours`). numba-cuda compiles those functions for the device when a kernel calls
them (from the same Python source, inlined into the kernels). What differs between the targets is how
particles are walked and what a GPU needs besides:

* the cell list rebuilt on the device: cell ids, a count per cell (atomics), a prefix sum (one block), a scatter,
  then each particle ranked within its cell by its index, which is the order the CPU's stable counting sort
  gives (the same order makes the same sums, so the two targets agree to round-off), and every array permuted;
* the largest speed and acceleration reduced on the device (a block reduction, one atomic per block); only these
  two numbers and the count of flagged particles come back each step.

The non-Newtonian viscosity update runs there too (:func:`sphfem.sph.rheology.particle_viscosity`). The FEM and
rigid-body couplings exchange only their own boundary particles' rows (what they read: acceleration, mass,
position, velocity; what they write: position, velocity); an inlet's buffer moves there
(:func:`sphfem.sph.sources.inlet_particle`). Output, probes and checkpoints read a host copy, downloaded when it
is behind; new particles (rain drops, an inlet's new layer), removals and the mirror / mDBC wall update change
the host copy, which is uploaded again. :class:`DeviceFluid` tracks which copy is current;
:class:`sphfem.sph.system.FluidSystem` copies on demand.

On numba's CUDA simulator (``NUMBA_ENABLE_CUDASIM=1``, for tests without a GPU) the kernels run as Python
threads and the physics functions, compiled for the CPU, are called on the arrays behind the simulator's device
arrays.
"""

from __future__ import annotations

import os
from dataclasses import fields

import numba as nb
import numpy as np

from ..state import Particles
from .integrator import particle_continuity_velocity, particle_kick, particle_kick_drift
from .neighbours import GridArgs, cell_of, cell_wet
from .rheology import particle_viscosity
from .sources import inlet_particle
from .terms import particle_rates

SIMULATOR = os.environ.get("NUMBA_ENABLE_CUDASIM", "0") == "1"
# threads per block of the particle kernels (a power of 2 for the reduction), blocks at most, threads of the
# one-block prefix sum over the cells; on the simulator one block of a few threads
BLOCK = 8 if SIMULATOR else 128
MAX_BLOCKS = 1 if SIMULATOR else 65536
SCAN_THREADS = 4 if SIMULATOR else 256
FIELDS = tuple(f.name for f in fields(Particles))
# the particle arrays in the order the permute kernel takes them
PERMUTED = ("pos", "vel", "acc", "shift", "rho", "drho", "p", "mass", "mu", "gdot", "fluid", "surf", "body", "face",
            "phase", "pid")

try:
    from numba import cuda
except ImportError:  # numba-cuda is an optional extra
    cuda = None


def unavailable() -> str | None:
    """Why the CUDA backend cannot run here, in one line; None where it can."""
    if cuda is None:
        return "numba-cuda is not installed (pip install 'sphfem[cuda]')"
    if SIMULATOR:
        return None
    try:
        if cuda.is_available():
            return None
    except Exception as exc:  # a broken driver install raises instead of answering False
        return f"CUDA is not usable here: {str(exc).strip().splitlines()[0]}"
    return "no CUDA GPU or driver found (numba.cuda.is_available() is False)"


def device_name() -> str:
    """The GPU's name (the simulator says so)."""
    if SIMULATOR:
        return "numba CUDA simulator"
    name = cuda.get_current_device().name
    return name.decode() if isinstance(name, bytes) else str(name)


def _host(a):
    """The host array behind a simulator device array (tuples of them element-wise); anything else as it is."""
    item = a.__dict__.get("_item") if hasattr(a, "__dict__") else None
    if item is not None:
        a = item
    ary = getattr(a, "_ary", None)
    if isinstance(ary, np.ndarray):
        return ary
    if isinstance(a, tuple) and hasattr(a, "_fields"):
        return type(a)(*(_host(x) for x in a))
    return a


def _on_device(f):
    """The shared physics function ``f`` as the kernels call it: its Python source compiled for the device by
    numba-cuda, inlined into the kernel (a device function called as such needs a driver to compile, so PTX could
    not be built without a GPU), or, on the simulator, called on the host arrays behind the device arrays (the CPU
    build of the same function)."""
    if not SIMULATOR:
        return f if cuda is None else cuda.jit(device=True, inline="always")(f.py_func)

    def call(*args):
        return f(*(_host(a) for a in args))

    return call


_rates = _on_device(particle_rates)
_kick_drift = _on_device(particle_kick_drift)
_kick = _on_device(particle_kick)
_vcon = _on_device(particle_continuity_velocity)
_cell_of = _on_device(cell_of)
_cell_wet = _on_device(cell_wet)
_viscosity = _on_device(particle_viscosity)
_inlet = _on_device(inlet_particle)


@nb.njit(cache=True, inline="always")
def _nanmax(a: float, b: float) -> float:
    """max(a, b) that keeps a NaN (the caller checks the maxima for NaN)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a > b else b


# -- kernels (compiled on first launch) ------------------------------------------------------------------------
# Every kernel walks its items with a grid-stride loop (item i, i + all threads, ...), so that the launch size can
# be capped (on the simulator a thread is a Python thread: few threads, each doing many items, run fastest).
def _k_fill(a, value):
    for i in range(cuda.grid(1), a.shape[0], cuda.gridsize(1)):
        a[i] = value


def _k_cells(pos, g, cells, counts):
    """Cell id of every particle (x fastest) and the count per cell, at counts[cell + 1]."""
    for i in range(cuda.grid(1), pos.shape[0], cuda.gridsize(1)):
        cx, cy, cz = _cell_of(pos[i, 0], pos[i, 1], pos[i, 2], g)
        c = cx + g.n0 * (cy + g.n1 * cz)
        cells[i] = c
        cuda.atomic.add(counts, c + 1, 1)


def _k_scan(a):
    """Inclusive prefix sum of ``a`` in place, by one block: each thread sums a slice, thread 0 the slices."""
    t = cuda.threadIdx.x
    nt = cuda.blockDim.x
    part = cuda.shared.array(SCAN_THREADS, nb.int64)
    n = a.shape[0]
    chunk = (n + nt - 1) // nt
    lo = t * chunk
    hi = min(n, lo + chunk)
    s = 0
    for k in range(lo, hi):
        s += a[k]
    part[t] = s
    cuda.syncthreads()
    if t == 0:
        run = 0
        for k in range(nt):
            v = part[k]
            part[k] = run
            run += v
    cuda.syncthreads()
    run = part[t]
    for k in range(lo, hi):
        run += a[k]
        a[k] = run


def _k_scatter(cells, offsets, fill, slots):
    """Each particle into a free slot of its cell's slice (in whatever order the atomics hand them out)."""
    for i in range(cuda.grid(1), cells.shape[0], cuda.gridsize(1)):
        c = cells[i]
        slots[offsets[c] + cuda.atomic.add(fill, c, 1)] = i


def _k_rank(cells, offsets, slots, order):
    """Each particle to its place in the stable order: after the particles of its cell with a lower index."""
    for i in range(cuda.grid(1), cells.shape[0], cuda.gridsize(1)):
        c = cells[i]
        a = offsets[c]
        rank = 0
        for k in range(a, offsets[c + 1]):
            if slots[k] < i:
                rank += 1
        order[a + rank] = i


def _k_permute(order, pos, vel, acc, shift, rho, drho, p, mass, mu, gdot, fluid, surf, body, face, phase, pid,
               pos_, vel_, acc_, shift_, rho_, drho_, p_, mass_, mu_, gdot_, fluid_, surf_, body_, face_, phase_, pid_):
    """Every particle array in the sorted order (x_[i] = x[order[i]])."""
    for i in range(cuda.grid(1), order.shape[0], cuda.gridsize(1)):
        j = order[i]
        for d in range(3):
            pos_[i, d] = pos[j, d]
            vel_[i, d] = vel[j, d]
            acc_[i, d] = acc[j, d]
            shift_[i, d] = shift[j, d]
        rho_[i] = rho[j]
        drho_[i] = drho[j]
        p_[i] = p[j]
        mass_[i] = mass[j]
        mu_[i] = mu[j]
        gdot_[i] = gdot[j]
        fluid_[i] = fluid[j]
        surf_[i] = surf[j]
        body_[i] = body[j]
        face_[i] = face[j]
        phase_[i] = phase[j]
        pid_[i] = pid[j]


def _k_wet(fluid, offsets, wet):
    for c in range(cuda.grid(1), wet.shape[0], cuda.gridsize(1)):
        _cell_wet(c, fluid, offsets, wet)


def _k_row_of_pid(pid, row_of_pid):
    """row_of_pid[pid] = row for the ids it covers (the movers' ids; later ones, from sources, are not movers)."""
    for i in range(cuda.grid(1), pid.shape[0], cuda.gridsize(1)):
        if pid[i] < row_of_pid.shape[0]:
            row_of_pid[pid[i]] = i


def _k_rows_of(pids, row_of_pid, rows):
    for k in range(cuda.grid(1), pids.shape[0], cuda.gridsize(1)):
        rows[k] = row_of_pid[pids[k]]


def _k_inlet(pos, fluid, body, code, axis, sign, move, face, released, count):
    """An inlet's buffer moved; count[0] takes how many crossed the face (:func:`sphfem.sph.sources.inlet_particle`)."""
    for i in range(cuda.grid(1), pos.shape[0], cuda.gridsize(1)):
        if _inlet(i, pos, fluid, body, code, axis, sign, move, face, released) == 1:
            cuda.atomic.add(count, 0, 1)


def _k_take_rows(rows, acc, mass, pos, vel, mu, out):
    """out[k] = (acc, mass, pos, vel, mu) of particle rows[k]: what a coupling reads of its boundary particles."""
    for k in range(cuda.grid(1), rows.shape[0], cuda.gridsize(1)):
        i = rows[k]
        for d in range(3):
            out[k, d] = acc[i, d]
            out[k, 4 + d] = pos[i, d]
            out[k, 7 + d] = vel[i, d]
        out[k, 3] = mass[i]
        out[k, 10] = mu[i]


def _k_put_rows(rows, buf, pos, vel):
    """(pos, vel) of particle rows[k] = buf[k]: what a coupling writes of its boundary particles."""
    for k in range(cuda.grid(1), rows.shape[0], cuda.gridsize(1)):
        i = rows[k]
        for d in range(3):
            pos[i, d] = buf[k, d]
            vel[i, d] = buf[k, 3 + d]


def _k_vcon(vel, acc, fluid, half_dt, vcon):
    for i in range(cuda.grid(1), vel.shape[0], cuda.gridsize(1)):
        _vcon(i, vel, acc, fluid, half_dt, vcon)


def _k_rates(pos, vel, vcon, rho, mass, p, fluid, phase, rho0, face, faces, mu, offsets, wet, g, prm, acc, drho,
             gdot, shift, surf_last, surf):
    for i in range(cuda.grid(1), pos.shape[0], cuda.gridsize(1)):
        _rates(i, i + 1, pos, vel, vcon, rho, mass, p, fluid, phase, rho0, face, faces, mu, offsets, wet, g, prm, acc,
               drho, gdot, shift, surf_last, surf)


def _k_to32(pos, vel, vcon, rho, mass, p, mu, lo0, lo1, lo2, pos32, vel32, vcon32, rho32, mass32, p32, mu32):
    """The float32 pass's inputs (``compute.precision = 'float32'``, :mod:`sphfem.sph.mixed`): positions from the
    grid's lower corner."""
    for i in range(cuda.grid(1), pos.shape[0], cuda.gridsize(1)):
        pos32[i, 0] = pos[i, 0] - lo0
        pos32[i, 1] = pos[i, 1] - lo1
        pos32[i, 2] = pos[i, 2] - lo2
        for d in range(3):
            vel32[i, d] = vel[i, d]
            vcon32[i, d] = vcon[i, d]
        rho32[i] = rho[i]
        mass32[i] = mass[i]
        p32[i] = p[i]
        mu32[i] = mu[i]


def _k_from32(acc32, drho32, gdot32, shift32, mu32, fluid, wetting, acc, drho, gdot, shift, mu):
    """The float32 pass's rates into the float64 state (boundary particles' viscosity too where it wrote them)."""
    for i in range(cuda.grid(1), acc.shape[0], cuda.gridsize(1)):
        for d in range(3):
            acc[i, d] = acc32[i, d]
            shift[i, d] = shift32[i, d]
        drho[i] = drho32[i]
        gdot[i] = gdot32[i]
        if wetting and fluid[i] == 0:
            mu[i] = mu32[i]


def _k_kick_drift(pos, vel, acc, rho, drho, p, fluid, phase, dt, eid, rho0, c0, gamma, lo, hi, periodic, guard,
                  rho_lo, rho_hi, flag, shift, shift_coef, shift_max, surf, surface_floor, n_flagged):
    for i in range(cuda.grid(1), pos.shape[0], cuda.gridsize(1)):
        _kick_drift(i, i + 1, pos, vel, acc, rho, drho, p, fluid, phase, dt, eid, rho0, c0, gamma, lo, hi, periodic,
                    guard, rho_lo, rho_hi, flag, shift, shift_coef, shift_max, surf, surface_floor)
        if flag[i] != 0:
            cuda.atomic.add(n_flagged, 0, 1)


def _k_kick(vel, acc, rho, drho, fluid, phase, dt, rho0, maxima):
    """Second half kick; maxima[0], maxima[1] take the largest |v|^2, |a|^2 (a block reduction, then atomics)."""
    sv = cuda.shared.array(BLOCK, nb.float64)
    sa = cuda.shared.array(BLOCK, nb.float64)
    t = cuda.threadIdx.x
    vm = 0.0
    am = 0.0
    for i in range(cuda.grid(1), vel.shape[0], cuda.gridsize(1)):
        v2, a2 = _kick(i, vel, acc, rho, drho, fluid, phase, dt, rho0)
        vm = _nanmax(vm, v2)
        am = _nanmax(am, a2)
    sv[t] = vm
    sa[t] = am
    cuda.syncthreads()
    step = BLOCK // 2
    while step > 0:
        if t < step:
            sv[t] = _nanmax(sv[t], sv[t + step])
            sa[t] = _nanmax(sa[t], sa[t + step])
        cuda.syncthreads()
        step //= 2
    if t == 0:
        cuda.atomic.nanmax(maxima, 0, sv[0])
        cuda.atomic.nanmax(maxima, 1, sa[0])


def _k_viscosity(gdot, fluid, phase, law, prm, rho0, mu, top):
    """The viscosity of every fluid particle from its shear rate; top[0] takes the largest mu / rho0."""
    s = cuda.shared.array(BLOCK, nb.float64)
    t = cuda.threadIdx.x
    m = 0.0
    for i in range(cuda.grid(1), gdot.shape[0], cuda.gridsize(1)):
        m = _nanmax(m, _viscosity(i, gdot, fluid, phase, law, prm, rho0, mu))
    s[t] = m
    cuda.syncthreads()
    step = BLOCK // 2
    while step > 0:
        if t < step:
            s[t] = _nanmax(s[t], s[t + step])
        cuda.syncthreads()
        step //= 2
    if t == 0:
        cuda.atomic.nanmax(top, 0, s[0])


KERNELS = ("fill", "cells", "scan", "scatter", "rank", "permute", "wet", "vcon", "rates", "kick_drift", "kick",
           "viscosity", "row_of_pid", "rows_of", "take_rows", "put_rows", "inlet", "to32", "from32")
_compiled: dict = {}


def kernel(name: str):
    """The CUDA kernel ``name`` (numba-cuda compiles it for each argument types at the first launch)."""
    if name not in _compiled:
        _compiled[name] = cuda.jit(globals()[f"_k_{name}"])
    return _compiled[name]


def _launch(name: str, n: int, *args) -> None:
    """Kernel ``name`` over n items (at most MAX_BLOCKS blocks: the grid-stride loops take the rest)."""
    if n > 0:
        kernel(name)[min((n + BLOCK - 1) // BLOCK, MAX_BLOCKS), BLOCK](*args)


class DeviceFluid:
    """The fluid's particle arrays on the GPU, their cell sort and which copy (device or host) is current.

    ``grid``: the cell grid's :class:`sphfem.sph.neighbours.GridArgs`; ``rho0`` (n_phases + 1,) kg/m^3 and
    ``kick_rho0`` the densities the second half kick floors the walls at (default ``rho0``: ``FluidSystem``);
    ``faces`` (n_faces, 4) the planes of the no-slip term (tank faces, then the
    particles' own: :meth:`set_faces` after the movers moved theirs); ``lo``, ``hi`` (3,) m the box a fluid particle is
    removed outside of, ``periodic`` (3,) uint8 its periodic axes.
    """

    def __init__(self, grid: GridArgs, rho0: np.ndarray, faces: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 periodic: np.ndarray, guard: np.ndarray, kick_rho0: np.ndarray | None = None,
                 precision: str = "float64"):
        problem = unavailable()
        if problem is not None:
            raise RuntimeError(problem)
        self.n_cells = grid.n0 * grid.n1 * grid.n2
        self.grid = grid  # scalars: passed by value
        self.rho0 = cuda.to_device(np.ascontiguousarray(rho0))
        self.kick_rho0 = cuda.to_device(np.ascontiguousarray(rho0 if kick_rho0 is None else kick_rho0))
        self.faces = cuda.to_device(np.ascontiguousarray(faces, dtype=np.float64))
        self.limits = tuple(cuda.to_device(np.ascontiguousarray(v)) for v in (lo, hi, periodic, guard))
        self.offsets = cuda.device_array(self.n_cells + 1, dtype=np.int64)
        self.wet = cuda.device_array(self.n_cells, dtype=np.uint8)
        self._fill = cuda.device_array(self.n_cells, dtype=np.int64)
        self._small = cuda.device_array(2, dtype=np.float64)
        self._count = cuda.device_array(1, dtype=np.int64)
        self._rheology = None  # the rheology tables on the device, at the first viscosity update
        self.n = -1
        self.a: dict = {}
        self.spare: dict = {}
        self.device_current = False  # the device arrays hold the newest state
        self.host_current = True  # the host copy does
        self.n_movers = 0  # particles the couplings move (set_movers)
        self.copied = 0  # bytes copied between host and device so far
        self.mixed = None  # float32 pair pass: its kernels' module, scalars, tables and scratch arrays
        if precision == "float32":
            from ..precision import module
            from .mixed import faces32, grid32

            self.mixed = module("sph.gpu", "float32")
            self.mixed_terms = module("sph.terms", "float32")
            self.grid32 = grid32(grid, module("sph.neighbours", "float32"))
            self.lo = (grid.lo0, grid.lo1, grid.lo2)
            self.rho0_32 = cuda.to_device(np.ascontiguousarray(rho0, dtype=np.float32))
            self.faces32 = cuda.to_device(faces32(faces, self.lo))
            self._s32n = -1  # the particle count of the scratch arrays

    # -- host <-> device -------------------------------------------------------------------------------------
    def upload(self, state: Particles, surf_last: np.ndarray) -> None:
        """The host state onto the device (into the arrays there when the particle count has not changed)."""
        self.copied += state.nbytes + surf_last.nbytes
        if state.n != self.n:
            self.n = state.n
            self.a = {name: cuda.to_device(np.ascontiguousarray(getattr(state, name))) for name in FIELDS}
            self.spare = {name: cuda.device_array_like(self.a[name]) for name in FIELDS}
            self.surf_last = cuda.to_device(np.ascontiguousarray(surf_last))
            self.flag = cuda.device_array(self.n, dtype=np.uint8)
            self._cells = cuda.device_array(self.n, dtype=np.int64)
            self._order = cuda.device_array(self.n, dtype=np.int64)
            self._slots = cuda.device_array(self.n, dtype=np.int64)
            self._vcon = cuda.device_array((self.n, 3), dtype=np.float64)
        else:
            for name in FIELDS:
                self.a[name].copy_to_device(np.ascontiguousarray(getattr(state, name)))
            self.surf_last.copy_to_device(np.ascontiguousarray(surf_last))
        self.device_current = True

    def download(self, offsets: np.ndarray) -> tuple[Particles, np.ndarray]:
        """The device state as a new host :class:`Particles` and the surface classes of the pass before; the cell
        offsets into ``offsets``."""
        self.offsets.copy_to_host(offsets)
        self.host_current = True
        self.copied += offsets.nbytes + sum(self.a[name].nbytes for name in FIELDS) + self.surf_last.nbytes
        return Particles(**{name: self.a[name].copy_to_host() for name in FIELDS}), self.surf_last.copy_to_host()

    def field(self, name: str) -> np.ndarray:
        """One array of the device state, copied to the host (the flags of the last drift: ``flag``)."""
        out = (self.flag if name == "flag" else self.a[name]).copy_to_host()
        self.copied += out.nbytes
        return out

    def set_movers(self, pids: np.ndarray, n_pid: int) -> None:
        """The particle ids the couplings move, in the order of their compact host copy (:meth:`take_rows`);
        ``n_pid`` bounds every particle id."""
        self.mover_pids = cuda.to_device(np.ascontiguousarray(pids, dtype=np.int64))
        self.n_movers = len(pids)
        self._row_of_pid = cuda.device_array(max(n_pid, 1), dtype=np.int64)
        self._rows = cuda.device_array(self.n_movers, dtype=np.int64)
        self._row_buf = cuda.device_array((self.n_movers, 11), dtype=np.float64)

    def locate_movers(self) -> None:
        """The movers' rows in the sorted order, on the device (after each sort)."""
        if self.n_movers:
            _launch("row_of_pid", self.n, self.a["pid"], self._row_of_pid)
            _launch("rows_of", self.n_movers, self.mover_pids, self._row_of_pid, self._rows)

    def take_rows(self, compact: Particles) -> None:
        """acc, mass, pos, vel and mu of the movers (in :meth:`set_movers`' order) into the host ``compact``
        state."""
        if self.n_movers == 0:
            return
        _launch("take_rows", self.n_movers, self._rows, self.a["acc"], self.a["mass"], self.a["pos"], self.a["vel"],
                self.a["mu"], self._row_buf)
        buf = self._row_buf.copy_to_host()
        self.copied += buf.nbytes
        compact.acc[:] = buf[:, 0:3]
        compact.mass[:] = buf[:, 3]
        compact.pos[:] = buf[:, 4:7]
        compact.vel[:] = buf[:, 7:10]
        compact.mu[:] = buf[:, 10]

    def put_rows(self, compact: Particles) -> None:
        """pos and vel of the movers from the host ``compact`` state onto the device."""
        if self.n_movers == 0:
            return
        buf = np.ascontiguousarray(np.concatenate([compact.pos, compact.vel], axis=1))
        self.copied += buf.nbytes
        _launch("put_rows", self.n_movers, self._rows, cuda.to_device(buf), self.a["pos"], self.a["vel"])
        self.host_current = False  # the host copy has not these moves

    # -- the step's parts ------------------------------------------------------------------------------------
    def sort(self) -> None:
        """Sort the particles by cell on the device (stable, as the CPU's counting sort) and permute every array."""
        a, spare = self.a, self.spare
        _launch("fill", self.n_cells + 1, self.offsets, 0)
        _launch("fill", self.n_cells, self._fill, 0)
        _launch("cells", self.n, a["pos"], self.grid, self._cells, self.offsets)
        kernel("scan")[1, SCAN_THREADS](self.offsets)
        _launch("scatter", self.n, self._cells, self.offsets, self._fill, self._slots)
        _launch("rank", self.n, self._cells, self.offsets, self._slots, self._order)
        _launch("permute", self.n, self._order, *(a[name] for name in PERMUTED), *(spare[name] for name in PERMUTED))
        self.a, self.spare = spare, a

    def set_faces(self, faces: np.ndarray) -> None:
        """The planes of the no-slip term, after the movers have moved theirs."""
        self.faces.copy_to_device(np.ascontiguousarray(faces, dtype=np.float64))
        self.copied += faces.nbytes
        if self.mixed is not None:
            from .mixed import faces32

            self.faces32.copy_to_device(faces32(faces, self.lo))

    def _scratch32(self) -> dict:
        """The float32 pass's arrays, for the current particle count."""
        if self._s32n != self.n:
            self._s32n = self.n
            v3 = lambda: cuda.device_array((self.n, 3), dtype=np.float32)  # noqa: E731
            v1 = lambda: cuda.device_array(self.n, dtype=np.float32)  # noqa: E731
            self._s32 = {"pos": v3(), "vel": v3(), "vcon": v3(), "acc": v3(), "shift": v3(), "rho": v1(),
                         "mass": v1(), "p": v1(), "mu": v1(), "drho": v1(), "gdot": v1()}
        return self._s32

    def kick_drift(self, dt, eid, c0, gamma, rho_lo, rho_hi, shift_coef, shift_max, surface_floor) -> int:
        """First half kick and drift of every particle; returns how many fluid particles it flagged."""
        a = self.a
        _launch("fill", 1, self._count, 0)
        _launch("kick_drift", self.n, a["pos"], a["vel"], a["acc"], a["rho"], a["drho"], a["p"], a["fluid"],
                a["phase"], dt, eid, self.rho0, c0, gamma, *self.limits, rho_lo, rho_hi, self.flag, a["shift"],
                shift_coef, shift_max, a["surf"], surface_floor, self._count)
        return int(self._count.copy_to_host()[0])

    def rates(self, prm, dt: float = 0.0) -> None:
        """The pair pass (rates of every particle) at the end of a step of size ``dt``; the surface classes of this
        pass become the last ones."""
        a = self.a
        _launch("wet", self.n_cells, a["fluid"], self.offsets, self.wet)
        _launch("vcon", self.n, a["vel"], a["acc"], a["fluid"], 0.5 * dt, self._vcon)
        if self.mixed is not None:  # in float32 (sph.mixed)
            from .mixed import params32

            b = self._scratch32()
            _launch("to32", self.n, a["pos"], a["vel"], self._vcon, a["rho"], a["mass"], a["p"], a["mu"], *self.lo,
                    b["pos"], b["vel"], b["vcon"], b["rho"], b["mass"], b["p"], b["mu"])
            self.mixed._launch("rates", self.n, b["pos"], b["vel"], b["vcon"], b["rho"], b["mass"], b["p"], a["fluid"],
                               a["phase"], self.rho0_32, a["face"], self.faces32, b["mu"], self.offsets, self.wet,
                               self.grid32, params32(prm, self.mixed_terms), b["acc"], b["drho"], b["gdot"],
                               b["shift"], a["surf"], self.surf_last)
            _launch("from32", self.n, b["acc"], b["drho"], b["gdot"], b["shift"], b["mu"], a["fluid"], prm.wetting,
                    a["acc"], a["drho"], a["gdot"], a["shift"], a["mu"])
        else:
            _launch("rates", self.n, a["pos"], a["vel"], self._vcon, a["rho"], a["mass"], a["p"], a["fluid"],
                    a["phase"], self.rho0, a["face"], self.faces, a["mu"], self.offsets, self.wet, self.grid, prm,
                    a["acc"], a["drho"], a["gdot"], a["shift"], a["surf"], self.surf_last)
        a["surf"], self.surf_last = self.surf_last, a["surf"]

    def viscosity(self, law: np.ndarray, prm: np.ndarray) -> float:
        """Each fluid particle's viscosity from its shear rate by the law of its phase (``law``, ``prm``: the
        tables of :func:`sphfem.sph.materials.phase_tables`, uploaded at the first call); the largest mu / rho0."""
        if self._rheology is None:
            self._rheology = (cuda.to_device(np.ascontiguousarray(law)), cuda.to_device(np.ascontiguousarray(prm)))
        a = self.a
        _launch("fill", 1, self._small, 0.0)
        _launch("viscosity", self.n, a["gdot"], a["fluid"], a["phase"], *self._rheology, self.rho0, a["mu"],
                self._small)
        return float(self._small.copy_to_host()[0])

    def inlet(self, code, axis, sign, move, face, released) -> int:
        """Move inlet buffer ``code`` and release the particles past its face (:mod:`sphfem.sph.sources`); returns
        how many it released."""
        a = self.a
        _launch("fill", 1, self._count, 0)
        _launch("inlet", self.n, a["pos"], a["fluid"], a["body"], code, axis, sign, move, face, released,
                self._count)
        self.host_current = False
        return int(self._count.copy_to_host()[0])

    def kick(self, dt: float) -> tuple[float, float]:
        """Second half kick; the largest |v|^2 and |a|^2 of the fluid particles."""
        a = self.a
        _launch("fill", 2, self._small, 0.0)
        _launch("kick", self.n, a["vel"], a["acc"], a["rho"], a["drho"], a["fluid"], a["phase"], dt, self.kick_rho0,
                self._small)
        v2, a2 = self._small.copy_to_host()
        return float(v2), float(a2)


def kernel_args(fluid) -> dict[str, tuple]:
    """Arguments of each kernel as a :class:`sphfem.sph.system.FluidSystem`'s host arrays give them (for
    :func:`compile_ptx`: the same types the device arrays have)."""
    s, d, ph = fluid.state, fluid.derived, fluid.case.physics
    a = {name: getattr(s, name) for name in FIELDS}
    index = np.zeros(s.n, np.int64)
    offsets = fluid.cells.offsets
    return {
        "fill": (offsets, 0),
        "cells": (a["pos"], fluid._grid_args, index, offsets),
        "scan": (offsets,),
        "scatter": (index, offsets, offsets[:-1], index),
        "rank": (index, offsets, index, index),
        "permute": (index, *(a[name] for name in PERMUTED), *(a[name] for name in PERMUTED)),
        "wet": (a["fluid"], offsets, fluid._wet),
        "vcon": (a["vel"], a["acc"], a["fluid"], 0.5, a["acc"]),
        "rates": (a["pos"], a["vel"], a["vel"], a["rho"], a["mass"], a["p"], a["fluid"], a["phase"], fluid._rho0, a["face"],
                  fluid._faces, a["mu"], offsets, fluid._wet, fluid._grid_args, fluid.params, a["acc"], a["drho"], a["gdot"],
                  a["shift"], a["surf"], a["surf"]),
        "kick_drift": (a["pos"], a["vel"], a["acc"], a["rho"], a["drho"], a["p"], a["fluid"], a["phase"], 1.0,
                       fluid._eos, fluid._rho0, d.c0, ph.gamma, d.domain_lo, fluid._limit_hi, d.periodic, fluid._guard,
                       0.5, 1.5, a["surf"], a["shift"], 1.0, 1.0, a["surf"], True, index[:1]),
        "kick": (a["vel"], a["acc"], a["rho"], a["drho"], a["fluid"], a["phase"], 1.0, fluid._rho0, np.zeros(2)),
        "row_of_pid": (a["pid"], index),
        "rows_of": (index, index, index),
        "inlet": (a["pos"], a["fluid"], a["body"], -3, 0, 1.0, 0.1, 0.5, 2, index[:1]),
        "take_rows": (index, a["acc"], a["mass"], a["pos"], a["vel"], a["mu"], np.zeros((2, 11))),
        "put_rows": (index, np.zeros((2, 6)), a["pos"], a["vel"]),
        "viscosity": (a["gdot"], a["fluid"], a["phase"], fluid._law, fluid._law_prm, fluid._rho0, a["mu"],
                      np.zeros(2)),
        "to32": (a["pos"], a["vel"], a["vel"], a["rho"], a["mass"], a["p"], a["mu"], 0.0, 0.0, 0.0,
                 *(a[name].astype(np.float32) for name in ("pos", "vel", "vel", "rho", "mass", "p", "mu"))),
        "from32": (*(a[name].astype(np.float32) for name in ("acc", "drho", "gdot", "shift", "mu")), a["fluid"], True,
                   a["acc"], a["drho"], a["gdot"], a["shift"], a["mu"]),
    }


def rates32_args(fluid) -> tuple:
    """The float32 rates kernel's arguments (:mod:`sphfem.sph.mixed`), from a FluidSystem's host arrays."""
    from ..precision import module
    from .mixed import grid32, params32

    s = fluid.state
    f32 = lambda x: np.ascontiguousarray(x, dtype=np.float32)  # noqa: E731
    return (f32(s.pos), f32(s.vel), f32(s.vel), f32(s.rho), f32(s.mass), f32(s.p), s.fluid, s.phase, f32(fluid._rho0),
            s.face, f32(fluid._faces), f32(s.mu), fluid.cells.offsets, fluid._wet,
            grid32(fluid._grid_args, module("sph.neighbours", "float32")),
            params32(fluid.params, module("sph.terms", "float32")), f32(s.acc), f32(s.drho), f32(s.gdot),
            f32(s.shift), s.surf, s.surf)


def float64_instructions(ptx: str) -> int:
    """How many float64 arithmetic instructions a PTX listing holds (add, sub, mul, fma, div, sqrt, min, max,
    neg, abs, rcp ... of type .f64; loads, stores and conversions not counted)."""
    ops = ("add", "sub", "mul", "fma", "div", "sqrt", "min", "max", "neg", "abs", "rcp", "mad", "setp")
    count = 0
    for line in ptx.splitlines():
        word = line.strip().split(" ", 1)[0].split("\t", 1)[0]
        parts = word.split(".")
        if parts and parts[0] in ops and "f64" in parts:
            count += 1
    return count


def compile_ptx(fluid, cc: tuple[int, int] = (9, 0)) -> dict[str, int]:
    """Compile every kernel to PTX for compute capability ``cc`` without a GPU (numba-cuda with NVVM and NVRTC);
    returns the PTX size of each (characters). Raises where the CUDA compiler libraries are missing."""
    out = {}
    for name, args in kernel_args(fluid).items():
        ptx, _ = cuda.compile_ptx(globals()[f"_k_{name}"], tuple(nb.typeof(x) for x in args), cc=cc)
        out[name] = len(ptx)
    return out


def rates_ptx(fluid, cc: tuple[int, int] = (9, 0)) -> dict[str, str]:
    """The PTX of the rates kernel in float64 and in float32 (``compute.precision``), for compute capability
    ``cc`` (no GPU needed; NVVM and NVRTC are)."""
    from ..precision import module

    out = {}
    for name, mod, args in (("float64", globals(), kernel_args(fluid)["rates"]),
                            ("float32", vars(module("sph.gpu", "float32")), rates32_args(fluid))):
        out[name], _ = cuda.compile_ptx(mod["_k_rates"], tuple(nb.typeof(x) for x in args), cc=cc)
    return out
