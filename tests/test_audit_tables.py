"""Audit B: numbers that should never come back, and unclear errors (bump, table and hardware
level, and the command line).  Each test is one defect found by the audit: the input, and the
flag or the error (type and message) that now comes back instead of a number or a traceback.
"""

from __future__ import annotations

import numpy as np
import pytest

import foilcoeffs as fc
from foilcoeffs.errors import ParameterError

TRUE = fc.BumpModel(6e6, 1e6, 0.22)


def _loop():
    """Two loading and two unloading legs of the nominal bump (m, N), noise free."""
    x = np.concatenate([np.linspace(8e-6, 1e-4, 80), np.linspace(1e-4, 3e-5, 60)[1:],
                        np.linspace(3e-5, 1e-4, 60)[1:], np.linspace(1e-4, 2e-5, 60)[1:]])
    f, _ = TRUE.force(x)
    return x, f


# -- fit_bump_model ----------------------------------------------------------------

def test_fit_constant_force_is_a_parameter_error_not_zerodivision():
    # Before: ZeroDivisionError (a traceback from the CLI).
    d, f = _loop()
    with pytest.raises(ParameterError, match=r"force_n is constant \(0\.0 N at all"):
        fc.fit_bump_model(d, np.zeros_like(f))
    with pytest.raises(ParameterError, match=r"force_n is constant \(50\.0 N"):
        fc.fit_bump_model(d, np.full_like(f, 50.0))


def test_fit_time_reversed_loop_is_refused_as_anticlockwise():
    # Before: "k2 = inf N/m is not allowed" from inside the refit, naming no input.
    d, f = _loop()
    with pytest.raises(ParameterError, match=r"loop runs anticlockwise: at 100% of \d+ compared"
                                             r".*time order"):
        fc.fit_bump_model(d[::-1], f[::-1])


def test_fit_of_a_loop_without_hysteresis_is_not_identified():
    # A purely elastic record, f = 1e6 d.  Before: k2 = 7.8e20 N/m and gamma_mu = 0.042
    # reported as "identified: all 4 parameters".
    from foilcoeffs.app.hardware_figures import example_loop
    from foilcoeffs.model.fit import MIN_HYSTERESIS
    for d in (_loop()[0], example_loop()[0]):
        fit = fc.fit_bump_model(d, 1e6 * d)
        assert not fit.identified
        assert set(fit.unidentified) >= {"k1", "k2"}
        assert "no measurable hysteresis" in fit.message
        assert np.isinf(fit.stderr["k1"]) and np.isinf(fit.stderr["k2"])
        # gamma_mu is either flagged, or the fit's own (correct) "no friction".
        assert "gamma_mu" in fit.unidentified or fit.model.gamma_mu < MIN_HYSTERESIS
        # The one number the data do fix, the spring rate, is still right.
        assert fit.model.loading_stiffness == pytest.approx(1e6, rel=1e-9)


def test_fit_of_the_clockwise_loop_is_unchanged_by_the_new_checks():
    d, f = _loop()
    fit = fc.fit_bump_model(d + 3e-6, f)
    assert fit.identified
    assert fit.model.k1 == pytest.approx(TRUE.k1, rel=1e-6)
    assert fit.model.gamma_mu == pytest.approx(TRUE.gamma_mu, rel=1e-6)


# -- lookup ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def small_table():
    return fc.build_table(TRUE, frequency_hz=[10.0, 100.0], amplitude_m=[1e-6, 1e-5, 3e-5],
                          static_load_n=[50.0, 100.0], method="mhb", progress=False)


@pytest.mark.parametrize("args, axis", [((10.0, 1e-5, -50.0), "static_load_n"),
                                        ((10.0, 0.0, 60.0), "amplitude_m"),
                                        ((-10.0, 1e-5, 60.0), "frequency_hz")])
