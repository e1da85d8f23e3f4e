#!/usr/bin/env python3
"""Writes wam7.urdf (Barrett WAM 7-DoF with a Barrett Hand palm frame) from Barrett's DH table.

Source of every number below (kinematics and link inertias): libbarrett, ``config/wam7w.conf``
(BarrettTechnology/libbarrett; "From inertial specifications Sept 2008"). Standard DH convention,
as libbarrett evaluates it: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), theta_i = q_i, followed by the
static toolplate transform. Link i's centre of mass and inertia (about the centre of mass) are given in
DH frame i.

URDF link frames: link i's URDF frame is DH frame i-1 rotated by q_i about z and shifted by d_i along z,
so joint i+1's origin is Tx(a_i) Rx(alpha_i) Tz(d_{i+1}) and link i's inertial frame is Tx(a_i) Rx(alpha_i).

Run: python3 hal/robots/generate_wam7.py > hal/robots/wam7.urdf
"""
from __future__ import annotations

import math

import numpy as np

# (alpha / pi, a [m], d [m]) per moving link, libbarrett wam7w.conf kinematics.moving
DH = [(-0.5, 0.0, 0.0), (0.5, 0.0, 0.0), (-0.5, 0.045, 0.55), (0.5, -0.045, 0.0),
      (-0.5, 0.0, 0.3), (0.5, 0.0, 0.0), (-0.5, 0.0, 0.0609)]
TOOLPLATE = dict(alpha_pi=0.5, theta_pi=0.0, a=0.0, d=0.0)

# libbarrett wam7w.conf dynamics.moving: mass [kg], com [m] and inertia [kg m^2] in DH frame i
DYN = [
    (10.7677, (-4.43e-3, 121.89e-3, -0.66e-3),
     ((134880.33e-6, -2130.41e-6, -124.85e-6), (-2130.41e-6, 113283.69e-6, 685.55e-6),
      (-124.85e-6, 685.55e-6, 90463.30e-6))),
    (3.8749, (-2.37e-3, 31.06e-3, 15.42e-3),
     ((21409.58e-6, 271.72e-6, 24.61e-6), (271.72e-6, 13778.75e-6, -1819.20e-6),
      (24.61e-6, -1819.20e-6, 15589.06e-6))),
    (1.8023, (-38.26e-3, 207.51e-3, 0.03e-3),
     ((59110.77e-6, -2496.12e-6, 7.38e-6), (-2496.12e-6, 3245.50e-6, -17.67e-6),
      (7.38e-6, -17.67e-6, 59270.43e-6))),
    (2.17266212, (0.00553408, 0.00006822, 0.11927695),
     ((0.01067491, 0.00004503, -0.00135557), (0.00004503, 0.01058659, -0.00011002),
      (-0.00135557, -0.00011002, 0.00282036))),
    (0.35655692, (0.00005483, 0.02886286, 0.00148493),
     ((0.00037112, -0.00000008, -0.00000003), (-0.00000008, 0.00019434, -0.00001613),
      (-0.00000003, -0.00001613, 0.00038209))),
    (0.40915886, (-0.00005923, -0.01686123, 0.02419052),
     ((0.00054889, 0.00000019, -0.00000010), (0.00000019, 0.00023846, -0.00004430),
      (-0.00000010, -0.00004430, 0.00045133))),
    (0.07548270, (0.00014836, 0.00007252, -0.00335185),
     ((0.00003911, 0.00000019, 0.00000000), (0.00000019, 0.00003877, 0.00000000),
      (0.00000000, 0.00000000, 0.00007614))),
]

JOINTS = ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]
LINKS = ["base_link", "shoulder_yaw_link", "shoulder_pitch_link", "upper_arm_link", "forearm_link",
         "wrist_yaw_link", "wrist_pitch_link", "wrist_palm_link"]
