"""All numba code of the generator.

Float64 C-contiguous arrays, SI units, no Python objects, no randomness (draws arrive in the
parameter vector), no module globals read at run time (the integer layout constants below are
frozen into the machine code when it compiles). Kernels that call each other stay in this file:
numba's cache does not see edits to other files. Kernels return status codes; the driver
(``simulate.py``) turns them into errors that name the case.

State vector: ``[q (nd), dq/dt (nd), sensor (2 ns)]``. The displacements ``q`` are
``[x1..x5, y1..y5]`` (nd = 10, rigid housings, the paper's model) or
``[x1..x5, y1..y5, xh_front, xh_rear, yh_front, yh_rear]`` (nd = 14, flexible housings,
docs/model.md section 10); y vertical, gravity along -y. Masses 2 and 4 (indices 1 and 3) are
the journals of the front and rear bearings. The ``ns`` mount modes of the sensor path
(section 11) add a modal displacement and its velocity each. With rigid housings and no sensor
path the state is the paper's 20 and every operation on it is the paper model's, in the same
order: its outputs do not change bit for bit.
"""

import math

import numpy as np
from numba import njit, prange
from numba.extending import intrinsic, overload

# ----------------------------------------------------------------------- parameter layout
P_W = 0  # shaft angular speed w, rad/s
P_G = 1  # gravity, m/s^2
P_E = 2  # unbalance eccentricity, m
P_M = 3  # masses m1..m5 at 3..7, kg
P_K = 8  # shaft stiffness k12, k23, k34, k45 at 8..11, N/m
P_C = 12  # shaft damping c12..c45 at 12..15, N s/m
P_CN = 16  # bearing damping c_n, N s/m
# one block per bearing (front at node 2, rear at node 4), BLOCK entries each
P_BRG = 17
B_Z = 0  # number of balls
B_KN = 1  # ball stiffness k_n, N/m^1.5
B_U = 2  # radial clearance, m
B_WC = 3  # cage angular speed, rad/s
B_TH0 = 4  # cage start angle, rad
BLOCK = 5
P_DEF_ON = P_BRG + 2 * BLOCK  # 1.0 when a ball has a defect
P_DEF_BRG = P_DEF_ON + 1  # 0 front, 1 rear
P_DEF_R = P_DEF_ON + 2  # ball radius Dw/2, m
P_DEF_TR = P_DEF_ON + 3  # defect span theta_R, rad
P_DEF_WB = P_DEF_ON + 4  # ball spin relative to the cage, w_b = 2 pi BSF, rad/s
P_DEF_PHI0 = P_DEF_ON + 5  # defect start angle, rad
P_NDOF = P_DEF_ON + 6  # displacement degrees of freedom: 10 (rigid housings) or 14
# housings (docs/model.md section 10), one block per bearing
P_HOUS = P_NDOF + 1
H_M = 0  # housing mass, kg
H_KX = 1  # stiffness to the foundation, N/m
H_KY = 2
H_CX = 3  # damping to the foundation, N s/m
H_CY = 4
HBLOCK = 5
# sensor path (section 11): ns mount modes driven by the acceleration of one displacement DOF
P_SEN_N = P_HOUS + 2 * HBLOCK  # number of modes; 0: no sensor path
P_SEN_DOF = P_SEN_N + 1  # the displacement DOF whose acceleration drives the mount
P_SEN_D = P_SEN_N + 2  # direct term
P_SEN_MODES = P_SEN_N + 3  # (w rad/s, zeta, gain) per mode
MAX_MODES = 4
# defect models (section 12)
P_DEF_PROFILE = P_SEN_MODES + 3 * MAX_MODES  # 0 paper (eq. 1), 1 edge
P_DEF_EXIT = P_DEF_PROFILE + 1  # edge: the exit angle, rad
P_DEF_WANDER = P_DEF_PROFILE + 2  # 1.0 when the spin axis wanders
P_DEF_ZC = P_DEF_PROFILE + 3  # contact while the wander process is below this level
P_DEF_DEEP = P_DEF_PROFILE + 4  # edge: the deepest point Dw/2 (1 - cos(theta_R / 2)), m
P_DEF_WAND = P_DEF_PROFILE + 5  # (w rad/s, phase rad) of each wander component
WANDER_TERMS = 16
# where the defect is and the rough profile (docs/model.md section 14)
P_DEF_LOC = P_DEF_WAND + 2 * WANDER_TERMS  # 0 ball (the paper), 1 outer race, 2 inner race
P_DEF_RPH0 = P_DEF_LOC + 1  # race: the pass phase chi at t = 0, rad
P_DEF_RRATE = P_DEF_LOC + 2  # race: d chi / dt, rad/s (the cage's, or the shaft's less it)
P_DEF_RPER = P_DEF_LOC + 3  # race: chi between two balls' passes, 2 pi / Z
P_DEF_RSCALE = P_DEF_LOC + 4  # race: window coordinate a per rad of chi, theta_R / Theta
P_DEF_BETA_O = P_DEF_LOC + 5  # rough: contact half-width (in a) per sqrt(m) of approach, outer
P_DEF_BETA_I = P_DEF_LOC + 6  # ... at the inner race
P_DEF_SIGMA = P_DEF_LOC + 7  # rough: floor amplitude sigma sqrt(2 / N_ROUGH), m
P_DEF_JIT = P_DEF_LOC + 8  # rough: half-range of a pass's start offset (ball: rad of phi;
#                            race: of the window coordinate a)
P_DEF_KEY = P_DEF_LOC + 9  # rough ball: the offsets' hash key, an integer below 2^52
P_DEF_ROUGH = P_DEF_LOC + 10  # rough: (wavenumber per unit a, phase) of each floor term
N_ROUGH = 4
# the balls' angles at t = 0 (docs/model.md section 16): for bearing b, cos(theta_0 + 2 pi j / Z)
# at P_BALLS + 2 MAX_BALLS b + j and the sine MAX_BALLS further, j < Z
P_BALLS = P_DEF_ROUGH + 2 * N_ROUGH
MAX_BALLS = 100  # BearingConfig.n_balls's upper bound
# the test bearing's ball sizes (section 17): 1.0 when its balls' diameters differ, and ball
# j's diameter less the set's mean (m) at P_BALL_E + j, j < Z (the defective bearing's)
P_BALL_VAR = P_BALLS + 4 * MAX_BALLS
P_BALL_E = P_BALL_VAR + 1
# the rotor's load swinging with the shaft (section 20): the number of harmonics H, then for
# harmonic h = 1..H the pair (r_h cos phi_h, r_h sin phi_h) at P_LOAD + 2 (h - 1): the rotor
# masses' weight m g (1 + sum_h r_h cos(h w t + phi_h))
MAX_LOAD_HARMONICS = 8
P_LOAD_N = P_BALL_E + MAX_BALLS
P_LOAD = P_LOAD_N + 1
N_PARAMS = P_LOAD + 2 * MAX_LOAD_HARMONICS

PROFILE_PAPER = 0.0
PROFILE_EDGE = 1.0
PROFILE_ROUGH = 2.0
LOC_BALL = 0.0
LOC_OUTER = 1.0
LOC_INNER = 2.0

# integrator settings vector
S_METHOD = 0  # 0 dopri5, 1 rk4
S_RTOL = 1
S_ATOL_D = 2
S_ATOL_V = 3
S_SUBSTEPS = 4
S_MAX_STEPS = 5
N_SETTINGS = 6

# status codes
OK = 0
STEP_UNDERFLOW = 1
TOO_MANY_STEPS = 2
NOT_FINITE = 3
DIVERGED = 4
NO_EQUILIBRIUM = 5

# channel kinds
CH_DISP = 0
CH_VEL = 1
CH_ACC = 2
CH_SENSOR = 3  # an acceleration seen through the sensor path