def test_clip_refuses_non_physical_points(small_table, args, axis):
    # Before: a load of -50 N (tension) was clipped to 50 N and got K, C with only a warning.
    unit = {"static_load_n": "N", "amplitude_m": "m", "frequency_hz": "Hz"}[axis]
    with pytest.raises(ParameterError, match=rf"{axis} = -?0?[.0-9e-]* {unit} is not allowed; expected "
                                             rf"values > 0 {unit} \(bounds='clip' moves only physical"):
        small_table.lookup(*args, bounds="clip")


def test_clip_still_moves_physical_points_onto_the_edge(small_table):
    with pytest.warns(fc.ExtrapolationWarning, match="clipped"):
        got = small_table.lookup(10.0, 1e-5, 20.0, bounds="clip")
    assert got == small_table.lookup(10.0, 1e-5, 50.0)


# -- table files -------------------------------------------------------------------

def test_swapped_column_names_are_named_in_the_error(small_table, tmp_path):
    # A file whose writer swapped the K and C column names and re-signed it.  Before: the
    # message printed the expected column line only, not what the file has or what differs.
    import re

    from foilcoeffs.tables.storage import _sign
    path = tmp_path / "t.csv"
    small_table.to_csv(path)
    lines = path.read_text().split("\n")
    lines[4] = lines[4].replace("stiffness_n_per_m,damping_ns_per_m", "damping_ns_per_m,stiffness_n_per_m")
    text = re.sub(r"# sha256 [0-9a-f]{64}", "# sha256 " + "0" * 64, "\n".join(lines))
    path.write_bytes(_sign(text.encode()))
    with pytest.raises(fc.TableFormatError, match=r"line 5, the column line, is 'frequency_hz,"
                       r"amplitude_m,static_load_n,damping_ns_per_m,.*: columns stiffness_n_per_m, "
                       r"damping_ns_per_m are renamed or swapped"):
        fc.read_table(path)


# -- command line ------------------------------------------------------------------

from foilcoeffs.app.cli import main  # noqa: E402

GRID = ["--frequency-hz", "10:100:2", "--amplitude-m", "1e-6:1e-5:2", "--static-load-n", "50:100:2"]


def _one_line_error(capsys, pattern):
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.startswith("error: "), err
    assert len(err.strip().splitlines()) == 1, err
    assert __import__("re").search(pattern, err), err


def test_build_axis_with_a_huge_n_is_refused_before_allocating(tmp_path, capsys):
    # Before: 50:100:1000000000 allocated 8 GB for the axis and the process was killed.
    out = tmp_path / "o"
    assert main(["build", *GRID[:4], "--static-load-n", "50:100:1000000000", "--out", str(out)]) == 2
    _one_line_error(capsys, r"axis static_load_n = '50:100:1000000000' \(N = 1000000000\) is not "
                            r"allowed; expected N <= 100000 values per axis")
    assert main(["build", "--frequency-hz", "10:100:100000", "--amplitude-m", "1e-6:1e-5:100000",
                 "--static-load-n", "50:100:2", "--out", str(out)]) == 2
    _one_line_error(capsys, r"grid = 100000 x 100000 x 2 = 20000000000 cells is not allowed; "
                            r"expected at most 100000000 cells")
    assert not out.exists()


def test_build_out_that_cannot_be_created_names_out(tmp_path, capsys):
    # Before: "error: [Errno 20] Not a directory: '...'", naming no option.
    blocker = tmp_path / "file.csv"
    blocker.write_text("keep me\n")
    assert main(["build", *GRID, "--out", str(blocker / "sub")]) == 2
    _one_line_error(capsys, r"--out = '.*file\.csv/sub' is not allowed; expected a directory that "
                            r"can be created \(Not a directory\)")
    assert blocker.read_text() == "keep me\n"


def _write_loop(path, d, f, header="displacement_m,force_n"):
    np.savetxt(path, np.column_stack([d, f]), delimiter=",", header=header, comments="")


