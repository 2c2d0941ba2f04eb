"""Atomic writes: the old file or the new one, never half of one, and nothing left behind on failure."""
import os
import stat

import pytest

from prism.io import atomic_file, atomic_path, write_json_atomic


def test_an_atomic_write_replaces_the_file_with_a_plain_files_mode(tmp_path):
    target = tmp_path / "sub" / "a.json"
    write_json_atomic(target, {"x": 1})
    assert target.read_text().strip().startswith("{")
    old_umask = os.umask(0o022)
    os.umask(old_umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~old_umask      # not mkstemp's private 0600
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.json"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary_file(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_file(target) as f:
            f.write("new, half")
            raise RuntimeError("writer died")
    assert target.read_text() == "old"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "v.mp4") as tmp:
            assert tmp.suffix == ".mp4" and tmp.parent == tmp_path     # writers pick the format from it
            tmp.write_bytes(b"partial")
            raise KeyboardInterrupt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
