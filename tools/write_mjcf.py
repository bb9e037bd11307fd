"""Write bmi/robot/mit_humanoid.xml from the figures of FLD's humanoid_R_sf.urdf.

Run once by hand (the MJCF is committed; nothing runs this at pipeline time):

    python tools/write_mjcf.py ../shared/robots/mit_humanoid/urdf/humanoid_R_sf.urdf

Every number (joint origins and axes, ranges, effort limits, masses, centres of mass,
inertia tensors, collision primitives) is read from the URDF; only the choices listed in
the MJCF's header comment are ours. Every rpy in this URDF turns about one axis only, so
MuJoCo's ``euler`` (default sequence) reproduces it exactly.
"""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET
from pathlib import Path

FOOT_INERTIA_FIX = {"ixx": 0.04, "izz": 0.04}  # see the header comment of the MJCF
LEG = ("hip_yaw", "hip_abad", "hip_pitch", "knee", "ankle")
ARM = ("shoulder_pitch", "shoulder_abad", "shoulder_yaw", "elbow")
HEADER = Path(__file__).with_name("mjcf_header.xml").read_text()


def _num(text: str) -> str:
    return " ".join(f"{float(v):g}" for v in text.split())


def main(urdf: str, out: str = "bmi/robot/mit_humanoid.xml") -> None:
    root = ET.parse(urdf).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    joints = {j.get("name"): j for j in root.findall("joint")}

    def inertial(link_name: str, pad: str) -> str:
        i = links[link_name].find("inertial")
        com = _num(i.find("origin").get("xyz"))
        keys = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
        t = {k: float(i.find("inertia").get(k)) for k in keys}
        if link_name.endswith("_foot"):
            t.update(FOOT_INERTIA_FIX)
        full = " ".join(f"{t[k]:g}" for k in keys)
        mass = float(i.find("mass").get("value"))
        return f'{pad}<inertial pos="{com}" mass="{mass:g}" fullinertia="{full}"/>'

    def chain(side: str, names: tuple[str, ...], pad: str) -> list[str]:
        lines, closes = [], []
        for depth, name in enumerate(names):
            joint = joints[f"{side}_{name}"]
            child = joint.find("child").get("link")
            origin = joint.find("origin")
            rpy = _num(origin.get("rpy", "0 0 0"))
            euler = f' euler="{rpy}"' if any(float(v) for v in rpy.split()) else ""
            limit = joint.find("limit")
            effort = float(limit.get("effort"))
            p = pad + "  " * depth
            lines.append(f'{p}<body name="{child}" pos="{_num(origin.get("xyz"))}"{euler}>')
            axis = _num(joint.find("axis").get("xyz"))
            lo, hi = float(limit.get("lower")), float(limit.get("upper"))
            lines.append(f'{p}  <joint name="{side}_{name}" axis="{axis}" range="{lo:g} {hi:g}" '
                         f'actuatorfrcrange="{-effort:g} {effort:g}"/>')
            lines.append(inertial(child, p + "  "))
            nxt = names[depth + 1] if depth + 1 < len(names) else None
            if nxt is not None:
                end = _num(joints[f"{side}_{nxt}"].find("origin").get("xyz"))
                lines.append(f'{p}  <geom class="visual" fromto="0 0 0 {end}"/>')
            closes.append(f"{p}</body>")
        last = pad + "  " * (len(names) - 1) + "  "
        if names[-1] == "ankle":
            col = links[f"{side}_foot"].find("collision")
            xyz, rpy = _num(col.find("origin").get("xyz")), _num(col.find("origin").get("rpy"))
            full = [float(v) for v in col.find("geometry/box").get("size").split()]
            half = " ".join(f"{v / 2:g}" for v in full)
            grown = " ".join(f"{v / 2 + 0.002:g}" for v in full)
            lines.append(f'{last}<geom name="{side}_foot" class="foot" pos="{xyz}" euler="{rpy}" '
                         f'size="{half}"/>')
            lines.append(f'{last}<site name="{side}_foot" type="box" pos="{xyz}" euler="{rpy}" '
                         f'size="{grown}"/>')
        else:
            hand = joints[f"{side}_hand_link"]
            col = links[f"{side}_hand"].find("collision")
            cyl = col.find("geometry/cylinder")
            at = _num(hand.find("origin").get("xyz"))
            lines.append(f'{last}<geom class="visual" fromto="0 0 0 {at}"/>')
            lines.append(f'{last}<body name="{side}_hand" pos="{at}">')
            lines.append(f'{last}  <inertial pos="0 0 0" mass="0.001" '
                         'diaginertia="1e-9 1e-9 1e-9"/>')
            lines.append(f'{last}  <geom name="{side}_hand" class="hand" '
                         f'euler="{_num(col.find("origin").get("rpy"))}" '
                         f'size="{float(cyl.get("radius")):g} {float(cyl.get("length")) / 2:g}"/>')
            lines.append(f"{last}</body>")
        return lines + closes[::-1]

    base = links["base"]
    col = base.find("collision")
    box = [float(v) for v in col.find("geometry/box").get("size").split()]
    size = " ".join(f"{v / 2:g}" for v in box)
    grown = " ".join(f"{v / 2 + 0.002:g}" for v in box)
    body = [
        '    <body name="base" pos="0 0 0.7">',
        '      <freejoint name="base"/>',
        inertial("base", "      "),
        f'      <geom name="torso" type="box" pos="{_num(col.find("origin").get("xyz"))}" '
        f'size="{size}" rgba="0.45 0.5 0.6 1"/>',
        f'      <site name="torso" type="box" pos="{_num(col.find("origin").get("xyz"))}" '
        f'size="{grown}"/>',
        '      <site name="imu" pos="0 0 0"/>',
    ]
    for side in ("left", "right"):
        body += chain(side, LEG, "      ")
    for side in ("left", "right"):
        body += chain(side, ARM, "      ")
    body.append("    </body>")
    actuators = [f'    <position name="{s}_{j}" joint="{s}_{j}" class="leg"/>'
                 for s in ("left", "right") for j in LEG]
    actuators += [f'    <position name="{s}_{j}" joint="{s}_{j}" class="arm"/>'
                  for s in ("left", "right") for j in ARM]
    names = [a.split('"')[1] for a in actuators]
    torques = [f'    <actuatorfrc name="{n}_torque" actuator="{n}"/>' for n in names]
    text = (HEADER.replace("{BODY}", "\n".join(body))
            .replace("{ACTUATORS}", "\n".join(actuators))
            .replace("{TORQUES}", "\n".join(torques)))
    Path(out).write_text(text)
    print(f"wrote {out}")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("urdf", help="FLD's humanoid_R_sf.urdf (e.g. "
                                "../shared/robots/mit_humanoid/urdf/humanoid_R_sf.urdf)")
    p.add_argument("out", nargs="?", default="bmi/robot/mit_humanoid.xml",
                   help="the MJCF to write (default: %(default)s)")
    return p


if __name__ == "__main__":
    args = _parser().parse_args()
    main(args.urdf, args.out)