def test_fit_cli_constant_force_and_reversed_loop_exit_2_without_traceback(tmp_path, capsys):
    d, f = _loop()
    _write_loop(tmp_path / "c.csv", d, np.full_like(f, 5.0))
    assert main(["fit", str(tmp_path / "c.csv")]) == 2
    _one_line_error(capsys, r"force_n is constant \(5\.0 N")
    _write_loop(tmp_path / "r.csv", d[::-1], f[::-1])
    assert main(["fit", str(tmp_path / "r.csv")]) == 2
    _one_line_error(capsys, r"loop runs anticlockwise")


def test_fit_cli_elastic_loop_exits_3(tmp_path, capsys):
    d, _ = _loop()
    _write_loop(tmp_path / "e.csv", d, 1e6 * d)
    assert main(["fit", str(tmp_path / "e.csv")]) == 3
    assert "NOT IDENTIFIED: " in capsys.readouterr().out


def test_fit_cli_binary_file_and_duplicate_columns(tmp_path, capsys):
    # Before: UnicodeDecodeError traceback; a second displacement column silently won.
    (tmp_path / "b.csv").write_bytes(b"\xff\xfe\x00garbage\n1,2\n")
    assert main(["fit", str(tmp_path / "b.csv")]) == 2
    _one_line_error(capsys, r"b\.csv: not a text CSV file \(byte 0 is not UTF-8 text\)")
    d, f = _loop()
    np.savetxt(tmp_path / "d.csv", np.column_stack([d, d * 1e3, f]), delimiter=",",
               header="displacement_m,displacement_mm,force_n", comments="")
    assert main(["fit", str(tmp_path / "d.csv")]) == 2
    _one_line_error(capsys, r"two columns give the displacement \('displacement_m' and "
                            r"'displacement_mm'\)")


def test_fit_cli_figure_path_is_checked_before_the_fit(tmp_path, capsys):
    # Before: --figure DATA.csv ran the fit, then matplotlib's ValueError traceback; a missing
    # folder failed after the fit with a bare "[Errno 2]".
    d, f = _loop()
    data = tmp_path / "loop.csv"
    _write_loop(data, d, f)
    before = data.read_bytes()
    assert main(["fit", str(data), "--figure", str(data)]) == 2
    _one_line_error(capsys, r"--figure = '.*loop\.csv' is not allowed; expected a file name ending in \.png")
    assert main(["fit", str(data), "--figure", str(tmp_path / "no" / "f.png")]) == 2
    _one_line_error(capsys, r"--figure = .* expected a path in an existing directory")
    assert data.read_bytes() == before


# -- bearing structure -------------------------------------------------------------

def test_structure_with_no_loaded_bump_raises_instead_of_zero_matrices():
    # Before: K = C = [[0, 0], [0, 0]] with nothing flagged (a rotor code gets no support).
    from foilcoeffs.tables.structure import BearingStructure, solve_static
    from foilcoeffs.tables.structure_dynamic import structure_coefficients
    s = BearingStructure.ring(12, TRUE, radius_m=0.025, axial_length_m=0.04, clearance_m=1e-5)
    st = solve_static(s, [0.0, 0.0])
    assert not st.in_contact.any()
    with pytest.raises(fc.LiftOffError, match=r"no bump carries static load \(all 12 bumps are "
                                              r"out of contact or at 0 N, largest load 0\.0 N\)"):
        structure_coefficients(s, st, 1e-6, 100.0)


def test_drop_that_would_drop_every_bump_raises():
    from foilcoeffs.tables.structure import BearingStructure, solve_static
    from foilcoeffs.tables.structure_dynamic import structure_coefficients
    s = BearingStructure.ring(12, TRUE, radius_m=0.025, axial_length_m=0.04)
    st = solve_static(s, [0.0, -200.0])
    with pytest.raises(fc.LiftOffError, match=r"every loaded bump \(\d+ of 12\) lifts off .* "
                                              r"amplitude_m 0\.001 m"):
        structure_coefficients(s, st, 1e-3, 100.0, on_lift_off="drop")
    # Dropping some bumps (not all) still works and flags them.
    amp = np.where(st.bump_load_n == st.bump_load_n.max(), 1e-7, 1e-3)
    sc = structure_coefficients(s, st, amp, 100.0, on_lift_off="drop")
    assert sc.dropped.any() and sc.stiffness[0].trace() > 0