# a displacement past this (m) means the rotor has left its bearings: stop and report
DIVERGE_M = 1e-3

# rows of the integrators' work arrays (state, stages, trial states, the recording's RHS)
N_WORK_DOPRI5 = 11
N_WORK_RK4 = 7


# ----------------------------------------------------------------------- the defect (eq. 1)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def defect_displacement(t, p):
    """Displacement excitation ``u_f`` (m) of the defective ball at time t (docs/model.md
    section 5).

    The defect faces the outer race while ``phi mod 2pi`` is in [0, theta_R] and the inner race
    while ``(phi - pi) mod 2pi`` is: both are ``phi mod pi`` in [0, theta_R].
    """
    if p[P_DEF_ON] == 0.0:
        return 0.0
    tr = p[P_DEF_TR]
    phi = p[P_DEF_PHI0] + p[P_DEF_WB] * t
    k = math.floor(phi / math.pi)
    a = phi - math.pi * k
    if a > tr:
        return 0.0
    if p[P_DEF_WANDER] != 0.0 and not _gate(k, p):
        return 0.0
    return _point_profile(a, tr, p)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _point_profile(a, tr, p):
    """Eq. 1 (``paper``) or the edge return at ``a`` in [0, theta_R] of the window."""
    if p[P_DEF_PROFILE] == 0.0:
        if a > 0.5 * tr:
            a = tr - a
    else:  # edge (section 12): drop as eq. 1, rest at the deepest point, then a straight
        # return over the exit angle x: the re-entry's rate grows with the depth and speed
        x = p[P_DEF_EXIT]
        if a > 0.5 * tr:
            deepest = p[P_DEF_DEEP]
            return deepest if a <= tr - x else deepest * (tr - a) / x
    s = math.sin(0.5 * a)
    return p[P_DEF_R] * 2.0 * s * s  # Dw/2 (1 - cos a), without cancellation


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _eq1_integral(a, tr, r):
    """``int_0^a h`` (m rad) of eq. 1's profile h over its window [0, tr], for any a."""
    if a <= 0.0:
        return 0.0
    half = 0.5 * tr
    if a <= half:
        return r * (a - math.sin(a))
    first = r * (half - math.sin(half))
    if a >= tr:
        return 2.0 * first
    # h = r (1 - cos(tr - s)) past the middle
    return first + r * ((a - half) - (math.sin(half) - math.sin(tr - a)))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _cos_integral(q, psi, mid, half):
    """``int cos(q a + psi) da`` over [mid - half, mid + half], stable as q -> 0."""
    x = q * half
    sinc = 1.0 if abs(x) < 1e-8 else math.sin(x) / x
    return 2.0 * half * math.cos(q * mid + psi) * sinc


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _floor_integral(a1, a2, tr, p):
    """``int r da`` over [a1, a2] inside [0, tr] of the rough floor
    ``r(a) = sigma sqrt(2/N) sum_i cos(k_i a + psi_i) sin^2(pi a / tr)`` (section 14)."""
    om = 2.0 * math.pi / tr
    mid = 0.5 * (a1 + a2)
    half = 0.5 * (a2 - a1)
    acc = 0.0
    for i in range(N_ROUGH):
        q = p[P_DEF_ROUGH + 2 * i]
        psi = p[P_DEF_ROUGH + 2 * i + 1]
        # cos(q a + psi) sin^2(om a / 2) = cos/2 - (cos((q + om) a + psi) + cos((q - om) a + psi))/4
        acc += (0.5 * _cos_integral(q, psi, mid, half)
                - 0.25 * (_cos_integral(q + om, psi, mid, half)
                          + _cos_integral(q - om, psi, mid, half)))
    return p[P_DEF_SIGMA] * acc


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _floor_point(a, tr, p):
    """The rough floor ``r(a)`` itself (a in [0, tr])."""
    acc = 0.0
    for i in range(N_ROUGH):
        acc += math.cos(p[P_DEF_ROUGH + 2 * i] * a + p[P_DEF_ROUGH + 2 * i + 1])
    s = math.sin(math.pi * a / tr)
    return p[P_DEF_SIGMA] * acc * s * s


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def rough_depth(a, beta, p):
    """The rough profile's excitation (m) at window coordinate a: eq. 1's pit with its rough
    floor, averaged over the contact's half-width ``beta`` (in units of a), and never below
    the unworn surface (section 14)."""
    tr = p[P_DEF_TR]
    r = p[P_DEF_R]
    if beta < 1e-9 * tr:  # (nearly) unloaded: a point contact
        if a <= 0.0 or a >= tr:
            return 0.0
        b = tr - a if a > 0.5 * tr else a
        sh = math.sin(0.5 * b)
        u = r * 2.0 * sh * sh + _floor_point(a, tr, p)
    else:
        lo = a - beta
        hi = a + beta
        if hi <= 0.0 or lo >= tr:
            return 0.0
        u = _eq1_integral(hi, tr, r) - _eq1_integral(lo, tr, r)
        if p[P_DEF_SIGMA] != 0.0:
            u += _floor_integral(max(lo, 0.0), min(hi, tr), tr, p)
        u /= 2.0 * beta
    return u if u > 0.0 else 0.0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def pass_offset(k, p):
    """Pass k's start offset, uniform in [-JIT, JIT] (a ball defect: rad of phi; a race
    defect: of the window coordinate a): splitmix64 of the pass index and the simulation's
    key, so that any pass's offset is known without a table."""
    z = np.uint64(p[P_DEF_KEY]) + np.uint64(k) * np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    u = float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return p[P_DEF_JIT] * (2.0 * u - 1.0)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def defect_contact(t, p):
    """Where the defect acts at t: ``(j, u, a, beta_per_root)``. Ball j of the defective
    bearing (-1: none) sees the excitation u (m) of the paper and edge profiles; with the
    rough profile u is 0 and the excitation is ``rough_depth(a, beta_per_root sqrt(delta))``
    with delta the ball's approach, evaluated in the contact loop (section 14)."""
    if p[P_DEF_ON] == 0.0:
        return -1, 0.0, 0.0, 0.0
    loc = p[P_DEF_LOC]
    rough = p[P_DEF_PROFILE] == PROFILE_ROUGH
    if loc == LOC_BALL:
        if not rough:
            return 0, defect_displacement(t, p), 0.0, 0.0
        tr = p[P_DEF_TR]
        phi = p[P_DEF_PHI0] + p[P_DEF_WB] * t
        k = math.floor(phi / math.pi)
        a = phi - math.pi * k
        ok = pass_offset(k, p)
        ok1 = pass_offset(k + 1, p)
        if a > 0.5 * (ok + tr + math.pi + ok1):  # past the gap's middle: the next pass
            k += 1
            a -= math.pi + ok1
        else:
            a -= ok
        if p[P_DEF_WANDER] != 0.0 and not _gate(k, p):
            return -1, 0.0, 0.0, 0.0
        # even passes face the outer race (phi mod 2 pi in [0, theta_R]), odd the inner
        beta = p[P_DEF_BETA_O] if k % 2 == 0 else p[P_DEF_BETA_I]
        return 0, 0.0, a, beta
    z = int(p[P_BRG + int(p[P_DEF_BRG]) * BLOCK + B_Z])
    chi = p[P_DEF_RPH0] + p[P_DEF_RRATE] * t
    per = p[P_DEF_RPER]
    sc = p[P_DEF_RSCALE]
    tr = p[P_DEF_TR]
    k = math.floor(chi / per)
    a = (chi - per * k) * sc
    if rough:  # each ball's pass jittered by slip, as a rough ball's (section 14)
        ok = pass_offset(k, p)
        ok1 = pass_offset(k + 1, p)
        if a > 0.5 * (ok + tr + per * sc + ok1):  # past the gap's middle: the next pass
            k += 1
            a -= per * sc + ok1
        else:
            a -= ok
    elif a > 0.5 * (tr + per * sc):  # past the gap's middle: the next ball's pass
        k += 1
        a -= per * sc
    # the ball in the window: -k mod Z on the outer race (the balls run forward over it),
    # k mod Z on the inner (it runs ahead of the balls)
    j = int(k) % z if loc == LOC_INNER else (-int(k)) % z
    if rough:
        beta = p[P_DEF_BETA_O] if loc == LOC_OUTER else p[P_DEF_BETA_I]
        return j, 0.0, a, beta
    if a <= 0.0 or a > tr:
        return -1, 0.0, 0.0, 0.0
    return j, _point_profile(a, tr, p), 0.0, 0.0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _gate(k, p):
    """``pass_meets(k, p)``, read from the table ``with_gate_table`` appended to p when it
    covers pass k (the same values, computed once per pass instead of at every RHS call in
    the window: 16 cosines each)."""
    if p.shape[0] > N_PARAMS:
        i = k - int(p[N_PARAMS])
        if 0 <= i < int(p[N_PARAMS + 1]):
            return p[N_PARAMS + 2 + i] != 0.0
    return pass_meets(k, p)


