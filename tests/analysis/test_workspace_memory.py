"""Hyperplane shifting over many cables: C(n, 5) combinations of 5 cables per pose (4,368
for 16, 42,504 for 24). Its blocks are cut to a memory budget, and what cannot fit even
one pose at a time is refused up front with the estimate."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from cablesim import memory
from cablesim.analysis import workspace


def ring_robot_file(n: int) -> str:
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    lines = ['name = "ring"', "[platform]", "mass = 10.0",
             "inertia = { xx = 1.0, yy = 1.0, zz = 1.5, xy = 0.0, xz = 0.0, yz = 0.0 }",
             "[tensions]", "min = 1.0", "max = 1000.0"]
    for k, a in enumerate(angles):
        up = k % 2 == 0
        lines += ["[[cables]]",
                  f"platform_anchor = [{0.3 * np.cos(a + 0.3):.6f}, {0.3 * np.sin(a + 0.3):.6f}, "
                  f"{0.1 if up else -0.1}]",
                  f"base_anchor = [{3 * np.cos(a):.6f}, {3 * np.sin(a):.6f}, {3.0 if up else 0.0}]"]
    return "\n".join(lines) + "\n"


@pytest.mark.slow  # 16 cables in a subprocess (about 7 s)
@pytest.mark.skipif(sys.platform != "linux", reason="the address-space limit is Linux's")
def test_sixteen_cables_fit_in_a_small_address_space(tmp_path):
    """1,024 poses of 16 cables took about 2.6 GB in one block; under a 1.5 GB address space
    (the interpreter and its libraries included) they must still be computed."""
    path = tmp_path / "ring16.toml"
    path.write_text(ring_robot_file(16))
    script = textwrap.dedent(f"""
        import resource
        import numpy as np
        import cablesim
        from cablesim.analysis import workspace
        robot = cablesim.load_robot({str(path)!r})
        poses = np.zeros((1024, 6))
        poses[:, 2] = np.linspace(0.8, 1.6, 1024)
        resource.setrlimit(resource.RLIMIT_AS, (1536 * 2**20, resource.RLIM_INFINITY))
        margin = workspace.capacity_margin_batch(robot, poses)
        print(int(np.isfinite(margin).sum()))
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip() == "1024"


def test_blocks_agree_with_one_pose_at_a_time(tmp_path, monkeypatch):
    import cablesim

    path = tmp_path / "ring12.toml"
    path.write_text(ring_robot_file(12))
    robot = cablesim.load_robot(path)
    poses = np.zeros((50, 6))
    poses[:, 2] = np.linspace(0.8, 1.6, 50)
    whole = workspace.capacity_margin_batch(robot, poses)
    monkeypatch.setattr(workspace, "BLOCK_BYTES", 1)  # one pose per block
    assert workspace._block_poses(12) == 1
    np.testing.assert_allclose(workspace.capacity_margin_batch(robot, poses), whole, rtol=1e-12, atol=0)


def test_too_many_cables_are_refused_up_front_with_the_estimate(tmp_path, monkeypatch, capsys):
    from cablesim.cli import main

    path = tmp_path / "ring40.toml"
    path.write_text(ring_robot_file(40))
    monkeypatch.setattr(memory, "available_bytes", lambda: 2**30)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "40 cables (658,008 combinations of 5 cables)" in err and "GiB" in err and "Traceback" not in err