# Joint ranges [rad]: Barrett WAM user manual ranges as encoded in jhu-lcsr/barrett_model
# (components.urdf.xacro); J4's upper limit there is pi, J7's +-2.95 (3.0 taken in for safety).
Q_MIN = [-2.6, -1.985, -2.8, -0.9, -4.8, -1.5707, -2.95]
Q_MAX = [2.6, 1.985, 2.8, math.pi, 1.3, 1.5707, 2.95]
# Torque limits [N m]: effort limits of jhu-lcsr/barrett_model (J1-J4); J5-J7 equal libbarrett's
# joint_position_control control_signal_limit (5 N m).
TAU_MAX = [60.0, 60.0, 45.0, 20.0, 5.0, 5.0, 5.0]
# Velocity limits [rad/s]: software limits of this project (not a Barrett figure; the WAM's safety
# module limits the endpoint speed instead).
QD_MAX = [2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0]
# Joint viscous damping [N m s/rad] and Coulomb friction [N m] of the simulation (project estimates).
DAMPING = [1.0, 1.0, 0.5, 0.5, 0.05, 0.05, 0.02]
FRICTION = [0.5, 0.5, 0.3, 0.3, 0.05, 0.05, 0.02]
# Reflected motor (rotor) inertia per joint [kg m^2], written as the psvf extension attribute
# <dynamics armature=...>: diag(j2mp^T diag(I_rotor) j2mp) with libbarrett's joint-to-motor matrix j2mp
# (wam7w.conf low_level.j2mp) and rotor inertias estimated by psvf (1e-4 kg m^2 for the J1-J4 motors,
# 1.5e-5 kg m^2 for the wrist motors); the off-diagonal terms vanish for equal rotor inertias.
J2MP = np.array([[-42.0, 0, 0, 0, 0, 0, 0], [0, 28.25, -16.8155, 0, 0, 0, 0],
                 [0, -28.25, -16.8155, 0, 0, 0, 0], [0, 0, 0, -18.0, 0, 0, 0],
                 [0, 0, 0, 0, 9.7, -9.7, 0], [0, 0, 0, 0, 9.7, 9.7, 0], [0, 0, 0, 0, 0, 0, -14.93]])
ROTOR_INERTIA = np.array([1e-4] * 4 + [1.5e-5] * 3)
ARMATURE = np.diag(J2MP.T @ np.diag(ROTOR_INERTIA) @ J2MP)

# Barrett Hand BH8-280: hand base on the toolplate, palm surface 0.08 m out along the toolplate z
# (palm height as in jhu-lcsr/barrett_model bhand_palm_surface_link); 1.2 kg (Barrett BH8 datasheet),
# inertia of a solid cylinder r = 0.045 m, h = 0.10 m with its centre of mass 0.05 m out.
PALM_OFFSET = 0.08
HAND_MASS, HAND_R, HAND_H = 1.2, 0.045, 0.10

# Visual geometry (for the view; no effect on kinematics or dynamics): psvf estimates. Every moving link is
# drawn as capsules (a cylinder with a sphere at each end) along its DH offsets (a_i along x, then d_{i+1}
# along the next joint axis), with the radius below [m]; the base as a cylinder below the shoulder, the
# hand as the cylinder above plus three fingers (BH8-280 fingers about 0.14 m long, drawn straight).
LINK_RADIUS = [0.09, 0.06, 0.045, 0.05, 0.04, 0.045, 0.04]
BASE_R, BASE_H = 0.10, 0.30
FINGER = (0.025, 0.02, 0.14)        # box x, y, z [m]
FINGER_SPREAD = 0.03                # finger root offset from the hand axis [m]


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rpy_of(R: np.ndarray) -> tuple[float, float, float]:
    """URDF rpy (R = Rz(y) Ry(p) Rx(r))."""
    p = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    r = math.atan2(R[2, 1], R[2, 2])
    y = math.atan2(R[1, 0], R[0, 0])
    return r, p, y


def fmt(v) -> str:
    return " ".join(num(x) for x in v)


def origin(p, R) -> str:
    return f'<origin xyz="{fmt(p)}" rpy="{fmt(rpy_of(R))}"/>'


def num(x: float) -> str:
    return repr(float(x)) if abs(x) > 1e-15 else "0"