#: the most passes ``with_gate_table`` tabulates (8 MiB); later passes are computed as before
GATE_TABLE_MAX = 1 << 20


@njit(cache=True, nogil=True, error_model="numpy")
def with_gate_table(p, t0, t_end):
    """p, or, when the wander gates the defect, a copy of p with ``pass_meets`` of every pass
    between t0 and t_end appended: ``(k_first, count, met 1.0/0.0 ...)`` after N_PARAMS."""
    if p[P_DEF_ON] == 0.0 or p[P_DEF_WANDER] == 0.0 or p[P_DEF_LOC] != LOC_BALL:
        return p  # (the wander is the ball's spin axis: a race defect never reads the gate)
    phi0 = p[P_DEF_PHI0]
    wb = p[P_DEF_WB]
    k0 = math.floor((phi0 + wb * t0) / math.pi) - 1
    k1 = math.floor((phi0 + wb * t_end) / math.pi) + 1
    nk = min(k1 - k0 + 1, GATE_TABLE_MAX)
    q = np.empty(N_PARAMS + 2 + nk)
    q[:N_PARAMS] = p[:N_PARAMS]
    q[N_PARAMS] = k0
    q[N_PARAMS + 1] = nk
    for i in range(nk):
        q[N_PARAMS + 2 + i] = 1.0 if pass_meets(k0 + i, p) else 0.0
    return q


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def pass_meets(k, p):
    """Whether pass k of the defect (its window ``phi mod pi``, k = floor(phi / pi)) finds the
    race: the wander process, read at the window's start, is below its contact level
    (docs/model.md section 12)."""
    tk = (k * math.pi - p[P_DEF_PHI0]) / p[P_DEF_WB]
    acc = 0.0
    for i in range(WANDER_TERMS):
        acc += math.cos(p[P_DEF_WAND + 2 * i] * tk + p[P_DEF_WAND + 2 * i + 1])
    return acc * math.sqrt(2.0 / WANDER_TERMS) < p[P_DEF_ZC]


@njit(cache=True, nogil=True, error_model="numpy")
def next_breakpoint(t, p):
    """First defect-window edge (start, middle, end) strictly after t; inf without a defect.

    ``u_f`` has kinks there, so the integrators land their steps on these instants.
    """
    if p[P_DEF_ON] == 0.0 or p[P_DEF_PROFILE] == PROFILE_ROUGH:
        return np.inf  # rough: the kinks move with the contact's width, so with the state
    if p[P_DEF_LOC] != LOC_BALL:
        return _race_breakpoint(t, p)
    wb = p[P_DEF_WB]
    tr = p[P_DEF_TR]
    phi0 = p[P_DEF_PHI0]
    n = math.floor((phi0 + wb * t) / math.pi) - 1.0
    margin = 1e-13 + 1e-15 * abs(t)
    if p[P_DEF_PROFILE] == 0.0:
        for k in range(4):
            base = (n + k) * math.pi - phi0
            for j in range(3):
                tb = (base + 0.5 * j * tr) / wb
                if tb > t + margin:
                    return tb
        return np.inf
    x = p[P_DEF_EXIT]  # edge: the rest and the exit are kinks too
    for k in range(4):
        base = (n + k) * math.pi - phi0
        for j in range(4):
            off = 0.0 if j == 0 else (0.5 * tr if j == 1 else (tr - x if j == 2 else tr))
            tb = (base + off) / wb
            if tb > t + margin:
                return tb
    return np.inf


@njit(cache=True, nogil=True, error_model="numpy")
def _race_breakpoint(t, p):
    """``next_breakpoint`` of a race defect: the instants a ball crosses its window's start,
    middle, end (and, for the edge profile, the exit's start)."""
    per = p[P_DEF_RPER]
    sc = p[P_DEF_RSCALE]
    rate = p[P_DEF_RRATE]
    chi0 = p[P_DEF_RPH0]
    tr = p[P_DEF_TR]
    x = p[P_DEF_EXIT] if p[P_DEF_PROFILE] == PROFILE_EDGE else 0.5 * tr
    n = math.floor((chi0 + rate * t) / per) - 1.0
    margin = 1e-13 + 1e-15 * abs(t)
    for k in range(4):
        base = (n + k) * per - chi0
        for j in range(4):
            off = 0.0 if j == 0 else (0.5 * tr if j == 1 else (tr - x if j == 2 else tr))
            tb = (base + off / sc) / rate
            if tb > t + margin:
                return tb
    return np.inf


# ----------------------------------------------------------------------- sine and cosine


# sine and cosine without a library call (docs/model.md section 16): Cody-Waite reduction by
# pi/2 in three parts (the first two of 33 significant bits, so that k times them is exact for
# |k| < 2^20), then the Taylor series on [-pi/4, pi/4] to the terms of order 17 and 16, whose
# first omitted terms are under 8e-20 and 2e-18 there
_PIO2_1 = 1.5707963267341256  # pi/2 to 33 bits
_PIO2_2 = 6.077100506303966e-11  # the next 33 bits
_PIO2_3 = 2.0222662487959506e-21  # the rest, to 53 bits
_TWO_OVER_PI = 0.6366197723675814
SINCOS_MAX = 8.0e5  # |x| below 2^19 pi/2; beyond it the library's sin and cos
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17 = (
    (-1.0) ** i / math.factorial(2 * i + 1) for i in range(1, 9))
_C4, _C6, _C8, _C10, _C12, _C14, _C16 = (
    (-1.0) ** i / math.factorial(2 * i) for i in range(2, 9))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def sincos(x):
    """``(sin x, cos x)``, each within two units in the last place of 1 of the library's,
    inlined where it is called: no call, no branch on the quadrant, the polynomials by
    Estrin's scheme (products of powers of r^2 side by side), so that its chain of dependent
    operations is about a third of Horner's and the RHS's three sincos run at once
    (section 16)."""
    if not abs(x) < SINCOS_MAX:
        return math.sin(x), math.cos(x)
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    z2 = z * z
    z4 = z2 * z2
    ps = ((_S3 + _S5 * z) + z2 * (_S7 + _S9 * z)) + z4 * (
        (_S11 + _S13 * z) + z2 * (_S15 + _S17 * z))
    pc = ((_C4 + _C6 * z) + z2 * (_C8 + _C10 * z)) + z4 * ((_C12 + _C14 * z) + z2 * _C16)
    sn = r + (r * z) * ps  # sin r
    cs = (1.0 - 0.5 * z) + z2 * pc  # cos r
    q = int(k) & 3  # x = k pi/2 + r: (sin, cos) x = (sn, cs), (cs, -sn), (-sn, -cs), (-cs, sn)
    odd = (q & 1) == 1
    a = cs if odd else sn
    b = sn if odd else cs
    return a * float(1 - (q & 2)), b * float(1 - 2 * ((q ^ (q >> 1)) & 1))


