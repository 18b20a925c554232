"""umpcosim/estimate.py's words and bounds: the sizes and durations a user reads before a run,
on both sides of each unit's bound, and when an estimate is large (written from docs/outputs.md,
"How large, how long", not from the code: a kB is 1000 bytes, a year 365.25 days)."""
from __future__ import annotations

from collections import namedtuple

import pytest

from umpcosim import estimate as est
from umpcosim.errors import SimulationError


@pytest.mark.parametrize("n, text", [
    (0, "0 bytes"), (999, "999 bytes"), (999.4, "999 bytes"), (1000, "1 kB"), (12345, "12.3 kB"),
    (999_000, "999 kB"), (1e6, "1 MB"), (24.35e6, "24.4 MB"), (1e9, "1 GB"), (2.5e9, "2.5 GB"), (999e9, "999 GB"),
    (1e12, "1 TB"), (4.2e13, "42 TB"),
])
def test_sizes_read_in_the_largest_unit_they_reach(n, text):
    assert est._size_text(n) == text


DAY, YEAR = 86400.0, 365.25 * 86400.0


@pytest.mark.parametrize("s, text", [
    (0.123, "0.12 s"), (59.0, "59 s"), (59.9, "60 s"), (60.0, "1 min"), (90.0, "1.5 min"), (3599.0, "60 min"),
    (3600.0, "1 h"), (5400.0, "1.5 h"), (DAY - 1, "24 h"), (DAY, "1 days"), (2.5 * DAY, "2.5 days"),
    (YEAR - 1, "365 days"), (YEAR, "1 years"), (3 * YEAR, "3 years"),
])
def test_durations_read_in_the_largest_unit_they_reach(s, text):
    assert est._duration_text(s) == text


@pytest.mark.parametrize("nbytes, seconds, large", [
    (1e9 - 1, 599.9, False), (1e9, 0.0, True), (0.0, 600.0, True), (0.0, 599.99, False),
])
def test_a_run_is_large_from_a_gigabyte_or_ten_minutes(nbytes, seconds, large):
    assert est.Estimate(1, 2, nbytes, seconds).large is large


def test_the_estimates_sentence():
    e = est.Estimate(12001, 133, 24.35e6, 2.2)
    assert e.text("runs/x") == ("this run writes about 24.4 MB to runs/x/results.csv (12,001 rows of 133 values) and "
                                "takes about 2.2 s (--output-interval writes fewer rows)")


Usage = namedtuple("Usage", "total used free")


def test_space_is_checked_against_the_nearest_existing_folder(tmp_path, monkeypatch):
    """A folder still to be made is checked on its nearest existing parent; with --overwrite the
    results.csv it replaces counts as free; a pseudo file system (total 0) is not checked."""
    seen = []

    def usage(path):
        seen.append(path)
        return Usage(10_000, 0, 1_000)

    monkeypatch.setattr(est.shutil, "disk_usage", usage)
    e = est.Estimate(10, 3, 1_500, 1.0)
    with pytest.raises(SimulationError) as err:
        est.check_space(tmp_path / "a" / "b", e, option="--out")
    assert seen == [tmp_path]
    assert str(err.value) == (f"--out {tmp_path / 'a' / 'b'}: this run would write about 1.5 kB to results.csv (10 rows of "
                              "3 values), more than the 1 kB free there; write fewer rows (--output-interval), shorten "
                              "it (--stop-time), or pass --no-space-check")
    est.check_space(tmp_path, est.Estimate(10, 3, 1_000, 1.0))          # exactly the free space fits
    (tmp_path / "results.csv").write_bytes(b"x" * 600)
    with pytest.raises(SimulationError):
        est.check_space(tmp_path, e)                                    # not overwriting: 1000 free
    est.check_space(tmp_path, e, overwrite=True)                        # 1000 + 600 free
    (tmp_path / "results.csv").unlink()
    (tmp_path / "results.csv").mkdir()                                  # not a file: not counted
    with pytest.raises(SimulationError):
        est.check_space(tmp_path, e, overwrite=True)
    monkeypatch.setattr(est.shutil, "disk_usage", lambda p: Usage(0, 0, 0))
    est.check_space(tmp_path, e)                                        # a pseudo file system


def test_a_folder_that_cannot_be_read_is_left_to_claim_out(tmp_path, monkeypatch):
    def fails(path):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(est.shutil, "disk_usage", fails)
    est.check_space(tmp_path / "x", est.Estimate(10, 3, 1e15, 1.0))


def test_the_wall_time_estimate_counts_each_lines_segments_and_the_turbines_factor():
    """STEP_SECONDS per line and per segment of every line, each macro step; the Turbine's
    steps TURBINE_STEP_FACTOR times the paper rotor's."""
    from umpcosim import estimate as E
    from umpcosim import runner

    def seconds(sets, mooring="single", rotor="paper"):
        system, params, grid = runner.plan(sets=sets, stop_time=10.0, system_path=runner.system_folder(rotor, mooring))
        assert grid.n_steps == 200
        return E.estimate(system, params, grid).seconds

    s0, s1 = E.STEP_SECONDS
    assert seconds(["cable.segments=40"]) == pytest.approx(200 * (s0 + 40 * s1), rel=1e-12)
    assert seconds(["cable.segments=40", "cable2.segments=30"], mooring="bridle") == pytest.approx(
        200 * (2 * s0 + 70 * s1), rel=1e-12)
    assert seconds(["cable.segments=40"], rotor="turbine") == pytest.approx(
        E.TURBINE_STEP_FACTOR * 200 * (s0 + 40 * s1), rel=1e-12)
    # without a --set, the segments the SSD binds (a layout folder's own, written by import-moordyn),
    # and 20 for a line whose SSD gives none
    system, params, grid = runner.plan(stop_time=10.0)
    assert "segments" not in params.get("cable", {})
    system.components["cable"].parameters["segments"] = 30
    assert E.estimate(system, params, grid).seconds == pytest.approx(200 * (s0 + 30 * s1), rel=1e-12)
    del system.components["cable"].parameters["segments"]
    assert E.estimate(system, params, grid).seconds == pytest.approx(200 * (s0 + 20 * s1), rel=1e-12)
