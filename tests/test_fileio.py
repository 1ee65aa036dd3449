"""Atomic writes: the whole file or none, with the permissions a plain write would give."""

import os
import stat

import pytest

from uavplan.fileio import atomic_write_bytes, atomic_write_text


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_a_new_file_gets_the_umasks_mode_not_a_temporary_files(tmp_path, umask):
    previous = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "A.plan", "{}")
        with open(tmp_path / "plain", "w") as stream:
            stream.write("{}")
    finally:
        os.umask(previous)
    mode = stat.S_IMODE((tmp_path / "A.plan").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "plain").stat().st_mode) == 0o666 & ~umask


def test_an_existing_file_keeps_its_mode_and_gets_the_new_bytes(tmp_path):
    target = tmp_path / "A.waypoints"
    target.write_bytes(b"old")
    target.chmod(0o640)
    atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["A.waypoints"]  # no temporary left
