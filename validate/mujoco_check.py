#!/usr/bin/env python3
"""Cross-check of keel's rapier validation with MuJoCo (DESIGN.md section 6).

Reads DIR/scene.json (written by `keel validate DIR`), rebuilds every scenario in MuJoCo
from the same mesh, explicit mass properties, initial states and parameters, runs it,
computes the same metrics as keel, prints a table of rapier against MuJoCo with the
tolerances used, writes DIR/mujoco_check.json, and exits with status 1 when the two
engines disagree (0 when they agree, 2 on bad input). The scene's mass properties are
checked first against this script's own integration of the written meshes (outer.obj and
hollow.stl, the mesh to be printed); a difference is a disagreement too.

Modelling, matched to keel's rapier world:
- the body: a free body whose geom is the outer mesh (MuJoCo collides with the convex hull
  of a mesh: for contact with a plane that is exact, the plane only ever touches the hull,
  and it is what keel gives rapier too); mass, centre of mass and full inertia tensor set
  explicitly with <inertial>, never derived from the geom;
- stand and spin: a ground plane z = 0, Coulomb friction with the scene's coefficient,
  sliding friction only (condim 3: no torsional or rolling friction, as in rapier's
  Coulomb model), elliptic friction cones, stiff contacts (solref timeconst 2 time steps);
- float: no plane and no contacts; at every step the buoyancy of the posed outer surface
  below the waterline (exact volume and centre of buoyancy of the clipped triangles, with
  the tetrahedra's apex on the plane: DESIGN.md section 2) as a force rho_f g V upward at
  the centre of buoyancy, plus damping force -b_l v_com and torque -b_a omega, all through
  xfrc_applied (a force and torque at the body's centre of mass, world frame).

Usage:  python validate/mujoco_check.py DIR [--integrator implicit|implicitfast|euler|rk4]
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np

try:
    import mujoco
except ImportError:  # pragma: no cover - reported to the user
    sys.stderr.write("mujoco_check: the 'mujoco' Python package is missing (pip install -r validate/requirements.txt)\n")
    sys.exit(2)

# Tolerances of the comparison, with the reason for each.
TOLERANCES = {
    # Both engines release the body at rest; it tips exactly when its centre of mass passes
    # the support edge, so both searches find the static angle. Contact compliance moves the
    # pivot by a fraction of a millimetre and each search has its own resolution: 1 degree.
    "stand_recoverable_tilt_deg": 1.0,
    # A fast top precesses at the slow root of I_perp cos(theta) W^2 - I_c w W + m g l = 0
    # in both; nutation averaged over the run and different integrators leave a few per cent.
    "spin_precession_rel": 0.10,
    # The float rest pose is set by the hydrostatics alone (the damping vanishes at rest, the
    # buoyancy rule is the same), so only the motion left at the end of the run differs.
    "float_heel_deg": 0.5,
    "float_trim_deg": 0.5,
    "float_draft_rel_to_design": 0.005,
    # Quasi-static GZ points: rapier's come from clipped tetrahedra, these from clipped
    # triangles with the apex on the waterplane (this script's numpy code): two exact
    # integrations, each heave at rest to 1e-9 of the weight.
    "float_gz_rel_to_max": 1e-6,
}


class CheckError(Exception):
    """Bad input: unreadable or inconsistent scene or mesh."""


# ---------------------------------------------------------------- mesh and geometry


def read_obj(path):
    """Vertices (n, 3) and triangles (m, 3) of an OBJ file; polygons as fans."""
    verts, tris = [], []
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as f:
            for line in f:
                parts = line.split()
                if not parts:
                    continue
                if parts[0] == "v" and len(parts) >= 4:
                    verts.append([float(parts[1]), float(parts[2]), float(parts[3])])
                elif parts[0] == "f" and len(parts) >= 4:
                    idx = []
                    for p in parts[1:]:
                        i = int(p.split("/")[0])
                        idx.append(i - 1 if i > 0 else len(verts) + i)
                    for k in range(1, len(idx) - 1):
                        tris.append([idx[0], idx[k], idx[k + 1]])
    except OSError as e:
        raise CheckError(f"cannot read {path}: {e}")
    v = np.asarray(verts, dtype=float)
    t = np.asarray(tris, dtype=np.int64)
    if len(t) == 0 or t.min() < 0 or t.max() >= len(v):
        raise CheckError(f"{path}: no triangles or face indices out of range")
    return v, t


def read_stl(path):
    """Vertices (3m, 3) and triangles (m, 3) of a binary STL file (each facet its own three
    corners; the welded mesh is not needed for volume integrals)."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise CheckError(f"cannot read {path}: {e}")
    if len(data) < 84:
        raise CheckError(f"{path}: too short for a binary STL")
    n = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    if len(data) < 84 + 50 * n or n == 0:
        raise CheckError(f"{path}: the header says {n} facets, the file holds {(len(data) - 84) // 50}")
    rec = np.frombuffer(data[84:84 + 50 * n], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    verts = rec["v"].astype(float).reshape(-1, 3)
    return verts, np.arange(3 * n, dtype=np.int64).reshape(n, 3)


def mass_properties(verts, tris, density):
    """(mass, centre of mass (3), inertia tensor about it (3x3)) of the solid a closed, outward
    oriented mesh bounds, at uniform `density`: the divergence theorem over the tetrahedra
    joining each triangle to the origin, whose second moments are exact:
    integral of x_i x_j over (0, a, b, c) = V/20 (sum_k p_k,i p_k,j + S_i S_j), S = a + b + c.
    Written here from the formula, apart from keel's Moments."""
    a, b, c = (verts[tris[:, k]] for k in range(3))
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    s = a + b + c
    volume = vol.sum()
    first = (vol[:, None] * s).sum(axis=0) / 4.0
    second = np.einsum("t,tij->ij", vol, np.einsum("ti,tj->tij", a, a) + np.einsum("ti,tj->tij", b, b)
                       + np.einsum("ti,tj->tij", c, c) + np.einsum("ti,tj->tij", s, s)) / 20.0
    mass = density * volume
    com = first / volume
    # About the centre of mass: the covariance of the body, then I = tr(C) E - C.
    cov = density * (second - volume * np.outer(com, com))
    return mass, com, np.trace(cov) * np.eye(3) - cov


# Mass properties from the written meshes against scene.json's (which keel's own moments
# wrote): the scene's bodies are what both engines simulate. Both sides integrate the same
# single-precision coordinates, so only the order of the sums differs (1e-14 relative on the
# cross-check's models); a units slip or a wrong formula is off by far more than 1e-9.
MASS_TOLERANCE = 1e-9


def mass_rows(directory, scene):
    """Rows (body, quantity, numpy value, scene value, relative difference, tolerance, agrees)
    for the solid (the outer mesh alone) and the carved body (hollow.stl, the mesh that will
    be printed: the outer surface and the void's, reversed; without it, the outer mesh less
    the interior mesh), at the input density of report.json. The centre of mass is compared relative to the body's size, the inertia
    tensor by its largest entry."""
    with open(os.path.join(directory, "report.json"), encoding="utf-8") as f:
        report = json.load(f)
    density = report["input"]["density_kg_m3"]
    if density is None:
        raise CheckError("report.json gives no density: the mass properties cannot be checked")
    scale = scene["mesh"]["scale_to_m"]
    outer = read_obj(os.path.join(directory, scene["mesh"]["path"]))
    stl = os.path.join(directory, report.get("printable_mesh") or "hollow.stl")
    if os.path.exists(stl):
        carved = [(read_stl(stl), 1.0)]
    else:
        # No printable mesh (a result written without one): the outer surface less the void.
        interior = os.path.join(directory, report.get("interior_mesh") or "interior.obj")
        carved = [(outer, 1.0), (read_obj(interior), -1.0)]
    rows = []
    for body, parts in (("solid", [(outer, 1.0)]), ("carved", carved)):
        mass, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
        for (v, t), sign in parts:
            m, c, i = mass_properties(v * scale, t, density)
            # Sums of the parts' moments about the origin (the void's with its sign).
            mass += sign * m
            first += sign * m * c
            second += sign * (i + m * (np.dot(c, c) * np.eye(3) - np.outer(c, c)))
        com = first / mass
        inertia = second - mass * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
        v = outer[0] * scale
        size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
        want = scene["bodies"][body]
        ours = [("mass_kg", mass, want["mass_kg"], abs(mass - want["mass_kg"]) / abs(want["mass_kg"])),
                ("com_m", com.tolist(), want["com_m"], float(np.linalg.norm(com - np.asarray(want["com_m"]))) / size)]
        wi = np.asarray(want["inertia_com_kg_m2"], dtype=float)
        ours.append(("inertia_com_kg_m2", inertia.tolist(), wi.tolist(), float(np.abs(inertia - wi).max() / np.abs(wi).max())))
        for q, x, y, rel in ours:
            rows.append((body, q, x, y, rel, MASS_TOLERANCE, bool(rel <= MASS_TOLERANCE)))
    return rows


class Immersion:
    """Volume, centre of buoyancy and waterplane area of the part of a closed mesh below a
    horizontal plane, for any pose of the mesh (DESIGN.md section 2).

    Each triangle is clipped to the lower side of the plane and joined to an apex on the
    plane; the cap closing the cut lies in the plane, so its tetrahedra are flat and add
    nothing. A vertex exactly on the plane counts as immersed (as in keel::hydro). The work
    is done in the body frame: the sums over the fully immersed triangles come from
    per-triangle constants (the apex enters linearly), only the cut ones are clipped.
    """

    def __init__(self, verts, tris):
        self.verts = np.asarray(verts, dtype=float)
        self.tris = np.asarray(tris, dtype=np.int64)
        a, b, c = (self.verts[self.tris[:, k]] for k in range(3))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        n = np.cross(a, b) + np.cross(b, c) + np.cross(c, a)
        s = a + b + c
        # Columns: det, n (3), det*s (3), s n^T (9): summed over the immersed triangles.
        self.table = np.hstack([det[:, None], n, det[:, None] * s, (s[:, :, None] * n[:, None, :]).reshape(-1, 9)])
        self.centre = 0.5 * (self.verts.min(axis=0) + self.verts.max(axis=0))
        self.volume = det.sum() / 6.0

    def at(self, r, t, waterline_z):
        """(volume m^3, centre of buoyancy m (world), waterplane area m^2, lowest z, highest z)
        with the body at rotation `r` (3x3) and translation `t`."""
        up = r[2, :]  # world z of a body point x is up . x + t_z
        h = self.verts @ up + (t[2] - waterline_z)
        below = (h <= 0.0)[self.tris]
        nb = below.sum(axis=1)
        # Apex on the plane, above the middle of the body.
        o = self.centre - (self.centre @ up + t[2] - waterline_z) * up
        sums = (nb == 3).astype(float) @ self.table
        d, nn, sdet, sn = sums[0], sums[1:4], sums[4:7], sums[7:16].reshape(3, 3)
        vol = (d - o @ nn) / 6.0
        first = (sdet + o * d - sn @ o - o * (nn @ o)) / 24.0  # about the body origin
        cap2 = 0.0
        for count in (1, 2):
            sel = nb == count
            if not sel.any():
                continue
            q = self.verts[self.tris[sel]] - o
            hq = h[self.tris[sel]]
            bq = below[sel]
            # Roll each triangle so that its odd vertex (the lone one below, or the lone one
            # above) comes first; rolling keeps the orientation.
            odd = np.argmax(bq if count == 1 else ~bq, axis=1)
            rows = np.arange(len(q))[:, None]
            order = (odd[:, None] + np.arange(3)[None, :]) % 3
            q, hq = q[rows, order], hq[rows, order]
            a, b, c = q[:, 0], q[:, 1], q[:, 2]

            def cut(u, w, hu, hw):
                f = hu / (hu - hw)
                return u + (w - u) * f[:, None]

            ab, ca = cut(a, b, hq[:, 0], hq[:, 1]), cut(c, a, hq[:, 2], hq[:, 0])
            polys = [(a, ab, ca)] if count == 1 else [(ab, b, c), (ab, c, ca)]
            for x, y, z in polys:
                v = np.einsum("ij,ij->i", x, np.cross(y, z)) / 6.0
                vol += v.sum()
                first += ((x + y + z) * (v / 4.0)[:, None]).sum(axis=0) + v.sum() * o
            seg_from, seg_to = (ab, ca) if count == 1 else (ca, ab)
            cap2 += float((np.cross(seg_from, seg_to) @ up).sum())
        area = abs(0.5 * cap2)
        if vol <= 0.0:
            return 0.0, np.full(3, np.nan), area, h.min() + waterline_z, h.max() + waterline_z
        cob = r @ (first / vol) + t
        return vol, cob, area, h.min() + waterline_z, h.max() + waterline_z


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def quat_axis_angle(axis, angle):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    s = math.sin(0.5 * angle)
    return np.array([math.cos(0.5 * angle), *(axis * s)])


def quat_to_mat(q):
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


# ---------------------------------------------------------------- the MuJoCo world


class Sim:
    """One body (solid or carved) in one scenario, as a MuJoCo model."""

    def __init__(self, scene, directory, which, ground, integrator, dt, heave_only=None):
        """`heave_only`: None for a free body, or (position, quat_wxyz) of a body held in
        that orientation, free to move along z only (the quasi-static heel test)."""
        mass = scene["bodies"][which]
        i = np.asarray(mass["inertia_com_kg_m2"], dtype=float)
        com = mass["com_m"]
        g = scene["ground"]
        s = scene["mesh"]["scale_to_m"]
        mesh_path = os.path.join(directory, scene["mesh"]["path"])
        contact = "" if ground else 'contype="0" conaffinity="0"'
        plane = (
            f'<geom name="ground" type="plane" size="0 0 1" pos="0 0 {g["plane_z_m"]}" '
            f'friction="{g["friction"]} 0 0" condim="3" solref="{2 * dt} 1"/>'
            if ground
            else ""
        )
        if heave_only is None:
            body_open = '<body name="body">\n      <freejoint/>'
        else:
            pos, q = heave_only
            body_open = (
                f'<body name="body" pos="{pos[0]} {pos[1]} {pos[2]}" quat="{q[0]} {q[1]} {q[2]} {q[3]}">\n'
                '      <joint name="heave" type="slide" axis="0 0 1"/>'
            )
        xml = f"""
<mujoco model="keel-{which}">
  <compiler meshdir="{os.path.dirname(os.path.abspath(mesh_path))}"/>
  <option timestep="{dt}" gravity="0 0 {-scene['gravity_m_s2']}" integrator="{integrator}" cone="elliptic"/>
  <asset><mesh name="outer" file="{os.path.basename(mesh_path)}" scale="{s} {s} {s}"/></asset>
  <worldbody>
    {plane}
    {body_open}
      <inertial pos="{com[0]} {com[1]} {com[2]}" mass="{mass['mass_kg']}"
        fullinertia="{i[0,0]} {i[1,1]} {i[2,2]} {i[0,1]} {i[0,2]} {i[1,2]}"/>
      <geom type="mesh" mesh="outer" friction="{g['friction']} 0 0" condim="3" solref="{2 * dt} 1" {contact}/>
    </body>
  </worldbody>
</mujoco>"""
        try:
            self.model = mujoco.MjModel.from_xml_string(xml)
        except Exception as e:  # mujoco raises ValueError with the compiler's message
            raise CheckError(f"MuJoCo cannot build the scene: {e}")
        self.data = mujoco.MjData(self.model)
        self.body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "body")
        self.com_local = np.asarray(com, dtype=float)
        self.dt = dt

    def heave_velocity(self):
        return self.data.qvel[0]

    def reset(self, position, quat_wxyz, linvel_com, angvel_world):
        """Body frame at `position` with rotation `quat_wxyz`; the velocity of the centre of
        mass and the angular velocity in the world frame (as in scene.json)."""
        mujoco.mj_resetData(self.model, self.data)
        q = np.asarray(quat_wxyz, dtype=float)
        q = q / np.linalg.norm(q)
        self.data.qpos[0:3] = position
        self.data.qpos[3:7] = q
        r = quat_to_mat(q)
        w = np.asarray(angvel_world, dtype=float)
        # A free joint's velocity: the body-frame origin's linear velocity (world) and the
        # angular velocity in the body frame.
        com_offset = r @ self.com_local
        self.data.qvel[0:3] = np.asarray(linvel_com, dtype=float) - np.cross(w, com_offset)
        self.data.qvel[3:6] = r.T @ w
        mujoco.mj_forward(self.model, self.data)

    def reset_state(self, state):
        self.reset(state["position_m"], state["quaternion_wxyz"], state["linvel_m_s"], state["angvel_rad_s"])

    @property
    def time(self):
        return self.data.time

    def rotation(self):
        return self.data.xmat[self.body].reshape(3, 3).copy()

    def position(self):
        return self.data.xpos[self.body].copy()

    def com(self):
        return self.data.xipos[self.body].copy()

    def angvel(self):
        return self.rotation() @ self.data.qvel[3:6]

    def com_velocity(self):
        w = self.angvel()
        return self.data.qvel[0:3] + np.cross(w, self.com() - self.position())

    def tilt(self):
        return math.acos(max(-1.0, min(1.0, self.rotation()[2, 2])))

    def step(self):
        mujoco.mj_step(self.model, self.data)