# ----------------------------------------------------------------------- contact forces


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def cage_sincos(p, b, t):
    """``(sin, cos)(w_c t)`` of bearing b's cage: ball j's angle at t is
    ``w_c t + theta_0 + 2 pi j / Z``, whose cosine and sine at t = 0 the table ``P_BALLS``
    holds."""
    return sincos(p[P_BRG + b * BLOCK + B_WC] * t)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def bearing_force(x, y, t, p, b, uf):
    """Hertz force ``(fx, fy)`` (N) of bearing b (0 front, 1 rear) on its journal at (x, y).

    ``delta_j = x cos(theta_j) + y sin(theta_j) - u - u_f,j`` and ``Q_j = k_n delta_j^1.5`` for
    ``delta_j > 0``; ``uf`` is the defect's excitation, applied to ball 0 of the bearing. The
    test bearing's balls of unequal sizes (section 17) add each ball's excess ``e_j``.
    """
    sw, cw = cage_sincos(p, b, t)
    if sized_balls(p, b):
        return contact_at(x, y, cw, sw, p, b, uf, 0, 0.0, 0.0)
    return contact(x, y, cw, sw, p, b, uf)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def sized_balls(p, b):
    """Whether bearing b is the test bearing and its balls' sizes differ (section 17)."""
    return p[P_BALL_VAR] != 0.0 and b == int(p[P_DEF_BRG])


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def contact(x, y, cw, sw, p, b, uf):
    """``bearing_force`` with the cage's ``(cos, sin)(w_c t)`` given (the RHS computes the
    sincos of its three angles together). The sums run in the cage's frame, each ball's
    angle read from the table ``P_BALLS`` (no rotation from ball to ball, whose serial chain
    bounded the loop); see docs/model.md section 16."""
    o = P_BRG + b * BLOCK
    z = int(p[o + B_Z])
    kn = p[o + B_KN]
    u = p[o + B_U]
    tab = P_BALLS + 2 * MAX_BALLS * b
    xr = x * cw + y * sw  # the journal in the cage's frame: delta_j = xr c0_j + yr s0_j - u
    yr = y * cw - x * sw
    fx = 0.0
    fy = 0.0
    c0 = p[tab]
    s0 = p[tab + MAX_BALLS]
    d = xr * c0 + yr * s0 - u - uf
    if d > 0.0:
        q = kn * d * math.sqrt(d)
        fx = q * c0
        fy = q * s0
    for j in range(1, z):
        c0 = p[tab + j]
        s0 = p[tab + MAX_BALLS + j]
        d = xr * c0 + yr * s0 - u
        if d > 0.0:
            q = kn * d * math.sqrt(d)
            fx += q * c0
            fy += q * s0
    # back from the cage's frame to the fixed one
    return fx * cw - fy * sw, fy * cw + fx * sw


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def contact_at(x, y, cw, sw, p, b, uf, jd, a, beta):
    """``contact`` with the defect on ball ``jd`` (-1: none), as ``defect_contact`` gives it:
    with ``beta`` > 0 (the rough profile) that ball's excitation is
    ``rough_depth(a, beta sqrt(delta))`` at its approach delta, else ``uf`` (section 14). Each
    ball's approach gains its size excess ``e_j`` (section 17; zeros when the balls are equal,
    which leave every sum as it was)."""
    o = P_BRG + b * BLOCK
    z = int(p[o + B_Z])
    kn = p[o + B_KN]
    u = p[o + B_U]
    tab = P_BALLS + 2 * MAX_BALLS * b
    sized = sized_balls(p, b)
    xr = x * cw + y * sw
    yr = y * cw - x * sw
    fx = 0.0
    fy = 0.0
    for j in range(z):
        c0 = p[tab + j]
        s0 = p[tab + MAX_BALLS + j]
        d = xr * c0 + yr * s0 - u
        if sized:
            d += p[P_BALL_E + j]
        if j == jd:
            if beta > 0.0:
                if d > 0.0:  # an unloaded ball stays out of contact whatever the pit
                    d -= rough_depth(a, beta * math.sqrt(d), p)
            else:
                d -= uf
        if d > 0.0:
            q = kn * d * math.sqrt(d)
            fx += q * c0
            fy += q * s0
    return fx * cw - fy * sw, fy * cw + fx * sw


@njit(cache=True, nogil=True, error_model="numpy")
def bearing_stiffness(x, y, t, p, b, uf):
    """Tangent stiffness ``(kxx, kxy, kyy)`` (N/m) of bearing b's Hertz forces at (x, y)."""
    o = P_BRG + b * BLOCK
    z = int(p[o + B_Z])
    kn = p[o + B_KN]
    u = p[o + B_U]
    tab = P_BALLS + 2 * MAX_BALLS * b
    sized = sized_balls(p, b)
    sw, cw = cage_sincos(p, b, t)
    kxx = 0.0
    kxy = 0.0
    kyy = 0.0
    for j in range(z):
        c0 = p[tab + j]
        s0 = p[tab + MAX_BALLS + j]
        c = cw * c0 - sw * s0
        s = sw * c0 + cw * s0
        d = x * c + y * s - u
        if sized:
            d += p[P_BALL_E + j]
        if j == 0:
            d -= uf
        if d > 0.0:
            kd = 1.5 * kn * math.sqrt(d)
            kxx += kd * c * c
            kxy += kd * c * s
            kyy += kd * s * s
    return kxx, kxy, kyy


# ----------------------------------------------------------------------- equations of motion


@njit(cache=True, nogil=True, error_model="numpy")
def rhs(t, st, p, dst):
    """Right-hand side of the equations of motion (paper eq. 5; with the housings of
    docs/model.md section 10 and the sensor path of section 11 when on) into ``dst``."""
    _rhs_part(t, st, p, dst, 3, True, True, False)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _rhs_any(t, st, p, dst, general):
    """``rhs``, or ``_rhs_general`` when ``general`` (``general_defect(p)``, found once per
    run): the integrators' call, so that ``rhs`` itself stays the paper model's leaf function
    (a call inside it, even one never taken, cost the default case 9 %)."""
    if general:
        _rhs_general(t, st, p, dst, 3, True, True)
    else:
        rhs(t, st, p, dst)


