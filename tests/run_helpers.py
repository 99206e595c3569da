"""Helpers shared by the sweep and reproduction tests: a failing seed, the CLI in-process."""

from __future__ import annotations

import pytest


def fail_seed(monkeypatch, bad_seed: int) -> None:
    """Make the run of ``bad_seed`` raise, in this process (serial sweeps)."""
    from evorob.evolve import runner

    real = runner.run_experiment

    def run_experiment(experiment, config, seed, **kwargs):
        if seed == bad_seed:
            raise RuntimeError(f"injected failure at seed {seed}")
        return real(experiment, config, seed, **kwargs)

    monkeypatch.setattr(runner, "run_experiment", run_experiment)


def cli(args, capsys):
    """Run ``evorob ARGS`` in-process; returns (exit code, stdout, stderr)."""
    from evorob.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err