def pose_about(axis_point, direction, angle):
    """Rotation by `angle` about the line through `axis_point` along `direction`, as a
    (position, quaternion) of the body frame starting from the identity."""
    q = quat_axis_angle(direction, angle)
    r = quat_to_mat(q)
    p = np.asarray(axis_point, dtype=float)
    return p - r @ p, q


# ---------------------------------------------------------------- scenarios

TRACE_HZ = 100.0


class Trace:
    """Time series sampled at TRACE_HZ, in the column names keel's traces use."""

    def __init__(self, dt):
        self.stride = max(1, int(round(1.0 / (TRACE_HZ * dt))))
        self.count = 0
        self.data = {"t_s": []}

    def sample(self, t, **columns):
        if self.count % self.stride == 0:
            self.data["t_s"].append(round(t, 6))
            for k, v in columns.items():
                self.data.setdefault(k, []).append(round(float(v), 6))
        self.count += 1


def run_stand(sim, scenario, which, verts):
    par = scenario["parameters"]
    duration = scenario["duration_s"]
    limit = par["tilt_limit_deg"]
    window = duration - par["settle_window_s"]
    sim.reset_state(scenario["initial"][which])
    steps = int(round(duration / sim.dt))
    max_tilt, final_tilt, t_max = 0.0, 0.0, 0.0
    trace = Trace(sim.dt)
    trace.sample(sim.time, tilt_deg=math.degrees(sim.tilt()))
    for _ in range(steps):
        sim.step()
        tilt = math.degrees(sim.tilt())
        trace.sample(sim.time, tilt_deg=tilt)
        if tilt > max_tilt:
            max_tilt, t_max = tilt, sim.time
        if sim.time >= window - 1e-12:
            final_tilt = max(final_tilt, tilt)
    passed = final_tilt < limit
    verdict = (
        f"stands: tilt settles at {final_tilt:.1f}° (limit {limit:.0f}°)"
        if passed
        else f"falls over: tilt reaches {max_tilt:.0f}° after {t_max:.1f} s (limit {limit:.0f}°)"
    )
    axis = par["tip_axis"][which]
    rec = search_axis(sim, par, axis, verts)
    return {
        "passed": passed,
        "verdict": verdict,
        "final_tilt_deg": final_tilt,
        "max_tilt_deg": max_tilt,
        "static_tip_angle_deg": axis["static_tip_angle_deg"],
        "recoverable_tilt_deg": rec,
        "trace": trace.data,
    }


