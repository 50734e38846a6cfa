"""kbtool.tasks.recognize_batch: chunks, per-frame seeds, and a Dask run equal to the serial one."""

from __future__ import annotations

import shutil

import pytest

from kbtool.sensors.image_sets import open_image_set
from kbtool.tasks.recognize_batch import frame_seed, plan_chunks
from kbtool.tasks.recognize_set import recognize_set
from kbtool.vision.recognition import RecognitionOptions

from .conftest import SAMPLE


def test_chunks_and_seeds():
    s = open_image_set(SAMPLE)
    ind = plan_chunks([(None, s)], "independent")
    assert len(ind) == len(s) and all(len(c.entries) == 1 for c in ind)
    seq = plan_chunks([(48, s), (49, s)], "sequence")
    assert [c.scene_id for c in seq] == [48, 49] and len(seq[0].entries) == len(s)
    assert frame_seed(0, 48, 3) != frame_seed(0, 49, 3) != frame_seed(0, 48, 4)
    assert frame_seed(7, None, 2) == frame_seed(7, None, 2)
    with pytest.raises(Exception, match="independent or sequence"):
        plan_chunks([(None, s)], "random")


def test_independent_frames_do_not_depend_on_their_neighbours(kitchen_kb):
    opts = RecognitionOptions(objects=["cup"], particles=80, iterations=3, seed=5)
    s = open_image_set(SAMPLE)
    s.entries = s.entries[:3]
    all3 = recognize_set(kitchen_kb, s, opts, frames="independent", timings=False)
    s.entries = s.entries[2:]
    last = recognize_set(kitchen_kb, s, opts, frames="independent", timings=False)
    assert (
        all3.frames[2].objects[0].T_world_object == last.frames[0].objects[0].T_world_object
    ).all()


@pytest.mark.slow
@pytest.mark.parametrize("frames", ["independent", "sequence"])
def test_dask_two_workers_equal_serial_byte_for_byte(kitchen_kb, tmp_path, frames):
    src = tmp_path / "set"
    shutil.copytree(SAMPLE, src, ignore=shutil.ignore_patterns("mask*"))
    s = open_image_set(src)
    s.entries = s.entries[:4]
    opts = RecognitionOptions(objects=["cup", "tea_bottle"], particles=100, iterations=4, seed=11)
    outs = {}
    for name, kw in (("serial", {}), ("dask", {"workers": 2})):
        out = tmp_path / name
        rep = recognize_set(
            kitchen_kb, s, opts, out=out, overlays=False, frames=frames, timings=False, **kw
        )
        assert not rep.errors and len(rep.frames) == 4
        outs[name] = out
    for f in ("results.json", "results_bop.csv"):
        assert (outs["dask"] / f).read_bytes() == (outs["serial"] / f).read_bytes()


def test_frame_seed_uses_the_seed_whole_and_refuses_one_out_of_range():
    import pytest

    from kbtool.errors import UsageError

    assert frame_seed(0, 48, 3) == [0, 48, 3]  # the same entropy as before for seeds < 2**32
    assert frame_seed(2**32 - 1, None, 0) == [2**32 - 1, 0xFFFFFFFF, 0]
    for bad in (-1, 2**32):
        with pytest.raises(UsageError):
            frame_seed(bad, 48, 3)


@pytest.mark.slow
def test_dask_worker_recognises_with_the_modified_kb_it_was_given(kitchen_kb, tmp_path):
    # the knowledge base goes to the worker as a value: a prior moved 25 cm in memory
    # must change the worker's result exactly as it changes the serial one
    s = open_image_set(SAMPLE)
    s.entries = s.entries[:1]
    T = kitchen_kb.instance("cup").T_world_object.copy()
    T[0, 3] += 0.25
    moved = kitchen_kb.with_pose("cup", T)
    opts = RecognitionOptions(objects=["cup"], particles=60, iterations=2, seed=3)
    serial = recognize_set(moved, s, opts, frames="independent", timings=False)
    dask = recognize_set(moved, s, opts, frames="independent", timings=False, workers=1)
    original = recognize_set(kitchen_kb, s, opts, frames="independent", timings=False)
    got, want = dask.frames[0].objects[0], serial.frames[0].objects[0]
    assert (got.T_world_object == want.T_world_object).all()
    assert not (original.frames[0].objects[0].T_world_object == want.T_world_object).all()
