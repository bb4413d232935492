"""The union of two ranks' numba cache folders (tests/conftest.py, the session's warm-up)."""
from tests.conftest import _merge_rank_caches


def _write(folder, stem, n):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{stem}.nbi").write_text(f"index of {folder.name}")
    for k in range(1, n + 1):
        (folder / f"{stem}.{k}.nbc").write_text(f"{folder.name} {k}")


def test_each_function_comes_whole_from_the_folder_with_most_specializations(tmp_path):
    r0, r1, dst = tmp_path / "rank0", tmp_path / "rank1", tmp_path / "out" / "grid_x"
    _write(r0, "kernels.zone_pass-10.py311", 1)
    _write(r1, "kernels.zone_pass-10.py311", 2)      # rank 1 also reached a second layout
    _write(r0, "kernels.advance-20.py311", 2)
    _write(r1, "kernels.advance-20.py311", 1)
    _write(r1, "kernels.side_forces-30.py311", 1)    # reached by rank 1 alone
    _write(r0, "kernels.only0-40.py311", 1)
    dst.mkdir(parents=True)
    (dst / "stale.nbi").write_text("replaced")
    _merge_rank_caches([r0, r1], dst)
    got = {f.name: f.read_text() for f in dst.iterdir()}
    assert got == {
        "kernels.zone_pass-10.py311.nbi": "index of rank1", "kernels.zone_pass-10.py311.1.nbc": "rank1 1",
        "kernels.zone_pass-10.py311.2.nbc": "rank1 2",
        "kernels.advance-20.py311.nbi": "index of rank0", "kernels.advance-20.py311.1.nbc": "rank0 1",
        "kernels.advance-20.py311.2.nbc": "rank0 2",
        "kernels.side_forces-30.py311.nbi": "index of rank1", "kernels.side_forces-30.py311.1.nbc": "rank1 1",
        "kernels.only0-40.py311.nbi": "index of rank0", "kernels.only0-40.py311.1.nbc": "rank0 1",
    }
    assert not list(tmp_path.glob("out/*.part*")) and not list(tmp_path.glob("out/*.old*"))


def test_a_missing_folder_is_no_error(tmp_path):
    _write(tmp_path / "rank0", "k-1.py311", 1)
    _merge_rank_caches([tmp_path / "rank0", tmp_path / "absent"], tmp_path / "out")
    assert sorted(f.name for f in (tmp_path / "out").iterdir()) == ["k-1.py311.1.nbc", "k-1.py311.nbi"]