@njit(cache=True, nogil=True, error_model="numpy")
def _rhs_general(t, st, p, dst, brgs, unbalance, modes):
    """``_rhs_part`` with a race defect or the rough profile, as a function of its own (a call
    away from the paper model's right-hand side, which keeps its code as it was)."""
    _rhs_part(t, st, p, dst, brgs, unbalance, modes, True)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def general_defect(p):
    """A race defect, the rough profile (section 14) or balls of unequal sizes (section 17):
    the contact loop of ``contact_at``, in ``_rhs_general``."""
    return (p[P_DEF_LOC] != LOC_BALL or p[P_DEF_PROFILE] == PROFILE_ROUGH
            or p[P_BALL_VAR] != 0.0)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _rhs_part(t, st, p, dst, brgs, unbalance, modes, general):
    """``rhs`` evaluating only part of it: the contact of bearing b when bit b of ``brgs`` is
    set (its journal's and housing's accelerations are wrong otherwise), the unbalance when
    ``unbalance`` (the accelerations of nodes 1, 3 and 5 are wrong otherwise) and the sensor
    path's derivatives when ``modes``. What it does compute, it computes by the same
    operations in the same order as the whole, so those entries equal rhs's bit for bit; the
    recording uses it to evaluate only the accelerations it records (``_record_needs``)."""
    nd = int(p[P_NDOF])
    w = p[P_W]
    e = p[P_E]
    g = p[P_G]
    nload = int(p[P_LOAD_N])
    # the three angles' sincos first, side by side (no dependence between them)
    cw = 0.0
    sw = 0.0
    if unbalance or nload > 0:
        sw, cw = sincos(w * t)
    s0, c0, s1, c1 = 0.0, 1.0, 0.0, 1.0
    if brgs & 1:
        s0, c0 = cage_sincos(p, 0, t)
    if brgs & 2:
        s1, c1 = cage_sincos(p, 1, t)
    ew2 = e * w * w
    gk = g
    if nload > 0:  # the weight swinging at the shaft's harmonics (section 20)
        ch, sh, swing = cw, sw, 0.0
        for h in range(nload):
            swing += p[P_LOAD + 2 * h] * ch - p[P_LOAD + 2 * h + 1] * sh
            ch, sh = ch * cw - sh * sw, sh * cw + ch * sw
        gk = g * (1.0 + swing)
    for i in range(5):
        dst[i] = st[nd + i]
        dst[5 + i] = st[nd + 5 + i]
        m = p[P_M + i]
        if i % 2 == 0:  # unbalance at nodes 1, 3, 5
            dst[nd + i] = m * ew2 * cw
            dst[nd + 5 + i] = m * ew2 * sw - m * gk
        else:
            dst[nd + i] = 0.0
            dst[nd + 5 + i] = -m * gk
    for i in range(4):  # shaft springs and dampers between node i and i + 1
        k = p[P_K + i]
        c = p[P_C + i]
        fx = k * (st[i] - st[i + 1]) + c * (st[nd + i] - st[nd + 1 + i])
        fy = k * (st[5 + i] - st[6 + i]) + c * (st[nd + 5 + i] - st[nd + 6 + i])
        dst[nd + i] -= fx
        dst[nd + 1 + i] += fx
        dst[nd + 5 + i] -= fy
        dst[nd + 6 + i] += fy
    dbrg = int(p[P_DEF_BRG])
    uf, jd, a, beta = 0.0, -1, 0.0, 0.0
    if (brgs >> dbrg) & 1:
        if general:
            jd, uf, a, beta = defect_contact(t, p)
        else:
            uf = defect_displacement(t, p)
    cn = p[P_CN]
    for b in range(2):
        if not (brgs >> b) & 1:
            continue
        node = 1 + 2 * b
        ufb = uf if b == dbrg else 0.0
        cb = c0 if b == 0 else c1
        sb = s0 if b == 0 else s1
        if nd == 10:  # rigid housing: the outer ring is fixed
            if general and b == dbrg:
                fx, fy = contact_at(st[node], st[5 + node], cb, sb, p, b, uf, jd, a, beta)
            else:
                fx, fy = contact(st[node], st[5 + node], cb, sb, p, b, ufb)
            dst[nd + node] -= fx + cn * st[nd + node]
            dst[nd + 5 + node] -= fy + cn * st[nd + 5 + node]
        else:  # the contact acts between journal and housing (section 10)
            hx = 10 + b
            hy = 12 + b
            if general and b == dbrg:
                fx, fy = contact_at(st[node] - st[hx], st[5 + node] - st[hy], cb, sb, p, b,
                                    uf, jd, a, beta)
            else:
                fx, fy = contact(st[node] - st[hx], st[5 + node] - st[hy], cb, sb, p, b, ufb)
            fx += cn * (st[nd + node] - st[nd + hx])
            fy += cn * (st[nd + 5 + node] - st[nd + hy])
            dst[nd + node] -= fx
            dst[nd + 5 + node] -= fy
            o = P_HOUS + b * HBLOCK
            inv = 1.0 / p[o + H_M]
            dst[hx] = st[nd + hx]
            dst[hy] = st[nd + hy]
            dst[nd + hx] = (fx - p[o + H_KX] * st[hx] - p[o + H_CX] * st[nd + hx]) * inv
            dst[nd + hy] = (fy - p[o + H_KY] * st[hy] - p[o + H_CY] * st[nd + hy]) * inv - g
    for i in range(5):
        inv = 1.0 / p[P_M + i]
        dst[nd + i] *= inv
        dst[nd + 5 + i] *= inv
    ns = int(p[P_SEN_N])
    if modes and ns > 0:  # mount modes: q'' + 2 zeta w q' + w^2 q = gain a_in (section 11)
        a_in = dst[nd + int(p[P_SEN_DOF])]
        for k in range(ns):
            o = P_SEN_MODES + 3 * k
            wk = p[o]
            j = 2 * nd + 2 * k
            dst[j] = st[j + 1]
            dst[j + 1] = p[o + 2] * a_in - 2.0 * p[o + 1] * wk * st[j + 1] - wk * wk * st[j]


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def sensor_output(st, a_in, p):
    """What the sensor reads: ``direct a_in + sum_k w_k^2 q_k`` (docs/model.md section 11)."""
    nd = int(p[P_NDOF])
    out = p[P_SEN_D] * a_in
    for k in range(int(p[P_SEN_N])):
        wk = p[P_SEN_MODES + 3 * k]
        out += wk * wk * st[2 * nd + 2 * k]
    return out


# ----------------------------------------------------------------------- static equilibrium


@njit(cache=True, nogil=True, error_model="numpy")
def _chain(p, base, out):
    """Zero the nd x nd matrix ``out`` and add the chain of shaft elements ``p[base..base+3]``
    between neighbouring nodes, in x and y."""
    nd = out.shape[0]
    for i in range(nd):
        for j in range(nd):
            out[i, j] = 0.0
    for i in range(4):
        k = p[base + i]
        for a in range(2):
            o = 5 * a
            out[o + i, o + i] += k
            out[o + i + 1, o + i + 1] += k
            out[o + i, o + i + 1] -= k
            out[o + i + 1, o + i] -= k


@njit(cache=True, nogil=True, error_model="numpy")
def _couple(out, b, kxx, kxy, kyy):
    """Add bearing b's 2 x 2 block between its journal and its housing (the ground, with
    rigid housings)."""
    node = 1 + 2 * b
    dofs = (node, 5 + node, 10 + b, 12 + b)
    blk = ((kxx, kxy), (kxy, kyy))
    n = 2 if out.shape[0] == 10 else 4
    for i in range(n):
        for j in range(n):
            sign = 1.0 if (i < 2) == (j < 2) else -1.0
            out[dofs[i], dofs[j]] += sign * blk[i % 2][j % 2]


@njit(cache=True, nogil=True, error_model="numpy")
def stiffness_matrix(q, p, out):
    """The tangent stiffness (N/m) of the nd displacements at q, cage at its start angle and
    no defect: the shaft springs, each bearing's Hertz tangent and the housings' springs
    (docs/model.md sections 9 and 10). The static equilibrium's Newton step and the linearised
    model both use it."""
    _chain(p, P_K, out)
    flex = out.shape[0] > 10
    for b in range(2):
        node = 1 + 2 * b
        x = q[node] - q[10 + b] if flex else q[node]
        y = q[5 + node] - q[12 + b] if flex else q[5 + node]
        kxx, kxy, kyy = bearing_stiffness(x, y, 0.0, p, b, 0.0)
        _couple(out, b, kxx, kxy, kyy)
        if flex:
            o = P_HOUS + b * HBLOCK
            out[10 + b, 10 + b] += p[o + H_KX]
            out[12 + b, 12 + b] += p[o + H_KY]


@njit(cache=True, nogil=True, error_model="numpy")
def damping_matrix(p, out):
    """The viscous damping (N s/m) of the nd velocities: shaft dampers, c_n between journal and
    housing (the ground, with rigid housings) and the housings' dampers."""
    _chain(p, P_C, out)
    for b in range(2):
        _couple(out, b, p[P_CN], 0.0, p[P_CN])
        if out.shape[0] > 10:
            o = P_HOUS + b * HBLOCK
            out[10 + b, 10 + b] += p[o + H_CX]
            out[12 + b, 12 + b] += p[o + H_CY]


