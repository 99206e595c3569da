"""Errors reach the user as one verbatim line: install hints, missing extras."""

from __future__ import annotations

import sys

import pytest

from evorob.cli.main import main
from evorob.errors import ConfigError, MissingExtraError, missing_extra


def _run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.err


def test_install_hints_are_printed_verbatim(monkeypatch, capsys):
    from evorob.evolve.runlog import RunDir

    def fail(*args, **kwargs):
        raise ConfigError("rendered hallways need MuJoCo: pip install 'evorob[sim]'")

    monkeypatch.setattr(RunDir, "open", fail)
    code, err = _run(["show", "."], capsys)
    assert code == 2
    assert "pip install 'evorob[sim]'" in err
    assert len(err.strip().splitlines()) == 1


def test_a_missing_extra_is_one_line_naming_it(monkeypatch, tmp_path, capsys):
    for name in [m for m in sys.modules if m.startswith("evorob.vision.label")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "fastapi", None)  # as if not installed
    code, err = _run(["vision", "label", str(tmp_path), "--no-open"], capsys)
    assert code == 2
    assert "the 'label' extra is not installed" in err
    assert "pip install 'evorob[label]'" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_missing_extra_only_for_optional_modules():
    error = missing_extra(ModuleNotFoundError("no", name="mujoco"))
    assert isinstance(error, MissingExtraError) and isinstance(error, ImportError)
    assert "evorob[sim]" in str(error)
    assert missing_extra(ModuleNotFoundError("no", name="numpy")) is None