def test_bearing_cli_with_every_bump_unloaded_exits_2(capsys):
    assert main(["bearing", "--load-n", "0,0", "--clearance-m", "1e-5"]) == 2
    _one_line_error(capsys, r"no bump carries static load")


# -- ROSS adapters -----------------------------------------------------------------

@pytest.mark.slow          # about 6 s alone, nearly all of it importing ROSS
def test_ross_table_bearing_at_a_top_edge_that_does_not_round_trip_through_2pi():
    # (2 pi f) / (2 pi) != f for f = 107.98408271867909 Hz.  Before: a valid table with that
    # top frequency could not become a ROSS bearing at all (OutOfRangeError at its own edge).
    pytest.importorskip("ross")
    from foilcoeffs.adapters.ross_bearing import bearing_from_table
    from foilcoeffs.adapters.ross_table import table_bearing
    fmax = 107.98408271867909
    assert (2 * np.pi * fmax) / (2 * np.pi) != fmax
    t = fc.build_table(TRUE, frequency_hz=[5.830281060297256, fmax], amplitude_m=[1e-5, 3e-5],
                       static_load_n=[50.0, 100.0], method="mhb", progress=False)
    for make in (table_bearing, bearing_from_table):
        elem = make(0, t, 80.0, 2e-5)
        assert elem.kxx_interpolated(2 * np.pi * fmax) == t.lookup(fmax, 2e-5, 80.0)[0]
    # A real step outside is still refused by the table-evaluating element.
    with pytest.raises(fc.OutOfRangeError, match=r"outside the table's range"):
        table_bearing(0, t, 80.0, 2e-5).kxx_interpolated(2 * np.pi * fmax * (1 + 1e-9))


