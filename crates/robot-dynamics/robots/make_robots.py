#!/usr/bin/env python3
"""Makes the URDF files beside this script from the `example-robot-data`
package (PyPI wheel, version given below), keeping inertial and kinematic data
only.

Usage:
    pip download example-robot-data==6.0.0 --no-deps -d /tmp/erd
    (cd /tmp/erd && unzip -q example_robot_data-6.0.0-0-py3-none-any.whl)
    python3 crates/robot-dynamics/robots/make_robots.py /tmp/erd

What is stripped (see README.md): every <visual> and <collision> element (the
meshes they name are not shipped), the <gazebo> and <transmission> blocks,
top-level <material> elements, XML comments; for the Panda also the two
finger links and their prismatic joints (one of them a mimic joint), so that
the file is the arm with the hand as a fixed body. Everything else (links,
joints, origins, axes, limits, dynamics, safety controllers, inertials) is
copied unchanged, attribute strings included.
"""

import os
import sys
import xml.etree.ElementTree as ET

SHARE = "cmeel.prefix/share/example-robot-data/robots"
ROBOTS = [
    # (source inside the wheel, shipped name, links to drop with their joints)
    ("ur_description/urdf/ur5_robot.urdf", "ur5.urdf", set()),
    ("panda_description/urdf/panda.urdf", "panda.urdf", {"panda_leftfinger", "panda_rightfinger"}),
]
DROP_IN_LINK = {"visual", "collision"}
DROP_TOP = {"gazebo", "transmission", "material"}


def strip(src, dst, drop_links):
    tree = ET.parse(src)  # comments are not kept by ElementTree's default parser
    robot = tree.getroot()
    for child in list(robot):
        if child.tag in DROP_TOP:
            robot.remove(child)
        elif child.tag == "link":
            if child.get("name") in drop_links:
                robot.remove(child)
                continue
            for sub in list(child):
                if sub.tag in DROP_IN_LINK:
                    child.remove(sub)
        elif child.tag == "joint":
            if child.find("child").get("link") in drop_links:
                robot.remove(child)
    ET.indent(tree, space="  ")
    with open(dst, "w", encoding="utf-8") as f:
        f.write('<?xml version="1.0" encoding="utf-8"?>\n')
        f.write(f"<!-- Made by make_robots.py from example-robot-data 6.0.0 {os.path.basename(src)}; see README.md. -->\n")
        tree.write(f, encoding="unicode")
        f.write("\n")


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "/tmp/erd"
    here = os.path.dirname(os.path.abspath(__file__))
    for src, name, drop in ROBOTS:
        strip(os.path.join(root, SHARE, src), os.path.join(here, name), drop)
        print("wrote", name)


if __name__ == "__main__":
    main()