@njit(cache=True, nogil=True, error_model="numpy")
def _solve_dense(a, r, n):
    """Solve ``a x = r`` in place (r becomes x) by Gaussian elimination with partial pivoting."""
    for col in range(n):
        piv = col
        for row in range(col + 1, n):
            if abs(a[row, col]) > abs(a[piv, col]):
                piv = row
        if a[piv, col] == 0.0:
            return False
        if piv != col:
            for j in range(n):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
            r[col], r[piv] = r[piv], r[col]
        for row in range(col + 1, n):
            f = a[row, col] / a[col, col]
            for j in range(col, n):
                a[row, j] -= f * a[col, j]
            r[row] -= f * r[col]
    for col in range(n - 1, -1, -1):
        acc = r[col]
        for j in range(col + 1, n):
            acc -= a[col, j] * r[j]
        r[col] = acc / a[col, col]
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def _static_residual(q, p, res):
    """Static force balance at t = 0 under gravity alone (no unbalance, no defect): res = 0."""
    nd = q.shape[0]
    for i in range(5):
        res[i] = 0.0
        res[5 + i] = p[P_M + i] * p[P_G]
    for b in range(nd - 10 >> 1):  # housings: weight and foundation springs
        o = P_HOUS + b * HBLOCK
        res[10 + b] = p[o + H_KX] * q[10 + b]
        res[12 + b] = p[o + H_KY] * q[12 + b] + p[o + H_M] * p[P_G]
    for i in range(4):
        k = p[P_K + i]
        fx = k * (q[i] - q[i + 1])
        fy = k * (q[5 + i] - q[6 + i])
        res[i] += fx
        res[i + 1] -= fx
        res[5 + i] += fy
        res[6 + i] -= fy
    for b in range(2):
        node = 1 + 2 * b
        if nd == 10:
            fx, fy = bearing_force(q[node], q[5 + node], 0.0, p, b, 0.0)
        else:
            fx, fy = bearing_force(q[node] - q[10 + b], q[5 + node] - q[12 + b], 0.0, p, b,
                                   0.0)
            res[10 + b] -= fx
            res[12 + b] -= fy
        res[node] += fx
        res[5 + node] += fy
    s = 0.0
    for i in range(nd):
        s += res[i] * res[i]
    return math.sqrt(s)


@njit(cache=True, nogil=True, error_model="numpy")
def static_equilibrium(p, q):
    """Newton's method for the static equilibrium under gravity; q (nd) in and out (m).

    Starts where the caller put q (the driver sags the rotor past the clearance so that balls
    carry load) and backtracks on the residual norm. Returns a status code.
    """
    nd = q.shape[0]
    res = np.empty(nd)
    trial = np.empty(nd)
    jac = np.zeros((nd, nd))
    scale = 0.0
    for i in range(5):
        scale += p[P_M + i] * p[P_G]
    tol = 1e-11 * max(scale, 1.0)
    r0 = _static_residual(q, p, res)
    for it in range(100):
        if r0 < tol:
            return OK
        stiffness_matrix(q, p, jac)
        for i in range(nd):
            trial[i] = -res[i]
        if not _solve_dense(jac, trial, nd):
            return NO_EQUILIBRIUM
        lam = 1.0
        for ls in range(40):
            for i in range(nd):
                res[i] = q[i] + lam * trial[i]
            # res is reused as the trial point; evaluate its residual into jac's first row
            r1 = _static_residual(res, p, jac[0])
            if r1 < r0 or lam < 1e-6:
                for i in range(nd):
                    q[i] = res[i]
                for i in range(nd):
                    res[i] = jac[0, i]
                r0 = r1
                break
            lam *= 0.5
    return OK if r0 < tol else NO_EQUILIBRIUM


# ----------------------------------------------------------------------- recording


@njit(cache=True, nogil=True, error_model="numpy")
def _any_acc(channels):
    for c in range(channels.shape[0]):
        if channels[c, 0] >= CH_ACC:
            return True
    return False


@njit(cache=True, nogil=True, error_model="numpy")
def _record_needs(channels, nd):
    """What of the RHS the recorded accelerations need, as ``_rhs_part``'s ``(brgs,
    unbalance)``: displacement DOF d is node d % 5 (d < 10) or bearing (d - 10) % 2's housing;
    nodes 1 and 3 (indices) carry bearings 0 and 1, nodes 0, 2, 4 the unbalance."""
    brgs = 0
    unbalance = False
    for c in range(channels.shape[0]):
        if channels[c, 0] < CH_ACC:
            continue
        d = channels[c, 1]
        if d >= 10:
            brgs |= 1 << ((d - 10) % 2)
        else:
            node = d % 5
            if node % 2 == 0:
                unbalance = True
            else:
                brgs |= 1 << (node // 2)
    return brgs, unbalance


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _record_body(t, st, p, channels, need_acc, out, i, work, brgs, unbalance, general):
    """Write output sample i of every channel from the state st at time t; the accelerations
    come from the part of the RHS they need (``_record_needs``)."""
    nd = int(p[P_NDOF])
    if need_acc:
        if general:
            _rhs_general(t, st, p, work, brgs, unbalance, False)
        else:
            _rhs_part(t, st, p, work, brgs, unbalance, False, False)
    for c in range(channels.shape[0]):
        kind = channels[c, 0]
        dof = channels[c, 1]
        if kind == CH_DISP:
            out[c, i] = st[dof]
        elif kind == CH_VEL:
            out[c, i] = st[nd + dof]
        elif kind == CH_ACC:
            out[c, i] = work[nd + dof]
        else:
            out[c, i] = sensor_output(st, work[nd + dof], p)


@njit(cache=True, nogil=True, error_model="numpy")
def _record(t, st, p, channels, need_acc, out, i, work, brgs, unbalance):
    """``_record_body`` for the paper's contact."""
    _record_body(t, st, p, channels, need_acc, out, i, work, brgs, unbalance, False)


@njit(cache=True, nogil=True, error_model="numpy")
def _record_general(t, st, p, channels, need_acc, out, i, work, brgs, unbalance):
    """``_record_body`` with a race defect or the rough profile (section 14)."""
    _record_body(t, st, p, channels, need_acc, out, i, work, brgs, unbalance, True)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _record_any(t, st, p, channels, need_acc, out, i, work, brgs, unbalance, general):
    if general:
        _record_general(t, st, p, channels, need_acc, out, i, work, brgs, unbalance)
    else:
        _record(t, st, p, channels, need_acc, out, i, work, brgs, unbalance)


@njit(cache=True, nogil=True, error_model="numpy")
def _state_ok(st, nd):
    for i in range(st.shape[0]):
        if not math.isfinite(st[i]):
            return NOT_FINITE
    for i in range(nd):
        if abs(st[i]) > DIVERGE_M:
            return DIVERGED
    return OK


# ----------------------------------------------------------------------- borrowed views


def _borrowed(arr):
    """A view of ``arr`` that holds no reference to its memory (a null owner, as numba's
    ``carray`` views have), for use while ``arr`` itself stays alive in the caller.

    Numba counts references across calls between kernels: each RHS call took and dropped one
    on every array argument, two atomic operations apiece, 17 % of the default case's kernel
    time (a perf profile, docs/model.md section 16). On a view with a null owner the counting
    is a test and a return. Values, order of operations and outputs are unchanged. In plain
    Python (``NUMBA_DISABLE_JIT=1``) it is the array itself."""
    return arr


@intrinsic
def _null_owner_view(typingctx, arr):
    """``_borrowed``'s compiled form."""
    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, value=args[0])
        dst = context.make_array(sig.return_type)(context, builder)
        context.populate_array(dst, data=src.data, shape=src.shape, strides=src.strides,
                               itemsize=src.itemsize, meminfo=None)
        return dst._getvalue()
    return arr(arr), codegen