def recovers(sim, par, axis, deg, verts):
    pos, q = pose_about(axis["point_m"], axis["direction"], math.radians(deg))
    r = quat_to_mat(q)
    low = (verts @ r.T + pos)[:, 2].min()
    pos = pos - np.array([0.0, 0.0, low])
    sim.reset(pos, q, np.zeros(3), np.zeros(3))
    s = par["search"]
    fall = math.radians(deg + s["fall_margin_deg"])
    limit = math.radians(par["tilt_limit_deg"])
    calm = 0.0
    came_back = deg <= par["tilt_limit_deg"]
    for _ in range(int(round(s["trial_seconds"] / sim.dt))):
        sim.step()
        tilt = sim.tilt()
        if not math.isfinite(tilt):
            return False
        if tilt > fall and axis["static_tip_angle_deg"] < 0.0:
            return False  # beyond an edge already: any fall counts (keel's rule)
        if tilt > fall:
            # Fallen: over this edge (leaning within fall_side_deg of its outward normal, the
            # normal to its current direction), or over another (keel's rule).
            r = sim.rotation()
            e = r @ np.asarray(axis["direction"], dtype=float)
            e = np.array([e[0], e[1], 0.0]) / max(math.hypot(e[0], e[1]), 1e-300)
            a = r[:, 2]
            lean = np.array([a[0], a[1], 0.0]) / max(math.hypot(a[0], a[1]), 1e-300)
            return lean @ np.cross(e, [0.0, 0.0, 1.0]) < math.cos(math.radians(s["fall_side_deg"]))
        came_back |= tilt < limit
        if deg > par["tilt_limit_deg"] and tilt < limit and np.linalg.norm(sim.angvel()) < s["rest_angular_speed_rad_s"]:
            calm += sim.dt
            if calm >= s["rest_time_s"]:
                return True
        else:
            calm = 0.0
    return came_back  # back below the limit and no fall within the trial (keel's rule)


