"""An independent implementation of the model's equations with scipy, for checking the kernels.

Written plainly from docs/model.md, sharing nothing with ``brsbench.generator._kernels``: matrices
instead of loops for the rotor, every ball angle from its own cosine, the defect windows of
eq. 1 by their outer-race and inner-race definitions, the static equilibrium by
``scipy.optimize.fsolve`` and the integration by ``scipy.integrate.solve_ivp`` (DOP853),
restarted at each defect-window edge so that no step straddles a kink. With ``rotor.
flexible_housings`` the outer rings sit in housing masses on springs (docs/model.md section
10), and a sensor path's mount modes (section 11) are integrated beside them. Race defects and
the rough profile (section 14) are computed ball by ball from each ball's own angle, the
contact's average by Gauss-Legendre quadrature between the profile's kinks, and the passes'
offsets by a plain-Python splitmix64. The rotor's weight swinging with the shaft (section 20)
is the sum of its cosines at each time.
Only the bearing constants (k_n, frequencies, the contact's half-width, the raceway radii)
come from ``brsbench.generator.geometry``, which has its own tests against closed forms, and
the random draws from ``brsbench.generator.simulate.defect_draws``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from brsbench.generator.geometry import (ball_stiffness, characteristic_frequencies,
                                         get_bearing, half_width_per_root_approach,
                                         raceway_radius_m)
from brsbench.generator.simulate import ball_sizes, defect_draws, load_phases


class Oracle:
    def __init__(self, *, speed_rpm, defect_mm, clearance_um, theta0_front, theta0_rear, phi0,
                 rotor=None, sensor=None, location="ball", defect_model=None, seed=0):
        from brsbench.config import DefectModelConfig, RotorConfig

        r = rotor or RotorConfig()
        dm = defect_model or DefectModelConfig()
        self.flex = r.flexible_housings
        self.nd = 14 if self.flex else 10
        # housing b: mass, stiffness and damping (x, y) from its modal description
        self.housings = []
        for h in (r.front_housing, r.rear_housing):
            wx, wy = 2 * math.pi * h.freq_x_hz, 2 * math.pi * h.freq_y_hz
            self.housings.append(dict(m=h.mass_kg, kx=h.mass_kg * wx ** 2,
                                      ky=h.mass_kg * wy ** 2, cx=2 * h.zeta_x * h.mass_kg * wx,
                                      cy=2 * h.zeta_y * h.mass_kg * wy))
        # sensor: (input dof, direct, [(w, zeta, gain)...]) or None
        self.sensor = sensor
        self.m = np.array(r.masses_kg, float)
        ks = [r.k12, r.k23, r.k34, r.k45]
        cs = [r.c12, r.c23, r.c34, r.c45]
        self.Ks = self._chain(ks)
        self.Cs = self._chain(cs)
        self.cn = r.c_n
        self.e = r.e_um * 1e-6
        self.g = r.g
        self.w = 2 * math.pi * speed_rpm / 60
        self.u = clearance_um * 1e-6
        self.bearings = []
        for name, th0 in ((r.front_bearing, theta0_front), (r.rear_bearing, theta0_rear)):
            b = get_bearing(name)
            f = characteristic_frequencies(b, speed_rpm)
            self.bearings.append(dict(z=b.n_balls, kn=ball_stiffness(b, r.series),
                                      wc=2 * math.pi * f["fc"], th0=th0))
        self.defect_b = 0 if r.defect_bearing == "front" else 1
        db = get_bearing(r.front_bearing if self.defect_b == 0 else r.rear_bearing)
        # section 17: the test bearing's balls' diameters less their mean, added to each
        # ball's approach
        self.sizes = (ball_sizes(seed, db.n_balls, r.ball_size_um) if r.ball_size_um > 0
                      else np.zeros(db.n_balls))
        # section 20: the rotor's weight swinging at the shaft's harmonics, r_h and phi_h
        self.load_depths = np.asarray(r.load_modulation, float)
        self.load_phases = (load_phases(seed, self.load_depths.size) if self.load_depths.any()
                            else np.zeros(0))
        self.has_defect = defect_mm > 0
        self.dw = db.ball_m
        self.theta_r = 2 * math.asin(defect_mm / db.ball_mm) if self.has_defect else 0.0
        self.wb = 2 * math.pi * characteristic_frequencies(db, speed_rpm)["bsf"]
        self.phi0 = phi0
        # section 14: where the defect is, and the rough profile
        self.location = location
        self.rough = dm.profile == "rough"
        assert dm.profile in ("paper", "rough"), "the oracle carries eq. 1 and the rough profile"
        self.R = db.ball_m / 2
        self.series = r.series
        if location == "ball":
            arc_per_a = self.R
        else:
            self.length = defect_mm * 1e-3
            self.span = self.length / raceway_radius_m(db, location)
            arc_per_a = self.length / self.theta_r
        self.arc_per_a = arc_per_a
        if self.has_defect:
            d = defect_draws(seed, dm.roughness_corr_um * 1e-6, arc_per_a)
            self.inner_angle0 = d["inner_angle0"]
            self.key = d["key"]
            self.floor_terms = d["terms"]
            self.sigma = dm.roughness_um * 1e-6
            # a pass's offset: RMS jitter_pct of a ball pass (ball: pi of phi; race: one ball
            # spacing of the cage's angle, in the window coordinate)
            period = math.pi if location == "ball" else \
                2 * math.pi / db.n_balls * self.theta_r / self.span
            self.jitter = math.sqrt(3) * dm.jitter_pct / 100 * period
            self.hw = {race: half_width_per_root_approach(db, race, r.series)
                       for race in ("inner", "outer")}
            self.outer_angle = math.radians(dm.outer_angle_deg)

    @staticmethod
    def _chain(vals):
        a = np.zeros((5, 5))
        for i, v in enumerate(vals):
            a[i, i] += v
            a[i + 1, i + 1] += v
            a[i, i + 1] -= v
            a[i + 1, i] -= v
        return a

    def u_f(self, t):
        """Eq. 1: the defect's displacement excitation, outer- and inner-race windows apart."""
        if not self.has_defect:
            return 0.0
        phi = self.phi0 + self.wb * t
        tr = self.theta_r
        for theta in (phi % (2 * math.pi), (phi - math.pi) % (2 * math.pi)):
            if 0 <= theta <= tr / 2:
                return self.dw / 2 * (1 - math.cos(theta))
            if tr / 2 < theta <= tr:
                return self.dw / 2 * (1 - math.cos(tr - theta))
        return 0.0

    # ---- section 14

    def offset(self, k):
        """Pass k's start offset (rad of phi): splitmix64 of the key and k, mapped to
        [-J, J]."""
        mask = (1 << 64) - 1
        z = (self.key + k * 0x9E3779B97F4A7C15) & mask
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        z ^= z >> 31
        return self.jitter * (2 * ((z >> 11) / 2.0 ** 53) - 1)

    def floor(self, a):
        """The rough floor r(a) = sigma sqrt(2/N) sum cos(k a + psi) sin^2(pi a / theta_R)
        inside the window, 0 outside."""
        a = np.asarray(a, float)
        n = len(self.floor_terms)
        acc = sum(np.cos(k * a + psi) for k, psi in self.floor_terms)
        inside = (a > 0) & (a < self.theta_r)
        return np.where(inside, self.sigma * math.sqrt(2 / n) * acc
                        * np.sin(math.pi * a / self.theta_r) ** 2, 0.0)

    def pit(self, a):
        """Eq. 1's profile at window coordinate a (0 outside [0, theta_R])."""
        a = np.asarray(a, float)
        tr = self.theta_r
        b = np.where(a > tr / 2, tr - a, a)
        inside = (a > 0) & (a < tr)
        return np.where(inside, self.R * (1 - np.cos(b)), 0.0)

    def seen(self, a, beta):
        """The rough profile: pit plus floor averaged over [a - beta, a + beta], at least 0."""
        h = (lambda s: self.pit(s) + self.floor(s)) if self.rough else self.pit
        if not self.rough:
            return float(h(a))
        if beta <= 1e-9 * self.theta_r:
            return max(float(h(a)), 0.0)
        lo, hi = a - beta, a + beta
        cuts = [lo] + [c for c in (0.0, self.theta_r / 2, self.theta_r) if lo < c < hi] + [hi]
        x, w = np.polynomial.legendre.leggauss(24)
        total = 0.0
        for c0, c1 in zip(cuts[:-1], cuts[1:]):
            total += 0.5 * (c1 - c0) * np.sum(w * h(0.5 * (c1 - c0) * x + 0.5 * (c1 + c0)))
        return max(total / (2 * beta), 0.0)

    def ball_window(self, t):
        """``(a, race)`` of the defect on ball 0 at t, or None between passes."""
        phi = self.phi0 + self.wb * t
        k0 = math.floor(phi / math.pi)
        for k in (k0 - 1, k0, k0 + 1):
            start = k * math.pi + (self.offset(k) if self.rough else 0.0)
            a = phi - start
            margin = math.pi / 4
            if -margin < a < self.theta_r + margin:
                return a, "outer" if k % 2 == 0 else "inner"
        return None

    def race_coordinate(self, th, t):
        """Window coordinate a of each ball at angles th over a race defect, less its pass's
        offset with the rough profile. The pass is numbered as the defect meets the balls:
        ball j's n-th turn past an outer-race defect is pass Z n - j (the balls run forward
        over it: ball 0 first, then ball Z-1...), past an inner-race one Z n + j."""
        z = len(th)
        j = np.arange(z)
        if self.location == "outer":
            unwrapped = th - self.outer_angle + self.span / 2
        else:  # the defect turns with the shaft; the balls fall behind it
            unwrapped = self.inner_angle0 + self.w * t + self.span / 2 - th
        turns = np.floor((unwrapped + math.pi) / (2 * math.pi))
        raw = unwrapped - 2 * math.pi * turns  # in [-pi, pi)
        a = raw * self.theta_r / self.span
        if self.rough:
            passes = z * turns - j if self.location == "outer" else z * turns + j
            a = a - np.array([self.offset(int(k)) for k in passes])
        return a

    def excite(self, d, th, t):
        """Subtract the defect's excitation from the approaches d of the defective bearing's
        balls (at angles th)."""
        if not self.has_defect:
            return d
        d = d.copy()
        if self.location == "ball":
            w = self.ball_window(t)
            if w is not None:
                a, race = w
                beta = self.hw[race] * math.sqrt(max(d[0], 0)) / self.arc_per_a \
                    if self.rough else 0.0
                if not self.rough or d[0] > 0:
                    d[0] -= self.seen(a, beta) if self.rough else self.u_f(t)
            return d
        race = self.location
        for j, a in enumerate(self.race_coordinate(th, t)):
            if abs(a) > self.theta_r + math.pi / 8:
                continue
            if self.rough:
                if d[j] > 0:
                    d[j] -= self.seen(a, self.hw[race] * math.sqrt(d[j]) / self.arc_per_a)
            else:
                d[j] -= self.seen(a, 0.0)
        return d

    def hertz(self, b, x, y, t, uf):
        p = self.bearings[b]
        j = np.arange(p["z"])
        th = p["th0"] + 2 * math.pi * j / p["z"] + p["wc"] * t
        d = x * np.cos(th) + y * np.sin(th) - self.u
        if b == self.defect_b:
            d = d + self.sizes
        if b == self.defect_b and (self.location != "ball" or self.rough):
            d = self.excite(d, th, t)
        else:
            d[0] -= uf
        q = np.where(d > 0, p["kn"] * np.clip(d, 0, None) ** 1.5, 0.0)
        return np.sum(q * np.cos(th)), np.sum(q * np.sin(th))

    def accel(self, t, s):
        """The nd accelerations: rotor x, rotor y, then the housings' (x front, x rear,
        y front, y rear)."""
        nd = self.nd
        q, v = s[:nd], s[nd:2 * nd]
        x, y, vx, vy = q[:5], q[5:10], v[:5], v[5:10]
        unb = np.array([1, 0, 1, 0, 1.0]) * self.m * self.e * self.w ** 2
        fx = unb * math.cos(self.w * t) - self.Ks @ x - self.Cs @ vx
        swing = sum(r * math.cos(h * self.w * t + ph) for h, (r, ph) in
                    enumerate(zip(self.load_depths, self.load_phases), start=1))
        fy = (unb * math.sin(self.w * t) - self.m * self.g * (1.0 + swing) - self.Ks @ y
              - self.Cs @ vy)
        fh = np.zeros(4)  # net forces on the housings
        mh = np.zeros(4)
        uf = self.u_f(t)
        for b, node in ((0, 1), (1, 3)):
            # the outer ring's displacement and velocity: the housing's, or zero when rigid
            ox, oy = (q[10 + b], q[12 + b]) if self.flex else (0.0, 0.0)
            ovx, ovy = (v[10 + b], v[12 + b]) if self.flex else (0.0, 0.0)
            hx, hy = self.hertz(b, x[node] - ox, y[node] - oy, t,
                                uf if b == self.defect_b else 0.0)
            qx = hx + self.cn * (vx[node] - ovx)
            qy = hy + self.cn * (vy[node] - ovy)
            fx[node] -= qx
            fy[node] -= qy
            if self.flex:
                h = self.housings[b]
                fh[b] = qx - h["kx"] * ox - h["cx"] * ovx
                fh[2 + b] = qy - h["ky"] * oy - h["cy"] * ovy - h["m"] * self.g
                mh[b] = mh[2 + b] = h["m"]
        acc = np.concatenate([fx, fy]) / np.concatenate([self.m, self.m])
        if self.flex:
            acc = np.concatenate([acc, fh / mh])
        return acc

    def rhs(self, t, s):
        nd = self.nd
        a = self.accel(t, s)
        out = [s[nd:2 * nd], a]
        if self.sensor is not None:
            dof, _, modes = self.sensor
            for k, (w, z, g) in enumerate(modes):
                qk, dqk = s[2 * nd + 2 * k], s[2 * nd + 2 * k + 1]
                out.append(np.array([dqk, g * a[dof] - 2 * z * w * dqk - w * w * qk]))
        return np.concatenate(out)

    def sensor_reading(self, t, s):
        """What the sensor path gives: direct a_in + sum_k w_k^2 q_k."""
        dof, direct, modes = self.sensor
        a = self.accel(t, s)[dof]
        return direct * a + sum(w * w * s[2 * self.nd + 2 * k] for k, (w, _, _) in
                                enumerate(modes))

    def static(self):
        nd = self.nd

        def res(q_um):
            q = q_um * 1e-6
            x, y = q[:5], q[5:10]
            rx = self.Ks @ x
            ry = self.Ks @ y + self.m * self.g
            rh = np.zeros(nd - 10)
            for b, node in ((0, 1), (1, 3)):
                ox, oy = (q[10 + b], q[12 + b]) if self.flex else (0.0, 0.0)
                hx, hy = self.hertz(b, x[node] - ox, y[node] - oy, 0.0, 0.0)
                rx[node] += hx
                ry[node] += hy
                if self.flex:
                    h = self.housings[b]
                    rh[b] = h["kx"] * ox - hx
                    rh[2 + b] = h["ky"] * oy + h["m"] * self.g - hy
            return np.concatenate([rx, ry, rh])

        q0 = np.zeros(nd)
        q0[5:10] = -(self.u + 2e-6) * 1e6
        q_um, info, ok, msg = fsolve(res, q0, full_output=True, xtol=1e-13)
        assert ok == 1, msg
        return q_um * 1e-6

    def breakpoints(self, t0, t1):
        """Times in (t0, t1) where phi mod pi is 0, theta_R / 2 or theta_R (a ball defect), or
        a ball crosses a race defect's start, middle or end; none for the rough profile (its
        kinks move with the contact's width)."""
        if not self.has_defect or self.rough:
            return []
        if self.location != "ball":
            return self.race_breakpoints(t0, t1)
        out = []
        k0 = math.floor((self.phi0 + self.wb * t0) / math.pi) - 1
        k = k0
        while True:
            for off in (0.0, self.theta_r / 2, self.theta_r):
                t = (k * math.pi + off - self.phi0) / self.wb
                if t0 < t < t1:
                    out.append(t)
            if (k * math.pi - self.phi0) / self.wb > t1:
                break
            k += 1
        return sorted(out)

    def race_breakpoints(self, t0, t1):
        p = self.bearings[self.defect_b]
        out = []
        for j in range(p["z"]):
            th0 = p["th0"] + 2 * math.pi * j / p["z"]
            for off in (0.0, self.span / 2, self.span):
                # the ball's raw coordinate crosses off (mod 2 pi) at these times
                if self.location == "outer":
                    c0, rate = th0 - self.outer_angle + self.span / 2, p["wc"]
                else:
                    c0, rate = self.inner_angle0 + self.span / 2 - th0, self.w - p["wc"]
                n0 = math.floor((c0 + rate * t0 - off) / (2 * math.pi))
                for n in range(n0, n0 + int(rate * (t1 - t0) / (2 * math.pi)) + 2):
                    t = (off + 2 * math.pi * n - c0) / rate
                    if t0 < t < t1:
                        out.append(t)
        return sorted(out)

    def solve(self, t_eval, rtol=1e-11, atol=1e-16, method="DOP853"):
        """States at ``t_eval`` (s), from the static equilibrium at t = 0.

        ``atol`` may be one number or one per state component.
        """
        n = 2 * self.nd + (0 if self.sensor is None else 2 * len(self.sensor[2]))
        s = np.zeros(n)
        s[:self.nd] = self.static()
        t_end = float(t_eval[-1])
        edges = [0.0] + self.breakpoints(0.0, t_end) + [t_end]
        out = np.empty((n, len(t_eval)))
        for a, b in zip(edges[:-1], edges[1:]):
            sol = solve_ivp(self.rhs, (a, b), s, method=method, rtol=rtol, atol=atol,
                            dense_output=True)
            assert sol.success, sol.message
            sel = (t_eval >= a) & (t_eval <= b)
            if sel.any():
                out[:, sel] = sol.sol(t_eval[sel])
            s = sol.y[:, -1]
        return out
