"""MuJoCo's step on the benchmark cell, for comparing with `workcell bench`.

Builds the iiwa14 of assets/robots/iiwa14.urdf in MuJoCo (collision capsules as in the URDF,
visuals dropped) alone and with the static shapes of scenes/bench_workcell.toml (floor,
table, crate, pole, bar and the person of ten capsules), holds it at the scene's posture by
applying the bias forces (gravity compensation), and times `mj_step` at 1 ms steps: the
median and minimum of 15 rounds of 500 steps run inside MuJoCo. Run it in the same sitting
as `workcell bench`, whose "physics step" line measures the same thing:

    pip install mujoco==3.3.0
    python3 tools/peers/mujoco_step.py
"""

import pathlib
import statistics
import time
import xml.etree.ElementTree as ET

import mujoco

ROOT = pathlib.Path(__file__).resolve().parents[2]
POSTURE = [-0.4, 0.7, 0.0, -1.2, 0.0, 0.9, 0.0]  # scenes/bench_workcell.toml
# (from, to, radius) of the person's capsules, standing at (0.75, -0.75).
PERSON = [
    ((0.0, 0.10, 0.06), (0.0, 0.10, 0.48), 0.055),
    ((0.0, -0.10, 0.06), (0.0, -0.10, 0.48), 0.055),
    ((0.0, 0.10, 0.52), (0.0, 0.10, 0.90), 0.075),
    ((0.0, -0.10, 0.52), (0.0, -0.10, 0.90), 0.075),
    ((0.0, 0.0, 1.00), (0.0, 0.0, 1.38), 0.16),
    ((0.0, 0.0, 1.58), (0.0, 0.0, 1.68), 0.10),
    ((0.0, 0.24, 1.40), (-0.10, 0.27, 1.12), 0.05),
    ((-0.10, 0.27, 1.12), (-0.38, 0.22, 1.05), 0.045),
    ((0.0, -0.24, 1.40), (0.0, -0.27, 1.12), 0.05),
    ((0.0, -0.27, 1.12), (0.0, -0.27, 0.85), 0.045),
]


def arm() -> ET.Element:
    """The iiwa14 as MJCF: MuJoCo reads URDF cylinders, not capsules, so the capsules go in
    as cylinders of the same size and come back as capsules."""
    urdf = (ROOT / "assets/robots/iiwa14.urdf").read_text().replace("<capsule", "<cylinder")
    urdf = urdf.replace(
        '<robot name="iiwa14">',
        '<robot name="iiwa14"><mujoco><compiler discardvisual="true" fusestatic="false"/>'
        "</mujoco>",
    )
    model = mujoco.MjModel.from_xml_string(urdf)
    path = "/tmp/workcell_mujoco_iiwa14.xml"
    mujoco.mj_saveLastXML(path, model)
    root = ET.parse(path).getroot()
    for geom in root.iter("geom"):
        if geom.get("type") == "cylinder":
            geom.set("type", "capsule")
    option = root.find("option")
    if option is None:
        option = ET.SubElement(root, "option")
    option.set("timestep", "0.001")
    return root


def add_cell(root: ET.Element) -> None:
    world = root.find("worldbody")

    def geom(**attributes: str) -> None:
        element = ET.SubElement(world, "geom", attributes)
        element.set("contype", "1")
        element.set("conaffinity", "1")

    geom(type="plane", size="5 5 0.1")
    geom(type="box", size="0.25 0.20 0.25", pos="-0.15 0.80 0.25")
    geom(type="box", size="0.15 0.15 0.20", pos="-0.55 -0.45 0.20")
    geom(type="capsule", fromto="-0.35 -0.75 0.0 -0.35 -0.75 1.2", size="0.05")
    geom(type="capsule", fromto="-0.55 -0.70 0.85 -0.55 0.70 0.85", size="0.04")
    for a, b, radius in PERSON:
        ends = (a[0] + 0.75, a[1] - 0.75, a[2], b[0] + 0.75, b[1] - 0.75, b[2])
        geom(type="capsule", fromto=" ".join(map(str, ends)), size=str(radius))


def step_us(xml: str) -> tuple[float, float, int]:
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[:7] = POSTURE
    mujoco.mj_forward(model, data)
    rounds = []
    for _ in range(15):
        data.qfrc_applied[:7] = data.qfrc_bias[:7]
        start = time.perf_counter()
        mujoco.mj_step(model, data, nstep=500)
        rounds.append((time.perf_counter() - start) / 500 * 1e6)
    return statistics.median(rounds), min(rounds), model.ngeom


def main() -> None:
    root = arm()
    alone = ET.tostring(root, encoding="unicode")
    add_cell(root)
    cell = ET.tostring(root, encoding="unicode")
    for name, xml in [("arm alone", alone), ("in the cell", cell)]:
        median, least, geoms = step_us(xml)
        print(
            f"MuJoCo {mujoco.__version__} mj_step, {name}: median {median:.2f} µs, "
            f"min {least:.2f} µs ({geoms} geoms)"
        )


if __name__ == "__main__":
    main()