def test_point_with_a_negative_mass_prints_nothing_before_the_error(capsys):
    # Before: the Eq. 10 line was printed, then "error: mass = -1.0 kg ...".
    assert main(["point", "--frequency-hz", "50", "--amplitude-m", "2e-5", "--static-load-n", "100",
                 "--mass", "-1"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: --mass = -1.0 kg is not allowed")


def test_fit_warns_when_the_displacement_looks_like_mm():
    # Before: mm passed as m gave k1 = 6e3 N/m and an offset of 8 mm without a word.
    d, f = _loop()
    with pytest.warns(UserWarning, match=r"displacement_m spans 0\.09\d* m, more than a bump foil "
                                         r"deflects \(< 0\.01 m\); if it is in mm"):
        fit = fc.fit_bump_model(d * 1e3, f)
    assert fit.model.k1 == pytest.approx(TRUE.k1 * 1e-3, rel=1e-6)   # numbers themselves unchanged


# -- build checkpoints -------------------------------------------------------------

def _ck_build(ck):
    return fc.build_table(TRUE, frequency_hz=[10.0, 100.0], amplitude_m=[1e-6, 1e-5],
                          static_load_n=[50.0, 70.0, 100.0], method="eq10", progress=False,
                          checkpoint=ck, chunk_loads=1)


def test_damaged_checkpoint_chunk_is_recomputed(tmp_path):
    # Before: zipfile.BadZipFile traceback on the resumed build.
    ck = tmp_path / "ck"
    ref = _ck_build(ck)
    chunk = sorted(ck.glob("chunk_*.npz"))[1]
    chunk.write_bytes(chunk.read_bytes()[:100])
    with pytest.warns(UserWarning, match=r"chunk_00001\.npz is damaged \(BadZipFile"):
        again = _ck_build(ck)
    assert again == ref


def test_damaged_checkpoint_manifest_is_a_clear_error(tmp_path):
    # Before: json.JSONDecodeError traceback.
    ck = tmp_path / "ck"
    _ck_build(ck)
    (ck / "manifest.json").write_text('{"build_key": ')
    with pytest.raises(ParameterError, match=r"checkpoint = '.*ck' is not allowed; expected a "
                                             r"checkpoint directory with a readable manifest\.json"):
        _ck_build(ck)


def test_fit_cli_options_of_the_other_data_kind_are_refused_not_ignored(tmp_path, capsys):
    # Before: --static-load-n with a loop was ignored (exit 0); --figure with K/C data printed a
    # note and exited 0 without writing the figure.
    d, f = _loop()
    _write_loop(tmp_path / "loop.csv", d, f)
    assert main(["fit", str(tmp_path / "loop.csv"), "--static-load-n", "100"]) == 2
    _one_line_error(capsys, r"--static-load-n = 100\.0 N is not allowed with a loop")
    a = np.array([1e-6, 2.5e-6, 5e-6, 1e-5, 2e-5])
    K, C = fc.energy_coefficients(TRUE, 100.0, a, 2 * np.pi)
    np.savetxt(tmp_path / "dyn.csv", np.column_stack([a, K, C]), delimiter=",",
               header="amplitude_m,stiffness_n_per_m,damping_n_s_per_m", comments="")
    args = ["fit", str(tmp_path / "dyn.csv"), "--static-load-n", "100", "--frequency-hz", "1"]
    assert main(args + ["--figure", str(tmp_path / "f.png")]) == 2
    _one_line_error(capsys, r"--figure is not allowed with dynamic K/C data")
    assert main(args) == 0


def test_table_writers_name_the_path_asked_for(small_table, tmp_path):
    # Before: to_csv('') -> FileNotFoundError about '/cwd/..<pid>.<random>.tmp' -> ''; a
    # directory or a missing folder was reported through the temporary file's name.
    with pytest.raises(ParameterError, match=r"path = '' \(an empty path\) is not allowed"):
        small_table.to_csv("")
    with pytest.raises(ParameterError, match=r"that path is an existing directory"):
        small_table.to_json(tmp_path)
    target = tmp_path / "missing" / "t.csv"
    with pytest.raises(FileNotFoundError, match=rf"cannot write '{target}' \(No such file or "
                                                r"directory; folder"):
        small_table.to_csv(target)
    assert not list(tmp_path.rglob("*.tmp"))


def test_bench_json_is_checked_first_and_an_existing_file_survives_a_failed_run(tmp_path, capsys,
                                                                               monkeypatch):
    # Before: --json DIR said "[Errno 21] Is a directory" (no option named), and an existing
    # --json file was truncated to 0 bytes before the benchmark ran, so an interrupted run lost it.
    import foilcoeffs.app.bench as bench

    def interrupted(quick=False):
        raise KeyboardInterrupt

    monkeypatch.setattr(bench, "run_bench", interrupted)
    assert main(["bench", "--json", str(tmp_path)]) == 2
    _one_line_error(capsys, r"--json = '.*' is not allowed; expected a file path; that path is an "
                            r"existing directory")
    assert main(["bench", "--json", str(tmp_path / "no" / "b.json")]) == 2
    _one_line_error(capsys, r"--json = .* expected a path in an existing directory")
    old = tmp_path / "old.json"
    old.write_text('{"kept": true}\n')
    assert main(["bench", "--json", str(old)]) == 130
    assert old.read_text() == '{"kept": true}\n'


def test_structure_with_a_table_of_another_model_is_refused(small_table):
    # Before: `foilcoeffs bearing --k1 3e6 --table nominal.csv` solved the static loads with
    # k1 = 3e6 and took K from the 6e6 table: bump K = 5.0e6 N/m > k1 = 3e6, unflagged.
    from foilcoeffs.tables.structure import BearingStructure, solve_static
    from foilcoeffs.tables.structure_dynamic import structure_coefficients
    soft = fc.BumpModel(3e6, 1e6, 0.1)
    s = BearingStructure.ring(12, soft, radius_m=0.025, axial_length_m=0.04)
    st = solve_static(s, [0.0, -300.0])
    with pytest.raises(ParameterError, match=r"table\.model = BumpModel\(k1=6000000\.0.* is not "
                                             r"allowed with bump \d+'s model BumpModel\(k1=3000000\.0"):
        structure_coefficients(s, st, 2e-6, 50.0, table=small_table, bounds="clip")
    same = BearingStructure.ring(12, TRUE, radius_m=0.025, axial_length_m=0.04)
    st = solve_static(same, [0.0, -300.0])
    with pytest.warns(fc.ExtrapolationWarning):
        sc = structure_coefficients(same, st, 2e-6, 50.0, table=small_table, bounds="clip")
    assert np.all(sc.bump_stiffness <= TRUE.k1)


def test_symmetric_ring_gives_symmetric_k_whatever_the_rounding():
    # 12 bumps from 0 deg, a vertical load: the bumps at 0 and 180 deg sit at zero deflection.
    # The equilibrium's x = 1.2e-20 m gave the 0-deg bump 8.8e-15 N (in contact) and the
    # 180-deg bump none.  Before: at zero amplitude K_xx = 3 k1 (one side bump counted as
    # stuck); at 2 um a LiftOffError about the 8.8e-15 N bump.  Independent reference: the
    # loaded bumps at 210..330 deg, stuck, K_xx = k1 * sum(cos^2), K_yy = k1 * sum(sin^2).
    from foilcoeffs.tables.structure import BearingStructure, solve_static
    from foilcoeffs.tables.structure_dynamic import structure_coefficients
    s = BearingStructure.ring(12, TRUE, radius_m=0.025, axial_length_m=0.04)
    st = solve_static(s, [0.0, -300.0])
    sc = structure_coefficients(s, st, 0.0, 50.0)
    th = np.radians([210.0, 240.0, 270.0, 300.0, 330.0])
    assert sc.stiffness[0, 0, 0] == pytest.approx(TRUE.k1 * np.sum(np.cos(th) ** 2), rel=1e-12)
    assert sc.stiffness[0, 1, 1] == pytest.approx(TRUE.k1 * np.sum(np.sin(th) ** 2), rel=1e-12)
    assert sc.bump_stiffness[0, 0] == 0.0 == sc.bump_stiffness[0, 6]
    structure_coefficients(s, st, 2e-6, 50.0)          # no LiftOffError from a rounding-level load


def test_fit_cli_names_the_file_line_of_a_nan_sample(tmp_path, capsys):
    # Before: "displacement_m[5] = nan m", an index into the array, not the file's line 7.
    d, f = _loop()
    d = d.copy()
    d[5] = np.nan
    _write_loop(tmp_path / "n.csv", d, f)
    assert main(["fit", str(tmp_path / "n.csv")]) == 2
    _one_line_error(capsys, r"n\.csv: line 7, column 'displacement_m': 'nan' is not allowed; "
                            r"expected a finite number")


def test_bearing_cli_typo_sized_ring_or_load_steps_exit_2_at_once(capsys):
    # Before: --bumps 1000000000 allocated the ring until the process was killed;
    # --load-steps 1000000000 ran Newton a billion times.
    assert main(["bearing", "--load-n", "0,-432", "--bumps", "1000000000"]) == 2
    _one_line_error(capsys, r"n_bumps = 1000000000 is not allowed; expected an integer in \[1, 100000\]")
    assert main(["bearing", "--load-n", "0,-432", "--load-steps", "1000000000"]) == 2
    _one_line_error(capsys, r"load_steps = 1000000000 is not allowed; expected an integer in \[1, 10000\]")