def search_axis(sim, par, axis, verts):
    """Bisection for the largest initial tilt recovered from (the rule keel uses)."""
    res = par["search"]["resolution_deg"]
    top = 89.0
    guess = min(max(axis["static_tip_angle_deg"], 0.0), top)
    lo, hi = max(guess - 2.0, 0.0), min(guess + 2.0, top)
    test = lambda d: recovers(sim, par, axis, d, verts)  # noqa: E731
    if not test(lo):
        if lo > 0.0 and test(0.0):
            lo, hi = 0.0, lo
        else:
            return 0.0
    elif test(hi):
        if hi < top and not test(top):
            lo, hi = hi, top
        else:
            return top
    while hi - lo > res:
        mid = 0.5 * (lo + hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return lo


def run_spin(sim, scenario, which):
    par = scenario["parameters"]
    duration = scenario["duration_s"]
    limit = par["tilt_limit_deg"]
    sim.reset_state(scenario["initial"][which])
    steps = int(round(duration / sim.dt))
    max_tilt, over = 0.0, None
    precession, last_az = 0.0, None
    trace = Trace(sim.dt)
    trace.sample(sim.time, tilt_deg=math.degrees(sim.tilt()))
    for _ in range(steps):
        sim.step()
        tilt = math.degrees(sim.tilt())
        trace.sample(sim.time, tilt_deg=tilt)
        max_tilt = max(max_tilt, tilt)
        if over is None and tilt > limit:
            over = sim.time
        a = sim.rotation()[:, 2]
        if math.hypot(a[0], a[1]) > 1e-6:
            az = math.atan2(a[1], a[0])
            if last_az is not None:
                d = az - last_az
                d -= round(d / (2 * math.pi)) * 2 * math.pi
                precession += d
            last_az = az
    passed = over is None
    verdict = (
        f"spins: tilt stays below {max_tilt:.1f}° for {duration:.0f} s (limit {limit:.0f}°)"
        if passed
        else f"falls: tilt passes {limit:.0f}° after {over:.1f} s (reaches {max_tilt:.0f}°)"
    )
    axis = sim.rotation()[:, 2]
    return {
        "passed": passed,
        "verdict": verdict,
        "max_tilt_deg": max_tilt,
        "final_tilt_deg": math.degrees(sim.tilt()),
        "time_over_limit_s": over,
        "mean_precession_rad_s": precession / duration,
        "final_spin_rad_s": float(sim.angvel() @ axis),
        "trace": trace.data,
    }


def spins_at(sim, scenario, which, rate):
    """Whether the top, released as in the scenario but at `rate` (rad/s), keeps its tilt
    below the limit for the whole run (the initial velocities scale with the rate)."""
    par = scenario["parameters"]
    st = scenario["initial"][which]
    k = rate / par["rate_rad_s"]
    sim.reset(st["position_m"], st["quaternion_wxyz"], np.asarray(st["linvel_m_s"]) * k, np.asarray(st["angvel_rad_s"]) * k)
    limit = math.radians(par["tilt_limit_deg"])
    for _ in range(int(round(scenario["duration_s"] / sim.dt))):
        sim.step()
        if not sim.tilt() <= limit:
            return False
    return True


def threshold_search(sim, scenario, which, guess, resolution):
    """Bisection on the rate for the lowest at which the top spins (keel's rule): the
    bracket (falls, spins) to a relative width `resolution`."""
    test = lambda w: spins_at(sim, scenario, which, w)  # noqa: E731
    lo, hi = 0.9 * guess, 1.1 * guess
    while test(lo):
        hi, lo = lo, lo * 0.7
        if lo < 1e-3 * guess:
            return 0.0, hi
    while not test(hi):
        lo, hi = hi, hi * 1.4
        if hi > 20 * guess:
            return lo, math.inf
    while hi - lo > resolution * hi:
        mid = 0.5 * (lo + hi)
        if test(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def heel_trim(r):
    """Heel and trim (rad) of keel::hydro's R = R_y(trim) R_x(heel), after taking out the
    yaw (R = R_z(yaw) R_y(trim) R_x(heel)): a floating body is free to yaw."""
    yaw = math.atan2(r[1, 0], r[0, 0])
    c, s = math.cos(-yaw), math.sin(-yaw)
    a = r[:, 2]
    a = np.array([c * a[0] - s * a[1], s * a[0] + c * a[1], a[2]])
    return math.atan2(-a[1], math.hypot(a[0], a[2])), math.atan2(a[0], a[2])


def gz_points(scene, directory, which, scenario, integrator, verts, tris):
    """Quasi-static heel test (the rule keel uses): held at each heel about x through the
    centre of mass with only the heave free and critically damped for the waterplane of
    the moment, until weight and buoyancy balance; GZ = -M_x / (m g) (mm)."""
    par = scenario["parameters"]
    fluid = par["fluid"]
    rho, wl = fluid["density"], fluid["waterline_z"]
    mass = scene["bodies"][which]
    m = mass["mass_kg"]
    com = np.asarray(mass["com_m"], dtype=float)
    g = scene["gravity_m_s2"]
    dt = scenario["timestep_s"]
    immersion = Immersion(verts, tris)
    out = []
    for heel in par["gz_angles_deg"]:
        pos, q = pose_about(com, [1.0, 0.0, 0.0], math.radians(heel))
        sim = Sim(scene, directory, which, False, integrator, dt, heave_only=(pos, q))
        mujoco.mj_forward(sim.model, sim.data)
        rested = False
        for _ in range(int(round(30.0 / dt))):
            vol, cob, area, _, _ = immersion.at(sim.rotation(), sim.position(), wl)
            force = rho * g * vol
            if abs(force - m * g) < 1e-9 * m * g and abs(sim.heave_velocity()) < 1e-6:
                rested = True
                break
            damping = 2.0 * math.sqrt(rho * g * area * m) if area > 0.0 else 0.0
            sim.data.xfrc_applied[sim.body, 0:3] = [0.0, 0.0, force - damping * sim.heave_velocity()]
            sim.data.xfrc_applied[sim.body, 3:6] = 0.0
            sim.step()
        if not rested:
            raise CheckError(f"{which}: quasi-static heel test at {heel} deg did not come to rest")
        lever = cob - sim.com()
        moment = np.cross(lever, [0.0, 0.0, force])
        out.append({"heel_deg": heel, "gz_mm": -moment[0] / (m * g) * 1e3})
    return out


def run_float(sim, scenario, which, verts, tris, initial=None):
    """The float run from the scenario's initial state, or from `initial` (a scene state)."""
    par = scenario["parameters"]
    fluid = par["fluid"]
    rho, wl = fluid["density"], fluid["waterline_z"]
    b_lin, b_ang = fluid["linear_damping"], fluid["angular_damping"]
    g = sim.model.opt.gravity[2] * -1.0
    duration = scenario["duration_s"]
    design = par["design_draft_m"]
    level = math.radians(par["level_limit_deg"])
    tol = par["draft_tolerance"]
    window = duration - par["settle_window_s"]
    sim.reset_state(initial or scenario["initial"][which])
    steps = int(round(duration / sim.dt))
    settled_tilt, sank = 0.0, False
    dmin, dmax = math.inf, -math.inf
    draft = None

    immersion = Immersion(verts, tris)
    # Fully under the waterline, a body sinks only if it is at least as heavy as the fluid it
    # then displaces; a lighter one rises again and sank only if still under at the end.
    heavy = sim.model.body_mass[sim.body] >= rho * immersion.volume
    submerged_s = 0.0

    def apply():
        vol, cob, _, zmin, zmax = immersion.at(sim.rotation(), sim.position(), wl)
        f = np.zeros(3)
        tau = np.zeros(3)
        if vol > 0.0:
            f[2] = rho * g * vol
            tau += np.cross(cob - sim.com(), f)
        f -= b_lin * sim.com_velocity()
        tau -= b_ang * sim.angvel()
        sim.data.xfrc_applied[sim.body, 0:3] = f
        sim.data.xfrc_applied[sim.body, 3:6] = tau
        return zmin, zmax

    zmin, zmax = apply()
    trace = Trace(sim.dt)

    def record():
        h, t = heel_trim(sim.rotation())
        trace.sample(sim.time, heel_deg=math.degrees(h), trim_deg=math.degrees(t), draft_mm=(wl - zmin) * 1e3)

    record()
    for _ in range(steps):
        sim.step()
        zmin, zmax = apply()
        if zmax < wl:
            submerged_s += sim.dt
            if heavy:
                sank = True
                break
        record()
        draft = wl - zmin
        if sim.time >= window - 1e-12:
            settled_tilt = max(settled_tilt, sim.tilt())
            dmin, dmax = min(dmin, draft), max(dmax, draft)
    sank = bool(sank or zmax < wl)
    heel, trim = heel_trim(sim.rotation())
    out = {
        "sank": sank,
        "submerged_s": submerged_s,
        "final_heel_deg": math.degrees(heel),
        "final_trim_deg": math.degrees(trim),
        "settled_tilt_deg": math.degrees(settled_tilt),
        "final_draft_mm": None if sank else draft * 1e3,
        "design_draft_mm": design * 1e3,
        "trace": trace.data,
    }
    level_ok = not sank and settled_tilt <= level
    draft_ok = (
        not sank
        and abs(draft - design) <= tol * design
        and abs(dmin - design) <= tol * design
        and abs(dmax - design) <= tol * design
    )
    out["passed"] = bool(level_ok and draft_ok)
    if sank:
        out["verdict"] = "sinks"
    else:
        e = 100.0 * (draft - design) / design
        out["verdict"] = (
            f"{'floats level' if out['passed'] else 'fails'}: heel {math.degrees(heel):.1f}°, "
            f"trim {math.degrees(trim):.1f}°, draft {draft * 1e3:.1f} mm ({e:+.1f} % of design)"
        )
    return out


# ---------------------------------------------------------------- theory


def natural_period(sim, scenario, run, verts, tris):
    """Period (s) of the free, undamped oscillation rapier ran (`period_runs` of its float
    metrics): the same release, the same buoyancy without damping, twice the mean spacing of
    the zero crossings of the rotation about the axis away from the rest rotation."""
    fluid = scenario["parameters"]["fluid"]
    rho, wl = fluid["density"], fluid["waterline_z"]
    g = -sim.model.opt.gravity[2]
    immersion = Immersion(verts, tris)
    axis = np.asarray(run["axis"], dtype=float)
    rest_inv = quat_to_mat(run["rest_quaternion_wxyz"]).T
    sim.reset_state(run["initial"])

    def apply():
        vol, cob, _, _, _ = immersion.at(sim.rotation(), sim.position(), wl)
        f = np.zeros(3)
        tau = np.zeros(3)
        if vol > 0.0:
            f[2] = rho * g * vol
            tau = np.cross(cob - sim.com(), f)
        sim.data.xfrc_applied[sim.body, 0:3] = f
        sim.data.xfrc_applied[sim.body, 3:6] = tau

    def angle():
        r = sim.rotation() @ rest_inv
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, r.reshape(-1))
        s = np.linalg.norm(q[1:])
        ang = 2.0 * math.atan2(s, q[0])
        return 0.0 if s == 0.0 else float(q[1:] @ axis) / s * ang

    apply()
    prev, t_prev, crossings = angle(), sim.time, []
    for _ in range(int(round(run["duration_s"] / sim.dt))):
        sim.step()
        apply()
        a = angle()
        if (prev > 0.0) != (a > 0.0):
            crossings.append(t_prev + (sim.time - t_prev) * prev / (prev - a))
        prev, t_prev = a, sim.time
    if len(crossings) < 3:
        return math.inf
    n = len(crossings) - 1
    return 2.0 * (crossings[n] - crossings[0]) / n


def angle_gap(a, b):
    """|a - b| for two angles in degrees, taken round the circle (-179.9999 and 179.9999 are
    2e-4 apart)."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


def is_angle(quantity):
    """Whether a theory row is a rest pose's heel or trim, compared round the circle."""
    return quantity.startswith("rest_after_") and quantity.endswith(("_heel_deg", "_trim_deg"))


def within_theory(measured, lower, predicted, tol, angle=False):
    """Whether a measured value agrees with a theory row: within tol of predicted, or of the
    range [lower, predicted] when the row gives a lower end (keel's TheoryCheck::within).
    `angle`: a heel or trim (degrees), compared round the circle."""
    if measured is None or predicted is None or tol is None:
        return False  # a value that could not be measured or predicted (NaN in JSON) agrees with nothing
    if lower is None:
        return (angle_gap(measured, predicted) if angle else abs(measured - predicted)) <= tol
    return lower - tol <= measured <= predicted + tol


def theory_rows(name, sim, scenario, which, mj, verts, tris, make_sim=None):
    """MuJoCo's measurement of each prediction rapier's metrics state (`theory` rows:
    predicted, tolerance, rapier's measured value), with the same method: rows of
    (quantity, lower end of the range or None, predicted, rapier, mujoco or None when not
    measured here, tolerance, outside-the-theory reason or None)."""
    rapier = scenario["rapier"][which]
    out = []
    for row in rapier.get("theory", []):
        q = row["quantity"]
        m = None
        if name == "spin" and q == "threshold_rate_rad_s":
            lo, hi = threshold_search(sim, scenario, which, row["predicted"], 0.005)
            m = 0.5 * (lo + hi) if math.isfinite(hi) else math.inf
        elif name == "spin" and q == "mean_precession_rad_s":
            m = mj["mean_precession_rad_s"] if mj["passed"] else None
        elif name == "stand" and q.startswith("recoverable_tilt_deg"):
            axis = scenario["parameters"]["tip_axis"][which]
            d = axis["direction"]
            if q.startswith(f"recoverable_tilt_deg about ({d[0]:.3f}, {d[1]:.3f}, {d[2]:.3f})"):
                m = mj["recoverable_tilt_deg"]
        elif name == "float" and q.startswith("period_") and make_sim is not None:
            run = next((r for r in rapier.get("period_runs", []) if r["quantity"] == q), None)
            if run is not None:
                m = natural_period(make_sim(run["timestep_s"]), scenario, run, verts, tris)
        elif name == "float" and q.startswith("design_"):
            # The design pose (keel float's promise): MuJoCo's rest after the release about x.
            key = {"heel_deg": "final_heel_deg", "trim_deg": "final_trim_deg", "draft_mm": "final_draft_mm"}
            m = mj.get(key[q[len("design_"):]])
        elif name == "float" and q.startswith("rest_after_x_release_"):
            key = {"heel_deg": "final_heel_deg", "trim_deg": "final_trim_deg", "draft_mm": "final_draft_mm"}
            m = mj.get(key[q[len("rest_after_x_release_"):]])
        elif name == "float" and q.startswith("rest_after_weakest_axis_release_"):
            rel = rapier.get("weakest_axis_release")
            if rel and "weakest" not in mj:
                com = np.asarray(scene_mass(scenario, which)["com_m"], dtype=float)
                a = math.radians(rel["axis_deg"])
                pos, quat = pose_about(com, [math.cos(a), math.sin(a), 0.0], math.radians(rel["initial_heel_deg"]))
                state = {"position_m": list(pos), "quaternion_wxyz": list(quat), "linvel_m_s": [0, 0, 0], "angvel_rad_s": [0, 0, 0]}
                w = run_float(sim, scenario, which, verts, tris, initial=state)
                mj["weakest"] = {k: w[k] for k in ("final_heel_deg", "final_trim_deg", "final_draft_mm", "sank")}
            if rel:
                key = {"heel_deg": "final_heel_deg", "trim_deg": "final_trim_deg", "draft_mm": "final_draft_mm"}
                m = mj["weakest"].get(key[q[len("rest_after_weakest_axis_release_"):]])
        out.append((q, row.get("lower_bound"), row["predicted"], row["measured"], m, row["tolerance"], row.get("not_applicable")))
    return out


SCENE = {}


def scene_mass(scenario, which):
    return SCENE["bodies"][which]


# ---------------------------------------------------------------- comparison


def compare(name, rapier, mj, parameters):
    """Checks (label, rapier value, mujoco value, tolerance text, ok) for one body."""
    checks = [("passed", rapier.get("passed"), mj["passed"], "equal", rapier.get("passed") == mj["passed"])]
    if name == "stand":
        r, m = rapier["recoverable_tilt_deg"], mj["recoverable_tilt_deg"]
        tol = TOLERANCES["stand_recoverable_tilt_deg"]
        checks.append(("recoverable_tilt_deg", r, m, f"±{tol}°", bool(abs(r - m) <= tol)))
        checks.append(("final_tilt_deg", rapier["final_tilt_deg"], mj["final_tilt_deg"], "info", True))
    elif name == "spin":
        limit = parameters["tilt_limit_deg"]
        r, m = rapier["max_tilt_deg"], mj["max_tilt_deg"]
        checks.append(("max_tilt_deg", r, m, f"both below {limit:g}° or both above", bool((r < limit) == (m < limit))))
        if rapier["passed"] and mj["passed"]:
            r, m = rapier["mean_precession_rad_s"], mj["mean_precession_rad_s"]
            tol = TOLERANCES["spin_precession_rel"]
            ok = bool(abs(r - m) <= tol * max(abs(r), 1e-9))
            checks.append(("mean_precession_rad_s", r, m, f"±{100 * tol:.0f} %", ok))
    elif name == "float":
        checks.append(("sank", rapier["sank"], mj["sank"], "equal", rapier["sank"] == mj["sank"]))
        if not rapier["sank"] and not mj["sank"]:
            for key, tol in (("final_heel_deg", TOLERANCES["float_heel_deg"]), ("final_trim_deg", TOLERANCES["float_trim_deg"])):
                r, m = rapier[key], mj[key]
                checks.append((key, r, m, f"±{tol}°", bool(angle_gap(r, m) <= tol)))
            r, m = rapier["final_draft_mm"], mj["final_draft_mm"]
            tol = TOLERANCES["float_draft_rel_to_design"] * rapier["design_draft_mm"]
            checks.append(("final_draft_mm", r, m, f"±{tol:.3f} mm", bool(abs(r - m) <= tol)))
        if rapier.get("gz") and mj.get("gz"):
            pts = rapier["gz"]["points"]
            scale = max(max(abs(p["gz_hydro_mm"]) for p in pts), 1e-12)
            worst, at = 0.0, None
            for p, q in zip(pts, mj["gz"]):
                e = abs(p["gz_sim_mm"] - q["gz_mm"]) / scale
                if e >= worst:
                    worst, at = e, q
            tol = TOLERANCES["float_gz_rel_to_max"]
            checks.append((f"gz_mm (worst at {at['heel_deg']:g}°)", next(p["gz_sim_mm"] for p in pts if p["heel_deg"] == at["heel_deg"]),
                           at["gz_mm"], f"±{100 * tol:g} % of max", bool(worst <= tol)))
    return checks


def fmt(v):
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(argv=None):
    ap = argparse.ArgumentParser(description="Cross-check keel's rapier validation with MuJoCo.")
    ap.add_argument("dir", help="result directory holding scene.json (from `keel validate DIR`)")
    ap.add_argument("--integrator", default="rk4", choices=["rk4", "implicit", "implicitfast", "euler"],
                    help="MuJoCo integrator (default: rk4; the first-order ones let a fast top's axis "
                         "drift, as the gyroscopic term is then integrated with a first-order error)")
    args = ap.parse_args(argv)
    names = {"implicit": "implicit", "implicitfast": "implicitfast", "euler": "Euler", "rk4": "RK4"}
    try:
        with open(os.path.join(args.dir, "scene.json"), encoding="utf-8") as f:
            scene = json.load(f)
        if scene.get("format") != "keel-scene":
            raise CheckError("scene.json is not a keel scene")
        verts, tris = read_obj(os.path.join(args.dir, scene["mesh"]["path"]))
        if len(verts) != scene["mesh"]["vertices"] or len(tris) != scene["mesh"]["triangles"]:
            raise CheckError(
                f"mesh has {len(verts)} vertices and {len(tris)} triangles, scene.json says "
                f"{scene['mesh']['vertices']} and {scene['mesh']['triangles']}"
            )
        verts = verts * scene["mesh"]["scale_to_m"]
        SCENE.update(scene)
        results, agree = [], True
        rows = []
        masses = mass_rows(args.dir, scene)
        for body, q, x, y, rel, tol, ok in masses:
            agree &= ok
            rows.append(("mass", body, f"{q}: numpy against scene.json", "-", f"{rel:.1e} rel", f"<= {tol:g}",
                         "ok" if ok else "DISAGREE"))
        for scenario in scene["scenarios"]:
            name = scenario["name"]
            entry = {"name": name}
            for which in ("solid", "carved"):
                start = time.perf_counter()
                sim = Sim(scene, args.dir, which, scenario["ground"], names[args.integrator], scenario["timestep_s"])
                if name == "stand":
                    mj = run_stand(sim, scenario, which, verts)
                elif name == "spin":
                    mj = run_spin(sim, scenario, which)
                elif name == "float":
                    mj = run_float(sim, scenario, which, verts, tris)
                    if not mj["sank"] and scenario["rapier"][which].get("gz"):
                        mj["gz"] = gz_points(scene, args.dir, which, scenario, names[args.integrator], verts, tris)
                else:
                    raise CheckError(f"unknown scenario {name!r}")
                rapier = scenario["rapier"][which]
                checks = compare(name, rapier, mj, scenario["parameters"])
                make_sim = lambda dt: Sim(scene, args.dir, which, False, names[args.integrator], dt)  # noqa: E731
                theory = theory_rows(name, sim, scenario, which, mj, verts, tris, make_sim)
                for q, lower, pred, r, m, tol, outside in theory:
                    if m is None:
                        continue
                    ok = outside is not None or within_theory(m, lower, pred, tol, is_angle(q))
                    g = lambda x: "none" if x is None else f"{x:.6g}"  # noqa: E731
                    span = f"predicted {g(pred)}" if lower is None else f"predicted {g(lower)} to {g(pred)}"
                    checks.append((f"theory {q} ({span})", r, m, f"±{'none' if tol is None else format(tol, '.3g')} of theory" + (" (outside)" if outside else ""), bool(ok)))
                margin = rapier.get("margin")
                if which == "solid" and margin is not None and not margin["passed"]:
                    # Theory says this solid fails: it must fail here too.
                    checks.append((f"solid fails ({margin['name']} {margin['value']:.4g} < {margin['required']:.4g})",
                                   rapier.get("passed"), mj["passed"], "both False", (not mj["passed"]) and not rapier.get("passed")))
                mj["wall_time_s"] = time.perf_counter() - start
                ok = all(c[4] for c in checks)
                agree &= ok
                entry[which] = {
                    "mujoco": mj,
                    "rapier_verdict": rapier.get("verdict"),
                    "checks": [{"metric": c[0], "rapier": c[1], "mujoco": c[2], "tolerance": c[3], "ok": c[4]} for c in checks],
                    "theory": [{"quantity": q, "lower_bound": lo, "predicted": p, "rapier": r, "mujoco": m, "tolerance": t,
                                "rapier_agrees": bool(o is not None or within_theory(r, lo, p, t, is_angle(q))),
                                "mujoco_agrees": None if m is None else bool(o is not None or within_theory(m, lo, p, t, is_angle(q))),
                                "not_applicable": o} for q, lo, p, r, m, t, o in theory],
                    "agree": ok,
                }
                for c in checks:
                    rows.append((name, which, c[0], fmt(c[1]), fmt(c[2]), c[3], "ok" if c[4] else "DISAGREE"))
            results.append(entry)
    except CheckError as e:
        sys.stderr.write(f"mujoco_check: {e}\n")
        return 2
    except OSError as e:
        sys.stderr.write(f"mujoco_check: cannot read the scene: {e}\n")
        return 2
    except (KeyError, TypeError, json.JSONDecodeError) as e:
        sys.stderr.write(f"mujoco_check: scene.json is malformed: {e!r}\n")
        return 2

    header = ("scenario", "body", "metric", "rapier", "mujoco", "tolerance", "")
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(len(header))]
    line = lambda r: "  ".join(str(v).ljust(w) for v, w in zip(r, widths))  # noqa: E731
    print(f"MuJoCo {mujoco.__version__} ({args.integrator}) against rapier, {os.path.join(args.dir, 'scene.json')}")
    print(line(header))
    for r in rows:
        print(line(r))
    print("engines agree" if agree else "engines DISAGREE")
    out = {
        "engine": f"mujoco {mujoco.__version__}",
        "integrator": args.integrator,
        "tolerances": TOLERANCES,
        "mass": {"source": "numpy divergence theorem over the outer mesh (solid) and hollow.stl (carved), "
                           "against scene.json",
                 "rows": [{"body": b, "quantity": q, "numpy": x, "scene": y, "relative_difference": r,
                           "tolerance": t, "agrees": o} for b, q, x, y, r, t, o in masses]},
        "scenarios": results,
        "agree": agree,
    }
    tmp = os.path.join(args.dir, ".mujoco_check.json.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(out, f, indent=2)
        f.write("\n")
    os.replace(tmp, os.path.join(args.dir, "mujoco_check.json"))
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
