"""MJCF of the Barrett Hand BH8-282 holding position at a palm pose, with the mug or the cylinder.

Generated from ``configs/physics/bh8_282.toml`` (hand, masses, friction, check), the mug of
``configs/grasp/mug.toml`` and the cylinder of ``configs/experiment/default.toml``; never edited by
hand. Run ``python -m psvf.physics`` to rewrite ``data/physics/bh8_282_{mug,cylinder}.xml``.

The model: a mocap body ``hand`` at the palm frame (origin at the palm surface, z the palm normal, x
toward finger 3, the thumb) carrying the palm (the URDF's hand cylinder, cut at the palm surface)
and three fingers. Each finger is a knuckle (the spread link of fingers 1 and 2, sharing one spread
angle; fixed for finger 3), a proximal link and a distal link, with Barrett's forward kinematics
(manual's Craig-DH table: Aw, A1, A2, A3, Dw, Φ3). A finger angle of 0 is straight out in the plane
of the finger axes; closing turns the finger toward the palm normal. The TorqueSwitch coupling is an
equality ``distal = ratio · proximal`` per finger that :mod:`psvf.physics.check` releases when the
proximal link is stopped by a contact; the proximal and distal joints are driven by torque
(``motor``) actuators, and the check keeps a stalled finger from opening (the BH8's worm drives are
not backdrivable) by raising the joint's lower limit as it closes. A weld ``object_hold`` keeps the object in place while the hand closes
(as the table or the DENSO would); the check releases it afterwards. The object is a free body whose frame is the world frame at rest: the mug
frame of ``psvf.grasp`` (bottom centre, z up, handle toward +x) or the cylinder's centre (axis z).
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from .._resources import SOURCE_ROOT
from .config import PhysicsConfig, load_config

#: Objects the generator writes a model for.
OBJECTS = ("mug", "cylinder")
#: Finger names (Barrett numbering: finger 3 is the thumb).
FINGERS = ("f1", "f2", "f3")
#: Shipped model file of each object, relative to the package's data.
MODEL_FILES = {name: f"data/physics/bh8_282_{name}.xml" for name in OBJECTS}

#: N m/rad, stiffness of the spread's position servo (the spread drive is not backdrivable).
SPREAD_KP = 20.0

# Collision groups: hand geoms touch objects only (contype 2 / conaffinity 1 against 1 / 2).
_HAND = 'contype="2" conaffinity="1"'
_OBJECT = 'contype="1" conaffinity="2"'


def _n(x: float) -> str:
    return f"{x:.12g}"


def _v(*xs: float) -> str:
    return " ".join(_n(x) for x in xs)


def finger_layout(hand) -> list[tuple[str, tuple[float, float, float], float, float]]:
    """(name, spread-axis position in the palm frame (m), yaw of the open finger (rad), spread sign) per finger.

    Fingers 1 and 2 sit at y = ±Aw and point along −x when the spread is 0 (opposing the thumb);
    finger 1 turns by −spread and finger 2 by +spread about the palm normal (so they part
    symmetrically); finger 3 sits on the palm centre line and points along +x.
    """
    h = hand.knuckle_height
    return [("f1", (0.0, hand.aw, h), math.pi, 1.0), ("f2", (0.0, -hand.aw, h), math.pi, -1.0),
            ("f3", (0.0, 0.0, h), 0.0, 0.0)]


def _capsule_inertia(mass: float, length: float, radius: float) -> str:
    """diaginertia of a rod along x (m kg, approximate: solid cylinder)."""
    ixx = 0.5 * mass * radius**2
    iyy = mass * (3 * radius**2 + length**2) / 12.0
    return _v(ixx, iyy, iyy)


def _finger(hand, name: str, pos, yaw: float, sign: float) -> str:
    phi3 = math.radians(hand.phi3_deg)
    pmax, dmax = math.radians(hand.proximal_max_deg), math.radians(hand.distal_max_deg)
    smax = math.radians(hand.spread_max_deg)
    common = (f'damping="{_n(hand.joint_damping)}" armature="{_n(hand.armature)}" limited="true" '
              'solreflimit="0.004 1"')
    spread = (f'        <joint name="{name}_spread" type="hinge" axis="0 0 {_n(-sign)}" range="0 {_n(smax)}" '
              f'{common}/>\n') if sign else ""
    # rotation about -y by an angle t takes x to (cos t, 0, sin t): closing toward the palm normal
    return (
        f'      <body name="{name}_knuckle" pos="{_v(*pos)}" euler="0 0 {_n(yaw)}">\n'
        f'        <inertial pos="{_n(hand.a1 / 2)} 0 0" mass="{_n(hand.knuckle_mass)}" '
        f'diaginertia="{_capsule_inertia(hand.knuckle_mass, hand.a1, hand.finger_radius)}"/>\n'
        + spread +
        f'        <geom name="{name}_knuckle" type="capsule" fromto="0.012 0 0 {_n(hand.a1)} 0 0" '
        f'size="{_n(hand.finger_radius * 0.6)}" {_HAND} class="finger"/>\n'
        f'        <body name="{name}_proximal" pos="{_n(hand.a1)} 0 0">\n'
        f'          <inertial pos="{_n(hand.a2 / 2)} 0 0" mass="{_n(hand.proximal_mass)}" '
        f'diaginertia="{_capsule_inertia(hand.proximal_mass, hand.a2, hand.finger_radius)}"/>\n'
        f'          <joint name="{name}_proximal" type="hinge" axis="0 -1 0" range="0 {_n(pmax)}" {common}/>\n'
        f'          <geom name="{name}_proximal" type="capsule" fromto="0 0 0 {_n(hand.a2)} 0 0" '
        f'size="{_n(hand.finger_radius)}" {_HAND} class="finger"/>\n'
        f'          <body name="{name}_distal" pos="{_n(hand.a2)} 0 0" euler="0 {_n(-phi3)} 0">\n'
        f'            <inertial pos="{_n(hand.a3 / 2)} 0 0" mass="{_n(hand.distal_mass)}" '
        f'diaginertia="{_capsule_inertia(hand.distal_mass, hand.a3, hand.distal_radius)}"/>\n'
        f'            <joint name="{name}_distal" type="hinge" axis="0 -1 0" range="0 {_n(dmax)}" {common}/>\n'
        f'            <geom name="{name}_distal" type="capsule" fromto="0 0 0 {_n(hand.a3)} 0 0" '
        f'size="{_n(hand.distal_radius)}" {_HAND} class="finger"/>\n'
        f'            <site name="{name}_tip" pos="{_n(hand.a3)} 0 0" size="0.002"/>\n'
        '          </body>\n'
        '        </body>\n'
        '      </body>\n')


def _mug_body(cfg: PhysicsConfig, mug) -> str:
    """The mug as convex pieces: the body cylinder and capsules along the handle's ring outside it."""
    r, h = mug.body_radius, mug.body_height
    cx, cz, big, small = mug.handle_center_x, mug.handle_center_z, mug.handle_major_radius, mug.handle_minor_radius
    # the ring's centre line leaves the body where cx + big cos(a) = r
    c = max(-1.0, min(1.0, (r - cx) / big))
    a_max = math.acos(c)
    k = cfg.mug.handle_pieces
    pieces = []
    for i in range(k):
        a0 = -a_max + 2 * a_max * i / k
        a1 = -a_max + 2 * a_max * (i + 1) / k
        p0 = (cx + big * math.cos(a0), 0.0, cz + big * math.sin(a0))
        p1 = (cx + big * math.cos(a1), 0.0, cz + big * math.sin(a1))
        pieces.append(f'      <geom name="handle_{i}" type="capsule" fromto="{_v(*p0, *p1)}" size="{_n(small)}" '
                      f'{_OBJECT} class="object" mass="0"/>\n')
    # mass and inertia of the whole mug: a solid cylinder of the body's size (the handle is light)
    m = cfg.mug.mass
    ixx = m * (3 * r**2 + h**2) / 12.0
    return (f'    <body name="object" pos="0 0 0">\n      <freejoint name="object"/>\n'
            f'      <inertial pos="0 0 {_n(h / 2)}" mass="{_n(m)}" diaginertia="{_v(ixx, ixx, 0.5 * m * r**2)}"/>\n'
            f'      <geom name="body" type="cylinder" pos="0 0 {_n(h / 2)}" size="{_v(r, h / 2)}" {_OBJECT} '
            f'class="object" mass="0"/>\n' + "".join(pieces) + '    </body>\n')