@overload(_borrowed)
def _borrowed_compiled(arr):
    return lambda arr: _null_owner_view(arr)


# ----------------------------------------------------------------------- Dormand-Prince 5(4)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _dopri5_body(p, y0, t0, t_first, dt_out, channels, settings, out, counters, own,
                 general):
    """Adaptive Dormand-Prince 5(4) from the state y0 at t0, recording at ``t_first + i dt_out``
    (``t_first >= t0``).

    Error per step in the max norm of ``err_i / (atol_i + rtol max|y_i|)`` (every component
    within its tolerance: the RMS norm lets the defective journal's error hide among the other
    nineteen) with Hairer's PI step-size control; the continuous extension of order 4 gives the samples; steps never
    cross a defect-window edge (``next_breakpoint``).
    """
    n_out = out.shape[1]
    rtol = settings[S_RTOL]
    atol_d = settings[S_ATOL_D]
    atol_v = settings[S_ATOL_V]
    max_steps = int(settings[S_MAX_STEPS])
    t_end = t_first + (n_out - 1) * dt_out
    need_acc = _any_acc(channels)
    n = y0.shape[0]
    nd = int(p[P_NDOF])
    brgs, unbalance = _record_needs(channels, nd)

    # the work arrays are rows of ``own``, which the caller holds for the whole run: the
    # loop uses views of it, of p, channels and out that hold no reference (``_borrowed``)
    own[0] = y0
    y = _borrowed(own[0])
    yn = _borrowed(own[1])
    yt = _borrowed(own[2])
    k1 = _borrowed(own[3])
    k2 = _borrowed(own[4])
    k3 = _borrowed(own[5])
    k4 = _borrowed(own[6])
    k5 = _borrowed(own[7])
    k6 = _borrowed(own[8])
    k7 = _borrowed(own[9])
    work = _borrowed(own[10])
    sc = np.empty(n)
    p = _borrowed(p)
    channels = _borrowed(channels)
    out = _borrowed(out)

    t = t0
    _rhs_any(t, y, p, k1, general)
    h = min(1e-6, dt_out)
    facold = 1e-4
    rejected = False
    i_out = 0
    if t_first <= t0:  # the first sample is the initial state
        _record_any(t, y, p, channels, need_acc, out, 0, work, brgs, unbalance, general)
        i_out = 1
    tb = next_breakpoint(t, p)
    n_steps = 0
    n_rej = 0
    while i_out < n_out:
        if n_steps + n_rej >= max_steps:
            counters[0] = n_steps
            counters[1] = n_rej
            return TOO_MANY_STEPS
        h_free = h
        land = t_end
        if tb < land:
            land = tb
        clipped = False
        if t + h >= land - 1e-3 * h:
            h = land - t
            clipped = True
        if h <= 1e-14 * max(1.0, abs(t)):
            counters[0] = n_steps
            counters[1] = n_rej
            return STEP_UNDERFLOW
        for i in range(n):
            yt[i] = y[i] + h * (0.2 * k1[i])
        _rhs_any(t + 0.2 * h, yt, p, k2, general)
        for i in range(n):
            yt[i] = y[i] + h * (3.0 / 40.0 * k1[i] + 9.0 / 40.0 * k2[i])
        _rhs_any(t + 0.3 * h, yt, p, k3, general)
        for i in range(n):
            yt[i] = y[i] + h * (44.0 / 45.0 * k1[i] - 56.0 / 15.0 * k2[i] + 32.0 / 9.0 * k3[i])
        _rhs_any(t + 0.8 * h, yt, p, k4, general)
        for i in range(n):
            yt[i] = y[i] + h * (19372.0 / 6561.0 * k1[i] - 25360.0 / 2187.0 * k2[i]
                                + 64448.0 / 6561.0 * k3[i] - 212.0 / 729.0 * k4[i])
        _rhs_any(t + 8.0 / 9.0 * h, yt, p, k5, general)
        for i in range(n):
            yt[i] = y[i] + h * (9017.0 / 3168.0 * k1[i] - 355.0 / 33.0 * k2[i]
                                + 46732.0 / 5247.0 * k3[i] + 49.0 / 176.0 * k4[i]
                                - 5103.0 / 18656.0 * k5[i])
        t_new = land if clipped else t + h
        _rhs_any(t_new, yt, p, k6, general)
        for i in range(n):
            yn[i] = y[i] + h * (35.0 / 384.0 * k1[i] + 500.0 / 1113.0 * k3[i]
                                + 125.0 / 192.0 * k4[i] - 2187.0 / 6784.0 * k5[i]
                                + 11.0 / 84.0 * k6[i])
        _rhs_any(t_new, yn, p, k7, general)
        err = 0.0
        for i in range(n):
            # displacement-like (q and the mount's modal displacements) or velocity-like
            atol = atol_d if i < nd or (i >= 2 * nd and (i - 2 * nd) % 2 == 0) else atol_v
            sc[i] = atol + rtol * max(abs(y[i]), abs(yn[i]))
            e = h * (71.0 / 57600.0 * k1[i] - 71.0 / 16695.0 * k3[i] + 71.0 / 1920.0 * k4[i]
                     - 17253.0 / 339200.0 * k5[i] + 22.0 / 525.0 * k6[i] - 1.0 / 40.0 * k7[i])
            err = max(err, abs(e) / sc[i])
        if not math.isfinite(err):
            err = 1e10
        fac11 = err ** 0.17
        if err <= 1.0:
            fac = fac11 / facold ** 0.04
            fac = max(0.1, min(5.0, fac / 0.9))
            h_next = h / fac
            if rejected:
                h_next = min(h_next, h)
            if clipped:
                h_next = max(h_next, h_free)
            facold = max(err, 1e-4)
            # samples that fall in (t, t_new]: Hairer's dense output of order 4
            if t_first + i_out * dt_out <= t_new:
                for i in range(n):
                    r2 = yn[i] - y[i]
                    r3 = h * k1[i] - r2
                    r4 = r2 - h * k7[i] - r3
                    r5 = h * (-12715105075.0 / 11282082432.0 * k1[i]
                              + 87487479700.0 / 32700410799.0 * k3[i]
                              - 10690763975.0 / 1880347072.0 * k4[i]
                              + 701980252875.0 / 199316789632.0 * k5[i]
                              - 1453857185.0 / 822651844.0 * k6[i]
                              + 69997945.0 / 29380423.0 * k7[i])
                    k2[i] = r2  # reuse stage storage for the interpolant's coefficients
                    k3[i] = r3
                    k4[i] = r4
                    k5[i] = r5
                while i_out < n_out:
                    ts = t_first + i_out * dt_out
                    if ts > t_new:
                        break
                    th = (ts - t) / h
                    th1 = 1.0 - th
                    for i in range(n):
                        yt[i] = y[i] + th * (k2[i] + th1 * (k3[i] + th * (k4[i] + th1 * k5[i])))
                    _record_any(ts, yt, p, channels, need_acc, out, i_out, work, brgs,
                                unbalance, general)
                    i_out += 1
            t = t_new
            for i in range(n):
                y[i] = yn[i]
                k1[i] = k7[i]
            status = _state_ok(y, nd)
            if status != OK:
                counters[0] = n_steps
                counters[1] = n_rej
                return status
            if clipped and t == tb:
                tb = next_breakpoint(t, p)
            h = h_next
            rejected = False
            n_steps += 1
        else:
            h = h / min(5.0, fac11 / 0.9)
            rejected = True
            n_rej += 1
    counters[0] = n_steps
    counters[1] = n_rej
    return OK


# ----------------------------------------------------------------------- classical RK4


