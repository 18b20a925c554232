"""Checkpoints and serialised FMU states are data, not code: reading one never runs anything,
and a foreign, truncated, altered or other-version file is refused with one line."""
import json
import os
import pickle
import struct

import numpy as np
import pytest

from umpcosim.cli import main
from umpcosim.fmu import FMICallException, FmuInstance
from umpcosim.master import CHECKPOINT_MAGIC, CHECKPOINT_VERSION, SimulationError, load_checkpoint, save_checkpoint
from umpcosim.packed import datafile

STATE_MAGIC, STATE_VERSION = b"UMPSTATE", 1


class _RunsCode:
    """Unpickling this runs a shell command: what a hostile checkpoint would do."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return os.system, (f"touch '{self.marker}'",)


def pretend_killed(out):
    """Mark the finished run in out as one that was killed (resume refuses a finished run)."""
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps(dict(record, status="running")))


def checkpoint_dict():
    rng = np.random.default_rng(1)
    return {"settings": {"t0": 0.0, "stop": 30.0, "h": 0.05, "every": 1, "algorithm": "gauss-seidel",
                         "columns": ["platform.x", "cable.top_tension"], "keep": ["platform.x"],
                         "parameters": {"cable": {"segments": 20, "length": 16.5}, "rotor": {"relative_inflow": True,
                                                                                            "force_table": ""}}},
            "k": 140, "rows": 141, "kept": rng.normal(size=(141, 1)), "kept_t": np.arange(141) * 0.05,
            "window": (rng.normal(size=(5, 1)), np.array([np.nan, 1.0, -0.0, 2.0, 3.0])),
            "row": rng.normal(size=2), "last_time": 7.0, "csv_bytes": 12345,
            "fmu_states": {"cable": b"\x00\x01state", "rotor": b""}, "monitor": rng.normal(size=19),
            "values": {("platform", "fairlead.x"): np.float64(0.1), ("cable", "fairlead_force.y"): np.float64(-1e300)}}


def assert_same(a, b):
    assert type(a) is type(b)
    if isinstance(a, dict):
        assert list(a) == list(b)
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_same(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    elif isinstance(a, float):
        assert struct.pack("<d", a) == struct.pack("<d", b)
    else:
        assert a == b


def test_checkpoint_round_trip_is_exact(tmp_path):
    data = checkpoint_dict()
    path = tmp_path / "checkpoint.ump"
    save_checkpoint(path, data)
    assert path.read_bytes()[:8] == CHECKPOINT_MAGIC
    assert not (tmp_path / "checkpoint.ump.tmp").exists()
    assert_same(load_checkpoint(path), data)


def refusal(path) -> str:
    with pytest.raises(SimulationError) as err:
        load_checkpoint(path)
    text = str(err.value)
    assert "\n" not in text and text.startswith(f"{path}: ")
    return text[len(f"{path}: "):]


def test_a_pickle_that_runs_code_is_refused_unread(tmp_path):
    marker = tmp_path / "marker"
    path = tmp_path / "checkpoint.ump"
    path.write_bytes(pickle.dumps(_RunsCode(marker)))
    assert refusal(path).startswith("not an umpcosim checkpoint (a Python pickle")
    assert not marker.exists()
    pickle.loads(path.read_bytes())        # the file does run code when unpickled
    assert marker.exists()


def test_damaged_foreign_and_other_version_files_are_refused(tmp_path):
    good = tmp_path / "good.ump"
    save_checkpoint(good, checkpoint_dict())
    blob = good.read_bytes()

    def check(name, content, expected):
        p = tmp_path / name
        p.write_bytes(content)
        assert refusal(p).startswith(expected), name

    check("empty", b"", "not an umpcosim checkpoint (empty)")
    check("png", b"\x89PNG\r\n\x1a\n" + bytes(200), "not an umpcosim checkpoint")
    check("text", b"time,platform.x\n0,0\n", "not an umpcosim checkpoint")
    check("truncated", blob[:len(blob) // 2], f"truncated ({len(blob) // 2} of {len(blob)} bytes)")
    check("short", blob[:10], "truncated")
    flipped = bytearray(blob)
    flipped[len(blob) // 2] ^= 0x10
    check("flipped", bytes(flipped), "checksum mismatch")
    check("appended", blob + b"\n", "trailing data")
    check("version", blob[:8] + struct.pack("<I", 9) + blob[12:], "format version 9, this version reads 2")
    check("state", datafile.dumps(STATE_MAGIC, STATE_VERSION, {}, {}), "not an umpcosim checkpoint")
    # a well-formed container of the wrong content (checksum right): refused, not half used
    check("content", datafile.dumps(CHECKPOINT_MAGIC, CHECKPOINT_VERSION, {}, {"k": 3}), "malformed checkpoint")
    check("version 1", datafile.dumps(CHECKPOINT_MAGIC, 1, {}, {"k": 3}), "format version 1, this version reads 2")
    with pytest.raises(SimulationError, match="cannot read checkpoint"):
        load_checkpoint(tmp_path / "nothing")


@pytest.mark.fmu
def test_resume_refuses_a_hostile_checkpoint_without_running_it(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "2", "--checkpoint-every", "1", "--out", str(out), "--no-plots"]) == 0
    marker = tmp_path / "marker"
    (out / "checkpoint.ump").write_bytes(pickle.dumps(_RunsCode(marker)))
    pretend_killed(out)
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip()
    assert "not an umpcosim checkpoint" in err and len(err.splitlines()) == 1
    assert not marker.exists()


@pytest.mark.fmu
def test_resume_reports_an_fmu_state_the_fmu_refuses(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "2", "--checkpoint-every", "1", "--out", str(out), "--no-plots"]) == 0
    path = out / "checkpoint.ump"
    saved = load_checkpoint(path)
    saved["fmu_states"]["cable"] = saved["fmu_states"]["cable"][:-7]       # a valid checkpoint, a cut state
    save_checkpoint(path, saved)
    pretend_killed(out)
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip()
    assert "cable: FMU state refused: truncated" in err and len(err.splitlines()) == 1


# -- inside the FMUs ---------------------------------------------------------------------------
def stepped(built, model, n=5):
    f = FmuInstance(built[model], model.lower()).instantiate()
    f.initialise({})
    for k in range(n):
        f.fmu.doStep(k * 0.05, 0.05)
    return f


def serialised(f) -> bytes:
    state = f.fmu.getFMUstate()
    blob = bytes(f.fmu.serializeFMUstate(state))
    f.fmu.freeFMUstate(state)
    return blob


def restore(f, blob: bytes):
    """deSerializeFMUstate + setFMUstate; returns the new messages. pythonfmu 0.7 can only
    return OK from both (a Python exception would be Fatal), so a refusal shows in the log
    and in every later step."""
    seen = len(f.messages)
    state = f.fmu.deSerializeFMUstate(blob)
    f.fmu.setFMUstate(state)
    f.fmu.freeFMUstate(state)
    return f.messages[seen:]


def assert_refused(f, blob, reason, t=0.25):
    new = restore(f, blob)
    assert any(m.startswith(f"[error] {f.name}: FMU state refused: {reason}") for m in new), new
    with pytest.raises(FMICallException) as err:
        f.fmu.doStep(t, 0.05)
    assert err.value.status == 2                      # discard: the step is refused, never fatal
    assert not any(m.startswith("[fatal]") or "internal error" in m for m in f.messages)


@pytest.mark.fmu
def test_fmu_refuses_a_pickled_state_without_running_it(built, tmp_path):
    marker = tmp_path / "marker"
    with stepped(built, "Rotor") as f:
        assert_refused(f, pickle.dumps(_RunsCode(marker)), "not an umpcosim FMU state (a Python pickle")
        assert_refused(f, pickle.dumps({"values": {}, "state": None}), "not an umpcosim FMU state")
    assert not marker.exists()


@pytest.mark.fmu
def test_fmu_refuses_truncated_altered_and_foreign_states_then_takes_a_good_one(built):
    with stepped(built, "Cable") as f:
        blob = serialised(f)
        expected = [f.get(n) for n in f.outputs]
        assert_refused(f, blob[:len(blob) - 40], "truncated")
        assert_refused(f, b"", "not an umpcosim FMU state (empty)")
        flipped = bytearray(blob)
        flipped[len(blob) // 3] ^= 1
        assert_refused(f, bytes(flipped), "checksum mismatch")
        assert_refused(f, blob[:8] + struct.pack("<I", 2) + blob[12:], "format version 2, this version reads 1")
        assert_refused(f, b"\x89PNG\r\n\x1a\n" + bytes(64), "not an umpcosim FMU state")
        # the state is kept, and a good state makes the instance step again
        assert restore(f, blob) == []
        assert [f.get(n) for n in f.outputs] == expected
        f.fmu.doStep(0.25, 0.05)


@pytest.mark.fmu
def test_fmu_refuses_a_state_of_another_fmu_or_build(built):
    with stepped(built, "Cable") as cable, stepped(built, "Rotor") as rotor:
        cable_state, rotor_state = serialised(cable), serialised(rotor)
        assert_refused(rotor, cable_state, "it is a state of 'Cable', this FMU is 'Rotor'")
        assert_refused(cable, rotor_state, "it is a state of 'Rotor', this FMU is 'Cable'")
        meta, tree = datafile.loads(rotor_state, STATE_MAGIC, STATE_VERSION, "a state")
        other = datafile.dumps(STATE_MAGIC, STATE_VERSION, {**meta, "build": "Rotor_0000000000000000"}, tree)
        assert_refused(rotor, other, "it is a state of build 'Rotor_0000000000000000'")


@pytest.mark.fmu
def test_fmu_refuses_a_well_formed_state_that_does_not_fit_its_model(built):
    """A crafted state with a right checksum and tag: wrong array shapes would make the compiled
    cable kernel read and write out of bounds, so they are refused before any step."""
    with stepped(built, "Cable") as f:
        meta, tree = datafile.loads(serialised(f), STATE_MAGIC, STATE_VERSION, "a state")
        n = tree["state"]["r"].shape[0]
        for key, value in [("r", np.zeros((3, 3))), ("v", np.zeros((n, 2))), ("top", np.zeros(2, dtype=np.int64)),
                           ("force_mean", 1.0)]:
            bad = {**tree, "state": {**tree["state"], key: value}}
            assert_refused(f, datafile.dumps(STATE_MAGIC, STATE_VERSION, meta, bad), f"the state['{key}'] is")
        bad = {**tree, "values": {**tree["values"], "length": "long"}}
        assert_refused(f, datafile.dumps(STATE_MAGIC, STATE_VERSION, meta, bad), "malformed: variable 'length'")
        bad = dict(tree)
        del bad["fresh_inputs"]
        assert_refused(f, datafile.dumps(STATE_MAGIC, STATE_VERSION, meta, bad), "malformed")