def _cylinder_body(cfg: PhysicsConfig) -> str:
    c = cfg.cylinder
    m, r, h = c.mass, c.radius, c.height
    ixx = m * (3 * r**2 + h**2) / 12.0
    return (f'    <body name="object" pos="0 0 0">\n      <freejoint name="object"/>\n'
            f'      <inertial pos="0 0 0" mass="{_n(m)}" diaginertia="{_v(ixx, ixx, 0.5 * m * r**2)}"/>\n'
            f'      <geom name="body" type="cylinder" size="{_v(r, h / 2)}" {_OBJECT} class="object" mass="0"/>\n'
            '    </body>\n')


def generate(obj: str, cfg: PhysicsConfig | None = None, mug=None) -> str:
    """MJCF text of the hand with ``obj`` ("mug" or "cylinder")."""
    if obj not in OBJECTS:
        raise ValueError(f"object: expected one of {', '.join(OBJECTS)}, got {obj!r}")
    cfg = cfg or load_config()
    hand, chk = cfg.hand, cfg.check
    if mug is None:
        from ..grasp.config import load_config as load_grasp
        mug = load_grasp().mug
    palm_h = hand.palm_offset
    fingers = "".join(_finger(hand, *f) for f in finger_layout(hand))
    eq = "".join(f'    <joint name="{f}_coupling" joint1="{f}_distal" joint2="{f}_proximal" '
                 f'polycoef="0 {_n(hand.coupling_ratio)} 0 0 0"/>\n' for f in FINGERS)
    act = "".join(f'    <motor name="{f}_{j}" joint="{f}_{j}" ctrlrange="0 {_n(lim)}"/>\n'
                  for f in FINGERS for j, lim in (("proximal", hand.proximal_torque), ("distal", hand.distal_torque)))
    act += (f'    <position name="spread" joint="f1_spread" kp="{_n(SPREAD_KP)}" '
            f'ctrlrange="0 {_n(math.radians(hand.spread_max_deg))}"/>\n')
    spread_eq = ('    <joint name="spread_coupling" joint1="f2_spread" joint2="f1_spread" polycoef="0 1 0 0 0"/>\n')
    body = _mug_body(cfg, mug) if obj == "mug" else _cylinder_body(cfg)
    ixx = hand.palm_mass * (3 * hand.palm_radius**2 + palm_h**2) / 12.0
    return (
        f'<mujoco model="bh8_282_{obj}">\n'
        f'  <!-- Barrett Hand BH8-282 with the {obj}, for psvf.physics. Generated by '
        f'python -m psvf.physics from\n'
        f'       configs/physics/bh8_282.toml (sources of every number there); do not edit by hand. -->\n'
        f'  <compiler angle="radian" autolimits="true"/>\n'
        f'  <option timestep="{_n(chk.timestep)}" integrator="implicitfast" cone="elliptic" impratio="5" '
        f'gravity="0 0 0"/>\n'
        '  <default>\n'
        f'    <default class="finger"><geom condim="4" friction="{_v(hand.friction, hand.torsional_friction, 0.0001)}" '
        f'solref="0.004 1" solimp="0.95 0.99 0.001" rgba="0.25 0.25 0.28 1"/></default>\n'
        f'    <default class="object"><geom condim="4" friction="{_v(hand.friction, hand.torsional_friction, 0.0001)}" '
        f'solref="0.004 1" solimp="0.95 0.99 0.001" rgba="0.8 0.55 0.3 1"/></default>\n'
        '  </default>\n'
        '  <worldbody>\n'
        '    <light pos="0 0 1" dir="0 0 -1"/>\n'
        '    <body name="hand" mocap="true">\n'
        f'      <inertial pos="0 0 {_n(-palm_h / 2)}" mass="{_n(hand.palm_mass)}" '
        f'diaginertia="{_v(ixx, ixx, 0.5 * hand.palm_mass * hand.palm_radius**2)}"/>\n'
        f'      <geom name="palm" type="cylinder" pos="0 0 {_n(-palm_h / 2)}" size="{_v(hand.palm_radius, palm_h / 2)}" '
        f'{_HAND} class="finger"/>\n'
        '      <site name="palm" pos="0 0 0" size="0.003"/>\n'
        + fingers +
        '    </body>\n'
        + body +
        '  </worldbody>\n'
        '  <equality>\n' + spread_eq + eq +
        '    <weld name="object_hold" body1="object"/>\n'
        '  </equality>\n'
        '  <actuator>\n' + act + '  </actuator>\n'
        '</mujoco>\n')


def main(argv: list[str] | None = None) -> int:
    """Writes the shipped MJCF files (or into ``--out``)."""
    ap = argparse.ArgumentParser(prog="python -m psvf.physics", description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=None, help="physics config TOML (default: configs/physics/bh8_282.toml)")
    ap.add_argument("--out", default=str(SOURCE_ROOT / "data/physics"), help="output directory (default: %(default)s)")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for obj in OBJECTS:
        path = out / Path(MODEL_FILES[obj]).name
        path.write_text(generate(obj, cfg))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