@njit(cache=True, nogil=True, error_model="numpy")
def _dopri5(p, y0, t0, t_first, dt_out, channels, settings, out, counters, own):
    """``_dopri5_body`` for the paper's contact (its own machine code: no branch to the
    general one's anywhere in its loop); ``own``: an (N_WORK_DOPRI5, n) array for its work,
    held by the caller for the whole run (``simulate_from`` makes it; its shape unchecked)."""
    return _dopri5_body(p, y0, t0, t_first, dt_out, channels, settings, out, counters, own,
                        False)


@njit(cache=True, nogil=True, error_model="numpy")
def _dopri5_general(p, y0, t0, t_first, dt_out, channels, settings, out, counters, own):
    """``_dopri5_body`` with a race defect or the rough profile (section 14)."""
    return _dopri5_body(p, y0, t0, t_first, dt_out, channels, settings, out, counters, own,
                        True)


@njit(cache=True, nogil=True, error_model="numpy")
def _rk4_step(t, h, y, p, k1, k2, k3, k4, yt, general):
    n = y.shape[0]
    _rhs_any(t, y, p, k1, general)
    for i in range(n):
        yt[i] = y[i] + 0.5 * h * k1[i]
    _rhs_any(t + 0.5 * h, yt, p, k2, general)
    for i in range(n):
        yt[i] = y[i] + 0.5 * h * k2[i]
    _rhs_any(t + 0.5 * h, yt, p, k3, general)
    for i in range(n):
        yt[i] = y[i] + h * k3[i]
    _rhs_any(t + h, yt, p, k4, general)
    for i in range(n):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, nogil=True, error_model="numpy")
def _rk4(p, y0, t0, t_first, dt_out, channels, settings, out, counters, own, general):
    """Fixed-step RK4, ``substeps`` steps per sample interval, split at defect-window edges;
    ``own``: an (N_WORK_RK4, n) array for its work."""
    n_out = out.shape[1]
    sub = int(settings[S_SUBSTEPS])
    h = dt_out / sub
    need_acc = _any_acc(channels)
    n = y0.shape[0]
    nd = int(p[P_NDOF])
    brgs, unbalance = _record_needs(channels, nd)
    own[0] = y0  # as in _dopri5_body: views of what the caller holds
    y = _borrowed(own[0])
    k1 = _borrowed(own[1])
    k2 = _borrowed(own[2])
    k3 = _borrowed(own[3])
    k4 = _borrowed(own[4])
    yt = _borrowed(own[5])
    work = _borrowed(own[6])
    p = _borrowed(p)
    channels = _borrowed(channels)
    out = _borrowed(out)
    t = t0
    tb = next_breakpoint(t, p)
    n_steps = 0
    for i_out in range(n_out):
        target = t_first + i_out * dt_out
        while t < target:
            t_next = t + h
            if t_next > target - 1e-6 * h:
                t_next = target
            if tb < t_next:
                t_next = tb
            _rk4_step(t, t_next - t, y, p, k1, k2, k3, k4, yt, general)
            if t_next == tb:
                tb = next_breakpoint(t_next, p)
            t = t_next
            n_steps += 1
            status = _state_ok(y, nd)
            if status != OK:
                counters[0] = n_steps
                return status
        _record_any(t, y, p, channels, need_acc, out, i_out, work, brgs, unbalance, general)
    counters[0] = n_steps
    counters[1] = 0
    return OK


# ----------------------------------------------------------------------- drivers' entry points


@njit(cache=True, nogil=True, error_model="numpy")
def simulate_one(p, y0, t_first, dt_out, channels, settings, out, counters):
    """Integrate one case from state y0 at t = 0 and record ``out[c, i]`` at
    ``t_first + i dt_out``. Returns a status code (0 = ok); counters gets (steps, rejections)."""
    return simulate_from(p, y0, 0.0, t_first, dt_out, channels, settings, out, counters)


@njit(cache=True, nogil=True, error_model="numpy")
def simulate_from(p, y0, t0, t_first, dt_out, channels, settings, out, counters):
    """``simulate_one`` from the state y0 at time t0 (the excitations' phases follow the
    absolute time, so a run continued from its own state at t0 follows the unbroken run,
    within the integrator's tolerance)."""
    pg = with_gate_table(p, t0, t_first + (out.shape[1] - 1) * dt_out)
    if settings[S_METHOD] == 0.0:
        own = np.empty((N_WORK_DOPRI5, y0.shape[0]))
        if general_defect(p):
            return _dopri5_general(pg, y0, t0, t_first, dt_out, channels, settings, out,
                                   counters, own)
        return _dopri5(pg, y0, t0, t_first, dt_out, channels, settings, out, counters, own)
    own = np.empty((N_WORK_RK4, y0.shape[0]))
    return _rk4(pg, y0, t0, t_first, dt_out, channels, settings, out, counters, own,
                general_defect(p))


@njit(cache=True, parallel=True, error_model="numpy")
def simulate_batch(params, y0, t_first, dt_out, channels, settings, out, status, counters):
    """Many independent cases over the cores; case k's output depends on case k alone."""
    for k in prange(params.shape[0]):
        status[k] = simulate_one(params[k], y0[k], t_first, dt_out, channels, settings,
                                 out[k], counters[k])


@njit(cache=True, parallel=True, error_model="numpy")
def sample_batch(params, y0, t0, t_first, dt_out, channels, settings, out, status, counters):
    """Like ``simulate_batch``, with a start (``y0[k]`` at ``t0[k]``), a recording grid
    (``t_first[k]``, ``dt_out[k]``) and integrator settings (``settings[k]``) per case: the
    Poincare sections of a speed sweep, where each speed has its own revolution period, and
    the pairs of nearby trajectories of a Lyapunov exponent."""
    for k in prange(params.shape[0]):
        status[k] = simulate_from(params[k], y0[k], t0[k], t_first[k], dt_out[k], channels,
                                  settings[k], out[k], counters[k])


# ----------------------------------------------------------------------- decimation


@njit(cache=True, nogil=True, error_model="numpy")
def decimate(raw, taps, down, first, out):
    """``out[c, m]``: output sample ``first + m`` of scipy's ``upfirdn(taps, raw[c], 1, down)``
    (zero-padded), summed in upfirdn's order (oldest input first, from 0.0), so that it equals
    ``resample_poly``'s to the last bit when ``taps`` are its zero-padded filter. Computes only
    the samples kept, eight at a time where the filter lies inside the record (eight
    independent sums, each in upfirdn's order), which lets them overlap."""
    n_in = raw.shape[1]
    nt = taps.shape[0]
    n_out = out.shape[1]
    for c in range(raw.shape[0]):
        x = raw[c]
        m = 0
        while m < n_out:
            xi = (first + m) * down
            if m + 8 <= n_out and xi - nt + 1 >= 0 and xi + 7 * down <= n_in - 1:
                b0 = xi - nt + 1
                a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 0.0
                for i in range(nt):
                    h = taps[nt - 1 - i]
                    j = b0 + i
                    a0 += x[j] * h
                    a1 += x[j + down] * h
                    a2 += x[j + 2 * down] * h
                    a3 += x[j + 3 * down] * h
                    a4 += x[j + 4 * down] * h
                    a5 += x[j + 5 * down] * h
                    a6 += x[j + 6 * down] * h
                    a7 += x[j + 7 * down] * h
                out[c, m] = a0
                out[c, m + 1] = a1
                out[c, m + 2] = a2
                out[c, m + 3] = a3
                out[c, m + 4] = a4
                out[c, m + 5] = a5
                out[c, m + 6] = a6
                out[c, m + 7] = a7
                m += 8
                continue
            j0 = max(xi - nt + 1, 0)
            j1 = min(xi, n_in - 1)
            acc = 0.0
            for j in range(j0, j1 + 1):
                acc += x[j] * taps[xi - j]
            out[c, m] = acc
            m += 1