def _align_z(d: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis to the unit vector d."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, d)
    s, c = np.linalg.norm(axis), float(z @ d)
    if s < 1e-12:
        return np.eye(3) if c > 0 else rx(math.pi)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def visual_cylinder(a, b, radius: float) -> str:
    """Visual capsule from point a to point b (link frame, m): a cylinder and two end spheres."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.linalg.norm(d))
    out = ""
    if length > 1e-9:
        out += (f'    <visual>\n      {origin((a + b) / 2, _align_z(d / length))}\n'
                f'      <geometry><cylinder radius="{num(radius)}" length="{num(length)}"/></geometry>\n'
                '    </visual>\n')
    for p in (a, b) if length > 1e-9 else (a,):
        out += visual_sphere(p, radius)
    return out


def visual_sphere(p, radius: float) -> str:
    return (f'    <visual>\n      {origin(p, np.eye(3))}\n'
            f'      <geometry><sphere radius="{num(radius)}"/></geometry>\n    </visual>\n')


def visual_box(p, size) -> str:
    return (f'    <visual>\n      {origin(p, np.eye(3))}\n'
            f'      <geometry><box size="{fmt(size)}"/></geometry>\n    </visual>\n')


def link_visuals(i: int) -> str:
    """Capsules of moving link i (0-based) in its URDF frame: along a_i on x, then to the next joint."""
    a_i, alpha_i = DH[i][1], DH[i][0] * math.pi
    d_next = DH[i + 1][2] if i + 1 < 7 else 0.0
    elbow = np.array([a_i, 0.0, 0.0])
    nxt = elbow + rx(alpha_i) @ np.array([0.0, 0.0, d_next])
    r = LINK_RADIUS[i]
    out = visual_cylinder(np.zeros(3), elbow, r)
    if np.linalg.norm(nxt - elbow) > 1e-9:
        out += visual_cylinder(elbow, nxt, r)
    return out


def inertial(mass, com, inertia, R=np.eye(3), p=np.zeros(3)) -> str:
    """Inertial block in the URDF link frame: com = p + R com_dh, inertia rotated as R I R^T."""
    I = R @ np.asarray(inertia, dtype=float) @ R.T
    return (f'    <inertial>\n      {origin(np.asarray(p) + R @ np.asarray(com), np.eye(3))}\n'
            f'      <mass value="{num(mass)}"/>\n'
            f'      <inertia ixx="{num(I[0,0])}" ixy="{num(I[0,1])}" ixz="{num(I[0,2])}" '
            f'iyy="{num(I[1,1])}" iyz="{num(I[1,2])}" izz="{num(I[2,2])}"/>\n    </inertial>\n')


def main() -> None:
    out = ['<?xml version="1.0"?>',
           "<!-- Barrett WAM 7-DoF (wrist) with a Barrett Hand BH8-280 palm frame, for psvf.",
           "     Generated by hal/robots/generate_wam7.py; do not edit by hand.",
           "     Kinematics (standard DH) and link inertias: libbarrett config/wam7w.conf",
           "     (BarrettTechnology/libbarrett, inertial specifications Sept 2008).",
           "     Joint ranges: Barrett WAM manual values as in jhu-lcsr/barrett_model. Torque limits:",
           "     barrett_model effort (J1-J4), libbarrett control_signal_limit (J5-J7). Velocity limits,",
           "     damping, friction and armature (reflected rotor inertia: psvf extension attribute of",
           "     <dynamics>, from libbarrett's j2mp gear matrix and estimated rotor inertias): psvf estimates.",
           "     Palm: centre of the palm surface, 0.08 m along the toolplate z axis (BH8-280 palm height);",
           "     hand 1.2 kg, modelled as a solid cylinder. Base frame: DH frame 0, at the shoulder. -->",
           '<robot name="wam7">']
    out.append(f'  <link name="{LINKS[0]}">\n    <visual>\n      <origin xyz="0 0 {-(BASE_H / 2 + 0.05)!r}" '
               f'rpy="0 0 0"/>\n      <geometry><cylinder radius="{BASE_R!r}" length="{BASE_H!r}"/></geometry>\n'
               '    </visual>\n  </link>')
    for i in range(7):
        alpha_prev = DH[i - 1][0] * math.pi if i > 0 else 0.0
        a_prev = DH[i - 1][1] if i > 0 else 0.0
        d_i = DH[i][2]
        R = rx(alpha_prev)
        p = np.array([a_prev, 0.0, 0.0]) + R @ np.array([0.0, 0.0, d_i])
        out.append(f'  <joint name="{JOINTS[i]}" type="revolute">\n'
                   f'    <parent link="{LINKS[i]}"/>\n    <child link="{LINKS[i+1]}"/>\n'
                   f'    {origin(p, R)}\n    <axis xyz="0 0 1"/>\n'
                   f'    <limit lower="{Q_MIN[i]!r}" upper="{Q_MAX[i]!r}" effort="{TAU_MAX[i]!r}" '
                   f'velocity="{QD_MAX[i]!r}"/>\n'
                   f'    <dynamics damping="{DAMPING[i]!r}" friction="{FRICTION[i]!r}" '
                   f'armature="{float(ARMATURE[i]):.6g}"/>\n  </joint>')
        mass, com, inertia = DYN[i]
        a_i, alpha_i = DH[i][1], DH[i][0] * math.pi
        out.append(f'  <link name="{LINKS[i+1]}">\n'
                   + inertial(mass, com, inertia, rx(alpha_i), np.array([a_i, 0.0, 0.0]))
                   + link_visuals(i) + "  </link>")
    # toolplate: Tx(a7) Rx(alpha7) then the static toolplate DH transform
    a7, alpha7 = DH[6][1], DH[6][0] * math.pi
    tp = TOOLPLATE
    R = rx(alpha7) @ rz(tp["theta_pi"] * math.pi) @ rx(tp["alpha_pi"] * math.pi)
    p = np.array([a7, 0.0, 0.0]) + rx(alpha7) @ (
        np.array([0.0, 0.0, tp["d"]]) + rz(tp["theta_pi"] * math.pi) @ np.array([tp["a"], 0.0, 0.0]))
    R[np.abs(R) < 1e-15] = 0.0
    out.append(f'  <joint name="toolplate_joint" type="fixed">\n    <parent link="{LINKS[7]}"/>\n'
               f'    <child link="toolplate"/>\n    {origin(p, R)}\n  </joint>\n  <link name="toolplate"/>')
    ixx = HAND_MASS * (3 * HAND_R**2 + HAND_H**2) / 12.0
    izz = HAND_MASS * HAND_R**2 / 2.0
    out.append('  <joint name="bhand_joint" type="fixed">\n    <parent link="toolplate"/>\n'
               '    <child link="bhand"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>')
    out.append('  <link name="bhand">\n'
               + inertial(HAND_MASS, (0.0, 0.0, HAND_H / 2), np.diag([ixx, ixx, izz]))
               + f'    <visual>\n      <origin xyz="0 0 {HAND_H/2!r}" rpy="0 0 0"/>\n'
               f'      <geometry><cylinder radius="{HAND_R!r}" length="{HAND_H!r}"/></geometry>\n'
               '    </visual>\n'
               + "".join(visual_box((x, y, HAND_H + FINGER[2] / 2), FINGER)
                         for x, y in ((FINGER_SPREAD, FINGER_SPREAD), (FINGER_SPREAD, -FINGER_SPREAD),
                                      (-FINGER_SPREAD, 0.0)))
               + '  </link>')
    out.append(f'  <joint name="palm_joint" type="fixed">\n    <parent link="bhand"/>\n'
               f'    <child link="palm"/>\n    <origin xyz="0 0 {PALM_OFFSET!r}" rpy="0 0 0"/>\n'
               '  </joint>\n  <link name="palm"/>')
    out.append("</robot>")
    print("\n".join(out))


if __name__ == "__main__":
    main()
