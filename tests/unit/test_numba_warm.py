"""The union of numba cache folders (tests/numba_warm.py, the session's warm-up).

The folders are written and read back with numba's own cache file class, so these tests
fail if the index format :func:`merge_caches` reads and writes is not numba's.
"""
import hashlib

from numba.core.caching import IndexDataCacheFile

from tests.numba_warm import merge_caches

STEM = "kernels.zone_pass-10.py311"


def _source(tmp_path, text="def zone_pass(): pass\n"):
    src = tmp_path / "src"
    src.mkdir(parents=True, exist_ok=True)
    (src / "kernels.py").write_text(text)
    return src, hashlib.sha256(text.encode()).digest()


def _save(folder, stem, stamp, entries):
    folder.mkdir(parents=True, exist_ok=True)
    cache = IndexDataCacheFile(str(folder), stem, stamp)
    for key, data in entries.items():
        cache.save(key, data)


def _load(folder, stem, stamp):
    cache = IndexDataCacheFile(str(folder), stem, stamp)
    return {key: cache.load(key) for key in cache._load_index()}


def test_every_specialization_of_every_folder_loads_from_the_union(tmp_path):
    src, stamp = _source(tmp_path)
    r0, r1, dst = tmp_path / "rank0", tmp_path / "rank1", tmp_path / "out" / "grid_x"
    # keys as numba's: (signature, target, bytecode hashes); the data any picklable object
    _save(r0, STEM, stamp, {("(f8[:, ::1],)", "cpu", "h"): "float64 C", ("(f4[:, ::1],)", "cpu", "h"): "float32 C"})
    _save(r1, STEM, stamp, {("(f8[:, ::1],)", "cpu", "h"): "float64 C on rank 1",   # both compiled it
                            ("(f8[:, :],)", "cpu", "h"): "float64 A"})             # a split strip's view
    _save(r1, "kernels.side_forces-30.py311", stamp, {("()", "cpu", "h"): "rank 1 alone"})
    dst.mkdir(parents=True)
    (dst / "stale.nbi").write_text("replaced")
    merge_caches([r0, r1], dst, src)
    assert _load(dst, STEM, stamp) == {("(f8[:, ::1],)", "cpu", "h"): "float64 C",
                                       ("(f4[:, ::1],)", "cpu", "h"): "float32 C",
                                       ("(f8[:, :],)", "cpu", "h"): "float64 A"}
    assert _load(dst, "kernels.side_forces-30.py311", stamp) == {("()", "cpu", "h"): "rank 1 alone"}
    assert sorted(f.name for f in dst.iterdir()) == sorted(
        [f"{STEM}.nbi", f"{STEM}.1.nbc", f"{STEM}.2.nbc", f"{STEM}.3.nbc",
         "kernels.side_forces-30.py311.nbi", "kernels.side_forces-30.py311.1.nbc"])
    assert not list(tmp_path.glob("out/*.part*")) and not list(tmp_path.glob("out/*.old*"))


def test_stale_and_foreign_indexes_are_left_out(tmp_path):
    src, stamp = _source(tmp_path)
    _, old_stamp = _source(tmp_path / "before", "def zone_pass(): return 1\n")
    r0, r1, dst = tmp_path / "rank0", tmp_path / "rank1", tmp_path / "out"
    # rank 0 compiled more, but against the source as it was before an edit
    _save(r0, STEM, old_stamp, {("a",): "old a", ("b",): "old b"})
    _save(r1, STEM, stamp, {("a",): "a"})
    _save(r1, "gone.kernel-5.py311", stamp, {("a",): "a"})  # its module no longer exists
    (r1 / "kernels.other-7.py311.nbi").write_bytes(b"not an index")
    merge_caches([r0, r1], dst, src)
    assert _load(dst, STEM, stamp) == {("a",): "a"}
    assert sorted(f.name for f in dst.iterdir()) == [f"{STEM}.1.nbc", f"{STEM}.nbi"]


def test_a_missing_folder_is_no_error(tmp_path):
    src, stamp = _source(tmp_path)
    _save(tmp_path / "rank0", STEM, stamp, {("a",): 1})
    merge_caches([tmp_path / "rank0", tmp_path / "absent"], tmp_path / "out", src)
    assert _load(tmp_path / "out", STEM, stamp) == {("a",): 1}
