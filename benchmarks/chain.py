"""A generated serial chain of n revolute links, for the DOF-scaling benchmarks."""

from __future__ import annotations

from pathlib import Path


def chain_urdf(n: int, path: Path) -> Path:
    """Write a URDF of ``n`` 0.1 m, 0.5 kg links; axes alternate y and z."""
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '<link name="base"/>']
    parent = "base"
    for i in range(1, n + 1):
        axis = "0 1 0" if i % 2 else "0 0 1"
        origin = "0 0 0" if i == 1 else "0 0 0.1"
        parts += [
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="l{i}"/><origin xyz="{origin}"/><axis xyz="{axis}"/>'
            '<limit lower="-3.14" upper="3.14" effort="100" velocity="10"/></joint>',
            f'<link name="l{i}"><inertial><origin xyz="0 0 0.05"/><mass value="0.5"/>'
            '<inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0004"/>'
            f'</inertial><visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" '
            f'length="0.1"/></geometry></visual></link>',
        ]
        parent = f"l{i}"
    parts.append("</robot>")
    path.write_text("\n".join(parts))
    return path
