"""What a new user sees from the command line: help, defaults, messages, progress."""

import os
import subprocess
import sys

import pytest

from foilcoeffs.app import cli
from foilcoeffs.solvers.settings import HarmonicSettings


def _sub(name):
    return cli.build_parser()._subparsers._group_actions[0].choices[name]


def _help(name):
    return _sub(name).format_help()


def _option(name, flag):
    return _sub(name)._option_string_actions[flag]


def test_every_option_has_help_and_every_default_is_shown():
    for name in ("build", "point", "bench", "plot"):
        for action in _sub(name)._actions:
            if action.dest == "help":
                continue
            assert action.help, f"{name} {action.option_strings} has no help"
            if action.default not in (None, False) and action.option_strings:
                assert "default" in action.help, f"{name} {action.option_strings} hides its default"
    for flag, default in (("--method", "both"), ("--harmonics", "auto"), ("--samples", "256"),
                          ("--mass", "0.0"), ("--jobs", "1"), ("--formats", "csv,json")):
        assert f"(default: {default}" in _option("build", flag).help, flag
        assert str(_sub("build").get_default(flag[2:])) == default, flag
    assert "kg" in _option("build", "--mass").help
    # The numbers the --harmonics help quotes for auto are the solver's defaults.
    auto = HarmonicSettings(harmonics="auto")
    text = " ".join(_help("build").split())
    assert f"<= {auto.truncation_tolerance * 100:g} %" in text
    assert f"up to {auto.max_harmonics})" in text
    assert "help" in _help("build") and "(default: auto)" in text


def test_point_options_state_units():
    for flag, unit in (("--frequency-hz", "(Hz)"), ("--amplitude-m", "(m)"),
                       ("--static-load-n", "(N)"), ("--mass", "(kg")):
        assert unit in _option("point", flag).help, flag
    assert _option("bench", "--quick").help and _option("plot", "--out").help


def test_plot_default_is_not_the_source_tree_figures():
    assert _sub("plot").get_default("out") == cli.DEFAULT_FIGURES
    assert "docs" not in cli.DEFAULT_FIGURES and not os.path.isabs(cli.DEFAULT_FIGURES)


def test_formats_csv_prints_dot_csv(tmp_path, capsys):
    assert cli.main(["build", "--method", "eq10", "--formats", "csv", "--frequency-hz", "5,50",
                     "--amplitude-m", "1e-6:1e-4:4", "--static-load-n", "20,400", "--quiet",
                     "--no-checkpoint", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"-> {tmp_path}{os.sep}swanson2006_eq10.csv;" in out and "{" not in out


def test_progress_in_a_pipe_is_logged_periodically(tmp_path):
    r = subprocess.run([sys.executable, "-m", "foilcoeffs", "build", "--method", "eq10",
                        "--frequency-hz", "5,50", "--amplitude-m", "1e-6:1e-4:4",
                        "--static-load-n", "lin:20:400:10", "--chunk-loads", "1",
                        "--no-checkpoint", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)       # 10 chunks, one per load
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "build progress" in ln]
    assert len(lines) == 10 and lines[-1].endswith("s") and "10/10 chunks (100 %)" in lines[-1]
    quiet = subprocess.run([sys.executable, "-m", "foilcoeffs", "build", "--method", "eq10",
                            "--frequency-hz", "5,50", "--amplitude-m", "1e-6:1e-4:4",
                            "--static-load-n", "20,400", "--no-checkpoint", "--quiet",
                            "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and "build progress" not in quiet.stderr


def test_missing_matplotlib_hint_suits_a_source_install(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert cli.main(["plot", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "pip install matplotlib" in err and "pip install '.[plot]'" in err


def test_skipped_ross_figure_is_reported(monkeypatch, capsys, tmp_path):
    from foilcoeffs.adapters import (_ross_checks, describing_figures, figures, rotor_mhb_figures,
                                     ss_figures, whirl_hb_figures)

    def no_ross():
        raise ImportError("No module named 'ross'")

    monkeypatch.setattr(_ross_checks, "_ross", no_ross)
    monkeypatch.setattr(ss_figures, "write_figures", lambda d: [])
    monkeypatch.setattr(describing_figures, "write_figures", lambda d: [])
    monkeypatch.setattr(rotor_mhb_figures, "write_figures", lambda d: [])
    monkeypatch.setattr(whirl_hb_figures, "write_figures", lambda d: [])
    assert figures.write_figures(tmp_path) == []
    assert "skipped the ROSS rotor figure: ROSS is not installed" in capsys.readouterr().err
